"""One time-series object from any run: OpenFAST `.out`, CSV, NPZ, MCAP, or arrays.

Every source ends as a `Series`: a uniform time grid (s) and columns in the paper's units
(surge, sway, heave m; roll, pitch, yaw deg; rotor_speed rpm; wave_elevation m,
wave_elevation_rate m/s; wind_speed m/s; blade_pitch deg; generator_torque kN*m), plus the
wave heading (deg) when the source records it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.signal import savgol_filter

from fowt_msgs_py.checks import InputError, check_number
from fowt_sim.core.io_tables import check_table, read_table, sample_step, strip_unit
from fowt_sim.core.openfast import read_out
from fowt_sim.core.scenario import RANGES
from fowt_sim.core.schema import DOF_COLUMNS, units_of

POSITIONS = DOF_COLUMNS
INPUT_COLUMNS = ("wave_elevation", "wind_speed", "blade_pitch", "generator_torque")
REQUIRED = POSITIONS + INPUT_COLUMNS
UNITS = units_of((*POSITIONS, *INPUT_COLUMNS, "wave_elevation_rate", "wave_heading"))
# Rates a source may carry (MCAP twist); otherwise velocities are differentiated.
RATE_OF = {"surge": "surge_rate", "sway": "sway_rate", "heave": "heave_rate", "roll": "roll_rate",
           "pitch": "pitch_rate", "yaw": "yaw_rate", "rotor_speed": "rotor_acceleration"}


class DataError(InputError):
    """A run that cannot be used: missing column, bad window, bad grid; the message says which."""


@dataclass
class Series:
    """Uniformly sampled run. `columns[name]` in paper units; `time` in s."""

    time: np.ndarray
    columns: dict[str, np.ndarray]
    source: str = ""
    wave_heading: float | None = None      # deg, when the source records it
    units: dict[str, str] = field(default_factory=lambda: dict(UNITS))

    @property
    def dt(self) -> float:
        return sample_step(self.time)

    @property
    def span(self) -> tuple[float, float]:
        return float(self.time[0]), float(self.time[-1] + self.dt)

    def __len__(self) -> int:
        return int(self.time.size)

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "time":
            return self.time
        try:
            return self.columns[name]
        except KeyError:
            raise DataError(f"{self.source}: no column {name!r} (has: {', '.join(self.columns)})") \
                from None

    def rate(self, name: str) -> np.ndarray:
        """Time derivative of a column: the recorded rate if there is one, else a local cubic
        fit over 0.5 s (Savitzky-Golay): a central difference of a noisy 100 Hz record would
        turn 1% position noise into a velocity error as large as the motion itself."""
        recorded = RATE_OF.get(name) if name != "wave_elevation" else "wave_elevation_rate"
        if recorded in self.columns and np.all(np.isfinite(self.columns[recorded])):
            return self.columns[recorded]
        window = max(5, 2 * int(round(0.25 / self.dt)) + 1)
        if window > len(self) or window <= 3:
            return np.gradient(self.columns[name], self.time)
        return savgol_filter(self.columns[name], window, 3, deriv=1, delta=self.dt)

    def index(self, t: float) -> int:
        """Index of the first sample at or after t (within half a step)."""
        return int(np.ceil((t - self.time[0]) / self.dt - 1e-6))

    def slice(self, t0: float, t1: float) -> slice:
        return slice(self.index(t0), self.index(t1))

    def check_window(self, window: tuple[float, float], label: str = "window") -> tuple[float, float]:
        t0, t1 = window
        lo, hi = self.span
        if not t1 > t0:
            raise DataError(f"{label} {t0:g}:{t1:g}: end must be after start")
        if t0 < lo - 1e-9 or t1 > hi + 1e-6:
            raise DataError(f"{label} {t0:g}:{t1:g} s is outside the data ({lo:g} to {hi:g} s, "
                            f"{self.source})")
        if self.index(t1) - self.index(t0) < 20:
            raise DataError(f"{label} {t0:g}:{t1:g} s holds fewer than 20 samples at dt {self.dt:g} s")
        return float(t0), float(t1)


def parse_window(text: str, label: str = "window") -> tuple[float, float]:
    """'0:600' -> (0.0, 600.0) in s."""
    try:
        a, b = str(text).split(":")
        return float(a), float(b)
    except ValueError:
        raise DataError(f"{label} {text!r}: expected START:END in s, e.g. 0:600") from None


def from_columns(columns: dict, source: str = "arrays", wave_heading: float | None = None) -> Series:
    """A Series from a mapping of arrays with a `time` column (s); other names as in UNITS;
    time and the REQUIRED columns refused by io_tables.check_table unless usable."""
    cols = {strip_unit(k): np.asarray(v, dtype=float) for k, v in columns.items()}
    check_table(source, cols, REQUIRED)
    t = cols.pop("time")
    if t.size < 3:
        raise DataError(f"{source}: {t.size} data rows, a run needs 3 or more")
    for name, v in cols.items():
        if v.shape != t.shape:
            raise DataError(f"{source}: column {name!r} has shape {v.shape}, expected {t.shape} like 'time'")
    dt = sample_step(t)
    if np.max(np.abs(np.diff(t) - dt)) > 1e-3 * dt:
        # Recordings stamped by a scheduler jitter a little: put them on their median grid.
        grid = t[0] + dt * np.arange(int(np.floor((t[-1] - t[0]) / dt + 1e-6)) + 1)
        cols = {k: np.interp(grid, t, v) for k, v in cols.items()}
        t = grid
    else:
        t = t[0] + dt * np.arange(t.size)
    heading = wave_heading
    if heading is None and "wave_heading" in cols:
        heading = float(np.median(cols["wave_heading"]))
    return Series(t, cols, source, heading)


def resolve_heading(heading, series: Series, params) -> float:
    """The wave heading (deg): the given one, else the run's, else the parameter file's; finite or refused."""
    if heading is None:
        heading = series.wave_heading if series.wave_heading is not None else \
            params.operating_point["wave_heading"]
    low, high, unit = RANGES["heading"]
    return check_number("wave heading (--heading or the run's wave_heading)", heading, low, high,
                        unit=unit, error=DataError)


def load_series(source, wave_heading: float | None = None) -> Series:
    """A run from a path (.out, .csv, .npz, .mcap or an MCAP split directory), a mapping of
    arrays, a fowt_sim SimResult, or a Series (returned as is)."""
    if isinstance(source, Series):
        return source
    if isinstance(source, dict):
        return from_columns(source, "arrays", wave_heading)
    if hasattr(source, "outputs") and hasattr(source, "columns"):        # SimResult
        cols = source.columns()
        for name in ("surge", "sway", "heave", "roll", "pitch", "yaw"):
            cols[f"{name}_rate"] = np.asarray(source[f"{name}_rate"])
        # The rotor's velocity-level output (its name in RESULT_NAMES ends in "acceleration").
        accel = [n for n in source.output_names if n.startswith("rotor") and "acceleration" in n]
        if accel:
            cols["rotor_acceleration"] = np.asarray(source[accel[0]])
        heading = wave_heading if wave_heading is not None else float(np.median(source["wave_heading"]))
        return from_columns(cols, "simulation", heading)
    path = Path(source)
    if not path.exists():
        raise DataError(f"{path}: no such file or directory")
    suffix = path.suffix.lower()
    if suffix == ".out":
        try:
            return from_columns(read_out(path).signals(), str(path), wave_heading)
        except InputError as exc:
            raise DataError(str(exc)) from None
    if suffix in (".csv", ".npz"):
        try:
            return from_columns(read_table(path, REQUIRED), str(path), wave_heading)
        except InputError as exc:
            raise DataError(str(exc)) from None
    if suffix == ".mcap" or path.is_dir():
        try:
            from fowt_sim.mcap_io.reader import read_run
        except ImportError as exc:
            raise DataError(f"{path}: the MCAP reader is not available ({exc})") from None
        run = read_run(path)
        cols = {"time": run.time, **run.columns}
        return from_columns(cols, str(path), wave_heading)
    raise DataError(f"{path}: unknown run format {suffix or '(none)'} (use .out, .csv, .npz or .mcap)")
