"""The experiment's report (`fowt report RUN_DIR`): one page a person reads top-down, in one
folder opened from disk.

RUN_DIR is what `fowt experiment` writes (or `fowt identify --out RUN_DIR/identified.yaml
--plots RUN_DIR/plots --summary RUN_DIR/identification.json` and `fowt validate --plots
RUN_DIR/plots --summary RUN_DIR/validation.json`). The page (rendered from the Jinja2
template `templates/report.html.j2`) has, in order: what was run (source, windows, model
file, sea state measured from the recorded waves), the paper's numbers against this run's
with the tolerance each is judged by, a fit-per-DoF chart; the identification and
validation figures (Figs. 6-8 style, PSDs) found in RUN_DIR/plots and RUN_DIR; the
coefficient table; the section 6 analyses of the model (Figs. 9-12, Table 3), the co-design
sweep, open/closed runs (Figs. 13-14) when given or found (*open*.csv|npz and
*closed*.csv|npz), and the controller comparison of `fowt analyze controllers --out RUN_DIR`
(RUN_DIR/controllers.json: open loop, paper PD, ROSCO, ROSCO + PD). Without identified.yaml
the analyses use --params or the bundled file.
Every image is copied or drawn into `<page>_files/`, so the page and that folder can be
moved together.
A folder written by `fowt study` (it holds runs.parquet) gets the study's page instead
(study/page.py). The page machinery both use is html_page.
"""

from __future__ import annotations

import json
import shutil
import time
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from fowt_msgs_py.checks import InputError, user_file
from fowt_sim.core.params import default_params_path, load_params, paper_coefficients
from fowt_sim.core.schema import DOF_UNITS, DOFS, INPUT_UNITS, TERMS

from .analysis import (
    compare_runs,
    controllers,
    frequency_analysis,
    load_run,
    parse_grid,
    pitch_loop_analysis,
    root_locus,
    sweep,
    table3,
)
from .analysis.locus import DESIRED_RANGE
from .html_page import Page, num, pretty, render
from .laws import TABLE3

# The identified coefficients the headline holds against Eqs. (33)-(35), within 5%: a recorded
# run, which carries the graph's sampling and the chirp's own spread (batch data without noise
# hold 1%, the rotor's 2%: tests/test_identification.py).
HEADLINE_COEFFICIENTS = (("pitch", "D_phi"), ("pitch", "K_phi"), ("pitch", "Fd_phi"),
                         ("pitch", "Ta_dphi"), ("roll", "K_theta"), ("roll", "Th_dtheta"),
                         ("yaw", "G_psi_phidot"))
COEFFICIENT_TOLERANCE = 0.05
# Known plot files (stem -> caption), in reading order; others follow under their file names.
RUN_FIGURES = {
    "fig6_rotor": "Fig. 6 style: rotor speed, run against the identified equation (validation "
                  "window, each equation simulated with the measured couplings)",
    "fig7_translational": "Fig. 7 style: surge, sway and heave, run against the identified equations",
    "fig8_rotational": "Fig. 8 style: roll, pitch and yaw, run against the identified equations",
    "validation_rotor": "the identified file re-simulated as one coupled model (fowt validate): "
                        "rotor speed",
    "validation_translational": "coupled re-simulation: surge, sway and heave",
    "validation_rotational": "coupled re-simulation: roll, pitch and yaw",
    "validation_psd": "power spectral densities, run against the coupled model",
}
# fowt identify's own coupled re-simulation shows what validation_* shows, on its window.
SAME_AS = {f"coupled_{g}": f"validation_{g}" for g in ("rotor", "translational", "rotational", "psd")}


# -- what RUN_DIR holds --------------------------------------------------------------------
@dataclass
class RunFiles:
    run_dir: Path
    ident: object = None                               # ModelParams of identified.yaml
    summary: dict | None = None                        # identification.json
    validation: dict | None = None                     # validation.json
    bundled: dict | None = None                        # validation_bundled.json (OpenFAST runs)
    notes: list[str] = field(default_factory=list)    # what could not be read, said on the page

    @property
    def block(self) -> dict:
        return (self.ident.validation or {}) if self.ident is not None else {}

    def source(self) -> str | None:
        return self.block.get("source") or (self.summary or {}).get("source")


