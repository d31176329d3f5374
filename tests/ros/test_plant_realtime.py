"""Realtime mode, 12 s at 100 Hz with the disturbance and the controller: the step count and
the deadline statistics the plant publishes against the step times this test observes.
One-sided on purpose (timing thresholds belong in bench/bench_ros.py). Wall time ~15 s."""

from __future__ import annotations

import numpy as np

DT, DURATION = 0.01, 12.0      # s: 1200 steps
MIN_SAMPLES = 300              # 3 s the probe observes: enough for the percentiles
STEPS = round(DURATION / DT)


def test_realtime_steps_and_deadline_statistics(nodes, probe):
    nodes.start("disturbance", mode="realtime", dt=DT)
    nodes.start("controller", law="pd", period=0.05)
    # step 0 once the controller and this probe listen: the probe sees the steps the plant's
    # statistics cover (its first steps are its latest), so the one-sided checks below hold
    plant = nodes.start("plant", mode="realtime", dt=DT, duration=DURATION, diagnostics_period=1.0,
                        wait_for_subscribers=2)
    assert plant.wait(timeout=DURATION + 60) == 0, nodes.output(plant)
    assert probe.wait_for(lambda: probe.last_diagnostics().get("step_count") == str(STEPS), timeout=30)
    diag = probe.last_diagnostics()
    with probe.lock:
        stamps_ns = np.array([stamp for stamp, _ in probe.received], dtype=np.int64)
        arrival = np.array([at for _, at in probe.received])
    assert int(diag["step_count"]) == STEPS
    # The probe keeps every sample from its match on (a few may go before it, the match being
    # seen first on the plant's side), each stamped with its own deadline t0 + k*dt. Whether the
    # steps kept pace with the wall clock is bench_ros.py's question, not this test's.
    assert len(stamps_ns) >= MIN_SAMPLES, len(stamps_ns)
    assert np.all(np.diff(stamps_ns) == round(DT * 1e9)), np.unique(np.diff(stamps_ns))
    stamps = stamps_ns * 1e-9
    observed_ms = (arrival - stamps) * 1e3
    observed_p50, observed_p99 = np.percentile(observed_ms, [50, 99])
    latency_p50, latency_p99 = float(diag["latency_p50_ms"]), float(diag["latency_p99_ms"])
    # The plant's own lateness is part of what the test observes and delivery only adds to it
    # (by how much depends on the host's load: no upper bound here, that is bench_ros.py's),
    # so a plant that over-reports its lateness or jitter fails.
    assert observed_p50 >= latency_p50 - 0.5, (observed_p50, latency_p50)
    assert observed_p99 >= latency_p99 - 0.5, (observed_p99, latency_p99)
    jitter_obs = np.abs(np.diff(arrival) - DT) * 1e3
    assert np.percentile(jitter_obs, 99) >= float(diag["jitter_p99_ms"]) - 1.0
    assert diag["watchdog"] == "ok"                  # the controller answered throughout
    assert int(diag["commands_received"]) > 0.75 * DURATION / 0.05
