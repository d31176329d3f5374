"""`fowt analyze ...`: section 6 of the paper as numbers (and figures)."""

from __future__ import annotations

from pathlib import Path

from fowt_sim.params import load_params

from ..frequency import pitch_loop
from ..laws import PAPER_GAIN, PitchPD
from .common import CommandError, Parser, command, positive, print_json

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
    p.add_argument("--hs", type=positive("hs", 0, 30), help="override Hs [m]")
    p.add_argument("--tp", type=positive("tp", 0, 30), help="override Tp [s]")
    p.add_argument("--gamma", type=positive("gamma", 0, 10), help="override peak shape")
    p.add_argument("--heading", type=float, help="wave heading [deg] (default: the file's)")


def resolve_sea(args) -> tuple[float, float, float]:
    from fowt_sim.disturbances import sea_state

    preset = sea_state(args.sea_state)
    return (args.hs or preset.hs, args.tp or preset.tp, args.gamma or preset.gamma)


@analysis("pitch-loop")
def pitch_loop_command(argv):
    p = base_parser("pitch-loop", "Open and closed pitch loop (Eq. 36) on a sea state (Fig. 12).")
    sea_arguments(p)
    p.add_argument("--kp", type=float, default=PAPER_GAIN, help="deg/deg (default 1.12)")
    p.add_argument("--kd", type=float, default=PAPER_GAIN, help="deg/(deg/s) (default 1.12)")
    args = p.parse_args(argv)
    params = load_params(args.params)
    hs, tp, gamma = resolve_sea(args)
    result = pitch_loop(params, hs, tp, gamma, args.heading, PitchPD(kp=args.kp, kd=args.kd))
    data = result.to_dict()
    if args.plots:
        Path(args.plots).mkdir(parents=True, exist_ok=True)
        path = Path(args.plots) / "pitch_loop.png"
        result.plot(path)
        data["figures"] = [str(path)]
    if args.json:
        print_json(data)
    else:
        ol, cl = data["open_loop"], data["closed_loop"]
        print(f"open loop   damping {ol['damping_ratio']:.3f}  natural frequency "
              f"{ol['natural_frequency_rad_s']:.3f} rad/s")
        print(f"closed loop damping {cl['damping_ratio']:.3f}  natural frequency "
              f"{cl['natural_frequency_rad_s']:.3f} rad/s")
        print(f"pitch std closed/open {data['std_ratio']:.3f}   energy closed/open "
              f"{data['energy_ratio']:.3f}")
    return 0


@command("fowt analyze")
def main(argv):
    if not argv or argv[0] in ("-h", "--help"):
        print("usage: fowt analyze {" + ",".join(ANALYSES) + "} [options]")
        return 0 if argv else 2
    name = argv[0]
    if name not in ANALYSES:
        raise CommandError(f"unknown analysis {name!r} (one of {', '.join(ANALYSES)})")
    return ANALYSES[name](argv[1:])