def load_run_files(run_dir: Path) -> RunFiles:
    files = RunFiles(run_dir)
    path = run_dir / "identified.yaml"
    if path.is_file():
        files.ident = load_params(path, check_stability=False)
    for name, attr in (("identification.json", "summary"), ("validation.json", "validation"),
                       ("validation_bundled.json", "bundled")):
        path = run_dir / name
        if not path.is_file():
            continue
        try:
            setattr(files, attr, json.loads(path.read_text()))
        except (OSError, ValueError) as exc:
            files.notes.append(f"{name}: not readable ({exc}); its numbers are missing below")
    return files


def recorded_sea_text(files: RunFiles) -> str:
    """The run's sea and wind as fowt identify measured them (identification.json)."""
    sea = (files.summary or {}).get("recorded_sea")
    if not sea:
        return "not in identification.json (written by an older fowt identify)"
    return (f"Hs {sea['hs_m']:.2f} m (4 std of the recorded elevation), peak period "
            f"{sea['peak_period_s']:.1f} s, heading {num(files.summary.get('wave_heading_deg'), 3)} deg; "
            f"mean wind {sea['mean_wind_m_s']:.1f} m/s")


def window(pair) -> str:
    return f"{pair[0]:g}-{pair[1]:g} s" if pair else ""


def summary_facts(files: RunFiles, params, out: Path) -> list[tuple[str, str]]:
    b, v = files.block, files.validation or {}
    openfast = files.run_dir / "openfast"
    facts = [("source", files.source() or "not known"),
             ("plant", f"OpenFAST itself behind the topics; its own output files in {openfast.name}/"
              if openfast.is_dir() else ""),
             ("identification", f"{', '.join(b.get('methods', [])).upper()}, train "
                                f"{window(b.get('train_s'))}, validate {window(b.get('validate_s'))}"
              if b else "identified.yaml has no validation block" if files.ident else
              "no identified.yaml in the folder"),
             ("identified model file", f"identified.yaml ({files.ident.name})" if files.ident else ""),
             ("coupled re-simulation", f"{v.get('params', '')} from {window((v['from'], v['to']))}"
              if v else "no validation.json in the folder"),
             ("sea state of the run", recorded_sea_text(files) if files.summary else ""),
             ("model of the analyses", params.source or params.name),
             ("built", f"{time.strftime('%Y-%m-%d %H:%M %Z')} into {out.name} + {out.stem}_files/")]
    return [(k, val) for k, val in facts if val] + [("note", n) for n in files.notes]


# -- the headline: the paper's numbers against this run's ---------------------------------------
def check(quantity: str, unit: str, value, paper: float, tol: float, relative: bool = False) -> dict:
    diff = None if value is None else value - paper
    ok = diff is not None and abs(diff) <= (tol * abs(paper) if relative else tol)
    if ok or diff is None:
        verdict = "✓" if ok else "missing"
    else:
        verdict = f"{100 * diff / abs(paper):+.1f}%" if relative else f"{diff:+.3g}"
    return {"quantity": quantity, "unit": unit, "value": value, "paper": paper,
            "tolerance": f"±{100 * tol:g}%" if relative else f"±{tol:g}", "verdict": verdict, "ok": ok}


def headline(files: RunFiles, numbers: dict) -> list[dict]:
    rows = []
    if files.ident is not None:
        printed = paper_coefficients()
        for dof, name in HEADLINE_COEFFICIENTS:
            rows.append(check(f"{dof} {name} (Eqs. 33-35)", coefficient_unit(dof, name),
                              files.ident.coefficients[dof][name], printed[dof][name],
                              COEFFICIENT_TOLERANCE, relative=True))
    pl, rl = numbers["pitch_loop"], numbers["root_locus"]
    rows += [
        check("pitch open-loop damping ratio", "-", pl["open_loop"]["damping_ratio"], 0.10, 0.01),
        check("pitch open-loop natural frequency", "rad/s", pl["open_loop"]["natural_frequency_rad_s"],
              0.52, 0.01),
        check("pitch PD (Eq. 36) closed-loop damping ratio", "-", pl["closed_loop"]["damping_ratio"],
              0.27, 0.01),
        check("pitch PD closed-loop natural frequency", "rad/s",
              pl["closed_loop"]["natural_frequency_rad_s"], 0.45, 0.01),
        check("pitch P at the Table 3 gain: damping ratio", "-",
              rl["pitch_blade-pitch_p"]["closed_loop"]["damping_ratio"], 0.4, 0.05),
        check("pitch std closed/open, SSN 6", "-", pl["std_ratio"], 0.43, 0.02),
        check("propagated wave energy closed/open (Fig. 12)", "-", pl["energy_ratio"], 0.5, 0.05),
    ]
    for key, paper in TABLE3.items():
        r = rl[{"roll_to_blade_pitch": "roll_blade-pitch_p", "roll_to_generator_torque":
                "roll_generator-torque_p", "pitch_to_blade_pitch": "pitch_blade-pitch_pd"}[key]]
        rows.append(check(f"Table 3 max gain, {key.replace('_', ' ')}", pretty(r["gain_unit"]), r["max_gain"],
                          paper, 1e-3))
    return rows


