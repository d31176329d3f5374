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
from fowt_sim.core.disturbances import IrregularWaves
from fowt_sim.core.params import load_params
from fowt_sim.core.plant import Plant
from fowt_sim.core.scenario import Scenario, ScenarioConfig, ramp
from fowt_sim.core.schema import STATE_NAMES
from fowt_sim.core.simulate import RunInputs, simulate

DT, DURATION = 0.01, 1200.0
N = int(DURATION / DT)
# Monte Carlo case: Hs 5 m, Tp 10 s (1200 s repeat period), 600 s runs from calm (10 s fade-in).
MC_SECONDS, FADE = 600.0, 10.0
BATCH_REPEAT = 3
I_PITCH = STATE_NAMES.index("pitch")
MEASURED = [STATE_NAMES.index(name) for name in PitchPD.measured]


def median_time(func, repeat=5):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        func()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def monte_carlo(params, seeds, sequential_sample, stepwise_sample):
    """Rows of the Monte Carlo case: seeds simulated together against one after another."""
    waves = IrregularWaves(hs=5.0, tp=10.0, gamma=3.3, duration=DURATION)
    n = int(MC_SECONDS / DT)
    fade = ramp(np.arange(n) * DT, FADE)[0]
    wind, beta, tau = np.full(n, 14.0), np.full(n, 8.0), np.full(n, 43.09)

    def stepwise(seed):
        eta = waves.sample_many([seed], DT, n)[0][0] * fade
        plant, law = Plant(params, DT), PitchPD()
        law.reset()
        Y = np.empty((n, len(STATE_NAMES)))
        for k in range(n):
            Y[k] = plant.outputs()
            cmd = law.update(k * DT, [Y[k, i] for i in MEASURED])
            plant.step(eta[k], 30.0, wind[k], *cmd)
        return Y[:, I_PITCH]

    def run_one(seed):
        eta = waves.sample_many([seed], DT, n)[0][0] * fade
        return simulate(params, RunInputs(DT, eta, wind, beta, tau, 30.0), PitchPD(),
                        outputs=("pitch",))["pitch"]

    def run_all():
        eta = waves.sample_many(range(seeds), DT, n)[0]
        eta *= fade
        return simulate(params, RunInputs(DT, eta, wind, beta, tau, 30.0), PitchPD(), outputs=("pitch",))

    def per_seed(func, count):
        start = time.perf_counter()
        out = [func(seed) for seed in range(count)]
        return (time.perf_counter() - start) / count * seeds, out

    step_time, step_pitch = per_seed(stepwise, stepwise_sample)
    call_time, _ = per_seed(run_one, sequential_sample)
    start = time.perf_counter()
    together = run_all()
    cold = time.perf_counter() - start
    del together
    times = []
    for _ in range(BATCH_REPEAT):
        start = time.perf_counter()
        together = run_all()
        times.append(time.perf_counter() - start)
        if len(times) < BATCH_REPEAT:
            del together
    batch = statistics.median(times)
    assert together["pitch"].shape == (seeds, n)
    # The batch must be the per-step loop's answer, not just fast.
    error = max(np.max(abs(together["pitch"][s] - step_pitch[s])) for s in range(stepwise_sample))
    assert error < 1e-9, error
    return [
        ("Monte Carlo: per-step API, seeds one after another", f"{step_time:.1f} s", "baseline", ""),
        ("Monte Carlo: simulate() per seed, one after another", f"{call_time:.1f} s", "", ""),
        (f"Monte Carlo: {seeds} seeds together ({together.limit_steps.get('limited_runs', 0)} limited)",
         f"{batch:.2f} s", f"{step_time / batch:,.0f}x vs per-step", ">= 100x"),
        ("  same, against simulate() per seed", "", f"{call_time / batch:,.1f}x", "(none)"),
        ("  same, first run in the process (cold memory)", f"{cold:.2f} s", f"{step_time / cold:,.0f}x", ""),
    ]


def main(seeds: int = 1000, sequential_sample: int = 10, stepwise_sample: int = 3):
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

    rows += monte_carlo(params, seeds, sequential_sample, stepwise_sample)
    notes = [
        f"Monte Carlo case: {seeds} seeds, PitchPD (fowt_control.laws) + actuator limits, JONSWAP Hs 5 m "
        f"Tp 10 s,",
        f"  {MC_SECONDS:.0f} s at dt {DT} from calm ({FADE:.0f} s fade-in), constant wind 14 m/s, "
        "output pitch.",
        "per-step API: for each seed a Python loop of Plant.step() with PitchPD.update(t, [pitch_rate,",
        "  pitch]) on plant.outputs() every step (what simulate.py's _simulate_stepwise does), timed on",
        f"  {stepwise_sample} seeds (wave sampling included) and scaled to {seeds}.",
        "simulate() per seed: one simulate() call per seed (already vectorised over time), timed on",
        f"  {sequential_sample} seeds and scaled to {seeds}.",
        f"together: sample_many() for all {seeds} seeds + one simulate() of the batch; median of",
        f"  {BATCH_REPEAT} runs after one untimed warm-up run (cold: that first run, which also pays",
        "  the VM's first touch of fresh memory pages).",
    ]
    width = max(len(r[0]) for r in rows)
    print(f"{'case':<{width}}  {'time':>10}  {'speed':>22}  target")
    for case, t, speed, target in rows:
        print(f"{case:<{width}}  {t:>10}  {speed:>22}  {target}")
    print()
    for line in notes:
        print(line)


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:]))
