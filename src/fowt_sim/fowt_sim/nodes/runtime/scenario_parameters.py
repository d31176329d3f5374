"""The scenario as ROS parameters: what the disturbance node publishes, and what an OpenFAST
plant hands to OpenFAST's SeaState and InflowWind (one list for both). The ranges are
ScenarioConfig's (core.scenario.RANGES); a parameter's 0 for "not given" widens the low end to 0
(ROS ranges are intervals), and ScenarioConfig refuses what lies between in one line."""

from __future__ import annotations

from ...core.scenario import RANGES, TURBULENCE, WAVES, ScenarioConfig, parse_steps
from .spec import Spec

SCENARIO_PARAMETERS = {
    "sea_state": Spec(6, "Douglas sea state 0-9; -1 = use hs and tp", -1, 9, read_only=True),
    "hs": Spec(0.0, "significant wave height [m] (0 = from the sea state)", 0.0, RANGES["hs"][1],
               read_only=True),
    "tp": Spec(0.0, "peak period [s] (0 = from the sea state)", 0.0, RANGES["tp"][1], read_only=True),
    "gamma": Spec(0.0, "JONSWAP peak shape (0 = from the sea state, else 3.3)", 0.0, RANGES["gamma"][1],
                  read_only=True),
    "heading": Spec(30.0, "wave heading [deg]", *RANGES["heading"][:2], read_only=True),
    "waves": Spec("irregular", " | ".join(WAVES), choices=WAVES,
                  read_only=True),
    "wind": Spec(14.0, "mean hub wind [m/s]", *RANGES["wind"][:2], read_only=True),
    "wind_steps": Spec("", "wind steps 't:delta,...' [s:m/s]", read_only=True),
    "turbulence": Spec("", "Kaimal turbulence IEC class: '' (none), A, B or C",
                       choices=("", *TURBULENCE), read_only=True),
    "seed": Spec(0, "random seed", 0, 2**31 - 1, read_only=True),
    "wave_file": Spec("", "CSV with time, wave_elevation[, wave_elevation_rate] (replaces waves)",
                      read_only=True),
    "wind_file": Spec("", "CSV with time, wind_speed (replaces wind)", read_only=True),
}


def scenario_config(p: dict, duration: float) -> ScenarioConfig:
    """ScenarioConfig from the parameters (0 / '' = not given); `duration` [s] is the span the
    random components repeat over."""
    return ScenarioConfig(
        sea_state=None if p["sea_state"] < 0 else p["sea_state"],
        hs=p["hs"] or None, tp=p["tp"] or None, gamma=p["gamma"] or None,
        heading=p["heading"], wave=p["waves"], wind=p["wind"],
        wind_steps=parse_steps(p["wind_steps"]), turbulence=p["turbulence"] or None,
        seed=p["seed"], duration=duration,
        wave_file=p["wave_file"] or None, wind_file=p["wind_file"] or None)
