"""`fowt design` and `fowt verify`: section 6.2's design on a parameter file, and that design
run on OpenFAST through the ROS 2 graph (Fig. 14).

`fowt design PARAMS`: the sign and gain of Eq. (36)'s PD for the model (fowt_control.design),
its margins and, at the design sea, the predicted pitch std ratio and energy index; a gains
file (`--gains`) the controller node loads (`fowt launch --pd-gains`).

`fowt verify PARAMS`: the design, then OpenFAST in lockstep, the same sea and steady wind,
open loop, with the designed PD and with the paper's PD in both readings of Eq. (36)'s sign
(`--runs`); measured after the start-up, beside what PARAMS and the bundled file predict for
the same runs (analysis.verify). Files so far stay where they are when a step fails.
"""

from __future__ import annotations

import time
from pathlib import Path

from fowt_msgs_py.checks import InputError, user_file
from fowt_sim.commandline import Parser, command, fail, number
from fowt_sim.core.params import DEFAULT_PARAMS, load_params

from ..design import design_pitch_pd, save_gains
from ..laws import PAPER_GAIN
from .common import DOMAIN_ID, HEADING, graph_domain, print_json, scenario_value, write_summary

DESIGN_SEA = {"sea_state": 6, "heading": 30.0, "wind": 14.0}      # section 6.2's: SSN 6
# The runs of a verification, by key: (name, gains: "design" for the designed PD, (kp, kd), or
# None for open loop). The paper's PD in its two readings: the paper's model's damping sense
# (laws.PitchPD on the bundled file) and Eq. (36) as printed.
RUNS = {"open": ("open loop", None), "designed": ("designed PD", "design"),
        "paper": ("paper's PD (the paper's model's sign)", (PAPER_GAIN, PAPER_GAIN)),
        "printed": ("paper's PD (Eq. (36) as printed)", (-PAPER_GAIN, -PAPER_GAIN))}


def _sea_arguments(p: Parser) -> None:
    p.add_argument("--sea-state", type=number(0, 9, integer=True), default=None,
                   help="Douglas sea state of the design sea (default 6 unless --hs and --tp)")
    p.add_argument("--hs", type=scenario_value("hs"), help="significant wave height [m]")
    p.add_argument("--tp", type=scenario_value("tp"), help="peak period [s]")
    p.add_argument("--gamma", type=scenario_value("gamma"), default=3.3, help="JONSWAP peak shape")
    p.add_argument("--heading", type=HEADING, default=DESIGN_SEA["heading"], help="wave heading [deg]")


def _sea(args) -> dict:
    """The design sea (hs m, tp s, gamma, heading deg): --hs/--tp, else the sea state's."""
    from fowt_sim.core.disturbances import sea_state

    if (args.hs is None) != (args.tp is None):
        raise InputError("--hs and --tp: give both, or --sea-state")
    if args.hs is None:
        s = sea_state(DESIGN_SEA["sea_state"] if args.sea_state is None else args.sea_state)
        args.hs, args.tp = s.hs, s.tp
    return {"hs_m": args.hs, "tp_s": args.tp, "gamma": args.gamma, "heading_deg": args.heading}


def design_summary(params, sea: dict) -> dict:
    """The design and what the model predicts for it at the design sea (frequency domain)."""
    from ..analysis import pitch_loop_analysis
    from ..laws import make_law

    design = design_pitch_pd(params)
    law = make_law("pd", params, None)
    pl = pitch_loop_analysis(params, sea["hs_m"], sea["tp_s"], sea["gamma"], sea["heading_deg"],
                             law).to_dict()
    keys = ("std_ratio", "energy_ratio", "pitch_std_open_deg", "pitch_std_closed_deg",
            "blade_pitch_std_deg", "blade_pitch_saturation_fraction_gaussian")
    return {**design.to_dict(), "design_sea": sea, "predicted": {k: pl[k] for k in keys}}


def _design_parser(prog: str) -> Parser:
    p = Parser(prog=prog, description=__doc__.splitlines()[0])
    p.add_argument("params", nargs="?", default=DEFAULT_PARAMS,
                   help="parameter file (default: the bundled one, the paper's coefficients)")
    _sea_arguments(p)
    return p


@command("fowt design")
def design_main(argv):
    p = _design_parser("fowt design")
    p.add_argument("--gains", metavar="FILE", help="write the gains file here (YAML: kp, kd, ...)")
    p.add_argument("--summary", metavar="FILE", help="write the design as JSON here")
    p.add_argument("--json", action="store_true", help="print the design as JSON")
    args = p.parse_args(argv)
    params = load_params(args.params)
    data = design_summary(params, _sea(args))
    if args.gains:
        with user_file(args.gains, "write the gains file"):
            save_gains(design_pitch_pd(params), args.gains)
    if args.summary:
        write_summary(args.summary, data)
    if args.json:
        print_json(data)
    else:
        print(describe_design(data))
    return 0


