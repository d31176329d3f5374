"""Bad commands sent straight to a realtime plant: NaN, infinite and malformed ones are
rejected and counted, out-of-range ones limited and counted, the plant state stays finite.
Wall time ~12 s."""

from __future__ import annotations

import math

RAD = math.pi / 180


def test_bad_commands_rejected_or_limited(nodes, probe):
    plant = nodes.start("plant", mode="realtime", command_timeout=5.0, diagnostics_period=0.1)
    assert probe.wait_for(lambda: probe.last_diagnostics().get("step_count", "0") != "0", timeout=30), \
        nodes.output(plant)
    good = (["blade_pitch", "generator"], [9.0 * RAD, 0.0], [0.0, 43090.0])
    probe.send_command(*good)
    assert probe.wait_for(lambda: probe.last_diagnostics().get("watchdog") == "ok", timeout=5)
    bad = [
        (["blade_pitch", "generator"], [math.nan, 0.0], [0.0, 43090.0]),
        (["blade_pitch", "generator"], [0.1, 0.0], [0.0, math.inf]),
        (["blade_pitch", "generator"], [-math.inf, 0.0], [0.0, 43090.0]),
        (["blade_pitch"], [0.1], [0.0]),                                  # no generator
        (["blade_pitch", "generator"], [0.1], [0.0]),                     # effort too short
        (["rotor", "generator"], [0.1, 0.0], [0.0, 43090.0]),             # wrong names
    ]
    for command in bad:
        probe.send_command(*command)
    assert probe.wait_for(lambda: probe.last_diagnostics().get("commands_rejected") == str(len(bad)),
                          timeout=5), probe.last_diagnostics()
    seen = len(probe.joints)
    assert probe.wait_for(lambda: len(probe.joints) >= seen + 50, timeout=10)   # 0.5 s of steps
    with probe.lock:
        beta = probe.joints[-1][1][1] / RAD
    assert abs(beta - 9.0) < 1e-9                        # the last good command is kept
    # Out of range: 40 deg blade pitch and 10x the torque are limited to beta_nom + 8 deg and
    # tau0 + the torque range, at the rate limits on the way.
    probe.send_command(["generator", "blade_pitch"], [0.0, 40.0 * RAD], [430900.0, 0.0])

    def limited() -> bool:       # the pitch has reached its limit, the torque is on the way
        with probe.lock:
            _, position, _, effort = probe.joints[-1]
        return (abs(position[1] / RAD - 16.0) < 1e-9
                and int(probe.last_diagnostics().get("limited_generator_torque_range", "0")) > 0)
    assert probe.wait_for(limited, timeout=10), probe.last_diagnostics()
    diag = probe.last_diagnostics()
    with probe.lock:
        _, position, _, effort = probe.joints[-1]
    assert abs(position[1] / RAD - 16.0) < 1e-9
    assert int(diag["limited_blade_pitch_range"]) > 0 and int(diag["limited_blade_pitch_rate"]) > 0
    assert int(diag["limited_generator_torque_range"]) > 0
    assert effort[2] < 430900.0
    assert diag["state_finite"] == "True"
    assert diag["rejected /fowt/cmd/actuators"] == str(len(bad))
    # rejections are logged (throttled: the first one at least)
    assert "rejected /fowt/cmd/actuators: position[0] (blade_pitch): nan, need a finite number" in \
        nodes.output(plant)
    assert nodes.stop(plant) == 0
