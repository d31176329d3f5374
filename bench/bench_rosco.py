"""Cost of ROSCO in the loop (issue 13): one DISCON call, one law update, 1200 s closed loop.

SSN 6 at 30 deg, IEC class-B turbulence at 14 m/s; medians of repeated runs. Skips (exit 0)
where the rosco wheel does not exist.
"""

from __future__ import annotations

import functools
import math
import sys

from bench_core import median_time

from fowt_control.discon import Discon, DisconError, Measurements
from fowt_control.laws import hub_wind, make_law
from fowt_sim.core.params import load_params
from fowt_sim.core.plant import Plant
from fowt_sim.core.scenario import Scenario, ScenarioConfig
from fowt_sim.core.schema import STATE_NAMES
from fowt_sim.core.simulate import simulate

DURATION = 1200.0


def discon_call_us(n=20_000) -> float:
    d = Discon(None, None, 0.01)
    omega = 12.1 * 2 * math.pi / 60
    m = Measurements(0.0, omega * 97, omega, math.radians(8), 43093.0, 14.0, 0.0, 0.0, 0.0)
    d.step(m)

    def calls():
        for k in range(1, n + 1):
            m.time = k * 0.01
            d.step(m)

    cost = median_time(calls, repeat=3) / n * 1e6
    d.close()
    return cost


def per_step(params, inputs, law) -> None:
    """The per-step API: Plant.step and the law every control tick, in Python."""
    plant, rows = Plant(params, inputs.dt), [STATE_NAMES.index(n) for n in law.measured]
    every = max(1, round(law.period / inputs.dt))
    law.reset()
    for k in range(inputs.n_steps):
        if k % every == 0:
            y = plant.outputs()
            cmd = law.update(k * inputs.dt, [float(y[i]) for i in rows])
        plant.step(inputs.wave_elevation[k], inputs.wave_heading, inputs.wind_speed[k], *cmd)


def main() -> int:
    try:
        print(f"one DISCON call (ROSCO 2.10.6, NREL-5MW): {discon_call_us():.1f} us")
    except DisconError as exc:
        print(f"skipped: {exc}")
        return 0
    params = load_params()
    print("| dt [s] | control period [s] | law | per-step API x real time | batch simulate x real time |")
    print("|---|---|---|---|---|")
    for dt, period in ((0.01, 0.01), (0.01, 0.05), (0.05, 0.05)):
        config = ScenarioConfig(sea_state=6, turbulence="B", wind=14.0, seed=1, duration=DURATION)
        inputs = Scenario(config, params).inputs(int(round(DURATION / dt)), dt)
        for name in ("rosco", "rosco+pd"):
            law = make_law(name, params, period, dt, wind=hub_wind(inputs.wind_speed, dt))
            step = median_time(functools.partial(per_step, params, inputs, law), repeat=3)
            batch = median_time(functools.partial(simulate, params, inputs, controller=law), repeat=3)
            law.close()
            print(f"| {dt:g} | {period:g} | {name} | {DURATION / step:.0f} | {DURATION / batch:.0f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
