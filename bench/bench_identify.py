"""Identification and validation timings (prints a table; not a test).

    .venv/bin/python bench/bench_identify.py
"""

from __future__ import annotations

import time
from pathlib import Path

from fowt_control.identification import identify
from fowt_control.validation import validate
from fowt_sim.core.params import load_params
from fowt_sim.core.scenario import Scenario, ScenarioConfig
from fowt_sim.core.simulate import simulate

ROOT = Path(__file__).resolve().parents[1]
REF = next((p / "ITIBarge_chirp.out" for p in (ROOT.parent / "shared" / "reference" / "openfast_itibarge",)
            if (p / "ITIBarge_chirp.out").exists()), None)
OPENFAST_WALL_S = 246.0      # the reference run's README: 1200 s simulated


def best_of(fn, n=3):
    times, out = [], None
    for _ in range(n):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main() -> None:
    params = load_params()
    cfg = ScenarioConfig(excitation="chirp", wind_steps=((300.0, 1.0), (700.0, -1.5), (1000.0, 0.5)),
                         seed=1)
    run = simulate(params, Scenario(cfg, params).inputs(120_000, 0.01), apply_limits=False)
    rows = []
    t, res = best_of(lambda: identify(run, (0, 600), (600, 1200), method="arx", coupled=False))
    rows.append(("ARX, 1200 s at 100 Hz, 7 equations (incl. load + fits)", t, "< 2 s"))
    rows.append(("  of which ARX least squares + ZOH inverse", res.timings["arx"], ""))
    if REF is not None:
        # The reference run's surge drifts and its sway is not linear: ARX identifies neither
        # (docs/guides/identification.md, "Against a real OpenFAST v5 run"), OE replaces surge.
        t, res = best_of(lambda: identify(REF, (200, 700), (700, 1200), method="arx",
                                          coupled=False, allow_prior=("surge", "sway")))
        rows.append(("ARX on the OpenFAST reference (7 equations)", t, ""))
        t, res = best_of(lambda: identify(REF, (200, 700), (700, 1200), method="oe",
                                          coupled=False, allow_prior=("sway",)), n=1)
        rows.append(("ARX + OE with wave lag on the reference (7 eq.)", t, ""))
        t, val = best_of(lambda: validate("nrel5mw_itibarge_openfast.yaml", REF, 0.0, warmup=0.0))
        rows.append(("validate: 1200 s coupled model vs OpenFAST (load+sim+fits)", t,
                     f"OpenFAST {OPENFAST_WALL_S:.0f} s"))
        rows.append(("  of which the model simulation", val.sim_time_s,
                     f"{OPENFAST_WALL_S / val.sim_time_s:,.0f}x faster than OpenFAST"))
    width = max(len(r[0]) for r in rows)
    print(f"{'what':<{width}}  {'time [s]':>9}  note")
    for name, t, note in rows:
        print(f"{name:<{width}}  {t:9.3f}  {note}")


if __name__ == "__main__":
    main()
