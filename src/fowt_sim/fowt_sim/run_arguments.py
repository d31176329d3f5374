"""The command-line flags of a run: the scenario's (sea, wind, excitation) and `--plant`'s
(OpenFAST's deck, sea, wind, run folder), shared by `fowt simulate`, `fowt launch` and `fowt
experiment`. Built here, above the core, from the core's tables (`scenario.WAVES`, `RANGES`,
`openfast.options.SEAS`): the core builds no parser, and a range is stated once."""

from __future__ import annotations

import argparse
from pathlib import Path

from .core.openfast.deck import DEFAULT_DECK, DeckError, check_step, deck_dt, find_fst
from .core.openfast.library import find_library
from .core.openfast.options import SEAS, WINDS, OpenFastConfig, default_run_dir, sea_and_wind
from .core.scenario import EXCITATIONS, RANGES, TURBULENCE, WAVES, ScenarioConfig, parse_steps


def _span(name: str) -> str:
    low, high, unit = RANGES[name]
    return f"{low:g}-{high:g}" + (f" {unit}" if unit else "")


def add_scenario_arguments(parser: argparse.ArgumentParser) -> None:
    g = parser.add_argument_group("disturbances")
    g.add_argument("--sea-state", type=int, default=None, metavar="N",
                   help="Douglas sea state 0-9 (default 6 unless --hs/--tp are given)")
    g.add_argument("--hs", type=float, help=f"significant wave height ({_span('hs')})")
    g.add_argument("--tp", type=float, help=f"peak period ({_span('tp')})")
    g.add_argument("--gamma", type=float, help=f"JONSWAP peak shape ({_span('gamma')}, default 3.3)")
    g.add_argument("--heading", type=float, default=30.0,
                   help=f"wave heading ({_span('heading')}, default 30)")
    g.add_argument("--waves", choices=WAVES, default="irregular")
    g.add_argument("--wind", type=float, default=14.0,
                   help=f"mean hub wind ({_span('wind')}, default 14)")
    g.add_argument("--wind-steps", default="", metavar="T:DV,...",
                   help="wind steps, e.g. 300:1,700:-1.5 [s:m/s]")
    g.add_argument("--turbulence", choices=TURBULENCE, help="Kaimal turbulence, IEC class")
    g.add_argument("--excitation", choices=EXCITATIONS, default="none",
                   help="chirp: Fig. 4 excitation on blade pitch and generator torque; reference: the "
                        "chirps of the OpenFAST reference run (8 +/- 1 deg from 60 s, 43.09 +/- 2 kN*m "
                        "from 23 s, 0.01 -> 0.25 Hz over 1200 s)")
    g.add_argument("--chirp-pitch-amplitude", type=float, default=1.0, metavar="DEG",
                   help="chirp: the blade-pitch segments' largest amplitude "
                        f"({_span('chirp_pitch_amplitude')}, default 1; each segment's U(0.25, 1) x it)")
    g.add_argument("--seed", type=int, default=0)
    g.add_argument("--wave-file", help="CSV with time, wave_elevation [m] (replaces the generator)")
    g.add_argument("--wind-file", help="CSV with time, wind_speed [m/s]")


def scenario_config(args, duration: float) -> ScenarioConfig:
    sea_state = args.sea_state
    if sea_state is None and args.hs is None and args.tp is None:
        sea_state = 6
    return ScenarioConfig(
        sea_state=sea_state, hs=args.hs, tp=args.tp, gamma=args.gamma, heading=args.heading,
        wave=args.waves, wind=args.wind, wind_steps=parse_steps(args.wind_steps),
        turbulence=args.turbulence, excitation=args.excitation,
        chirp_pitch_amplitude=args.chirp_pitch_amplitude, seed=args.seed,
        duration=duration, wave_file=args.wave_file, wind_file=args.wind_file)


def add_plant_arguments(parser: argparse.ArgumentParser) -> None:
    g = parser.add_argument_group("OpenFAST as the plant")
    g.add_argument("--plant", choices=("linear", "openfast"), default="linear",
                   help="linear: the paper's model (default); openfast: OpenFAST itself (build it once "
                        "with `make openfast`), with its own sea and wind")
    g.add_argument("--deck", default=None, metavar="DIR",
                   help="OpenFAST deck: a folder holding one .fst, or a .fst (default: the bundled "
                        "ITI barge deck of the reference run)")
    g.add_argument("--openfast-sea", choices=SEAS, default="series",
                   help="series: the scenario's wave elevation (WaveMod 5, default); jonswap: its "
                        "Hs/Tp/gamma/heading/seed to SeaState (WaveMod 2); deck: the deck's sea")
    g.add_argument("--openfast-wind", choices=WINDS, default="scenario",
                   help="scenario: the run's wind (default); deck: the deck's")
    g.add_argument("--openfast-run-dir", default=None, metavar="DIR",
                   help="folder for the run's deck and OpenFAST's own output (.out, .sum, log; "
                        "default: openfast-<date>-<pid> here)")


def resolve_plant_arguments(args, linear_dt: float = 0.01) -> None:
    """Fill in what --plant openfast leaves open: the deck (its .fst, absolute), `dt` (the
    deck's DT unless given, and then a multiple of it) and the run folder (absolute). A bad
    deck or step raises DeckError naming the flag, a missing library LibraryMissing (which
    names `make openfast`): before anything starts."""
    if args.plant != "openfast":
        args.dt = linear_dt if args.dt is None else args.dt
        return
    find_library()
    try:
        args.deck = str(find_fst(args.deck or DEFAULT_DECK)[0])
        step = deck_dt(args.deck)
    except DeckError as exc:
        raise DeckError(f"--deck: {exc}") from None
    args.dt = step if args.dt is None else args.dt
    check_step("--dt", args.dt, step, Path(args.deck))
    args.openfast_run_dir = str(Path(args.openfast_run_dir or default_run_dir()).resolve())


def openfast_config(args, scenario, duration: float) -> OpenFastConfig:
    """The OpenFastConfig of resolved --plant openfast arguments and the run's scenario."""
    sea, wind = sea_and_wind(scenario, duration, args.openfast_sea, args.openfast_wind)
    return OpenFastConfig(args.deck, args.openfast_run_dir, None, sea, wind)
