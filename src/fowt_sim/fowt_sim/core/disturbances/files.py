"""Disturbances replayed from data: a CSV column, or arrays (the base for MCAP replay).

Between samples the value is linearly interpolated; outside the recorded span it is held
at the end values (outside="hold") or refused (outside="error"). Units are those of the data.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fowt_msgs_py.checks import InputError

from ..io_tables import TableError, check_table, read_table
from ._synthesis import check_grid

OUTSIDE = ("hold", "error")
# A file or array that cannot be replayed: the tables' error, one line naming source, column, row.
SeriesError = TableError


class CsvSeries:
    """One column of a CSV file as a function of its time column.

    The first non-comment row ('#' comments are skipped) is the header; a name matches a
    header cell exactly or without a trailing unit ("wind_speed [m/s]" matches "wind_speed").
    """

    def __init__(self, path, column, time_column="time", outside="hold"):
        self.path = Path(path)
        self.column = column
        self.time_column = time_column
        table = read_table(self.path, (column,), time_column)
        self._init(table[time_column], table[column], f"{self.path}", outside)

    @classmethod
    def from_arrays(cls, t, values, name="values", outside="hold") -> CsvSeries:
        """A series from arrays of times (s, strictly increasing) and values."""
        self = cls.__new__(cls)
        self.path, self.column, self.time_column = None, name, "time"
        t = np.asarray(t, dtype=float)
        values = np.asarray(values, dtype=float)
        check_table(name, {"time": t, name: values}, (name,))
        self._init(t, values, name, outside)
        return self

    def _init(self, t, values, source, outside):
        if outside not in OUTSIDE:
            raise InputError(f"outside must be one of {OUTSIDE}, got {outside!r}")
        self.source = source
        self.outside = outside
        self.t = t
        self.values = values

    @property
    def span(self) -> tuple[float, float]:
        """First and last time (s)."""
        return float(self.t[0]), float(self.t[-1])

    def _check_inside(self, t):
        if self.outside == "error" and (np.min(t) < self.t[0] or np.max(t) > self.t[-1]):
            raise SeriesError(f"{self.source}: t outside the recorded span "
                              f"[{self.t[0]:g}, {self.t[-1]:g}] s")

    def value(self, t):
        """Linearly interpolated value at time t (s), scalar or array."""
        self._check_inside(t)
        out = np.interp(t, self.t, self.values)
        return float(out) if np.ndim(out) == 0 else out

    def sample(self, dt, n):
        """Values at t = k dt, k = 0..n-1."""
        dt, n = check_grid(dt, n)
        return self.value(np.arange(n) * dt) if n else np.empty(0)


def from_arrays(t, values, name="values", outside="hold") -> CsvSeries:
    """A replayable series from arrays of times (s) and values; see CsvSeries.from_arrays."""
    return CsvSeries.from_arrays(t, values, name=name, outside=outside)