def describe_design(d: dict) -> str:
    pr, o, c = d["predicted"], d["open_mode"], d["closed_mode"]
    met = "target met" if d["target_met"] else f"target {d['target_damping']:g} not reachable"
    how = ("Eq. (36)'s weights" if d["structure"] == "eq36" else
           f"weights freed (Eq. (36)'s reach {d['eq36_damping']:.3f})")
    return (f"PD, {how}: sign {d['sign']:+d}, K {d['gain']:.3g} (Table 3 max {d['max_gain']:.3g}): "
            f"kp {d['kp']:.3g} deg/deg, kd {d['kd']:.3g} deg/(deg/s) [{d['convention']}]\n"
            f"pitch mode: damping {o['damping_ratio']:.3f} -> {c['damping_ratio']:.3f} ({met}; the "
            f"other sign {d['other_sign_mode']['damping_ratio']:.3f}), wn {o['natural_frequency_rad_s']:.3f}"
            f" -> {c['natural_frequency_rad_s']:.3f} rad/s; predicted at Hs {d['design_sea']['hs_m']:g} m "
            f"Tp {d['design_sea']['tp_s']:g} s: pitch std ratio {pr['std_ratio']:.3f}, energy ratio "
            f"{pr['energy_ratio']:.3f}")


def build_verify_parser(prog: str = "fowt verify") -> Parser:
    p = _design_parser(prog)
    p.add_argument("--out", default="out/verify", help="output directory")
    p.add_argument("--duration", type=number(120, 7200, unit="s"), default=600.0,
                   help="each OpenFAST run [s] (default 600)")
    p.add_argument("--from", dest="t_from", type=number(0, 7200, unit="s"), default=None,
                   help="measure from [s] (default: 200, or a third of a shorter run: OpenFAST's start-up)")
    p.add_argument("--wind", type=scenario_value("wind"), default=DESIGN_SEA["wind"],
                   help="steady hub wind [m/s]")
    p.add_argument("--seed", type=int, default=2, help="the sea's seed (default 2: not the "
                   "experiment's identification run, seed 1)")
    p.add_argument("--dt", type=number(0, 0.1, low_open=True, unit="s"), default=0.05,
                   help="plant step and control period [s]")
    p.add_argument("--deck", default=None, metavar="DIR", help="the OpenFAST deck (default: the ITI barge)")
    p.add_argument("--domain-id", type=DOMAIN_ID, default=None,
                   help="ROS_DOMAIN_ID for the graphs (default: the first free one from $ROS_DOMAIN_ID on)")
    p.add_argument("--runs", default=",".join(RUNS), type=_run_keys,
                   help=f"which OpenFAST runs, of {', '.join(RUNS)} (open is always run: the others are "
                        "measured against it)")
    p.add_argument("--no-step-test", dest="step_test", action="store_false",
                   help="leave out the blade-pitch step test on OpenFAST (+1 deg at 14 m/s, torque held, "
                        f"{STEP_RUN:g} s: the sign and size of the platform-pitch response)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    return p


def _run_keys(text: str) -> list[str]:
    keys = [k.strip() for k in text.split(",") if k.strip()]
    unknown = [k for k in keys if k not in RUNS]
    if unknown:
        raise InputError(f"--runs: {', '.join(unknown)} not among {', '.join(RUNS)}")
    return ["open"] + [k for k in keys if k != "open"]


def _launch_argv(args, out: Path, key: str, law: str, gains: Path | None) -> list[str]:
    argv = ["--mode", "lockstep", "--plant", "openfast", "--duration", str(args.duration),
            "--controller", law, "--dt", str(args.dt), "--control-period", str(args.dt),
            "--params", str(args.params), "--hs", str(args.hs), "--tp", str(args.tp),
            "--gamma", str(args.gamma), "--heading", str(args.heading), "--wind", str(args.wind),
            "--seed", str(args.seed), "--record", str(out / f"verify_{key}.mcap"), "--overwrite",
            "--openfast-run-dir", str(out / f"openfast_{key}")]
    argv += ["--pd-gains", str(gains)] if gains else []
    argv += ["--deck", args.deck] if args.deck else []
    argv += ["--domain-id", str(args.domain_id)] if args.domain_id is not None else []
    return argv + (["--quiet"] if args.quiet else [])


STEP_RUN, STEP_AT = 350.0, 200.0     # s: the step test's length, and its step after the start-up


def run_step_test(args, models: dict, out: Path) -> dict:
    """+1 deg collective at STEP_AT on OpenFAST, steady wind, torque held, no waves (no ROS: a
    fact about the plant), beside each model's response to the same step."""
    from fowt_sim.core.openfast.deck import DEFAULT_DECK, find_fst
    from fowt_sim.core.openfast.options import OpenFastConfig, sea_and_wind
    from fowt_sim.core.openfast.plant import OpenFastPlant
    from fowt_sim.core.scenario import Scenario, ScenarioConfig
    from fowt_sim.core.simulate import run_plant, simulate

    from ..analysis.verify import step_inputs, step_response

    first = next(iter(models.values()))
    scenario = Scenario(ScenarioConfig(wave="none", sea_state=None, wind=args.wind, duration=STEP_RUN), first)
    inputs = step_inputs(scenario.inputs(int(round(STEP_RUN / args.dt)), args.dt), STEP_AT, 1.0)
    config = OpenFastConfig(str(find_fst(args.deck or DEFAULT_DECK)[0]), str(out / "openfast_step"), None,
                            *sea_and_wind(scenario, STEP_RUN))
    with OpenFastPlant(first, config, args.dt, STEP_RUN) as plant:
        measured = step_response(run_plant(plant, inputs), STEP_AT, 1.0)
    return {"openfast": measured, "wind_m_s": args.wind,
            **{label: step_response(simulate(params, inputs), STEP_AT, 1.0)
               for label, params in models.items()}}


def _gains_file(params, gains, out: Path, key: str) -> tuple[Path, dict]:
    """A run's gains file: the design's, or fixed (kp, kd) such as the paper's."""
    if gains == "design":
        design = design_pitch_pd(params)
        return save_gains(design, out / f"pd_gains_{key}.yaml"), {"kp": design.kp, "kd": design.kd}
    fixed = {"kp": gains[0], "kd": gains[1]}
    return save_gains({**fixed, "run": RUNS[key][0]}, out / f"pd_gains_{key}.yaml"), fixed


def run_verification(args, out: Path, say=print) -> int:
    """Design on args.params, the OpenFAST runs, the analysis; 0, or 2 with one line."""
    from fowt_control.bringup.launcher import launch_main

    from ..analysis.verify import verify
    from ..identification.data import load_series

    params = load_params(args.params)
    sea = _sea(args)
    design = design_summary(params, sea)             # (a file no PD can damp stops here)
    write_summary(out / "design.json", design)
    say(describe_design(design))
    t_from = args.t_from if args.t_from is not None else min(200.0, args.duration / 3)
    runs, gains = {}, {}
    for i, key in enumerate(args.runs, 1):
        name, fixed = RUNS[key]
        say(f"--- OpenFAST run {i}/{len(args.runs)}: {name}, {args.duration:g} s")
        start = time.perf_counter()
        path, g = _gains_file(params, fixed, out, key) if fixed else (None, None)
        code = launch_main(_launch_argv(args, out, key, "pd" if fixed else "off", path))
        if code != 0:
            return fail("fowt verify", f"the OpenFAST run {name!r} failed (exit {code}); the files so "
                        f"far are in {out}")
        runs[name] = load_series(out / f"verify_{key}.mcap")
        gains[name] = g
        say(f"    {time.perf_counter() - start:.0f} s wall")
    models = {f"identified ({Path(args.params).name})": params, "bundled (paper)": load_params(None)}
    result = verify(runs, gains, models, t_from, {**sea, "wind_m_s": args.wind, "seed": args.seed})
    step = None
    if args.step_test:
        say(f"--- OpenFAST step test: +1 deg collective at {STEP_AT:g} s, torque held, no waves")
        step = run_step_test(args, models, out)
    data = {**result.to_dict(), "design": design, "step_test": step, "date": time.strftime("%Y-%m-%d"),
            "command": "fowt verify " + " ".join(args.argv)}
    write_summary(out / "verification.json", data)
    result.plot(out / "plots" / "fig14.png")
    say(describe_verification(data))
    return 0


def describe_verification(v: dict) -> str:
    lines = [f"OpenFAST {v['window_s'][0]:g}-{v['window_s'][1]:g} s: run | pitch std ratio measured | "
             + " | ".join(f"predicted by {m}" for m in v["predicted"])]
    for name, m in v["measured"].items():
        if name == "open loop":
            continue
        preds = " | ".join(f"{p[name]['pitch_std_ratio']:.3f}" for p in v["predicted"].values())
        lines.append(f"  {name} (kp {v['gains'][name]['kp']:+.3g}) | {m['pitch_std_ratio']:.3f} | {preds}")
    for name, m in v["measured"].items():
        lines.append(f"  {name}: pitch std {m['pitch_std']:.3f} deg, max |{m['pitch_max_abs']:.2f}| deg, "
                     f"rotor "
                     f"{m['rotor_speed_mean']:.2f} rpm, power {m['power_mean']:.2f} MW, blade pitch "
                     f"{m['blade_pitch_min']:.1f}-{m['blade_pitch_max']:.1f} deg")
    return "\n".join(lines)


@command("fowt verify")
def verify_main(argv):
    args = build_verify_parser().parse_args(argv)
    args.argv = list(argv)
    args.params = str(Path(args.params)) if Path(args.params).exists() else args.params
    out = Path(args.out)
    with user_file(out, "create the directory"):
        out.mkdir(parents=True, exist_ok=True)
    args.domain_id = graph_domain(args)
    return run_verification(args, out)
