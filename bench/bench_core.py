"""Speed of the model core (issue 2). Prints a table; thresholds are the issue's targets.

Medians of repeated runs; the Monte Carlo ratio is measured against one-after-another runs
of the same kind in this same process.
"""

from __future__ import annotations

import statistics
import sys
import time

import numpy as np

from fowt_control.laws import PitchPD
from fowt_sim.disturbances import IrregularWaves
from fowt_sim.params import load_params
from fowt_sim.plant import Plant
from fowt_sim.scenario import Scenario, ScenarioConfig, ramp
from fowt_sim.simulate import RunInputs, simulate

DT, DURATION = 0.01, 1200.0
N = int(DURATION / DT)


def median_time(func, repeat=5):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        func()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main(seeds: int = 1000, sequential_sample: int = 10):
    params = load_params()
    inputs = Scenario(ScenarioConfig(sea_state=6, seed=1, duration=DURATION), params).inputs(N, DT)
    rows = []

    t_open = median_time(lambda: simulate(params, inputs))
    rows.append(("open loop, 1200 s at 100 Hz, all 14 outputs", f"{t_open * 1e3:.1f} ms",
                 f"{DURATION / t_open:,.0f}x real time", ">= 10,000x"))
    t_closed = median_time(lambda: simulate(params, inputs, PitchPD()))
    rows.append(("closed loop PD + actuator limits, 1200 s at 100 Hz", f"{t_closed * 1e3:.1f} ms",
                 f"{DURATION / t_closed:,.0f}x real time", ">= 2,000x"))

    plant = Plant(params, DT)
    zeta = inputs.wave_elevation

    def steps(n=20000):
        for k in range(n):
            plant.step(zeta[k], 30.0, 14.0, 8.0, 43.09)

    per_step = median_time(steps) / 20000
    rows.append(("Plant.step() (per-step API)", f"{per_step * 1e6:.2f} us", "", "< 5 us"))

    waves = IrregularWaves(hs=5.0, tp=10.0, gamma=3.3, duration=DURATION)
    one = 600.0
    n = int(one / DT)
    fade = ramp(np.arange(n) * DT, 10.0)[0]

    def run_one(seed):
        eta = waves.sample_many([seed], DT, n)[0] * fade
        ins = RunInputs(DT, eta[0], np.full(n, 14.0), np.full(n, 8.0), np.full(n, 43.09), 30.0)
        return simulate(params, ins, PitchPD(), outputs=("pitch",))["pitch"]

    start = time.perf_counter()
    for seed in range(sequential_sample):
        run_one(seed)
    sequential = (time.perf_counter() - start) / sequential_sample * seeds

    def run_all():
        eta = waves.sample_many(list(range(seeds)), DT, n)[0] * fade
        ins = RunInputs(DT, eta, np.full((seeds, n), 14.0), np.full(n, 8.0), np.full(n, 43.09), 30.0)
        return simulate(params, ins, PitchPD(), outputs=("pitch",))["pitch"]

    start = time.perf_counter()
    together = run_all()
    batch = time.perf_counter() - start
    assert together.shape == (seeds, n)
    rows.append((f"{seeds} seeds closed loop, {one:.0f} s each: one after another "
                 f"(from {sequential_sample})", f"{sequential:.1f} s", "", ""))
    rows.append((f"{seeds} seeds together", f"{batch:.1f} s", f"{sequential / batch:,.0f}x faster",
                 ">= 100x"))

    width = max(len(r[0]) for r in rows)
    print(f"{'case':<{width}}  {'time':>10}  {'speed':>22}  target")
    for case, t, speed, target in rows:
        print(f"{case:<{width}}  {t:>10}  {speed:>22}  {target}")


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:]))
