"""`fowt report RUN_DIR`: one HTML page; every figure and table it lists is there and linked."""

import json
import shutil
from html.parser import HTMLParser
from pathlib import Path

import pytest

from fowt_control.report import report_main
from fowt_sim.params import default_params_path


class Links(HTMLParser):
    def __init__(self):
        super().__init__()
        self.ids, self.hrefs, self.srcs, self.tables, self.imgs = set(), [], [], [], []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "a" and "href" in a:
            self.hrefs.append(a["href"])
        if tag == "img":
            self.srcs.append(a["src"])
        if tag == "table":
            self.tables.append(a.get("id"))


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """What the identification writes: identified.yaml, validation PNGs, a JSON summary."""
    d = tmp_path_factory.mktemp("identified")
    shutil.copy(default_params_path(), d / "identified.yaml")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    fig.savefig(d / "fig8_rotational.png")
    plt.close(fig)
    (d / "identification.json").write_text(json.dumps({"equations": {"pitch": {
        "chosen": "oe", "oe": {"fit_validate_percent": 85.0, "rmse_validate": 0.2,
                               "fit_train_percent": 86.0}}}, "source": "run.csv"}))
    return d


def test_report_links_everything(run_dir, capsys):
    assert report_main([str(run_dir), "--json", "--sweep-grid", "0:2.24:5"]) == 0
    info = json.loads(capsys.readouterr().out)
    page = Path(info["report"])
    parser = Links()
    parser.feed(page.read_text())
    # Validation plot, Fig. 9, four root loci, Fig. 12, the sweep.
    assert len(info["figures"]) == 8 and "fig8_rotational.png" in info["figures"]
    assert len(parser.srcs) == len(info["figures"])
    for src in parser.srcs + [h for h in parser.hrefs if not h.startswith("#")]:
        path = page.parent / src
        assert path.is_file() and path.stat().st_size > 0, src
    anchors = [h[1:] for h in parser.hrefs if h.startswith("#")]
    assert all(a in parser.ids for a in anchors)
    # Every table is promised in the contents and every promise lands on a table or figure.
    assert set(info["tables"]) == set(parser.tables) and set(info["tables"]) <= set(anchors)
    assert sum(a.startswith("fig-") for a in anchors) == len(info["figures"])
    text = page.read_text()
    for paper_number in ("0.27", "0.45", "0.43", "Table 3", "identified coefficients", "85"):
        assert paper_number in text


def test_report_numbers_next_to_papers(run_dir, capsys):
    assert report_main([str(run_dir), "--json", "--sweep-grid", "0:2.24:3",
                        "--out", str(run_dir / "r2.html")]) == 0
    n = json.loads(capsys.readouterr().out)["numbers"]
    assert n["pitch_loop"]["closed_loop"]["damping_ratio"] == pytest.approx(0.27, abs=0.01)
    assert n["root_locus"]["roll_generator-torque_p"]["max_gain"] == pytest.approx(1.5)


def test_report_refuses_missing_dir(tmp_path, capsys):
    assert report_main([str(tmp_path / "nope")]) == 2
    assert "not a directory" in capsys.readouterr().err
