"""SIGKILL the controller of a realtime closed loop: the plant keeps stepping, falls back to
the operating point within the watchdog time and closes the loop again when a new controller
starts. Wall time ~20 s."""

from __future__ import annotations

import time

TIMEOUT = 0.5


def watchdog(probe):
    return probe.last_diagnostics().get("watchdog")


def test_controller_killed_and_restarted(nodes, probe):
    nodes.start("disturbance", mode="realtime")
    controller = nodes.start("controller", law="pd", period=0.05)
    plant = nodes.start("plant", mode="realtime", command_timeout=TIMEOUT, diagnostics_period=0.1)
    assert probe.wait_for(lambda: watchdog(probe) == "ok", timeout=30), nodes.output(plant)
    time.sleep(1.0)
    steps_before = probe.pose_count()
    killed_at = time.time()
    nodes.kill(controller)
    assert probe.wait_for(lambda: watchdog(probe) == "fallback", timeout=5)
    noticed = time.time() - killed_at
    # watchdog timeout + the last command's age + one diagnostics period + delivery
    assert noticed < TIMEOUT + 0.5, noticed
    time.sleep(1.0)
    assert probe.pose_count() - steps_before > 100          # kept stepping at 100 Hz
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
