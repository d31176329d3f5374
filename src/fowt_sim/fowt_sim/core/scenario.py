"""A run's exogenous inputs from a few options: sea state, wind, excitation, seed.

The same Scenario feeds `fowt simulate` (whole arrays, `inputs()`), the disturbance
node (one sample per step, `wave(t)`, `wind(t)`) and the controller's chirp
excitation (`commands(t)`); both paths give the same numbers to 1e-9.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fowt_msgs_py.checks import InputError, check_number

from . import disturbances as dist
from .disturbances import CsvSeries, sea_state
from .disturbances.wind import TURBULENCE_CLASSES
from .io_tables import MissingColumn
from .params import ModelParams
from .simulate import RunInputs

EXCITATIONS = ("none", "chirp", "reference")
WAVES = ("irregular", "regular", "none")
TURBULENCE = tuple(TURBULENCE_CLASSES)          # IEC classes, the letters a user gives
# The allowed range of every scenario value a user gives (low, high, unit): here, in a study
# file and on the command line.
RANGES = {"hs": (0.0, 30.0, "m"), "tp": (1.0, 30.0, "s"), "gamma": (1.0, 7.0, ""),
          "wind": (0.0, 40.0, "m/s"), "heading": (-360.0, 360.0, "deg"), "ramp": (0.0, 600.0, "s"),
          "chirp_pitch_amplitude": (0.0, 5.0, "deg")}


@dataclass
class ScenarioConfig:
    """Units: hs m, tp s, heading deg, wind m/s, wind_steps ((t s, delta m/s), ...)."""

    sea_state: int | None = 6
    hs: float | None = None
    tp: float | None = None
    gamma: float | None = None
    heading: float = 30.0
    wave: str = "irregular"            # irregular | regular | none
    wind: float = 14.0
    wind_steps: tuple = ()
    turbulence: str | None = None      # None | A | B | C
    excitation: str = "none"           # none | chirp (Fig. 4) | reference (the OpenFAST run's)
    chirp_pitch_amplitude: float = 1.0  # deg, chirp: the blade-pitch segments' largest amplitude
    seed: int = 0
    duration: float = 1200.0           # s, the span the random components repeat over (>= run)
    wave_file: str | None = None       # CSV (time, wave_elevation[, wave_elevation_rate]) or MCAP
    wind_file: str | None = None       # CSV (time, wind_speed) or a recorded MCAP
    ramp: float = 10.0                 # s, waves fade in (no velocity jump at t = 0)
    extra: dict = field(default_factory=dict)

    def validate(self) -> None:
        if self.wave not in WAVES:
            raise InputError(f"wave: {self.wave!r} is not one of {', '.join(WAVES)}")
        if self.excitation not in EXCITATIONS:
            raise InputError(f"excitation: {self.excitation!r} is not one of {', '.join(EXCITATIONS)}")
        if self.turbulence is not None and self.turbulence not in TURBULENCE:
            raise InputError(f"turbulence: {self.turbulence!r} is not one of {', '.join(TURBULENCE)} "
                             "(IEC class)")
        for name, (low, high, unit) in RANGES.items():
            if getattr(self, name) is not None:
                check_number(name, getattr(self, name), low, high, unit=unit)
        check_number("duration", self.duration, 0.0, low_open=True, unit="s")


class Scenario:
    def __init__(self, config: ScenarioConfig, params: ModelParams, read_recording=None):
        """`read_recording(path)`: a recording's `.time` and `.columns` (fowt_sim.recordings), for
        a wave or wind file that is an MCAP recording; the core reads CSV itself and imports no
        MCAP reader (the layer above hands it one)."""
        config.validate()
        self.config = config
        op = params.operating_point
        self.beta0, self.tau0 = op["blade_pitch"], op["generator_torque"]
        span = config.duration + 10.0
        if config.wave_file:
            self._wave = file_series(config.wave_file, "wave_elevation", read_recording)
            self._wave_rate = file_series(config.wave_file, "wave_elevation_rate", read_recording,
                                          required=False)
            if self._wave_rate is None:      # no recorded rate: the file's own slope, both paths
                self._wave_rate = dist.CsvSeries.from_arrays(
                    self._wave.t, np.gradient(self._wave.values, self._wave.t), "wave_elevation_rate")
        elif config.wave == "none":
            self._wave = self._wave_rate = None
        else:
            hs, tp, gamma = self.sea()
            if config.wave == "regular":
                waves = dist.RegularWaves(height=hs, period=tp, heading_deg=config.heading)
            else:
                waves = dist.IrregularWaves(hs=hs, tp=tp, gamma=gamma, heading_deg=config.heading,
                                            seed=config.seed, duration=span)
            self._wave, self._wave_rate = waves, None
        if config.wind_file:
            self._wind = file_series(config.wind_file, "wind_speed", read_recording)
        else:
            self._wind = dist.HubWind(mean=config.wind, steps=tuple(config.wind_steps),
                                      turbulence=config.turbulence, seed=config.seed + 1,
                                      duration=span)
        if config.excitation == "chirp":
            # Fig. 4: segments of full 0.01-0.25 Hz sweeps, amplitude and direction drawn per
            # segment (seeded), at least four over the run (of at most 300 s) so that a train
            # and a validation window each see the whole band.
            segment = max(60.0, min(300.0, config.duration / 4))
            n = max(8, int(np.ceil(config.duration / segment)))
            chirp = dict(amplitudes=(config.chirp_pitch_amplitude,) * n, segment_duration=segment,
                         start_time=5.0, ramp_time=min(10.0, segment / 4))
            self._beta = dist.blade_pitch_chirp(nominal=self.beta0, seed=config.seed + 2, **chirp)
            chirp["amplitudes"] = (2.0,) * n
            self._tau = dist.generator_torque_chirp(nominal=self.tau0, seed=config.seed + 3, **chirp)
        elif config.excitation == "reference":
            # the OpenFAST reference run's commands as they were (the factories' defaults): one
            # 1200 s sweep, pitch 8 +/- 1 deg from 60 s, torque 43.09355 +/- 2 kN*m from 23 s
            # (its ServoDyn's 43093.55 N*m, not the parameter file's rounded 43.09)
            self._beta = dist.blade_pitch_chirp()
            self._tau = dist.generator_torque_chirp()
        else:
            self._beta = self._tau = None

    def sea(self) -> tuple[float, float, float]:
        """(Hs m, Tp s, gamma) from the sea-state preset, overridden by explicit values."""
        c = self.config
        preset = sea_state(c.sea_state) if c.sea_state is not None else None
        hs = c.hs if c.hs is not None else (preset.hs if preset else None)
        tp = c.tp if c.tp is not None else (preset.tp if preset else None)
        gamma = c.gamma if c.gamma is not None else (preset.gamma if preset else 3.3)
        if hs is None or tp is None:
            raise InputError("sea state: give --sea-state N or both --hs and --tp")
        return hs, tp, gamma

    def wave(self, t: float) -> tuple[float, float, float]:
        """(elevation m, rate m/s, heading deg) at time t."""
        if self._wave is None:
            return 0.0, 0.0, self.config.heading
        if self._wave_rate is not None:
            eta, rate = float(self._wave.value(t)), float(self._wave_rate.value(t))
        elif hasattr(self._wave, "rate"):
            eta, rate = float(self._wave.elevation(t)), float(self._wave.rate(t))
        else:
            eta, rate = float(self._wave.value(t)), 0.0
        if t >= self.config.ramp or self.config.wave_file:
            return eta, rate, self.config.heading
        r, dr = ramp(np.array([t]), self.config.ramp)
        return float(r[0] * eta), float(r[0] * rate + dr[0] * eta), self.config.heading

    def wind(self, t: float) -> float:
        return float(self._wind.speed(t) if hasattr(self._wind, "speed") else self._wind.value(t))

    def commands(self, t: float) -> tuple[float, float]:
        """Open-loop (blade pitch deg, generator torque kN*m): nominal or the excitation chirps."""
        if self._beta is None:
            return self.beta0, self.tau0
        return float(self._beta.value(t)), float(self._tau.value(t))

    def inputs(self, n_steps: int, dt: float):
        t = np.arange(n_steps) * dt
        if self._wave is None:
            zeta = rate = np.zeros(n_steps)
        elif hasattr(self._wave, "sample"):
            zeta, rate = _pair(self._wave.sample(dt, n_steps), self._wave_rate, t)
        else:
            zeta, rate = self._wave.value(t), np.zeros(n_steps)
        if self._wave is not None and not self.config.wave_file:
            r, dr = ramp(t, self.config.ramp)
            zeta, rate = r * zeta, r * rate + dr * zeta
        wind = self._wind.sample(dt, n_steps) if hasattr(self._wind, "sample") else self._wind.value(t)
        if self._beta is None:
            beta, tau = np.full(n_steps, self.beta0), np.full(n_steps, self.tau0)
        else:
            beta, tau = self._beta.sample(dt, n_steps), self._tau.sample(dt, n_steps)
        return RunInputs(dt, np.asarray(zeta, float), np.asarray(wind, float), np.asarray(beta, float),
                         np.asarray(tau, float), self.config.heading, np.asarray(rate, float))


def ramp(t: np.ndarray, duration: float):
    """Cosine fade-in 0 -> 1 over `duration` s and its time derivative."""
    if duration <= 0:
        return np.ones_like(t), np.zeros_like(t)
    inside = t < duration
    r = np.where(inside, 0.5 * (1 - np.cos(np.pi * np.clip(t, 0, duration) / duration)), 1.0)
    dr = np.where(inside, 0.5 * np.pi / duration * np.sin(np.pi * np.clip(t, 0, duration) / duration), 0.0)
    return r, dr


def _pair(sampled, rate_series, t):
    if isinstance(sampled, tuple):
        return sampled
    rate = rate_series.value(t) if rate_series is not None else np.gradient(sampled, t)
    return sampled, rate


def file_series(path: str, column: str, read_recording=None, required: bool = True):
    """One recorded signal as a replayable series: a CSV column or a signal of an MCAP
    recording (read by `read_recording`), so the same disturbance sequence can be run again
    against another controller."""
    if str(path).endswith(".mcap") or Path(path).is_dir():
        if read_recording is None:
            raise InputError(f"{path}: an MCAP recording, and this command reads only CSV here")
        run = read_recording(path)
        values = run.columns.get(column)
        if values is None or not np.all(np.isfinite(values)):
            if required:
                raise InputError(f"{path}: no complete {column} signal in the recording")
            return None
        return CsvSeries.from_arrays(run.time, values, name=column)
    try:
        return CsvSeries(path, column)
    except MissingColumn:
        # An optional column may be absent; a present one that is broken is refused.
        if required:
            raise
        return None


def parse_steps(text: str) -> tuple:
    """'300:1.5,600:-1' -> ((300.0, 1.5), (600.0, -1.0)): wind steps (t s : delta m/s)."""
    if not text:
        return ()
    steps = []
    for item in text.split(","):
        try:
            t, delta = item.split(":")
            steps.append((float(t), float(delta)))
        except ValueError:
            raise InputError(f"--wind-steps: {item!r} is not T:DELTA (s:m/s)") from None
    return tuple(steps)
