"""`fowt report RUN_DIR`: one HTML page with the identification tables and validation plots
found in RUN_DIR and the section 6 analyses of its model, numbers next to the paper's.

RUN_DIR is what `fowt identify` writes: `identified.yaml` (a parameter file), PNG validation
plots and a JSON summary (found by globbing `*.png` and `*.json`). Without identified.yaml
the analyses use --params or the bundled default. Open/closed runs for Figs. 13-14 are taken
from --compare OPEN CLOSED or from files named *open*.csv|npz and *closed*.csv|npz in RUN_DIR.
The page links every figure and table from its contents list; all paths are relative, so the
directory can be moved or served as it is.
"""

from __future__ import annotations

import html
import json
from pathlib import Path

import numpy as np

from fowt_sim.params import default_params_path, load_params
from fowt_sim.schema import DOFS

from .commands.common import Parser, command, print_json
from .laws import TABLE3

PAPER = {  # section 6 of the paper
    "open_damping": 0.10, "open_wn": 0.52, "closed_damping": 0.27, "closed_wn": 0.45,
    "p_damping": 0.4, "std_ratio": 0.43, "energy_ratio": 0.5,
}


def esc(x) -> str:
    return html.escape(str(x))


def fmt(v) -> str:
    if isinstance(v, bool) or v is None:
        return esc(v)
    if isinstance(v, (int, float, np.floating)):
        v = float(v)
        return f"{v:.4g}" if v == v else "nan"
    return esc(v)


class Page:
    """Collects sections, figures and tables; every one gets an id the contents list links."""

    def __init__(self, title: str, root: Path):
        self.title, self.root = title, root
        self.body: list[str] = []
        self.toc: list[tuple[str, str, int]] = []   # (id, title, level)
        self.figures: list[str] = []
        self.tables: list[str] = []

    def section(self, ident: str, title: str, text: str = ""):
        self.toc.append((ident, title, 1))
        self.body.append(f'<h2 id="{ident}">{esc(title)}</h2>')
        if text:
            self.body.append(f"<p>{esc(text)}</p>")

    def figure(self, path: Path, caption: str):
        ident = f"fig-{len(self.figures) + 1}"
        rel = Path(path).resolve().relative_to(self.root.resolve()).as_posix()
        self.figures.append(rel)
        self.toc.append((ident, caption, 2))
        self.body.append(f'<figure id="{ident}"><a href="{esc(rel)}"><img src="{esc(rel)}" '
                         f'alt="{esc(caption)}"></a><figcaption>Figure {len(self.figures)}: '
                         f"{esc(caption)}</figcaption></figure>")

    def table(self, caption: str, header: list[str], rows: list[list]):
        ident = f"tab-{len(self.tables) + 1}"
        self.tables.append(ident)
        self.toc.append((ident, caption, 2))
        head = "".join(f"<th>{esc(h)}</th>" for h in header)
        body = "".join("<tr>" + "".join(f"<td>{fmt(c)}</td>" for c in r) + "</tr>" for r in rows)
        self.body.append(f'<table id="{ident}"><caption>Table {len(self.tables)}: {esc(caption)}'
                         f"</caption><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")

    def html(self) -> str:
        toc = "".join(f'<li class="l{lvl}"><a href="#{i}">{esc(t)}</a></li>' for i, t, lvl in self.toc)
        style = ("body{font-family:sans-serif;max-width:1100px;margin:auto;padding:1em}"
                 "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:2px 8px;"
                 "text-align:right}caption{text-align:left;font-weight:bold}img{max-width:100%}"
                 "li.l2{margin-left:1.5em;font-size:90%}")
        return (f"<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>{esc(self.title)}</title>"
                f"<style>{style}</style></head><body><h1>{esc(self.title)}</h1>"
                f'<nav id="contents"><h2>Contents</h2><ul>{toc}</ul></nav>'
                + "\n".join(self.body) + "</body></html>\n")


