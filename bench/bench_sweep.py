"""Benchmark of `fowt analyze sweep`: designs per second on the default parameters (SSN 6).

Each configuration is 10,000 designs on the 12,000-point grid of `pitch-loop` (so the entry at
the paper's gains is its energy index). The per-variant cost (a model rebuild and six full-model
frequency responses) shows in the rows with many coefficient values.

    python bench/bench_sweep.py [--repeat N]
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from fowt_control.analysis import sweep
from fowt_sim.core.params import load_params

CASES = [
    ("gains 100 x 100", np.linspace(0, 3, 100), np.linspace(0, 3, 100), {}),
    ("gains 25 x 25, K_phi 4 x G_psi_phidot 4", np.linspace(0, 3, 25), np.linspace(0, 3, 25),
     {"K_phi": np.linspace(-0.35, -0.2, 4), "G_psi_phidot": np.linspace(0, 0.08, 4)}),
    ("gains 10 x 10, G_psi_phidot 100", np.linspace(0, 3, 10), np.linspace(0, 3, 10),
     {"G_psi_phidot": np.linspace(0, 0.08, 100)}),
]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs per case; the best is reported")
    args = ap.parse_args()
    params = load_params()
    sweep(params, [1.0], [1.0])  # warm-up: imports, first model build
    print(f"# {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"numpy {np.__version__}, load average {os.getloadavg()[0]:.1f}")
    print(f"| {'case':<42} | designs | variants | best time [s] | designs/s |")
    print(f"|{'-' * 44}|---------|----------|---------------|-----------|")
    for name, kp, kd, coefs in CASES:
        times = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            res = sweep(params, kp, kd, coefs)
            times.append(time.perf_counter() - t0)
        best = min(times)
        print(f"| {name:<42} | {res.n:>7} | {res.n_variants:>8} | {best:>13.2f} | {res.n / best:>9.0f} |")


if __name__ == "__main__":
    main()
