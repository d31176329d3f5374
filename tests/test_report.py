"""`fowt report RUN_DIR`: a page read top-down from a short experiment-like run, in a folder
that can be moved, checked in headless Chromium (images loaded, no horizontal scroll, the
headline holding the run's numbers)."""

import html
import json
import math
import re
import shutil
from html.parser import HTMLParser
from pathlib import Path

import pytest
import support
from support import browse, needs_rosco_wheel

from fowt_control.commands.identify import identify_main
from fowt_control.commands.report import report_main
from fowt_control.commands.validate import validate_main
from fowt_sim.core.params import default_params_path, load_params
from fowt_sim.core.scenario import Scenario, ScenarioConfig
from fowt_sim.core.simulate import simulate

T, DT = 300.0, 0.05       # s: long enough for the chirps' 0.01 Hz, short enough for a test


class Page(HTMLParser):
    """Ids, links, images, section headings and table cells of a page."""

    def __init__(self, text):
        super().__init__()
        self.ids, self.hrefs, self.srcs, self.h2, self.tables, self._cell = [], [], [], [], {}, None
        self._table = None
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.append(a["id"])
        if tag == "a" and "href" in a:
            self.hrefs.append(a["href"])
        if tag == "img":
            self.srcs.append(a["src"])
        if tag == "h2":
            self.h2.append(a.get("id"))
        if tag == "table":
            self._table = a.get("id")
            self.tables[self._table] = []
        if tag == "tr" and self._table:
            self.tables[self._table].append([])
        if tag in ("td", "th") and self._table:
            self._cell = []

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self.tables[self._table][-1].append("".join(self._cell).strip())
            self._cell = None
        if tag == "table":
            self._table = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


@pytest.fixture(scope="module")
def experiment(tmp_path_factory):
    """What `fowt experiment` writes, from a 300 s batch run instead of a recording: the run,
    identified.yaml, identification.json, validation.json and plots/ (fowt identify and
    fowt validate, as the experiment calls them)."""
    d = tmp_path_factory.mktemp("experiment")
    params = load_params()
    cfg = ScenarioConfig(excitation="chirp", sea_state=6, heading=30.0, wind=14.0, seed=1, duration=T,
                         wind_steps=((90.0, 1.0), (210.0, -1.5)))
    simulate(params, Scenario(cfg, params).inputs(int(T / DT), DT), apply_limits=False).save(d / "run.csv")
    half = f"{T / 2:g}"
    assert identify_main([str(d / "run.csv"), "--train", f"0:{half}", "--validate", f"{half}:{T:g}",
                          "--dt-id", "0.1", "--out", str(d / "identified.yaml"), "--plots", str(d / "plots"),
                          "--summary", str(d / "identification.json")]) == 0
    assert validate_main([str(d / "run.csv"), "--params", str(d / "identified.yaml"), "--from", half,
                          "--plots", str(d / "plots"), "--summary", str(d / "validation.json")]) == 0
    return d


@pytest.fixture(scope="module")
def report(experiment):
    import sys
    from io import StringIO

    out, sys.stdout = sys.stdout, StringIO()
    try:
        assert report_main([str(experiment), "--json", "--sweep-grid", "0:2.24:5"]) == 0
        info = json.loads(sys.stdout.getvalue())
    finally:
        sys.stdout = out
    return info


def test_report_reads_top_down(report, experiment):
    page_path = Path(report["report"])
    text = page_path.read_text()
    page = Page(text)
    # Summary first, then the run's figures, the coefficients, the analysis and the sweep.
    assert page.h2[:2] == ["summary", None]          # None: the contents list after the summary
    assert [h for h in page.h2 if h] == ["summary", "figures", "coefficients", "analysis", "sweep",
                                         "controllers", "openfast"]
    assert f"No controllers.json in {experiment}: run fowt analyze controllers --out {experiment}" in text
    assert next(iter(page.tables)) == "headline"
    # What was run: the source, the windows and the sea state recorded in it (SSN 6, 30 deg).
    assert f"{experiment / 'run.csv'}" in text and "train 0-150 s, validate 150-300 s" in text
    hs = float(re.search(r"Hs (\d+\.\d+) m \(4 std", text).group(1))
    assert hs == pytest.approx(5.0, abs=0.5) and "heading 30 deg" in text
    # Figs. 6-8, the coupled re-simulation and its PSDs are on the page, copied beside it.
    for name in ("fig6_rotor", "fig7_translational", "fig8_rotational", "validation_rotational",
                 "validation_psd"):
        assert f"report_files/plots/{name}.png" in page.srcs, name
    assert page.srcs[0] == "report_files/fit_per_dof.png" and page.srcs == report["figures"]
    # No JSON key paths or Python's None; every table has named columns.
    assert "None" not in text and not re.search(r"\b(fits|coupled_fit_percent)\.\w+", text)
    for ident, rows in page.tables.items():
        assert rows[0] and all(rows[0]), ident
    # Coefficients: 4 significant digits, units, and this run's difference from Eq. (34)'s
    # D_phi = -0.1048 (the paper's, typed here).
    coef = {(r[0], r[1]): r for r in page.tables[report["tables"][1]][1:]}
    ident = load_params(experiment / "identified.yaml").coefficients
    d_phi = coef[("pitch", "D_phi")]
    assert d_phi[2] == "1/s" and d_phi[5] == "paper"
    assert float(d_phi[3]) == pytest.approx(ident["pitch"]["D_phi"], rel=5e-4)
    assert float(d_phi[6]) == pytest.approx(100 * (ident["pitch"]["D_phi"] + 0.1048) / 0.1048, abs=1e-3)
    assert len(d_phi[3].lstrip("-").replace(".", "").lstrip("0")) <= 4
    assert coef[("pitch", "Fd_phi")][2] == "deg/(m·s)" and coef[("roll", "Te_ktheta")][2] == "deg/(kN·m·s²)"
    # Every in-page link lands.
    assert all(h[1:] in page.ids for h in page.hrefs if h.startswith("#"))