def flatten(data, prefix="", depth=0, out=None, limit=300):
    """(key path, scalar) rows of a JSON document; lists of scalars joined."""
    out = [] if out is None else out
    if len(out) >= limit:
        return out
    if isinstance(data, dict):
        for k, v in data.items():
            flatten(v, f"{prefix}.{k}" if prefix else str(k), depth + 1, out, limit)
    elif isinstance(data, list) and all(not isinstance(x, (dict, list)) for x in data):
        out.append([prefix, ", ".join(fmt(x) for x in data)])
    elif isinstance(data, list):
        for i, v in enumerate(data):
            flatten(v, f"{prefix}[{i}]", depth + 1, out, limit)
    else:
        out.append([prefix, data])
    return out


def identification_section(page: Page, run_dir: Path, ident_params, reference):
    page.section("identification", "Identification",
                 f"Files found in {run_dir.name}: identified.yaml "
                 f"{'present' if ident_params is not None else 'absent'}.")
    if ident_params is not None:
        rows = []
        for dof in DOFS:
            for name, value in ident_params.coefficients[dof].items():
                ref = reference.coefficients[dof].get(name)
                rel = (value - ref) / abs(ref) * 100 if ref else None
                rows.append([dof, name, value, ref, rel])
        page.table("identified coefficients of Eqs. (26)-(32) against the bundled file (roll, pitch, "
                   "yaw: the paper's Eqs. 33-35)", ["DoF", "coefficient", "identified", "paper / default",
                                                     "difference %"], rows)
        if ident_params.validation:
            page.table("validation block of identified.yaml", ["key", "value"],
                       flatten(ident_params.validation))
    for path in sorted(run_dir.glob("*.json")):
        try:
            data = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            page.body.append(f"<p>{esc(path.name)}: not readable ({esc(exc)})</p>")
            continue
        eqs = data.get("equations") if isinstance(data, dict) else None
        if isinstance(eqs, dict):
            rows = []
            for dof, entry in eqs.items():
                for method, e in entry.items():
                    if isinstance(e, dict) and "fit_validate_percent" in e:
                        rows.append([dof, method, e.get("fit_validate_percent"), e.get("rmse_validate"),
                                     e.get("fit_train_percent"), entry.get("chosen") == method])
            page.table(f"{path.name}: validation fit per equation", ["DoF", "method", "fit validate %",
                                                                     "RMSE validate", "fit train %",
                                                                     "chosen"], rows)
        else:
            page.table(f"{path.name}", ["key", "value"], flatten(data))
    for path in sorted(run_dir.glob("*.png")):
        page.figure(path, f"validation plot {path.name}")