def headline_table(page: Page, rows: list[dict]):
    page.table("the paper's numbers against this run (✓: within the tolerance; otherwise the "
               "difference)", ["quantity", "unit", "this run", "paper", "tolerance", "check"],
               [[r["quantity"], r["unit"], r["value"], r["paper"], r["tolerance"], r["verdict"]]
                for r in rows], ident="headline",
               classes=[["", "", "value", "", "", "ok" if r["ok"] else "off"] for r in rows])


# -- fits, figures and coefficients of the run ------------------------------------------------
def fit_rows(files: RunFiles) -> list[dict]:
    b, fits = files.block, (files.validation or {}).get("fits", {})
    rows = []
    for dof in DOFS:
        method = b.get("chosen", {}).get(dof)
        key = "rotor_speed" if dof == "rotor" else dof
        eq = b.get("equation_fit_percent", {}).get(method, {}).get(dof)
        v = fits.get(key, {})
        if eq is None and not v:
            continue
        rows.append({"dof": dof, "unit": DOF_UNITS[dof], "method": (method or "").upper(),
                     "equation": eq, "coupled": b.get("coupled_fit_percent", {}).get(method, {}).get(key),
                     "resim": v.get("fit_percent"), "rmse": v.get("rmse"), "std_ratio": v.get("std_ratio")})
    return rows


