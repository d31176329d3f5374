"""`fowt analyze ...`: section 6 of the paper as numbers (and figures)."""

from __future__ import annotations

import argparse
from pathlib import Path

from fowt_msgs_py.checks import InputError, user_file
from fowt_sim.commandline import Parser, command, number
from fowt_sim.core.params import load_params
from fowt_sim.core.scenario import TURBULENCE

from ..laws import PAPER_GAIN, PitchPD
from .common import HEADING, print_json, scenario_value

ANALYSES = {}


def analysis(name):
    def register(func):
        ANALYSES[name] = func
        return func

    return register


def base_parser(name: str, description: str) -> Parser:
    p = Parser(prog=f"fowt analyze {name}", description=description)
    p.add_argument("--params", help="parameter file (default: the bundled NREL 5-MW ITI barge)")
    p.add_argument("--json", action="store_true", help="print the numbers as JSON")
    p.add_argument("--plots", help="directory for PNG figures")
    return p


def sea_arguments(p: Parser) -> None:
    p.add_argument("--sea-state", type=int, default=6, help="Douglas sea state (default 6)")
    p.add_argument("--hs", type=scenario_value("hs"), help="override Hs [m]")
    p.add_argument("--tp", type=scenario_value("tp"), help="override Tp [s]")
    p.add_argument("--gamma", type=scenario_value("gamma"), help="override peak shape")
    p.add_argument("--heading", type=HEADING, help="wave heading [deg] (default: the file's)")


def resolve_sea(args) -> tuple[float, float, float]:
    from fowt_sim.core.disturbances import sea_state

    preset = sea_state(args.sea_state)
    return (args.hs or preset.hs, args.tp or preset.tp, args.gamma or preset.gamma)


def figure_dir(args) -> Path | None:
    if not args.plots:
        return None
    path = Path(args.plots)
    with user_file(path, "create the directory"):
        path.mkdir(parents=True, exist_ok=True)
    return path


def emit(args, data: dict, lines: list[str]) -> int:
    if args.json:
        print_json(data)
    else:
        print("\n".join(lines))
    return 0


@analysis("frequency")
def frequency_command(argv):
    p = base_parser("frequency", "Wave PSD against the wave -> roll/pitch/yaw gains and the gyroscopic "
                    "pitch -> yaw gain (Fig. 9); natural frequency and damping of every DoF.")
    sea_arguments(p)
    args = p.parse_args(argv)
    from ..analysis import frequency_analysis

    hs, tp, gamma = resolve_sea(args)
    res = frequency_analysis(load_params(args.params), hs, tp, gamma, args.heading)
    data = res.to_dict()
    out = figure_dir(args)
    if out:
        res.plot(out / "frequency.png")
        data["figures"] = [str(out / "frequency.png")]
    lines = [f"wave spectral peak {data['spectral_peak_rad_s']:.3f} rad/s (Hs {hs} m, Tp {tp} s)"]
    for dof, m in data["modes"].items():
        lines.append(f"{dof:<6} natural frequency {m['natural_frequency_rad_s']:.4f} rad/s  "
                     f"damping {m['damping_ratio']:.4f}")
    for dof, r in data["resonances"].items():
        lines.append(f"wave -> {dof:<5} resonance {r['resonance_rad_s']:.3f} rad/s "
                     f"({r['ratio_to_spectral_peak']:.2f} x spectral peak), "
                     f"peak {r['peak_gain_deg_per_m']:.3g} deg/m")
    g = data["gyroscopic_pitch_to_yaw"]
    lines.append("gyroscopic pitch -> yaw peaks at " + ", ".join(f"{w:.3f}" for w in g["peaks_rad_s"])
                 + " rad/s")
    return emit(args, data, lines)