def analysis_section(page: Page, params, fig_dir: Path, compare_pair, sweep_grid: str):
    from .analysis import (
        compare_runs,
        frequency_analysis,
        load_run,
        parse_grid,
        pitch_loop_analysis,
        root_locus,
        sweep,
    )

    page.section("analysis", "Analysis and control design (section 6)",
                 f"Model: {params.source or params.name}. Sea state SSN 6 (Hs 5 m, Tp 10 s, gamma 3.3), "
                 f"heading {params.operating_point['wave_heading']:g} deg. Feedback u - u_nom = -K y "
                 "(the model's sign convention).")
    freq = frequency_analysis(params)
    fd = freq.to_dict()
    freq.plot(fig_dir / "frequency.png")
    page.figure(fig_dir / "frequency.png", "wave PSD and rotational gains, gyroscopic pitch -> yaw (Fig. 9)")
    page.table("natural frequency and damping of every DoF", ["DoF", "natural frequency [rad/s]",
                                                               "damping ratio [-]", "period [s]"],
               [[d, m["natural_frequency_rad_s"], m["damping_ratio"], m["period_s"]]
                for d, m in fd["modes"].items()])
    loci = {}
    for dof, act, law in (("roll", "blade-pitch", "p"), ("roll", "generator-torque", "p"),
                          ("pitch", "blade-pitch", "p"), ("pitch", "blade-pitch", "pd")):
        r = root_locus(params, dof, act, law)
        path = fig_dir / f"root_locus_{dof}_{act}_{law}.png"
        r.plot(path)
        loci[(dof, act, law)] = r.to_dict()
        page.figure(path, f"root locus, {dof} via {act}, {law.upper()} (Fig. {10 if dof == 'roll' else 11})")
    pl = pitch_loop_analysis(params)
    pd_ = pl.to_dict()
    pl.plot(fig_dir / "pitch_loop.png")
    page.figure(fig_dir / "pitch_loop.png",
                "pitch loop: gains against the wave PSD, propagated energy (Fig. 12)")
    sw = sweep(params, parse_grid(sweep_grid), parse_grid(sweep_grid))
    sw.plot(fig_dir / "sweep.png")
    page.figure(fig_dir / "sweep.png",
                "co-design sweep over (kp, kd): energy vs blade-pitch use, Pareto front")
    cmp_ = None
    if compare_pair:
        beta0, rng = params.operating_point["blade_pitch"], params.actuators["blade_pitch_range"]
        c = compare_runs(load_run(compare_pair[0]), load_run(compare_pair[1]), (beta0 - rng, beta0 + rng),
                         sources=compare_pair)
        c.plot(fig_dir / "compare.png")
        cmp_ = c.to_dict()
        page.figure(fig_dir / "compare.png", "open vs closed run: pitch and blade pitch (Figs. 13, 14)")

    rl_roll_bp, rl_roll_gt = loci[("roll", "blade-pitch", "p")], loci[("roll", "generator-torque", "p")]
    rl_p, rl_pd = loci[("pitch", "blade-pitch", "p")], loci[("pitch", "blade-pitch", "pd")]
    wp = fd["spectral_peak_rad_s"]
    rows = [
        ["pitch open-loop damping [-]", pd_["open_loop"]["damping_ratio"], PAPER["open_damping"]],
        ["pitch open-loop natural frequency [rad/s]", pd_["open_loop"]["natural_frequency_rad_s"],
         PAPER["open_wn"]],
        ["pitch PD closed-loop damping [-]", pd_["closed_loop"]["damping_ratio"], PAPER["closed_damping"]],
        ["pitch PD closed-loop natural frequency [rad/s]", pd_["closed_loop"]["natural_frequency_rad_s"],
         PAPER["closed_wn"]],
        ["pitch P closed-loop damping at K = 1.6 [-]", rl_p["closed_loop"]["damping_ratio"], "about 0.4"],
        ["pitch std closed/open, SSN 6 (frequency domain) [-]", pd_["std_ratio"], PAPER["std_ratio"]],
        ["propagated energy closed/open (Fig. 12) [-]", pd_["energy_ratio"], "about 0.5"],
        ["roll resonance / spectral peak [-]", fd["resonances"]["roll"]["ratio_to_spectral_peak"], "about 1"],
        ["pitch resonance / spectral peak [-]", fd["resonances"]["pitch"]["ratio_to_spectral_peak"],
         "about 1"],
        ["yaw resonance / spectral peak [-]", fd["resonances"]["yaw"]["ratio_to_spectral_peak"],
         "far below"],
        ["wave spectral peak [rad/s]", wp, 2 * np.pi / 10],
        ["roll via blade pitch: pole shift at K = 0.8 [-]", rl_roll_bp["pole_shift_relative"],
         "virtually none"],
        ["roll via generator torque: pole shift at K = 1.5 [-]", rl_roll_gt["pole_shift_relative"],
         "virtually none"],
        ["blade-pitch std from waves, PD [deg]", pd_["blade_pitch_std_deg"], "within +/-8"],
    ]
    if sw.paper_index is not None:
        rows.append(["sweep entry at kp = kd = 1.12: energy [m deg]",
                     sw.designs["energy_pitch"][sw.paper_index],
                     pd_["energy_closed"]])
    if cmp_:
        rows += [["pitch std closed/open, time domain [-]", cmp_["std_ratio"], PAPER["std_ratio"]],
                 ["blade pitch saturated, fraction of time [-]", cmp_["blade_pitch_saturated_fraction"],
                  "rarely"]]
    page.table("this model against the paper (section 6)", ["quantity", "this model", "paper"], rows)
    page.table("Table 3: maximum feedback gains from actuator margins and desired ranges",
               ["loop", "margin", "range [deg]", "max gain (this run)", "paper"],
               [["roll to blade pitch", "8 deg", 10, rl_roll_bp["max_gain"], TABLE3["roll_to_blade_pitch"]],
                ["roll to generator torque", "15 kN*m", 10, rl_roll_gt["max_gain"],
                 TABLE3["roll_to_generator_torque"]],
                ["pitch to blade pitch", "8 deg", 5, rl_pd["max_gain"], TABLE3["pitch_to_blade_pitch"]]])
    best = [sw.record(i) for i in sw.ranking_energy(5)] + [sw.record(i) for i in sw.ranking_actuator(5)]
    page.table("co-design sweep: five lowest-energy designs, then five with least blade pitch reaching "
               f"energy ratio {sw.energy_target}", ["kp [deg/deg]", "kd [deg/(deg/s)]", "energy ratio",
                                                    "pitch std ratio", "blade pitch std [deg]",
                                                    "pitch damping"],
               [[d["kp"], d["kd"], d["energy_ratio"], d["pitch_std_ratio"], d["beta_std_deg"],
                 d["pitch_damping"]] for d in best])
    return {"frequency": fd, "pitch_loop": pd_, "compare": cmp_,
            "root_locus": {"_".join(k): v for k, v in loci.items()}}