def test_report_folder_moves(report, tmp_path):
    src = Path(report["report"])
    shutil.copy(src, tmp_path / "report.html")
    shutil.copytree(src.parent / "report_files", tmp_path / "report_files")
    page = Page((tmp_path / "report.html").read_text())
    links = page.srcs + [h for h in page.hrefs if not h.startswith("#")]
    assert links and all((tmp_path / s).is_file() for s in links)
    assert report["size_bytes"] == sum(p.stat().st_size for p in tmp_path.rglob("*") if p.is_file())


# What the browser loaded and laid out.
SEEN = """(() => {
  const rows = id => [...document.querySelectorAll(`#${id} tbody tr`)].map(
    r => [...r.cells].map(c => c.textContent));
  return {images: [...document.images].map(i => [i.getAttribute("src"), i.naturalWidth]),
          scrollWidth: document.documentElement.scrollWidth, innerWidth: window.innerWidth,
          headline: rows("headline"), controllers: rows("controllers")};
})()"""


def probed(page: Path, profile: Path) -> dict:
    """What SEEN saw of `page` in the browser."""
    return support.probed(page, profile, SEEN)


def test_report_in_chromium(report, experiment, tmp_path):
    page = Path(report["report"])
    seen = probed(page, tmp_path / "profile")
    # Every image loaded, and none makes the page scroll sideways at 1280 px.
    assert [s for s, _ in seen["images"]] == report["figures"]
    assert all(w > 0 for _, w in seen["images"]), seen["images"]
    assert seen["innerWidth"] == 1280 and seen["scrollWidth"] <= seen["innerWidth"]
    # The headline holds this run's numbers: the identified file's and the analyses'.
    rows = {r[0]: r for r in seen["headline"]}
    assert len(rows) == len(report["headline"]) >= 15
    ident = load_params(experiment / "identified.yaml").coefficients
    assert float(rows["pitch K_phi (Eqs. 33-35)"][2]) == pytest.approx(ident["pitch"]["K_phi"], rel=5e-4)
    # The PD's closed-loop damping of the identified Eq. (34) by hand: with beta = -K (ph_dot + ph),
    # (1 + K b1) s^2 + (-D + K (b1 + b0)) s + (-K_phi + K b0) = 0 (pitch reads no other DoF here).
    pitch, k = ident["pitch"], 1.12
    assert pitch["Fh_phi_xdot"] == pitch["G_phi_psidot"] == pitch["Ta_phi_w"] == 0.0
    a2 = 1 + k * pitch["Ta_dphi"]
    a1 = -pitch["D_phi"] + k * (pitch["Ta_dphi"] + pitch["Ta_kphi"])
    a0 = -pitch["K_phi"] + k * pitch["Ta_kphi"]
    closed = a1 / (2 * math.sqrt(a0 * a2))
    assert float(rows["pitch PD (Eq. 36) closed-loop damping ratio"][2]) == pytest.approx(closed, rel=5e-4)
    assert [r[5] == "✓" for r in seen["headline"]] == [h["ok"] for h in report["headline"]]
    # A screenshot of the first screen for a person to look at.
    shot = experiment / "report_first_screen.png"
    browse(page, tmp_path / "profile", f"--screenshot={shot}")
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and shot.stat().st_size > 20_000


