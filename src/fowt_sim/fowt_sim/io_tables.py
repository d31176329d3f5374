"""Write and read time-series tables: CSV with a units row in the header, or NPZ."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np


def write_table(path, columns: dict[str, np.ndarray], units: dict[str, str]) -> None:
    path = Path(path)
    if path.suffix.lower() == ".npz":
        np.savez(path, **columns, units=np.array([f"{k}={units.get(k, '')}" for k in columns]))
        return
    if path.suffix.lower() != ".csv":
        raise ValueError(f"--out {path}: use a .csv or .npz file name")
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    with path.open("w", newline="") as fh:
        fh.write("# units: " + ", ".join(f"{n} [{units.get(n, '-')}]" for n in names) + "\n")
        csv.writer(fh).writerow(names)
        # repr: the shortest text that reads back to the same float; joined in C, not per cell
        fh.writelines(",".join(map(repr, row)) + "\r\n" for row in data.tolist())


def read_table(path) -> dict[str, np.ndarray]:
    """Columns of a CSV written by write_table (or any CSV with a header row) or an NPZ."""
    path = Path(path)
    if not path.exists():
        raise ValueError(f"{path}: no such file")
    if path.suffix.lower() == ".npz":
        with np.load(path) as data:
            return {k: data[k] for k in data.files if k != "units"}
    with path.open() as fh:
        lines = [ln for ln in fh if not ln.startswith("#")]
    if not lines:
        raise ValueError(f"{path}: empty table")
    names = [n.strip() for n in lines[0].split(",")]
    try:
        data = np.loadtxt(lines[1:], delimiter=",", ndmin=2)
    except ValueError as exc:
        raise ValueError(f"{path}: not a numeric table ({exc})") from None
    if data.shape[1] != len(names):
        raise ValueError(f"{path}: {data.shape[1]} values per row but {len(names)} column names")
    return {n: data[:, i] for i, n in enumerate(names)}