def find_compare(run_dir: Path):
    def pick(word):
        hits = [p for p in sorted(run_dir.iterdir()) if word in p.name.lower()
                and p.suffix.lower() in (".csv", ".npz")]
        return hits[0] if hits else None

    o, c = pick("open"), pick("closed")
    return (str(o), str(c)) if o and c else None


def build_report(run_dir, out=None, params_file=None, compare=None, sweep_grid="0:2.24:21") -> dict:
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise ValueError(f"{run_dir}: not a directory")
    out = Path(out) if out else run_dir / "report.html"
    root = out.parent
    fig_dir = root / (out.stem + "_files")
    fig_dir.mkdir(parents=True, exist_ok=True)
    ident_path = run_dir / "identified.yaml"
    ident = load_params(ident_path, check_stability=False) if ident_path.is_file() else None
    params = load_params(params_file) if params_file else (ident if ident is not None else load_params())
    reference = load_params(default_params_path())
    page = Page(f"FOWT report: {run_dir.name}", root)
    # Validation PNGs must sit under the page's directory for relative links.
    if run_dir.resolve() != root.resolve() and root.resolve() not in run_dir.resolve().parents:
        raise ValueError(f"--out {out}: put the page in {run_dir} or a parent of it (relative links)")
    identification_section(page, run_dir, ident, reference)
    numbers = analysis_section(page, params, fig_dir, compare or find_compare(run_dir), sweep_grid)
    out.write_text(page.html())
    return {"report": str(out), "figures": page.figures, "tables": page.tables,
            "params": params.source, "identified": ident is not None, "numbers": numbers}


@command("fowt report")
def report_main(argv):
    p = Parser(prog="fowt report", description="HTML page of identification tables, validation plots "
               "and the section 6 analyses, with the paper's numbers alongside.")
    p.add_argument("run_dir", metavar="RUN_DIR", help="directory written by fowt identify")
    p.add_argument("--out", help="HTML file (default RUN_DIR/report.html)")
    p.add_argument("--params", help="model for the analyses (default RUN_DIR/identified.yaml, else bundled)")
    p.add_argument("--compare", nargs=2, metavar=("RUN_OPEN", "RUN_CLOSED"),
                   help="open and closed runs for Figs. 13-14 (.csv, .npz, .mcap)")
    p.add_argument("--sweep-grid", default="0:2.24:21", help="kp and kd grid of the sweep figure")
    p.add_argument("--json", action="store_true", help="print what was written as JSON")
    args = p.parse_args(argv)
    info = build_report(args.run_dir, args.out, args.params, args.compare, args.sweep_grid)
    if args.json:
        print_json(info)
    else:
        print(f"{info['report']}: {len(info['figures'])} figures, {len(info['tables'])} tables")
    return 0
