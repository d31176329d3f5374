"""What a run of OpenFAST is made of: the deck, the run folder, the sea and the wind it gets of a
scenario (`OpenFastConfig`, `sea_and_wind`), and the `--plant` options `fowt simulate`, `fowt
launch` and `fowt experiment` share. ROS-free."""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .deck import DEFAULT_DECK, Control, DeckError, Sea, Wind, check_step, deck_dt, find_fst, series_grid
from .library import find_library

SEA_STEP = 0.125            # s: the elevation series' WaveDT (SeaState recommends 0.1-1; a
                            # binary fraction keeps its FFT length exact: deck.series_grid)
WIND_STEP = 0.05            # s: the hub-wind series' step (InflowWind interpolates linearly)
SEAS = ("series", "jonswap", "deck")
WINDS = ("scenario", "deck")


@dataclass
class OpenFastConfig:
    """Where and how a run of OpenFAST is made (the deck as in `deck.prepare`)."""

    deck: str
    run_dir: str
    library: str | None = None
    sea: Sea = field(default_factory=Sea)
    wind: Wind = field(default_factory=Wind)
    control: Control = field(default_factory=Control)


def add_plant_arguments(parser: argparse.ArgumentParser) -> None:
    """--plant and the OpenFAST options, the same for `fowt simulate`, `fowt launch`, `fowt experiment`."""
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


def default_run_dir() -> Path:
    return Path.cwd() / f"openfast-{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}"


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


def config_from_args(args, scenario, duration: float) -> OpenFastConfig:
    """The OpenFastConfig of resolved --plant openfast arguments and the run's scenario."""
    sea, wind = sea_and_wind(scenario, duration, args.openfast_sea, args.openfast_wind)
    return OpenFastConfig(args.deck, args.openfast_run_dir, None, sea, wind)


def sea_and_wind(scenario, duration: float, sea: str = "series", wind: str = "scenario") -> tuple[Sea, Wind]:
    """What OpenFAST gets of a `core.scenario.Scenario`. sea: series (the scenario's own
    elevation, as the disturbance node would publish it: WaveMod 5), jonswap (its Hs, Tp,
    gamma, heading and seed to SeaState's own synthesis: WaveMod 2) or deck (the deck's sea);
    wind: scenario (steady, or the hub wind series when it has steps, turbulence or a file)
    or deck."""
    config = scenario.config
    if sea == "series":
        t = series_grid(duration, SEA_STEP)
        elevation = np.array([scenario.wave(ti)[0] for ti in t])
        sea_in = Sea("series", heading=config.heading, time=t, elevation=elevation)
    elif sea == "jonswap":
        hs, tp, gamma = scenario.sea()
        sea_in = Sea("jonswap", hs, tp, gamma, config.heading, config.seed)
    else:
        sea_in = Sea("deck")
    if wind == "deck":
        wind_in = Wind("deck")
    elif config.wind_steps or config.turbulence or config.wind_file:
        t = series_grid(duration, WIND_STEP)
        wind_in = Wind("series", time=t, series=np.array([scenario.wind(ti) for ti in t]))
    else:
        wind_in = Wind("steady", speed=config.wind)
    return sea_in, wind_in
