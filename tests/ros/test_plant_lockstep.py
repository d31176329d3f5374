"""Lockstep closed loop over DDS (plant, disturbance and controller in separate processes,
and with the controller in the plant's process) against the core's batch simulation of
the same seed, and run-to-run determinism.

20 s runs (2000 steps, 400 round trips each; LOCKSTEP_S=300 for longer ones): a divergence
shows at the first step it happens, the length adds no check.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

# 20 s: a developed sea already (pitch std 0.42 deg, 0.43 over 60 s); two 120 s runs
# started together are bench_reliability's determinism row.
DT, DURATION, PERIOD, SEED = 0.01, float(os.environ.get("LOCKSTEP_S", 10.0)), 0.05, 7
N = int(round(DURATION / DT))


def run_lockstep(nodes, probe, duration: float = DURATION, compose: bool = False,
                 controller: dict | None = None, law: dict | None = None, **plant_extra) -> np.ndarray:
    n = int(round(duration / DT))
    with probe.lock:
        probe.pitch.clear()
        probe.received.clear()
    disturbance = nodes.start("disturbance", mode="lockstep", seed=SEED, dt=DT, turbulence="B")
    law = dict(law="pd", period=PERIOD) if law is None else law
    plant_params = dict(mode="lockstep", dt=DT, duration=duration, control_period=PERIOD,
                        wait_for_subscribers=2, **plant_extra)
    if compose:     # the controller in the plant's process (fowt_control container)
        others = [disturbance]
        plant = nodes.start_container(plant=plant_params, controller=law)
    else:
        started = nodes.start("controller", **law) if controller is None else nodes.start_script(**controller)
        others = [started, disturbance]
        plant = nodes.start("plant", **plant_params)
    code = plant.wait(timeout=240)
    assert code == 0, nodes.output(plant)
    probe.wait_for(lambda: probe.pose_count() >= n, timeout=10)
    for proc in others:
        assert nodes.stop(proc) == 0, nodes.output(proc)
    with probe.lock:
        stamps = sorted(probe.pitch)
        missing = sorted(set(k * int(DT * 1e9) for k in range(n)) - set(stamps))
        assert not missing, f"{len(missing)} plant steps missing, first {missing[:5]}, last {missing[-5:]}"
        assert len(stamps) == n
        return np.array([probe.pitch[s] for s in stamps])


def batch_run(n: int):
    """The core's batch simulation of the same seed, PD law and limits."""
    from fowt_control.laws import PitchPD
    from fowt_sim.core.params import load_params
    from fowt_sim.core.scenario import Scenario, ScenarioConfig
    from fowt_sim.core.simulate import simulate

    params = load_params("nrel5mw_itibarge.yaml")
    inputs = Scenario(ScenarioConfig(seed=SEED, turbulence="B"), params).inputs(n, DT)
    return simulate(params, inputs, controller=PitchPD(period=PERIOD))


def batch_pitch(n: int) -> np.ndarray:
    batch = batch_run(n)["pitch"]
    assert np.std(batch) > 0.1                     # a real trajectory, not a flat line
    return batch


def test_lockstep_matches_batch_and_repeats(nodes, probe):
    first = run_lockstep(nodes, probe)
    np.testing.assert_allclose(first, batch_pitch(N), rtol=0, atol=1e-9)
    second = run_lockstep(nodes, probe)
    assert np.array_equal(first, second)
    diag = probe.last_diagnostics()
    assert diag["watchdog"] == "ok" and diag["commands_rejected"] == "0"
    assert int(diag["round_trips"]) >= N // 5


def test_controller_in_the_plant_process_gives_the_same_trajectory(nodes, probe):
    """fowt_control container: the round trip takes the intra-process path, the disturbance
    still comes from its own process, and the run equals the batch simulation."""
    duration = DURATION
    n = int(round(duration / DT))
    composed = run_lockstep(nodes, probe, duration, compose=True)
    np.testing.assert_allclose(composed, batch_pitch(n), rtol=0, atol=1e-9)
    diag = probe.last_diagnostics()
    assert diag["watchdog"] == "ok" and diag["fallbacks"] == "0"
    assert int(diag["round_trips"]) == n // 5        # every tick answered, none from a fallback


