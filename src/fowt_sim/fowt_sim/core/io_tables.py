"""Write and read time-series tables: CSV with a units row in the header, or NPZ.

`check_table` is the one validation every table reader runs (CSV and NPZ here, OpenFAST
`.out`, MCAP runs and arrays elsewhere): a refused table raises TableError with one line
naming the file, the column and the row. Rows are named as the user finds them: `line N`
is the line of a text file (1-based, comments and header counted), `data row N` the N-th
sample (1-based) of a binary file or of arrays.
"""

from __future__ import annotations

import csv
import io
import re
import zipfile
from pathlib import Path

import numpy as np

from fowt_msgs_py.checks import InputError, user_file

# "time [s]" / "time (s)": a unit written after the name in a header cell.
_UNIT_SUFFIX = re.compile(r"\s*[\[(][^\])]*[\])]\s*$")


class TableError(InputError):
    """A table that cannot be used; the message names the file, column and row."""


class MissingColumn(TableError):
    """A column the reader needs is not in the table (an optional column may be absent)."""


def strip_unit(name: str) -> str:
    """'wind_speed [m/s]' -> 'wind_speed'."""
    return _UNIT_SUFFIX.sub("", name.strip())


def _plural(items) -> str:
    return f"column{'s' if len(items) > 1 else ''} {', '.join(repr(c) for c in items)}"


def sample_step(t) -> float:
    """The sample step [s] of a time column: the median of its steps (a recording stamped by a
    scheduler jitters a little), NaN with fewer than two samples."""
    t = np.asarray(t, dtype=float)
    return float(np.median(np.diff(t))) if t.size > 1 else float("nan")


def check_table(source, columns: dict, required=(), time: str = "time", lines=None) -> None:
    """Refuse a table unless `time` and every `required` column are there, 1-D, of one length,
    at least one row, finite, and time strictly increasing. `lines[i]` is the text-file line
    of data row i (None: rows are named `data row i+1`)."""
    where = (lambda i: f"line {lines[i]}") if lines is not None else (lambda i: f"data row {i + 1}")
    names = [time] + [c for c in required if c != time]
    missing = [c for c in names if c not in columns]
    if missing:
        raise MissingColumn(f"{source}: no {_plural(missing)} (has: {', '.join(columns) or 'none'})")
    t = np.asarray(columns[time])
    if t.ndim != 1:
        raise TableError(f"{source}: column {time!r} has shape {t.shape}, expected one value per row")
    if t.size == 0:
        raise TableError(f"{source}: no data rows (allowed: 1 or more)")
    for name in names:
        data = np.asarray(columns[name], dtype=float)
        if data.shape != t.shape:
            raise TableError(f"{source}: column {name!r} has shape {data.shape}, expected {t.shape} "
                             f"like {time!r}")
        bad = np.flatnonzero(~np.isfinite(data))
        if bad.size:
            allowed = "finite, strictly increasing" if name == time else "finite numbers"
            raise TableError(f"{source}: column {name!r}, {where(bad[0])}: {data[bad[0]]:g} is not "
                             f"finite (allowed: {allowed})")
    back = np.flatnonzero(np.diff(np.asarray(t, dtype=float)) <= 0)
    if back.size:
        i = back[0] + 1
        raise TableError(f"{source}: column {time!r}, {where(i)}: {t[i]:g} follows {t[i - 1]:g} "
                         "(allowed: strictly increasing)")


def write_table(path, columns: dict[str, np.ndarray], units: dict[str, str]) -> None:
    path = Path(path)
    if path.suffix.lower() not in (".csv", ".npz"):
        raise InputError(f"--out {path}: use a .csv or .npz file name")
    with user_file(path):
        _write(path, columns, units)


def _write(path: Path, columns: dict[str, np.ndarray], units: dict[str, str]) -> None:
    if path.suffix.lower() == ".npz":
        np.savez(path, **columns, units=np.array([f"{k}={units.get(k, '')}" for k in columns]))
        return
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    with path.open("w", newline="") as fh:
        fh.write("# units: " + ", ".join(f"{n} [{units.get(n, '-')}]" for n in names) + "\n")
        csv.writer(fh).writerow(names)
        # repr: the shortest text that reads back to the same float; joined in C, not per cell
        fh.writelines(",".join(map(repr, row)) + "\r\n" for row in data.tolist())


def read_table(path, required=(), time: str = "time") -> dict[str, np.ndarray]:
    """Columns of a CSV (header row, '#' comments; a unit after a name is dropped) or an NPZ,
    refused by check_table unless `time` and the `required` columns are usable."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise TableError(f"{path}: cannot read ({exc.strerror or exc})") from None
    if path.suffix.lower() == ".npz":
        if not zipfile.is_zipfile(io.BytesIO(raw)):
            raise TableError(f"{path}: not an NPZ file (no zip archive)")
        try:
            with np.load(io.BytesIO(raw)) as data:
                columns = {k: data[k] for k in data.files if k != "units"}
        except (OSError, ValueError, zipfile.BadZipFile) as exc:
            raise TableError(f"{path}: not a readable NPZ file ({exc})") from None
        lines = None
    else:
        columns, lines = _parse_csv(path, raw)
    check_table(path, columns, required, time, lines)
    return columns


def _parse_csv(path: Path, raw: bytes) -> tuple[dict[str, np.ndarray], list[int]]:
    try:
        text = raw.decode()
    except UnicodeDecodeError as exc:
        raise TableError(f"{path}: not a text CSV file ({exc.reason} at byte {exc.start})") from None
    rows = [(n, r) for n, r in enumerate(csv.reader(text.splitlines()), start=1)
            if r and not r[0].lstrip().startswith("#")]
    if not rows:
        raise TableError(f"{path}: empty file, expected a header row")
    (header_line, header), body = rows[0], rows[1:]
    names = [strip_unit(c) for c in header]
    for line, row in body:
        if len(row) != len(names):
            raise TableError(f"{path}: line {line}: {len(row)} values for the {len(names)} columns "
                             f"of the header (line {header_line})")
    cells = np.array([row for _, row in body], dtype=str).reshape(len(body), len(names))
    columns = {}
    for j, name in enumerate(names):
        try:
            columns[name] = cells[:, j].astype(float)
        except ValueError:
            k = next(k for k, c in enumerate(cells[:, j]) if not _is_number(c))
            raise TableError(f"{path}: column {name!r}, line {body[k][0]}: {cells[k, j].strip()!r} "
                             "is not a number") from None
    return columns, [line for line, _ in body]


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