@analysis("root-locus")
def root_locus_command(argv):
    p = base_parser("root-locus", "Root locus of a roll or pitch loop (Figs. 10, 11), the Table 3 "
                    "maximum gain and the closed-loop poles at it. Feedback u - u_nom = -K y.")
    p.add_argument("--dof", choices=("roll", "pitch"), default="pitch")
    p.add_argument("--actuator", choices=("blade-pitch", "generator-torque"), default="blade-pitch")
    p.add_argument("--law", choices=("p", "pd"), default="pd",
                   help="p: y = dof; pd: y = 0.7 dof_rate + 0.7 dof (Eq. 36)")
    p.add_argument("--blade-pitch-margin", type=number(0, 90, low_open=True, unit="deg"),
                   help="actuator margin [deg] (default: the parameter file's actuators.blade_pitch_range)")
    p.add_argument("--torque-margin", type=number(0, 1e4, low_open=True, unit="kN*m"),
                   help="actuator margin [kN*m] (default: the file's actuators.generator_torque_range)")
    range_arguments(p)
    args = p.parse_args(argv)
    from ..analysis import root_locus

    margin = args.blade_pitch_margin if args.actuator == "blade-pitch" else args.torque_margin
    rng = args.roll_range if args.dof == "roll" else args.pitch_range
    res = root_locus(load_params(args.params), args.dof, args.actuator, args.law, margin, rng)
    data = res.to_dict()
    margin, rng = data["actuator_margin"], data["desired_range_deg"]
    out = figure_dir(args)
    if out:
        path = out / f"root_locus_{args.dof}_{args.actuator}_{args.law}.png"
        res.plot(path)
        data["figures"] = [str(path)]
    o, c = data["open_loop"], data["closed_loop"]
    lines = [f"{args.dof} via {args.actuator} ({args.law}): max gain {data['max_gain']:.3g} "
             f"{data['gain_unit']} = {margin:g} / {rng:g}",
             f"open loop   damping {o['damping_ratio']:.3f}  natural frequency "
             f"{o['natural_frequency_rad_s']:.3f} rad/s",
             f"closed loop damping {c['damping_ratio']:.3f}  natural frequency "
             f"{c['natural_frequency_rad_s']:.3f} rad/s  "
             f"(pole moved {100 * data['pole_shift_relative']:.1f}%)"]
    return emit(args, data, lines)


def range_arguments(p: Parser) -> None:
    """Table 3's desired ranges (defaults: the paper's)."""
    from ..analysis.locus import DESIRED_RANGE

    for dof, rng in DESIRED_RANGE.items():
        p.add_argument(f"--{dof}-range", type=number(0, 90, low_open=True, unit="deg"), default=rng,
                       help=f"desired {dof} range, +/- [deg] (default {rng:g}, the paper's)")


@analysis("table3")
def table3_command(argv):
    p = base_parser("table3", "Table 3: maximum feedback gains = actuator margin (the parameter "
                    "file's actuators block) / desired range.")
    range_arguments(p)
    args = p.parse_args(argv)
    if args.plots:
        raise InputError("--plots: table3 draws no figure")
    from ..analysis import table3

    rows = table3(load_params(args.params), args.roll_range, args.pitch_range)
    lines = [f"{r['loop']:<26} max gain {r['max_gain']:.4g} {r['gain_unit']} = "
             f"{r['actuator_margin']:g} {r['margin_unit']} / {r['desired_range_deg']:g} deg" for r in rows]
    return emit(args, {"table3": rows}, lines)


@analysis("pitch-loop")
def pitch_loop_command(argv):
    p = base_parser("pitch-loop", "Open and closed pitch loop (Eq. 36) on a sea state (Fig. 12): gains "
                    "against the wave PSD, propagated energy density spectra and their integrals.")
    sea_arguments(p)
    p.add_argument("--kp", type=float, default=PAPER_GAIN, help="deg/deg (default 1.12)")
    p.add_argument("--kd", type=float, default=PAPER_GAIN, help="deg/(deg/s) (default 1.12)")
    p.add_argument("--spectra", help="write the Fig. 12 curves to this CSV")
    args = p.parse_args(argv)
    from ..analysis import pitch_loop_analysis

    params = load_params(args.params)
    hs, tp, gamma = resolve_sea(args)
    res = pitch_loop_analysis(params, hs, tp, gamma, args.heading, PitchPD(kp=args.kp, kd=args.kd))
    data = res.to_dict()
    out = figure_dir(args)
    if out:
        res.plot(out / "pitch_loop.png")
        data["figures"] = [str(out / "pitch_loop.png")]
    if args.spectra:
        from fowt_sim.core.io_tables import write_table

        cols = res.spectra()
        write_table(args.spectra, cols, {k: k.split("_", 1)[-1] for k in cols})
        data["spectra"] = args.spectra
    ol, cl = data["open_loop"], data["closed_loop"]
    lines = [f"open loop   damping {ol['damping_ratio']:.3f}  natural frequency "
             f"{ol['natural_frequency_rad_s']:.3f} rad/s   (paper 0.10, 0.52)",
             f"closed loop damping {cl['damping_ratio']:.3f}  natural frequency "
             f"{cl['natural_frequency_rad_s']:.3f} rad/s   (paper 0.27, 0.45)",
             f"energy integral open {data['energy_open']:.4f}  closed {data['energy_closed']:.4f} m deg",
             f"pitch std closed/open {data['std_ratio']:.3f} (paper 0.43)   energy closed/open "
             f"{data['energy_ratio']:.3f} (paper ~0.5)",
             f"blade pitch std {data['blade_pitch_std_deg']:.3f} deg "
             f"(range +/-{data['blade_pitch_range_deg']:g})"]
    return emit(args, data, lines)