def plot_fits(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    y = np.arange(len(rows))
    bars = [("equation", "each equation, measured couplings", "tab:blue"),
            ("resim", "coupled model re-simulated", "tab:orange")]
    fig, ax = plt.subplots(figsize=(9, 0.42 * len(rows) + 1.6))
    for k, (key, label, color) in enumerate(bars):
        vals = np.array([np.nan if r[key] is None else r[key] for r in rows], dtype=float)
        ax.barh(y + (k - 0.5) * 0.38, vals, 0.38, color=color, label=label)
        for yi, val in zip(y, vals):
            if val == val:
                ax.text(max(val, 0) + 0.5, yi + (k - 0.5) * 0.38, f"{val:.1f}", va="center", fontsize=7)
    ax.set_yticks(y, [f"{r['dof']} [{r['unit']}]" for r in rows])
    ax.invert_yaxis()
    ax.set_xlim(min(0, *(r["equation"] or 0 for r in rows), *(r["resim"] or 0 for r in rows)), 108)
    ax.set_xlabel("validation fit [%] (100 = exact)")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.22), ncol=2, fontsize=8, frameon=False)
    ax.grid(axis="x", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run_figures(page: Page, run_dir: Path):
    """Copy the run's PNGs (RUN_DIR/plots, RUN_DIR) beside the page; known ones first."""
    found = {p.stem: p for d in (run_dir, run_dir / "plots") if d.is_dir() for p in sorted(d.glob("*.png"))}
    order = [s for s in RUN_FIGURES if s in found] + sorted(s for s in found if s not in RUN_FIGURES)
    target = page.files_dir / "plots"
    target.mkdir(parents=True, exist_ok=True)
    linked = []
    for stem in order:
        dest = target / found[stem].name
        shutil.copyfile(found[stem], dest)
        if SAME_AS.get(stem) in found:
            linked.append(dest)
        else:
            page.figure(dest, RUN_FIGURES.get(stem, f"{found[stem].name} from {found[stem].parent.name}/"))
    if linked:
        page.add({"kind": "links", "links": [(page.rel(p), p.name) for p in linked],
                  "text": "fowt identify's own coupled re-simulation (the same model on its validation "
                          "window), not shown again:"})
    if not found:
        page.add({"kind": "text", "text": f"No PNG files in {run_dir} or {run_dir / 'plots'} (run "
                  "fowt identify --plots and fowt validate --plots there)."})


SUPERSCRIPT = {2: "²", 3: "³"}


def _unit(powers: dict[str, int]) -> str:
    """'deg/(m·s)' from {'deg': 1, 'm': -1, 's': -1}; '-' if dimensionless."""
    top = "·".join(u if e == 1 else f"{u}{SUPERSCRIPT[e]}" for u, e in powers.items() if e > 0)
    bottom = [u if e == -1 else f"{u}{SUPERSCRIPT[-e]}"
              for u, e in sorted(powers.items(), key=lambda x: x[0] == "s") if e < 0]
    if not bottom:
        return top or "-"
    return f"{top or '1'}/{bottom[0]}" if len(bottom) == 1 else f"{top or '1'}/({'·'.join(bottom)})"


def coefficient_unit(dof: str, name: str) -> str:
    """Unit of a coefficient: the DoF's acceleration over what the term multiplies."""
    term = next(t for t in TERMS[dof] if t.name == name)
    kind, _, other = term.source.partition(":")
    powers = {DOF_UNITS[dof]: 1, "s": (1 if kind == "vel" else term.order) - 2}
    base, _, per = (DOF_UNITS[other] if other else INPUT_UNITS[term.source]).partition("/")
    for u, e in ((base.replace("*", "·"), 1), (per, -1)):
        if u:
            powers[u] = powers.get(u, 0) - e
    return _unit(powers)


def coefficient_rows(files: RunFiles, reference) -> tuple[list[list], int]:
    """(DoF, coefficient, unit, identified, reference, which, difference %, status) rows and
    the number of terms zero in both files (not listed)."""
    eqs = (files.summary or {}).get("equations", {})
    rows, dropped = [], 0
    printed = paper_coefficients()
    for dof in DOFS:
        chosen = eqs.get(dof, {}).get(eqs.get(dof, {}).get("chosen"), {})
        for term in TERMS[dof]:
            value = files.ident.coefficients[dof][term.name]
            paper = printed.get(dof, {}).get(term.name)
            ref = paper if paper is not None else reference.coefficients[dof][term.name]
            if value == 0 and ref == 0:
                dropped += 1
                continue
            status = ("identified" if term.name in chosen.get("identified", []) else
                      f"kept: {chosen['kept'][term.name]}" if term.name in chosen.get("kept", {}) else
                      "from the prior" if chosen else "")
            rows.append([dof, term.name, coefficient_unit(dof, term.name), value, ref,
                         "paper" if paper is not None else "default file",
                         None if ref == 0 else f"{100 * (value - ref) / abs(ref):+.4g}", status])
    return rows, dropped


def run_sections(page: Page, files: RunFiles, reference):
    page.section("figures", "Figures (identification and validation)",
                 "Each figure is the run (blue) against the model over the validation window.")
    run_figures(page, files.run_dir)
    page.section("coefficients", "Coefficients (identified, Eqs. 26-32)",
                 "Roll, pitch and yaw against the paper's Eqs. (33)-(35); surge, sway, heave and the rotor "
                 "against the bundled file (derived from NREL data; the paper prints none).")
    if files.ident is None:
        page.add({"kind": "text", "text": f"No identified.yaml in {files.run_dir}."})
        return
    rows, dropped = coefficient_rows(files, reference)
    page.table("identified coefficients (difference = identified against the reference, in %)",
               ["DoF", "coefficient", "unit", "identified", "reference", "reference from",
                "difference [%]", "status"], rows)
    if dropped:
        page.add({"kind": "text", "text": f"{dropped} further terms are zero in both (dropped by the "
                  "paper's identification) and not listed."})
    fits = fit_rows(files)
    if fits:
        page.table("validation fit per DoF", ["DoF", "unit", "method", "equation fit [%]",
                                              "coupled fit, identify [%]", "re-simulation fit [%]",
                                              "re-simulation RMSE [DoF unit]", "std model/run [-]"],
                   [[r["dof"], r["unit"], r["method"], r["equation"], r["coupled"], r["resim"], r["rmse"],
                     r["std_ratio"]] for r in fits])
    if files.bundled:
        bundled_table(page, files.bundled)


def bundled_table(page: Page, validation: dict) -> None:
    """An OpenFAST run: the bundled file (the paper's coefficients) re-simulated against it."""
    page.table(f"the bundled parameter file ({validation.get('params', '')}) re-simulated against this "
               f"run from {window((validation['from'], validation['to']))}: the paper's model against the "
               "model it was identified from",
               ["signal", "unit", "fit [%]", "fit of the fluctuations [%]", "RMSE", "std model/run [-]"],
               [[name, f["unit"], f["fit_percent"], f["fit_fluctuation_percent"], f["rmse"], f["std_ratio"]]
                for name, f in validation.get("fits", {}).items()])


# -- section 6 on the model ---------------------------------------------------------------------
def analysis_numbers(page: Page, params, ranges: dict) -> dict:
    """Figs. 9-12 drawn into the page's folder; the numbers the headline and tables use."""
    fig_dir = page.files_dir
    freq = frequency_analysis(params)
    page.draw(lambda: freq.plot(fig_dir / "frequency.png"))
    page.figure(fig_dir / "frequency.png", "wave PSD against the wave -> roll, pitch, yaw gains and the "
                "gyroscopic pitch -> yaw gain (Fig. 9)")
    fd = freq.to_dict()
    page.table("natural frequency and damping of every DoF", ["DoF", "natural frequency [rad/s]",
                                                               "damping ratio [-]", "period [s]"],
               [[d, m["natural_frequency_rad_s"], m["damping_ratio"], m["period_s"]]
                for d, m in fd["modes"].items()])
    loci = {}
    for dof, act, law in (("roll", "blade-pitch", "p"), ("roll", "generator-torque", "p"),
                          ("pitch", "blade-pitch", "p"), ("pitch", "blade-pitch", "pd")):
        r = root_locus(params, dof, act, law, desired_range=ranges[dof])
        path = fig_dir / f"root_locus_{dof}_{act}_{law}.png"
        page.draw(lambda r=r, path=path: r.plot(path))
        loci[f"{dof}_{act}_{law}"] = r.to_dict()
        page.figure(path, f"root locus, {dof} through {act.replace('-', ' ')}, {law.upper()} law, at the "
                    f"Table 3 gain {r.max_gain:.3g} {pretty(r.unit)} (Fig. {10 if dof == 'roll' else 11})",
                    half=True)
    pl = pitch_loop_analysis(params)
    page.draw(lambda: pl.plot(fig_dir / "pitch_loop.png"))
    page.figure(fig_dir / "pitch_loop.png", "pitch loop of Eq. (36): gains against the wave PSD and the "
                "propagated energy, open and closed (Fig. 12)")
    return {"frequency": fd, "pitch_loop": pl.to_dict(), "root_locus": loci}


def analysis_tables(page: Page, params, numbers: dict, ranges: dict):
    fd, pl, rl = numbers["frequency"], numbers["pitch_loop"], numbers["root_locus"]
    res = fd["resonances"]
    rows = [["roll resonance / wave spectral peak", "-", res["roll"]["ratio_to_spectral_peak"], "about 1"],
            ["pitch resonance / wave spectral peak", "-", res["pitch"]["ratio_to_spectral_peak"], "about 1"],
            ["yaw resonance / wave spectral peak", "-", res["yaw"]["ratio_to_spectral_peak"], "far below 1"],
            ["roll through blade pitch: pole shift at the Table 3 gain", "%",
             100 * rl["roll_blade-pitch_p"]["pole_shift_relative"], "virtually none"],
            ["roll through generator torque: pole shift at the Table 3 gain", "%",
             100 * rl["roll_generator-torque_p"]["pole_shift_relative"], "virtually none"],
            ["blade-pitch std from the waves, PD", "deg", pl["blade_pitch_std_deg"],
             f"within ±{params.actuators['blade_pitch_range']:g}"]]
    page.table("further numbers of section 6 against the paper's words", ["quantity", "unit", "this model",
                                                                          "paper"], rows)
    page.table("Table 3: maximum feedback gain = actuator margin (the model's actuators block) / "
               "desired range", ["loop", "actuator margin ±", "desired range ± [deg]", "max gain",
                                 "gain unit", "paper"],
               [[r["loop"], f"{r['actuator_margin']:g} {pretty(r['margin_unit'])}", r["desired_range_deg"],
                 r["max_gain"], pretty(r["gain_unit"]), TABLE3[r["loop"].replace(" ", "_")]]
                for r in table3(params, ranges["roll"], ranges["pitch"])])


def sweep_section(page: Page, params, grid: str, numbers: dict):
    sw = sweep(params, parse_grid(grid), parse_grid(grid))
    page.draw(lambda: sw.plot(page.files_dir / "sweep.png"))
    page.section("sweep", "Sweep (co-design over the pitch PD gains)",
                 f"{len(sw.designs['kp'])} designs on the grid kp, kd = {grid} (start:stop:count); the "
                 f"energy index is the propagated wave energy of Fig. 12. The paper's design kp = kd = 1.12 "
                 f"gives {num(numbers['pitch_loop']['energy_closed'])} m·deg." if sw.paper_index is not None
                 else "")
    page.figure(page.files_dir / "sweep.png", "energy index against blade-pitch use, Pareto front")
    best = [sw.record(i) for i in sw.ranking_energy(5)] + [sw.record(i) for i in sw.ranking_actuator(5)]
    page.table(f"five lowest-energy designs, then five with the least blade pitch reaching an energy ratio "
               f"of {sw.energy_target:g}", ["kp [deg/deg]", "kd [deg/(deg/s)]", "energy closed/open [-]",
                                          "pitch std closed/open [-]", "blade pitch std [deg]",
                                          "pitch damping ratio [-]"],
               [[d["kp"], d["kd"], d["energy_ratio"], d["pitch_std_ratio"], d["beta_std_deg"],
                 d["pitch_damping"]] for d in best])


def compare_section(page: Page, params, pair) -> dict:
    beta0, rng = params.operating_point["blade_pitch"], params.actuators["blade_pitch_range"]
    c = compare_runs(load_run(pair[0]), load_run(pair[1]), (beta0 - rng, beta0 + rng), sources=pair)
    page.draw(lambda: c.plot(page.files_dir / "compare.png"))
    d = c.to_dict()
    page.section("compare", "Open and closed loop (time domain)",
                 f"Runs: {Path(pair[0]).name} (open), {Path(pair[1]).name} (closed).")
    page.figure(page.files_dir / "compare.png", "pitch and blade pitch, open and closed (Figs. 13, 14)")
    page.table("open against closed run", ["quantity", "unit", "this run", "paper"],
               [["pitch std closed/open", "-", d["std_ratio"], 0.43],
                ["blade pitch at a limit, fraction of the time", "%",
                 100 * d["blade_pitch_saturated_fraction"], "rarely"]])
    return d


def find_compare(run_dir: Path):
    def pick(word):
        hits = [p for p in sorted(run_dir.iterdir()) if word in p.name.lower()
                and p.suffix.lower() in (".csv", ".npz")]
        return hits[0] if hits else None

    o, c = pick("open"), pick("closed")
    return (str(o), str(c)) if o and c else None


def controllers_section(page: Page, run_dir: Path) -> dict | None:
    """The table of RUN_DIR/controllers.json, or how to make it; its data (None: absent or bad)."""
    path = run_dir / controllers.TABLE_FILE
    page.section("controllers", "Controller comparison (open loop, paper PD, ROSCO, ROSCO + PD)")
    if not path.is_file():
        page.add({"kind": "text", "text": f"No {controllers.TABLE_FILE} in {run_dir}: run fowt analyze "
                  f"controllers --out {run_dir} (SSN 6 at 30 deg, 14 m/s class-B turbulence, 1200 s, "
                  "seeds 1,2,3 by default) and build the report again."})
        return None
    try:
        data = controllers.load(path)
    except InputError as exc:
        page.add({"kind": "text", "text": f"{exc}; write it again with fowt analyze controllers "
                  f"--out {run_dir}."})
        return None
    table = data["controllers"]
    page.add({"kind": "text", "text": f"From {path.name}: {controllers.describe(data)}; same waves and wind "
              "for every controller."})
    page.table("controllers on the same disturbances (mean ± std over seeds)",
               ["metric", "unit", *(controllers.LABELS.get(n, n) for n in table)],
               [[label, pretty(unit), *(controllers.cell(table[n][metric], 4) for n in table)]
                for metric, (unit, label) in controllers.METRICS.items()], ident="controllers")
    return data


COMMITTED_VERIFICATION = "verification_openfast.json"     # results/: issue 26's run, committed


def find_verification(run_dir: Path) -> tuple[dict | None, str, Path]:
    """This run's verify/verification.json, else the committed result; (data, where from, its
    Fig. 14: plots/fig14.png beside this run's, the committed one's png of the same name)."""
    own = run_dir / "verify" / "verification.json"
    path = own if own.is_file() else Path(str(resources.files("fowt_control") / "results"
                                              / COMMITTED_VERIFICATION))
    fig = own.parent / "plots" / "fig14.png" if path == own else path.with_suffix(".png")
    try:
        data = json.loads(path.read_text())
        data["measured"]["open loop"]["pitch_std"]
    except (OSError, ValueError, KeyError, TypeError):
        return None, str(path), fig
    return data, ("this run" if path == own else "committed"), fig


def verification_section(page: Page, run_dir: Path) -> dict | None:
    """Section 6.2 closed on OpenFAST: the design, its runs on OpenFAST and the predictions."""
    data, origin, fig = find_verification(run_dir)
    page.section("openfast", "On OpenFAST (the design verified, Fig. 14)")
    if data is None:
        page.add({"kind": "text", "text": f"No verification ({origin}): fowt verify PARAMS or fowt "
                  "experiment --plant openfast writes it."})
        return None
    d, sea = data["design"], data["sea"]
    page.add({"kind": "text", "text": (
        f"{'This run' if origin == 'this run' else 'A committed result'}: "
        f"`{data.get('command', 'fowt verify')}`{', ' + data['date'] if data.get('date') else ''}. "
        f"The PD of Eq. (36) designed on {Path(d['params_source']).name} (sign {d['sign']:+d}, kp "
        f"{d['kp']:.3g}, kd {d['kd']:.3g}; {d['convention']}), run on OpenFAST in lockstep through the "
        f"ROS graph: Hs {sea['hs_m']:g} m, Tp {sea['tp_s']:g} s, seed {sea['seed']}, steady "
        f"{sea['wind_m_s']:g} m/s, measured {data['window_s'][0]:g}-{data['window_s'][1]:g} s. "
        "A linear model's number (the paper's 0.43 among them) is that model's, not the turbine's: "
        "here is what OpenFAST does with the same design.")})
    if fig.is_file():
        dest = page.files_dir / "fig14_openfast.png"
        shutil.copyfile(fig, dest)
        page.figure(dest, "Fig. 14 on OpenFAST: platform pitch open loop and with the PDs; blade pitch")
    pr, mg = d["predicted"], d["margins"]
    page.table("the design on the model (section 6.2: the pitch mode's damping, Table 3's gain)",
               ["quantity", "value"],
               [["structure", "Eq. (36)'s equal weights" if d.get("structure", "eq36") == "eq36" else
                 f"weights freed (Eq. (36)'s reach damping {d['eq36_damping']:.3f})"],
                ["kp [deg/deg], kd [deg/(deg/s)]", f"{d['kp']:.3g}, {d['kd']:.3g}"],
                ["sign of kd (+1: the paper's model's sense)", f"{d['sign']:+d}"],
                ["gain K [deg/deg]", d["gain"]],
                ["Table 3 maximum gain [deg/deg]", d["max_gain"]],
                ["pitch damping open -> closed", f"{d['open_mode']['damping_ratio']:.3f} -> "
                 f"{d['closed_mode']['damping_ratio']:.3f} (target {d['target_damping']:g}"
                 f"{', met' if d['target_met'] else ', not reachable'})"],
                ["the other sign at K max", f"{d['other_sign_mode']['damping_ratio']:.3f}"],
                ["gain margin / phase margin [deg]", f"{num(mg['gain_margin']) or 'inf'} / "
                 f"{num(mg['phase_margin_deg']) or 'none'}"],
                ["predicted at the design sea: pitch std ratio", pr["std_ratio"]],
                ["predicted at the design sea: energy ratio", pr["energy_ratio"]]], ident="openfast-design")
    runs_and_predictions(page, data)
    return data


def runs_and_predictions(page: Page, data: dict) -> None:
    """The verification's tables: OpenFAST's runs, each model's prediction of them, and how
    far the identified model's moves with its pitch coefficients."""
    runs = list(data["measured"])
    page.table("OpenFAST's runs (measured)", ["metric", "unit", *runs],
               [[label, pretty(unit), *(data["measured"][r][m] for r in runs)]
                for m, (unit, label) in data["metrics"].items()], ident="openfast-runs")
    closed = [r for r in runs if r != "open loop"]
    models = list(data["predicted"])
    rows = [[f"{r}: pitch std ratio", data["measured"][r]["pitch_std_ratio"],
             *(data["predicted"][m][r]["pitch_std_ratio"] for m in models)] for r in closed]
    rows += [[f"{r}: energy ratio, {band}", data["measured"][r]["band_energy_ratio"][band],
              *(data["predicted"][m][r]["band_energy_ratio"][band] for m in models)]
             for r in closed for band in data["bands"]]
    page.table("closed / open on OpenFAST against each model's prediction of the same runs (Fig. 12's "
               "energy measure per band)", ["quantity", "OpenFAST", *(f"predicted, {m}" for m in models)],
               rows, ident="openfast-predicted")
    sens = data.get("sensitivity", {}).get("ratios")
    if sens:
        page.table("the identified model's prediction on OpenFAST's open loop with one pitch coefficient "
                   "scaled (pitch std ratio): how much of a gap an identification error of that size "
                   "explains", ["coefficient", *closed],
                   [[f"{c} ×{f}", *(sens[c][f][r] for r in closed)] for c in sens for f in sens[c]],
                   ident="openfast-sensitivity")


def openfast_fact(data: dict | None) -> list[tuple[str, str]]:
    """The summary's line on OpenFAST: beside the linear model's numbers, what the designs do there."""
    if not data:
        return []
    m = data["measured"]
    ratios = ", ".join(f"{name} ×{m[name]['pitch_std_ratio']:.2f} (kp {data['gains'][name]['kp']:+.2f})"
                       for name in m if name != "open loop")
    return [("on OpenFAST", f"platform pitch std against open loop: {ratios}; {data.get('date', '')} "
             f"`{data.get('command', 'fowt verify')}` (the section On OpenFAST)")]


def build_report(run_dir, out=None, params_file=None, compare=None, sweep_grid="0:2.24:21",
                 roll_range=None, pitch_range=None) -> dict:
    started = time.perf_counter()
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise InputError(f"{run_dir}: not a directory")
    out = Path(out) if out else run_dir / "report.html"
    files_dir = out.parent / f"{out.stem}_files"
    shutil.rmtree(files_dir, ignore_errors=True)       # a rebuilt page keeps no stale figure
    with user_file(files_dir, "create the directory"):
        files_dir.mkdir(parents=True)
    files = load_run_files(run_dir)
    params = load_params(params_file) if params_file else (files.ident or load_params())
    ranges = {"roll": roll_range or DESIRED_RANGE["roll"], "pitch": pitch_range or DESIRED_RANGE["pitch"]}
    page = Page(f"FOWT experiment report: {run_dir.resolve().name}", files_dir)
    page.section("summary", "Summary")
    summary_at = len(page.sections)
    run_sections(page, files, load_params(default_params_path()))
    page.section("analysis", "Analysis (control design, section 6)",
                 f"Model: {params.name}. Sea state SSN 6 (Hs 5 m, Tp 10 s, γ 3.3) at "
                 f"{params.operating_point['wave_heading']:g} deg; feedback u - u_nom = -K y in the model's "
                 "sign convention.")
    numbers = analysis_numbers(page, params, ranges)
    analysis_tables(page, params, numbers, ranges)
    if sweep_grid:
        sweep_section(page, params, sweep_grid, numbers)
    pair = compare or find_compare(run_dir)
    numbers["compare"] = compare_section(page, params, pair) if pair else None
    numbers["controllers"] = controllers_section(page, run_dir)
    numbers["openfast"] = verification_section(page, run_dir)
    head = headline(files, numbers)
    rest, page.sections = page.sections[summary_at:], page.sections[:summary_at]
    headline_table(page, head)
    fits = fit_rows(files)
    if fits:
        page.draw(lambda: plot_fits(fits, files_dir / "fit_per_dof.png"))
        page.figure(files_dir / "fit_per_dof.png", "validation fit per DoF: each identified equation and "
                    "the coupled model re-simulated against the run")
    page.sections += rest
    page.figures.draw_all()
    figures, tables = page.numbered()
    out.write_text(render(page, facts=summary_facts(files, params, out) + openfast_fact(numbers["openfast"]),
                          passed=sum(r["ok"] for r in head), checked=len(head)))
    size = out.stat().st_size + sum(p.stat().st_size for p in files_dir.rglob("*") if p.is_file())
    return {"report": str(out), "files": str(files_dir), "figures": figures, "tables": tables,
            "params": params.source, "identified": files.ident is not None, "headline": head,
            "numbers": numbers, "size_bytes": size, "build_s": round(time.perf_counter() - started, 2)}