def test_lockstep_at_the_control_rate_matches_held_batch(nodes, probe):
    """Exchange at 20 Hz (outputs, /clock and disturbance every 0.05 s) while the plant steps
    at 100 Hz: the published pitch equals the batch run on the disturbance held for 0.05 s."""
    from fowt_control.laws import PitchPD
    from fowt_sim.core.params import load_params
    from fowt_sim.core.scenario import Scenario, ScenarioConfig
    from fowt_sim.core.simulate import RunInputs, simulate

    duration, every = DURATION, int(round(PERIOD / DT))
    n = int(round(duration / DT))
    with probe.lock:
        probe.pitch.clear()
    disturbance = nodes.start("disturbance", mode="lockstep", seed=SEED, dt=PERIOD, turbulence="B")
    controller = nodes.start("controller", law="pd", period=PERIOD)
    plant = nodes.start("plant", mode="lockstep", dt=DT, duration=duration, control_period=PERIOD,
                        publish_period=PERIOD, disturbance_period=PERIOD, wait_for_subscribers=2)
    assert plant.wait(timeout=120) == 0, nodes.output(plant)
    probe.wait_for(lambda: probe.pose_count() >= n // every, timeout=10)
    for proc in (controller, disturbance):
        assert nodes.stop(proc) == 0, nodes.output(proc)
    with probe.lock:
        stamps = sorted(probe.pitch)
        published = np.array([probe.pitch[s] for s in stamps])
    assert stamps == [k * int(PERIOD * 1e9) for k in range(n // every)]   # the 20 Hz grid only

    params = load_params("nrel5mw_itibarge.yaml")
    coarse = Scenario(ScenarioConfig(seed=SEED, turbulence="B"), params).inputs(n // every, PERIOD)
    held = RunInputs(DT, np.repeat(coarse.wave_elevation, every), np.repeat(coarse.wind_speed, every),
                     np.full(n, 8.0), np.full(n, 43.09), coarse.wave_heading)
    batch = simulate(params, held, controller=PitchPD(period=PERIOD))["pitch"][::every]
    assert np.std(batch) > 0.1
    np.testing.assert_allclose(published, batch, rtol=0, atol=1e-9)


SLOW_CONTROLLER = """
import sys, time
from fowt_control.nodes import controller_node
build_law = controller_node.build_law


def late_law(values, *wind):     # the real PD law, each new tick answered {delay} s late
    law = build_law(values, *wind)
    update = law.update
    law.update = lambda t, y: (time.sleep({delay}), update(t, y))[1]
    return law


controller_node.build_law = late_law
sys.exit(controller_node.main())
"""


@pytest.mark.long
def test_a_controller_slower_than_the_watchdog_changes_nothing(nodes, probe, tmp_path):
    """Every command arrives 3x command_timeout late: lockstep waits (its sender is alive), the
    trajectory is the batch simulation's and no step ran on the fallback."""
    from fowt_control.bringup.graph import ros_args

    duration, timeout = 2.0, 0.1
    n = int(round(duration / DT))
    script = tmp_path / "slow_controller.py"
    script.write_text(SLOW_CONTROLLER.format(delay=3 * timeout))
    late = run_lockstep(nodes, probe, duration, command_timeout=timeout, diagnostics_period=0.2,
                        controller=dict(name="slow_controller",
                                        args=[str(script), *ros_args(dict(law="pd", period=PERIOD,
                                                                          use_sim_time=True))]))
    batch = batch_run(n)
    assert np.max(np.abs(batch["blade_pitch"] - 8.0)) > 1e-3     # a fallback (8 deg) would show
    np.testing.assert_allclose(late, batch["pitch"], rtol=0, atol=1e-9)
    diag = probe.last_diagnostics()
    assert diag["fallback steps"] == "0" and diag["fallbacks"] == "0", diag