def test_report_numbers_next_to_papers(report, experiment):
    """The page's section 6 numbers are those of the analysis of the identified file (their
    agreement with the paper is test_analysis's, on the paper's own coefficients)."""
    from fowt_control.analysis import pitch_loop_analysis

    n = report["numbers"]
    analysed = pitch_loop_analysis(load_params(experiment / "identified.yaml")).to_dict()
    assert n["pitch_loop"]["closed_loop"] == pytest.approx(analysed["closed_loop"], rel=1e-12)
    assert n["root_locus"]["roll_generator-torque_p"]["max_gain"] == pytest.approx(1.5)
    # A 300 s run identifies pitch within the headline's 5%: the check marks say so.
    marks = {h["quantity"]: h["ok"] for h in report["headline"]}
    assert marks["pitch K_phi (Eqs. 33-35)"] and marks["Table 3 max gain, pitch to blade pitch"]


def test_report_of_a_bare_folder(tmp_path, capsys):
    """Only a parameter file and a plot: the page says what is missing and still analyses."""
    shutil.copy(default_params_path(), tmp_path / "identified.yaml")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    fig.savefig(tmp_path / "my_plot.png")
    plt.close(fig)
    assert report_main([str(tmp_path), "--json", "--sweep-grid", "", "--out",
                        str(tmp_path / "page.html")]) == 0
    info = json.loads(capsys.readouterr().out)
    text = Path(info["report"]).read_text()
    assert "page_files/plots/my_plot.png" in info["figures"]
    assert "no validation.json in the folder" in text and 'id="sweep"' not in text
    assert "None" not in text


def test_report_refuses_missing_dir(tmp_path, capsys):
    assert report_main([str(tmp_path / "nope")]) == 2
    assert "not a directory" in capsys.readouterr().err


@needs_rosco_wheel
def test_report_shows_the_controller_comparison(tmp_path, capsys):
    """`fowt analyze controllers --out DIR` (one seed, 10 s: the length proves nothing here) and
    the page of DIR: its comparison table, seen in the browser, holds the file's numbers."""
    from fowt_control.commands.analyze import main as analyze_main

    shutil.copy(default_params_path(), tmp_path / "identified.yaml")
    assert analyze_main(["controllers", "--seeds", "3", "--duration", "10", "--t-from", "0", "--quiet",
                         "--json", "--out", str(tmp_path)]) == 0
    written = json.loads(capsys.readouterr().out)
    assert written["file"] == str(tmp_path / "controllers.json")
    assert report_main([str(tmp_path), "--json", "--sweep-grid", ""]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["numbers"]["controllers"]["seeds"] == [3]
    seen = probed(Path(info["report"]), tmp_path / "profile")
    rows = {r[0]: r for r in seen["controllers"]}
    assert seen["scrollWidth"] <= seen["innerWidth"]
    table = written["controllers"]
    assert len(rows) == 8 and list(table) == ["off", "pd", "rosco", "rosco+pd"]
    for metric, label in (("rotor_speed_std", "rotor speed std"), ("pitch_std", "platform pitch std"),
                          ("power_mean", "generator power mean")):
        shown = [float(c.split(" ± ")[0]) for c in rows[label][2:]]
        assert shown == pytest.approx([table[n][metric]["mean"] for n in table], rel=5e-4), label
    assert rows["rotor speed std"][1] == "rpm"
    # ROSCO regulates the rotor differently from open loop even in 10 s: the columns are the runs'.
    assert table["rosco"]["rotor_speed_std"]["mean"] != table["off"]["rotor_speed_std"]["mean"]


def test_a_broken_comparison_file_is_named(tmp_path):
    """What the page says instead of the table (controllers_section shows the message)."""
    from fowt_control.analysis.controllers import load

    path = tmp_path / "controllers.json"
    for text, why in (('{"controllers": {"pd": {}}}', "KeyError: 'sea'"), ("{", "JSONDecodeError")):
        path.write_text(text)
        with pytest.raises(ValueError, match=f"{path}: not a comparison of fowt analyze controllers "
                          f"\\({why}"):
            load(path)


def test_the_report_says_what_the_paper_design_does_on_openfast(report):
    """A linear run's report (make run) shows the committed OpenFAST verification beside the
    paper's numbers: the same Eq. (36) gains with the paper's model's sign (kp +1.12) make
    OpenFAST's platform pitch worse, the sign designed on OpenFAST's identified model does not."""
    text = Path(report["report"]).read_text()
    page = Page(text)
    assert "A committed result: " in text and "fowt verify" in text
    runs = {row[0]: row for row in page.tables["openfast-predicted"][1:]}
    paper = "paper's PD (the paper's model's sign)"
    worse = float(runs[f"{paper}: pitch std ratio"][1].replace("×", ""))
    better = float(runs["designed PD: pitch std ratio"][1])
    assert better < 1.0 < worse
    assert report["numbers"]["openfast"]["gains"][paper]["kp"] == pytest.approx(1.12)
    assert "on OpenFAST" in text and f"{paper} ×" in html.unescape(text)
