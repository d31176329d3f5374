"""What a run of OpenFAST is made of: the deck, the run folder, the sea and the wind it gets of a
scenario (`OpenFastConfig`, `sea_and_wind`). ROS-free; the `--plant` flags are
`fowt_sim.run_arguments`."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .deck import Control, Sea, Wind, series_grid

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


def default_run_dir() -> Path:
    return Path.cwd() / f"openfast-{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}"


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
