"""Disturbance generators (no ROS): waves, hub wind, identification chirps, replay from data.

Every generator is seeded and reproducible and has `sample(dt, n)` on the grid t = k dt
that equals its per-call evaluation at those times.
"""

from .excitation import ChirpSegments, blade_pitch_chirp, generator_torque_chirp
from .files import CsvSeries, SeriesError, from_arrays
from .waves import (
    SEA_STATES,
    IrregularWaves,
    RegularWaves,
    SeaState,
    iec_peak_shape,
    jonswap_spectrum,
    sea_state,
)
from .wind import (
    KAIMAL_LENGTH_SCALE,
    TURBULENCE_CLASSES,
    HubWind,
    iec_turbulence_sigma,
    kaimal_spectrum,
)

__all__ = [
    "SEA_STATES",
    "KAIMAL_LENGTH_SCALE",
    "TURBULENCE_CLASSES",
    "ChirpSegments",
    "CsvSeries",
    "HubWind",
    "IrregularWaves",
    "RegularWaves",
    "SeaState",
    "SeriesError",
    "blade_pitch_chirp",
    "from_arrays",
    "generator_torque_chirp",
    "iec_peak_shape",
    "iec_turbulence_sigma",
    "jonswap_spectrum",
    "kaimal_spectrum",
    "sea_state",
]
