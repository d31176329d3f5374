"""Damage-equivalent loads (DEL) of a run's load channels, as the field computes them.

The rainflow count is fatpack's (the counter pCrunch uses); the DEL is the constant-range load
that, cycled once a second over the run, does the damage of the counted cycles under a Wöhler
curve of exponent m (Palmgren-Miner):

    DEL = (sum_i S_i^m / T)^(1/m)        S_i the cycle ranges, T the run's length [s]

the residue closed into full cycles by repeating it (fatpack's method). pCrunch bins the ranges first (100
bins by default); here they are used as counted, which pCrunch approaches as its bins get
finer (tests/test_loads.py measures the two on OpenFAST's own channels). A constant-amplitude
sine of amplitude A and frequency f gives the textbook 2 A f^(1/m).
"""

from __future__ import annotations

from math import gamma

import numpy as np

from fowt_msgs_py.checks import InputError

# what a FOWT controller is judged by (issue 28): ElastoDyn's channel and the usual Wöhler
# exponent, 4 for the steel tower, 10 for the composite blade; moments in kN*m as OpenFAST writes
LOAD_CHANNELS = {
    "tower base fore-aft": ("TwrBsMyt", 4.0),
    "tower base side-side": ("TwrBsMxt", 4.0),
    "blade root flap": ("RootMyc1", 10.0),
    "blade root edge": ("RootMxc1", 10.0),
}


def rainflow_ranges(y) -> np.ndarray:
    """The full-cycle ranges of a load history (fatpack.find_rainflow_ranges, as pCrunch calls
    it)."""
    import fatpack  # (the one rainflow counter; only a DEL needs it)

    y = np.asarray(y, dtype=float)
    if y.size < 3 or not np.all(np.isfinite(y)):
        raise InputError(f"a load history of {y.size} samples, "
                         f"{int(np.sum(~np.isfinite(y)))} not finite: no DEL")
    try:
        return np.asarray(fatpack.find_rainflow_ranges(y, k=256), dtype=float)
    except (ValueError, IndexError):      # fatpack: too few reversals (a constant or monotonic load)
        return np.zeros(0)


def damage_equivalent_load(y, m: float, duration: float) -> float:
    """DEL at 1 Hz over `duration` s for Wöhler exponent m (module docstring)."""
    if not duration > 0:
        raise InputError(f"duration: {duration!r} s, must be > 0")
    ranges = rainflow_ranges(y)
    return float((np.sum(ranges ** m) / duration) ** (1.0 / m)) if ranges.size else 0.0


def run_loads(channels, t_from: float = 0.0) -> dict[str, float]:
    """{"<channel>_DEL": value} for every LOAD_CHANNELS entry among `channels` ({name: array}
    with "Time": an OutFile's .channels), over t >= t_from."""
    time = np.asarray(channels["Time"], dtype=float)
    keep = time >= t_from
    duration = float(time[keep][-1] - time[keep][0]) if keep.sum() > 1 else 0.0
    out = {}
    for name, m in LOAD_CHANNELS.values():
        if name in channels:
            out[f"{name}_DEL"] = damage_equivalent_load(np.asarray(channels[name])[keep], m, duration)
    return out


def mean_power(channels, t_from: float = 0.0) -> dict[str, float]:
    """{"GenPwr_mean": kW} of OpenFAST's electrical power over t >= t_from ({} without it)."""
    if "GenPwr" not in channels:
        return {}
    keep = np.asarray(channels["Time"], dtype=float) >= t_from
    return {"GenPwr_mean": float(np.mean(np.asarray(channels["GenPwr"], dtype=float)[keep]))}


def weibull_weights(winds, mean_wind: float, k: float = 2.0) -> np.ndarray:
    """The share of a site's time in each wind speed's bin, the bins split halfway between the
    grid's speeds and reaching half a step beyond its ends: Weibull of shape k (2: Rayleigh)
    and the site's mean wind [m/s], normalized over the bins (the grid's range)."""
    v = np.sort(np.asarray(winds, dtype=float))
    if v.size == 0 or not mean_wind > 0 or not k > 0:
        raise InputError(f"weibull: winds {list(v)}, mean {mean_wind!r} m/s, k {k!r}: need winds and a "
                         "mean and shape > 0")
    step = np.diff(v) if v.size > 1 else np.ones(1)      # one speed: a 1 m/s bin
    edges = np.concatenate([[max(0.0, v[0] - step[0] / 2)], (v[1:] + v[:-1]) / 2, [v[-1] + step[-1] / 2]])
    scale = mean_wind / gamma(1.0 + 1.0 / k)
    cdf = 1.0 - np.exp(-(edges / scale) ** k)
    share = np.diff(cdf)
    return share / share.sum()


def lifetime_del(dels, weights, m: float) -> float:
    """The DEL of the weighted mix of conditions (Palmgren-Miner over the site's time):
    (sum w_i DEL_i^m)^(1/m), weights summing to 1."""
    d, w = np.asarray(dels, dtype=float), np.asarray(weights, dtype=float)
    return float(np.sum(w * d ** m) ** (1.0 / m))
