"""ROSCO through ROS in lockstep (disturbance, controller with law rosco and plant in separate
processes) against the per-step path (Plant.step + Rosco.update, as `fowt simulate
--controller rosco` runs it), seed 7, SSN 6 at 30 deg, class-B turbulence at 14 m/s. The
library reads the turbulent hub wind on both paths (the controller node takes /fowt/wind at
each tick's stamp); with the constant hub wind the commands would differ.

The library computes in float32; what it reads crosses the messages as rad and rad/s and comes
back to deg and rpm, a few ulp of a double away from the per-step values, far below a float32
step: the library sees the same numbers and the runs agree to 1e-9.
"""

from __future__ import annotations

import numpy as np
import pytest
from support import needs_rosco_wheel
from test_plant_lockstep import DT, PERIOD, SEED, run_lockstep

pytestmark = needs_rosco_wheel
DURATION = 20.0        # 2000 steps, 400 ticks: a divergence shows at the tick it happens


def per_step(n: int, turbulent_hub_wind: bool = True) -> dict:
    """Plant.step + Rosco.update on the disturbance node's inputs; hub wind for the library
    the run's series (as `fowt simulate` gives it) or the parameter file's constant."""
    from fowt_control.laws import hub_wind, make_law
    from fowt_msgs_py.units import RPM_TO_RAD_S
    from fowt_sim.core.params import load_params
    from fowt_sim.core.plant import Plant
    from fowt_sim.core.scenario import Scenario, ScenarioConfig
    from fowt_sim.core.schema import STATE_NAMES

    params = load_params("nrel5mw_itibarge.yaml")
    inputs = Scenario(ScenarioConfig(seed=SEED, turbulence="B"), params).inputs(n, DT)
    law = make_law("rosco", params, PERIOD, DT,
                    wind=hub_wind(inputs.wind_speed, DT) if turbulent_hub_wind else None)
    plant, rows, every = Plant(params, DT), [STATE_NAMES.index(m) for m in law.measured], round(PERIOD / DT)
    law.reset()
    out = {"pitch": [], "rotor": [], "commands": {}}
    try:
        for k in range(n):
            y = plant.outputs()
            out["pitch"].append(y[STATE_NAMES.index("pitch")])
            out["rotor"].append(y[STATE_NAMES.index("rotor")] * RPM_TO_RAD_S)
            if k % every == 0:
                cmd = law.update(k * DT, [float(y[i]) for i in rows])
                out["commands"][k * int(DT * 1e9)] = cmd
            plant.step(inputs.wave_elevation[k], inputs.wave_heading, inputs.wind_speed[k], *cmd)
    finally:
        law.close()
    return out


@pytest.mark.long
def test_rosco_lockstep_equals_the_per_step_path(nodes, probe):
    from fowt_msgs_py import convert

    n = int(round(DURATION / DT))
    pitch = run_lockstep(nodes, probe, DURATION, law=dict(law="rosco", period=PERIOD))
    diag = probe.last_diagnostics()
    assert diag["fallback steps"] == "0" and diag["fallbacks"] == "0", diag
    assert probe.wait_for(lambda: "discon failures" in probe.last_diagnostics("fowt controller"), 10)
    controller = probe.last_diagnostics("fowt controller")
    assert controller["discon failures"] == "0" and controller["constant wind ticks"] == "0", controller
    with probe.lock:
        rotor = dict((stamp, velocity[0]) for stamp, _, velocity, _ in probe.joints)
        commands = {stamp: convert.command_from_msg(msg) for stamp, msg in probe.commands}
    reference = per_step(n)
    assert np.ptp([beta for beta, _ in reference["commands"].values()]) > 1.0   # ROSCO acts
    # Every step's state is the per-step path's (so was every command the plant applied); the
    # commands the probe heard are compared too. The plant waits for readers of its own outputs
    # only, so the probe's command subscription may match a few ticks after the first.
    np.testing.assert_allclose(pitch, reference["pitch"], rtol=0, atol=1e-9)
    np.testing.assert_allclose([rotor[k * int(DT * 1e9)] for k in range(n)], reference["rotor"],
                               rtol=0, atol=1e-9)
    assert commands and set(commands) <= set(reference["commands"])
    np.testing.assert_allclose([commands[s] for s in sorted(commands)],
                               [reference["commands"][s] for s in sorted(commands)], rtol=0, atol=1e-9)
    constant = per_step(n, turbulent_hub_wind=False)                 # what the test tells apart
    assert np.max(np.abs(np.asarray(pitch) - constant["pitch"])) > 1e-3
    assert max(abs(commands[s][0] - constant["commands"][s][0]) for s in commands) > 1e-3
