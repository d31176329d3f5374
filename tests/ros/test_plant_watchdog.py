"""SIGKILL the controller of a realtime closed loop: the plant keeps stepping, falls back to
the operating point after the watchdog time and closes the loop again when a new controller
starts. Wall time ~20 s. In lockstep the same kill is noticed through the liveliness lease,
the steps on the fallback are counted and fail the run unless allowed."""

from __future__ import annotations

import re
import signal
import time

import pytest

TIMEOUT = 0.5


def watchdog(probe):
    return probe.last_diagnostics().get("watchdog")


@pytest.mark.long
def test_controller_killed_and_restarted(nodes, probe):
    nodes.start("disturbance", mode="realtime")
    controller = nodes.start("controller", law="pd", period=0.05)
    plant = nodes.start("plant", mode="realtime", command_timeout=TIMEOUT, diagnostics_period=0.1)
    assert probe.wait_for(lambda: watchdog(probe) == "ok", timeout=30), nodes.output(plant)
    time.sleep(1.0)
    steps_before = probe.pose_count()
    nodes.kill(controller)
    # (how soon is a wall-clock figure of a loaded machine, not a test: only that it happens)
    assert probe.wait_for(lambda: watchdog(probe) == "fallback", timeout=30)
    time.sleep(1.0)
    assert probe.pose_count() - steps_before > 10           # kept stepping
    with probe.lock:
        blade_pitch_deg = probe.joints[-1][1][1] * 180 / 3.141592653589793
    diag = probe.last_diagnostics()
    assert int(diag["fallbacks"]) == 1
    assert abs(blade_pitch_deg - 8.0) < 1e-6               # holding beta_nom
    nodes.start("controller", law="pd", period=0.05)
    assert probe.wait_for(lambda: watchdog(probe) == "ok", timeout=30)
    out = nodes.output(plant)
    assert "falling back to the operating point" in out and "commands resumed" in out
    assert plant.poll() is None
    assert nodes.stop(plant) == 0


NOTICED = re.compile(r"\[WARN\] \[(\d+\.\d+)\] \[plant\]: no controller for")
CLOSING = re.compile(r"done after (\d+) steps .*; not deterministic: (\d+) steps on fallback")


DRAINING = "reader(s) to acknowledge before exit"


def run_and_kill_controller(nodes, probe, duration: float, end_drain: bool = False, **plant_extra):
    """A lockstep loop whose controller is SIGKILLed 1 s (simulated) into the run: (plant,
    its exit code, wall seconds from the kill to the plant's fallback line). end_drain: once
    the plant waits at its exit for the dead controller's pose reader (which stays matched for
    Fast DDS's 20 s participant lease), two SIGINTs end that wait, as the plant offers."""
    nodes.start("disturbance", mode="lockstep", dt=0.01)
    controller = nodes.start("controller", law="pd", period=0.05, use_sim_time=True)
    plant = nodes.start("plant", mode="lockstep", duration=duration, command_timeout=TIMEOUT,
                        wait_for_subscribers=2, diagnostics_period=0.2, **plant_extra)
    assert probe.wait_for(lambda: probe.pose_count() >= 100, timeout=120), nodes.output(plant)
    killed_at = time.time()
    nodes.kill(controller)
    if end_drain:
        assert probe.wait_for(lambda: DRAINING in nodes.output(plant) or plant.poll() is not None,
                              timeout=120), nodes.output(plant)
        for _ in range(2):
            if plant.poll() is None:
                plant.send_signal(signal.SIGINT)
                time.sleep(0.2)
    code = plant.wait(timeout=120)
    noticed = NOTICED.search(nodes.output(plant))
    assert noticed, nodes.output(plant)
    return plant, code, float(noticed.group(1)) - killed_at


def test_lockstep_controller_killed_is_counted_and_fails_the_run(nodes, probe):
    plant, code, noticed = run_and_kill_controller(nodes, probe, duration=10.0, end_drain=True)
    out = nodes.output(plant)
    assert code == 1, out
    steps, on_fallback = map(int, CLOSING.search(out).groups())
    assert steps == 1000 and 0 < on_fallback < steps
    assert probe.wait_for(lambda: probe.last_diagnostics().get("fallback steps") == str(on_fallback), 10)
    # The liveliness lease (1 s), not the participant's (20 s), tells the plant; then the watchdog.
    print(f"SIGKILLed controller noticed after {noticed:.2f} s")
    assert noticed < 15.0, noticed


@pytest.mark.long
def test_lockstep_fallback_allowed_exits_0(nodes, probe):
    plant, code, _ = run_and_kill_controller(nodes, probe, duration=10.0, allow_fallback=True)
    out = nodes.output(plant)
    assert code == 0, out
    assert CLOSING.search(out) and "(allowed)" in out
