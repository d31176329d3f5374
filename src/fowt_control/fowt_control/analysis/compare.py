"""Figs. 13, 14 as numbers: open vs closed loop on the same disturbance.

Runs are the tables `fowt simulate --out` writes (CSV with a units row, NPZ) or a rosbag2
MCAP recording (read with fowt_sim.mcap_io.reader when it is installed). Signals in the
paper's units: time s, pitch deg, blade pitch deg. The standard deviation (not the peak)
is the performance index, as in section 6.2, because it discounts the wind-induced offset.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fowt_msgs_py.checks import InputError
from fowt_sim.core.io_tables import check_table, read_table

RUN_COLUMNS = ("pitch", "blade_pitch")


def load_run(path) -> dict[str, np.ndarray]:
    """Columns of a run (time, pitch, blade_pitch, ...) from CSV, NPZ or MCAP (file or split dir);
    refused (io_tables.check_table) unless time increases and pitch and blade pitch are finite."""
    path = Path(path)
    if path.suffix.lower() in (".csv", ".npz"):
        return read_table(path, RUN_COLUMNS)
    if path.suffix.lower() == ".mcap" or path.is_dir():
        try:
            from fowt_sim.mcap_io.reader import read_run
        except ImportError as exc:
            raise InputError(f"{path}: MCAP input needs fowt_sim.mcap_io ({exc})") from None
        run = read_run(path)
        cols = {"time": run.time, **run.columns}
        check_table(path, cols, RUN_COLUMNS)
        return {k: np.asarray(v, dtype=float) for k, v in cols.items()}
    raise InputError(f"{path}: use a .csv, .npz or .mcap run")


@dataclass
class CompareResult:
    std_open: float          # deg
    std_closed: float        # deg
    std_ratio: float
    pitch_peak_open: float   # deg, max |pitch - mean|
    pitch_peak_closed: float
    beta_limits: tuple       # deg (low, high)
    saturated_fraction: float
    beta_std: float          # deg
    t_from: float            # s
    sources: tuple
    time_open: np.ndarray = field(repr=False)
    time_closed: np.ndarray = field(repr=False)
    pitch_open: np.ndarray = field(repr=False)
    pitch_closed: np.ndarray = field(repr=False)
    beta_closed: np.ndarray = field(repr=False)
    beta_open: np.ndarray = field(repr=False)

    def to_dict(self) -> dict:
        return {
            "pitch_std_open_deg": self.std_open, "pitch_std_closed_deg": self.std_closed,
            "std_ratio": self.std_ratio, "paper_std_ratio_linear": 0.43,
            "pitch_peak_open_deg": self.pitch_peak_open, "pitch_peak_closed_deg": self.pitch_peak_closed,
            "blade_pitch_limits_deg": list(self.beta_limits),
            "blade_pitch_saturated_fraction": self.saturated_fraction,
            "blade_pitch_std_deg": self.beta_std,
            "t_from_s": self.t_from, "runs": list(self.sources),
        }

    def plot(self, path=None):
        from .compare_plot import plot_compare

        return plot_compare(self, path)


def compare_runs(open_run: dict, closed_run: dict, beta_limits: tuple, t_from: float = 0.0,
                 sources=("", "")) -> CompareResult:
    """beta_limits: absolute blade-pitch range [deg], e.g. beta_nom -/+ 8 deg."""
    def window(run):
        keep = run["time"] >= t_from
        if keep.sum() < 2:
            raise InputError(f"t_from {t_from} s: fewer than two samples left")
        return {k: v[keep] for k, v in run.items() if np.shape(v) == np.shape(keep)}

    o, c = window(open_run), window(closed_run)
    s_o, s_c = float(np.std(o["pitch"])), float(np.std(c["pitch"]))
    low, high = beta_limits
    beta = c["blade_pitch"]
    tol = 1e-6 * max(1.0, abs(high - low))  # a clipped sample sits on the limit to rounding
    saturated = float(np.mean((beta <= low + tol) | (beta >= high - tol)))
    return CompareResult(
        std_open=s_o, std_closed=s_c, std_ratio=s_c / s_o if s_o > 0 else float("nan"),
        pitch_peak_open=float(np.max(abs(o["pitch"] - o["pitch"].mean()))),
        pitch_peak_closed=float(np.max(abs(c["pitch"] - c["pitch"].mean()))),
        beta_limits=(float(low), float(high)), saturated_fraction=saturated,
        beta_std=float(np.std(beta)), t_from=t_from, sources=tuple(str(s) for s in sources),
        time_open=o["time"], time_closed=c["time"], pitch_open=o["pitch"], pitch_closed=c["pitch"],
        beta_closed=beta, beta_open=o["blade_pitch"])
