"""`fowt report DIR` of a `fowt study` folder: what was run, a figure per statistic kept
(controllers side by side, a panel per heading), the summary's numbers in a table, every
image beside the page; loaded in headless Chromium when it is installed."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pyarrow.parquet as pq
import pytest
import yaml
from test_report import Page, probed

from fowt_control.commands.report import report_main
from fowt_control.study import load_study, run_study
from fowt_control.study.page import stat_label
from fowt_control.study.run import stat_columns

# 2 sea states x 2 headings x 2 controllers x 2 seeds = 16 runs of 60 s.
STUDY = {
    "name": "tiny-report", "duration": 60.0, "dt": 0.05, "transient": 10.0,
    "sea_states": [1, {"hs": 5.0, "tp": 10.0}], "headings": [0, 30], "wind": [{"mean": 14}],
    "seeds": [0, 1], "controllers": [{"name": "open-loop", "law": "off"}, {"name": "pd-paper", "law": "pd"}],
    "channels": ["roll", "pitch", "rotor_speed"], "statistics": ["std"],
}


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("study")
    (d / "tiny.yaml").write_text(yaml.safe_dump(STUDY))
    study = load_study(d / "tiny.yaml")
    assert run_study(study, d / "out").complete
    return d / "out", study


@pytest.fixture(scope="module")
def report(study_dir):
    import sys
    from io import StringIO

    out, sys.stdout = sys.stdout, StringIO()
    try:
        assert report_main([str(study_dir[0]), "--json"]) == 0
        info = json.loads(sys.stdout.getvalue())
    finally:
        sys.stdout = out
    return info


def test_study_page_figures_and_facts(report, study_dir):
    folder, study = study_dir
    page_path = folder / "report.html"
    assert Path(report["report"]) == page_path
    text = page_path.read_text()
    page = Page(text)
    stats = stat_columns(study)
    assert len(stats) == 9 and len(page.srcs) == len(stats) == len(report["figures"])
    assert all((folder / s).is_file() and s.startswith("report_files/") for s in page.srcs)
    assert "reproduced within their tolerance" not in text and "None" not in text
    # What was run: the study, its axes and values, the runs.
    for words in ("tiny-report", "SSN 1, Hs 5 m, Tp 10 s", "0 deg, 30 deg", "open-loop (off)",
                  "pd-paper (pd)", "16 of 16"):
        assert words in text, words
    assert re.search(r"<dt>failed runs</dt><dd>0</dd>", text)
    captions = re.findall(r"<figcaption>Figure \d+: ([^<]*)</figcaption>", text)
    assert captions[:3] == [f"{stat_label(c)} against sea state" for c in stats[:3]]
    assert "roll std [deg]" in captions[0] and "blade pitch travel [deg]" in captions[3]


def test_study_table_holds_the_summary(report, study_dir):
    folder, study = study_dir
    page = Page((folder / "report.html").read_text())
    header, *rows = page.tables["summary-table"]
    assert header[:4] == ["controller", "sea state", "heading", "runs"]
    summary = pq.read_table(folder / "summary.parquet").to_pylist()
    assert len(rows) == len(summary) == 8
    by_key = {(r[0], r[1], r[2]): dict(zip(header, r)) for r in rows}
    pitch = "pitch std [deg] mean"
    for s in summary:
        sea = "SSN 1" if s["sea_state"] == 1 else "Hs 5 m, Tp 10 s"
        row = by_key[(s["controller"], sea, f"{s['heading']:g} deg")]
        assert row["runs"] == "2" and row["failed runs"] == "0"
        assert float(row[pitch]) == pytest.approx(s["pitch_std_mean_over_seeds"], rel=5e-4)
        assert float(row["pitch std [deg] std over seeds"]) == pytest.approx(
            s["pitch_std_std_over_seeds"], rel=5e-4, abs=1e-12)
    # The controllers differ where they should: the PD damps pitch in 5 m seas.
    open_, pd = (by_key[(c, "Hs 5 m, Tp 10 s", "30 deg")][pitch] for c in ("open-loop", "pd-paper"))
    assert float(pd) < float(open_)


def test_study_report_refuses_a_folder_without_study_json(study_dir, tmp_path, capsys):
    folder, _ = study_dir
    (tmp_path / "runs.parquet").write_bytes((folder / "runs.parquet").read_bytes())
    assert report_main([str(tmp_path)]) == 2
    assert "study.json: not readable as a fowt study's study.json" in capsys.readouterr().err


def test_study_report_in_chromium(report, tmp_path):
    seen = probed(Path(report["report"]), tmp_path / "profile")
    assert [s for s, _ in seen["images"]] == report["figures"]
    assert all(w > 0 for _, w in seen["images"]), seen["images"]
    assert seen["innerWidth"] == 1280 and seen["scrollWidth"] <= seen["innerWidth"]


def test_the_site_table_weights_each_wind_as_the_weibull_says(tmp_path):
    """A grid over wind alone (sea_by_wind) with two controllers: the site table's lifetime DEL
    is the Miner mix of the winds' DELs under the Rayleigh weights (0.568635 at 5 m/s, 0.431365
    at 15 m/s for a 10 m/s site, tests/test_loads.py), its mean power the weighted mean, and
    each value's ratio is to the first controller's."""
    from fowt_control.study.page import site_table

    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump({"wind": [5, 15], "sea_by_wind": {5: 3, 15: 6}, "seeds": 1,
                                    "controllers": [{"name": "base", "law": "off"},
                                                    {"name": "pd", "law": "pd"}]}))
    study = load_study(path)
    dels = {"base": (100.0, 200.0), "pd": (100.0, 100.0)}
    summary = [{"controller": c, "wind": w, "TwrBsMyt_DEL_mean_over_seeds": d, "GenPwr_mean_mean_over_seeds":
                1000.0 * w} for c, pair in dels.items() for w, d in zip((5.0, 15.0), pair)]
    tables = []

    class Tables:
        def table(self, title, columns, rows, ident):
            tables.append((columns, rows))

    out = site_table(Tables(), study, summary, mean_wind=10.0)
    w = [0.568635, 0.431365]
    assert out["weights"] == pytest.approx(w, abs=2e-6)
    assert out["values"]["base"][0] == pytest.approx((w[0] * 100.0**4 + w[1] * 200.0**4) ** 0.25, rel=1e-5)
    assert out["values"]["pd"][0] == pytest.approx(100.0)
    assert out["values"]["base"][-1] == pytest.approx(w[0] * 5000.0 + w[1] * 15000.0, rel=1e-5)
    (columns, rows), = tables
    assert columns[0] == "controller" and columns[-1] == "electrical power [kW]"
    assert rows[0][1].endswith("(1.000)") and rows[1][1].startswith("100 (")
