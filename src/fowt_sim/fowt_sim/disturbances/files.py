"""Disturbances replayed from data: a CSV column, or arrays (the base for MCAP replay).

Between samples the value is linearly interpolated; outside the recorded span it is held
at the end values (outside="hold") or refused (outside="error"). Units are those of the data.
"""

from __future__ import annotations

import csv
import math
import re
from pathlib import Path

import numpy as np

from ._synthesis import check_grid

OUTSIDE = ("hold", "error")
# "time [s]" / "time (s)": a unit written after the name in the header.
_UNIT_SUFFIX = re.compile(r"\s*[\[(][^\])]*[\])]\s*$")


class SeriesError(ValueError):
    """A data file or array that cannot be replayed; the message names the source and the reason."""


class CsvSeries:
    """One column of a CSV file as a function of its time column.

    The first non-comment row ('#' comments are skipped) is the header; a name matches a
    header cell exactly or without a trailing unit ("wind_speed [m/s]" matches "wind_speed").
    """

    def __init__(self, path, column, time_column="time", outside="hold"):
        self.path = Path(path)
        self.column = column
        self.time_column = time_column
        t, values, lines = _read_columns(self.path, (time_column, column))
        self._init(t, values, f"{self.path}", column, outside, lines)

    @classmethod
    def from_arrays(cls, t, values, name="values", outside="hold") -> CsvSeries:
        """A series from arrays of times (s, strictly increasing) and values."""
        self = cls.__new__(cls)
        self.path, self.column, self.time_column = None, name, "time"
        t = np.asarray(t, dtype=float)
        values = np.asarray(values, dtype=float)
        if t.ndim != 1 or values.shape != t.shape:
            raise SeriesError(f"{name}: t and values must be 1-D arrays of one length, "
                              f"got shapes {t.shape} and {values.shape}")
        self._init(t, values, name, name, outside)
        return self

    def _init(self, t, values, source, column, outside, lines=None):
        where = (lambda i: f"line {lines[i]}") if lines is not None else (lambda i: f"sample {i}")
        if outside not in OUTSIDE:
            raise ValueError(f"outside must be one of {OUTSIDE}, got {outside!r}")
        if t.size == 0:
            raise SeriesError(f"{source}: no data rows")
        for label, data in (("time", t), (column, values)):
            bad = np.flatnonzero(~np.isfinite(data))
            if bad.size:
                raise SeriesError(f"{source}: non-finite {label} value {data[bad[0]]!r} at {where(bad[0])}")
        back = np.flatnonzero(np.diff(t) <= 0)
        if back.size:
            i = back[0]
            raise SeriesError(f"{source}: time must be strictly increasing, but {where(i + 1)} "
                              f"(t = {t[i + 1]:g} s) follows t = {t[i]:g} s")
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


def _header_index(header, name):
    for i, cell in enumerate(header):
        cell = cell.strip()
        if cell == name or _UNIT_SUFFIX.sub("", cell) == name:
            return i
    return None


def _read_columns(path: Path, names):
    try:
        text = path.read_text()
    except OSError as exc:
        raise SeriesError(f"{path}: cannot read ({exc.strerror or exc})") from None
    rows = [(n, r) for n, r in enumerate(csv.reader(text.splitlines()), start=1)
            if r and not r[0].lstrip().startswith("#")]
    if not rows:
        raise SeriesError(f"{path}: empty file, expected a header row")
    header_line, header = rows[0]
    index = []
    for name in names:
        i = _header_index(header, name)
        if i is None:
            found = ", ".join(c.strip() for c in header)
            raise SeriesError(f"{path}: no column {name!r} in the header (line {header_line}: {found})")
        index.append(i)
    columns = [np.empty(len(rows) - 1) for _ in names]
    lines = [line for line, _ in rows[1:]]
    for row_number, (line, row) in enumerate(rows[1:]):
        for data, i, name in zip(columns, index, names, strict=True):
            cell = row[i].strip() if i < len(row) else ""
            try:
                data[row_number] = float(cell)
            except ValueError:
                raise SeriesError(f"{path}: line {line}, column {name!r}: "
                                  f"{cell!r} is not a number") from None
            if not math.isfinite(data[row_number]):
                raise SeriesError(f"{path}: line {line}, column {name!r}: non-finite value {cell!r}")
    return columns[0], columns[1], lines


def from_arrays(t, values, name="values", outside="hold") -> CsvSeries:
    """A replayable series from arrays of times (s) and values; see CsvSeries.from_arrays."""
    return CsvSeries.from_arrays(t, values, name=name, outside=outside)