@analysis("compare")
def compare_command(argv):
    p = base_parser("compare", "Open vs closed run on the same disturbance (Figs. 13, 14): pitch std "
                    "and ratio, blade pitch with its limits and the time fraction saturated.")
    p.add_argument("run_open", metavar="RUN_OPEN", help="uncontrolled run (.csv, .npz, .mcap)")
    p.add_argument("run_closed", metavar="RUN_CLOSED", help="controlled run (.csv, .npz, .mcap)")
    p.add_argument("--t-from", type=float, default=0.0, help="ignore samples before this time [s]")
    args = p.parse_args(argv)
    from ..analysis import compare_runs, load_run

    params = load_params(args.params)
    beta0, rng = params.operating_point["blade_pitch"], params.actuators["blade_pitch_range"]
    res = compare_runs(load_run(args.run_open), load_run(args.run_closed), (beta0 - rng, beta0 + rng),
                       args.t_from, (args.run_open, args.run_closed))
    data = res.to_dict()
    out = figure_dir(args)
    if out:
        res.plot(out / "compare.png")
        data["figures"] = [str(out / "compare.png")]
    lines = [f"pitch std open {data['pitch_std_open_deg']:.3f} deg  "
             f"closed {data['pitch_std_closed_deg']:.3f} deg"
             f"  ratio {data['std_ratio']:.3f} (paper, linear model: 0.43)",
             f"blade pitch limits {beta0 - rng:g} .. {beta0 + rng:g} deg, saturated "
             f"{100 * data['blade_pitch_saturated_fraction']:.2f}% of the time"]
    return emit(args, data, lines)


@analysis("sweep")
def sweep_command(argv):
    p = base_parser("sweep", "Co-design sweep over the pitch PD gains and model coefficients, ranked by "
                    "the propagated wave energy (Fig. 12 index) and blade-pitch use; Pareto front.")
    sea_arguments(p)
    p.add_argument("--kp", default="0:2.24:21", help="grid start:stop:count or a,b,c [deg/deg]")
    p.add_argument("--kd", default="0:2.24:21", help="grid start:stop:count or a,b,c [deg/(deg/s)]")
    p.add_argument("--coef", action="append", default=[], metavar="NAME=GRID",
                   help="sweep a model coefficient too, e.g. G_psi_phidot=0:0.08:5 (repeatable)")
    p.add_argument("--generator-sense", choices=("file", "same", "counter", "both"), default="file",
                   help="generator rotation sense relative to the rotor (Eq. 7)")
    p.add_argument("--energy-target", type=number(0, 10, low_open=True), default=0.6,
                   help="energy ratio a design must reach for the actuator ranking (default 0.6)")
    p.add_argument("--top", type=int, default=10, help="designs listed per ranking")
    p.add_argument("--out", help="write every design to this CSV/NPZ")
    p.add_argument("--quiet", action="store_true", help="no progress bar or lines (on stderr)")
    args = p.parse_args(argv)
    from fowt_sim.progress import Progress

    from ..analysis import parse_grid, sweep

    coefs = {}
    for item in args.coef:
        name, sep, grid = item.partition("=")
        if not sep:
            raise InputError(f"--coef {item!r}: use NAME=GRID")
        coefs[name.strip()] = parse_grid(grid)
    senses = {"file": (None,), "same": (False,), "counter": (True,), "both": (False, True)}
    hs, tp, gamma = resolve_sea(args)
    with Progress("fowt analyze sweep", unit="designs", quiet=args.quiet) as progress:
        res = sweep(load_params(args.params), parse_grid(args.kp), parse_grid(args.kd), coefs,
                    senses[args.generator_sense], hs, tp, gamma, args.heading,
                    progress=lambda done, total: progress.update(done, total=total),
                    energy_target=args.energy_target)
    data = res.to_dict(top=args.top)
    out = figure_dir(args)
    if out:
        res.plot(out / "sweep.png")
        data["figures"] = [str(out / "sweep.png")]
    if args.out:
        from fowt_sim.core.io_tables import write_table

        write_table(args.out, res.columns(), {"kp": "deg/deg", "kd": "deg/(deg/s)", "energy_pitch": "m deg",
                                              "beta_std_deg": "deg", "pitch_std_deg": "deg"})
        data["table"] = args.out
    lines = [f"{data['n_designs']} designs ({data['n_stable']} stable) in {data['elapsed_s']:.2f} s "
             f"({data['designs_per_s']:.0f} designs/s)"]
    if data["paper_design"]:
        d = data["paper_design"]
        lines.append(f"paper's design kp = kd = 1.12: energy {d['energy_pitch']:.4f} m deg "
                     f"(ratio {d['energy_ratio']:.3f}), blade pitch std {d['beta_std_deg']:.3f} deg")
    for title, key in (("lowest energy", "ranking_energy"), ("least blade pitch", "ranking_actuator")):
        lines.append(f"{title}:")
        for d in data[key][:5]:
            extra = "".join(f" {k}={d[k]:.4g}" for k in res.coefficient_names)
            lines.append(f"  kp {d['kp']:.3f} kd {d['kd']:.3f}{extra}: energy ratio {d['energy_ratio']:.3f}, "
                         f"blade pitch std {d['beta_std_deg']:.3f} deg, damping {d['pitch_damping']:.3f}")
    lines.append(f"Pareto front: {len(data['pareto'])} designs")
    return emit(args, data, lines)


@analysis("controllers")
def controllers_command(argv):
    p = base_parser("controllers", "Open loop, the paper's pitch PD, ROSCO and ROSCO + PD on the same "
                    "waves and turbulent wind, several seeds: platform, rotor, blade pitch and power.")
    sea_arguments(p)
    p.add_argument("--wind", type=scenario_value("wind"), default=14.0, help="mean wind [m/s] (14)")
    p.add_argument("--turbulence", choices=TURBULENCE, default="B", help="IEC class (B)")
    p.add_argument("--seeds", type=seed_list, default=(1, 2, 3), help="comma-separated seeds (1,2,3)")
    p.add_argument("--duration", type=number(0, 1e5, low_open=True, unit="s"), default=1200.0,
                   help="[s] (1200)")
    p.add_argument("--dt", type=number(0, 1.0, low_open=True, unit="s"), default=0.05,
                   help="step and control period [s] (0.05)")
    p.add_argument("--t-from", type=float, default=100.0, help="ignore samples before this time [s]")
    p.add_argument("--discon-library", help="rosco: the library (default: the rosco wheel's)")
    p.add_argument("--discon-infile", help="rosco: its input file (default: the bundled NREL-5MW)")
    p.add_argument("--quiet", action="store_true", help="no progress bar or lines (on stderr)")
    p.add_argument("--out", metavar="RUN_DIR", help="also write the table as RUN_DIR/controllers.json "
                   "(fowt report RUN_DIR shows it)")
    args = p.parse_args(argv)
    from fowt_sim.core.scenario import ScenarioConfig
    from fowt_sim.progress import Progress

    from ..analysis.controllers import CONTROLLERS, compare_controllers, describe, markdown, save
    from ..laws import make_law

    params = load_params(args.params)
    hs, tp, gamma = resolve_sea(args)
    heading = params.operating_point["wave_heading"] if args.heading is None else args.heading
    config = ScenarioConfig(hs=hs, tp=tp, gamma=gamma, heading=heading, wind=args.wind,
                            turbulence=args.turbulence, duration=args.duration)

    def law(name, wind):
        return make_law(name, params, args.dt, args.dt, (args.discon_library, args.discon_infile), wind)

    total = len(args.seeds) * len(CONTROLLERS)
    with Progress("fowt analyze controllers", total, "runs", args.quiet) as progress:
        table = compare_controllers(params, law, config, args.seeds, args.dt, args.t_from,
                                    progress=progress.update)
    data = {"params": params.source, "sea": {"hs": hs, "tp": tp, "gamma": gamma}, "wind": args.wind,
            "turbulence": args.turbulence, "seeds": list(args.seeds), "duration_s": args.duration,
            "dt_s": args.dt, "t_from_s": args.t_from, "controllers": table}
    lines = [describe(data), *markdown(table)]
    if args.out:
        data = dict(data, file=str(save(data, args.out)))
        lines.append(f"written to {data['file']}")
    return emit(args, data, lines)


def seed_list(text):
    try:
        seeds = tuple(int(s) for s in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of integers") from None
    if not seeds or min(seeds) < 0:
        raise argparse.ArgumentTypeError(f"{text!r}: seeds are integers >= 0")
    return seeds


@command("fowt analyze")
def main(argv):
    if not argv or argv[0] in ("-h", "--help"):
        print("usage: fowt analyze {" + ",".join(ANALYSES) + "} [options]")
        return 0 if argv else 2
    name = argv[0]
    if name not in ANALYSES:
        raise InputError(f"unknown analysis {name!r} (one of {', '.join(ANALYSES)})")
    return ANALYSES[name](argv[1:])
