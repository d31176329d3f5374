"""A bad parameter file or start value stops a node with one clear line and a non-zero exit,
before anything is published; bad runtime values are refused with their reason. ~25 s."""

from __future__ import annotations

import time

import pytest


@pytest.mark.parametrize("node,params,needle", [
    ("plant", {"params_file": "no_such_model.yaml"}, "no_such_model.yaml"),
    ("plant", {"dt": 5.0}, "dt"),
    ("plant", {"mode": "turbo"}, "mode"),
    ("plant", {"control_period": 0.015}, "not a multiple of dt"),
    ("plant", {"publish_period": 0.015}, "publish_period: 0.015 s is not a multiple of dt"),
    ("plant", {"publish_period": 0.02, "control_period": 0.05}, "not a multiple of publish_period"),
    ("plant", {"disturbance_period": 0.013}, "disturbance_period: 0.013 s is not a multiple of dt"),
    ("disturbance", {"turbulence": "Z"}, "turbulence"),
    ("controller", {"law": "lqr"}, "law"),
])
def test_bad_start_configuration(nodes, probe, node, params, needle):
    proc = nodes.start(node, **params)
    assert proc.wait(timeout=30) != 0
    out = nodes.output(proc).strip().splitlines()
    assert len(out) == 1 and needle in out[0], out
    assert probe.pose_count() == 0


@pytest.mark.parametrize("nodes_params,needle", [
    ({"plant": {"mode": "lockstep"}, "controller": {"law": "lqr"}}, "law"),
    ({"controller": {}, "plant": {"dt": 5.0}}, "dt"),
    ({"plant": {"mode": "fast"}, "disturbance": {"mode": "realtime"}},
     "plant and disturbance each run their own loop"),
])
def test_bad_container_configuration(nodes, probe, nodes_params, needle):
    """One bad node stops the whole container before any node runs."""
    proc = nodes.start_container(**nodes_params)
    assert proc.wait(timeout=30) == 2
    # (a node built before the bad one has logged its configuration at INFO)
    out = [line for line in nodes.output(proc).strip().splitlines() if "[INFO]" not in line]
    assert len(out) == 1 and out[0].startswith("container: ") and needle in out[0], out
    time.sleep(0.5)
    assert probe.pose_count() == 0


def test_bad_parameter_file_content(nodes, probe, tmp_path):
    from fowt_sim.core.params import load_params

    text = open(load_params("nrel5mw_itibarge.yaml").source).read()
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("K_phi: -0.2678", "K_phi: .nan"))
    proc = nodes.start("plant", params_file=str(bad), mode="fast", duration=10.0)
    assert proc.wait(timeout=30) != 0
    out = nodes.output(proc).strip().splitlines()
    assert len(out) == 1 and "K_phi" in out[0], out
    time.sleep(0.5)
    assert probe.pose_count() == 0


def test_runtime_parameters_refused_with_reason(nodes, probe):
    plant = nodes.start("plant", mode="realtime")
    controller = nodes.start("controller")
    assert probe.wait_for(lambda: probe.pose_count() > 10, timeout=30), nodes.output(plant)

    def verdict(node, **values):
        results = probe.set_parameters(node, **values)
        return all(r.successful for r in results), "; ".join(r.reason for r in results)

    ok, reason = verdict("plant", dt=0.02)
    assert not ok and "dt" in reason
    ok, reason = verdict("plant", command_timeout=-1.0)
    assert not ok and "command_timeout" in reason
    ok, reason = verdict("plant", control_period=0.015)
    assert not ok and "not a multiple of dt" in reason
    ok, reason = verdict("plant", real_time_factor=float("nan"))
    assert not ok
    assert verdict("plant", command_timeout=1.5)[0]
    ok, reason = verdict("controller", law="lqr")
    assert not ok and "law" in reason
    ok, reason = verdict("controller", pitch_kp=1000.0)
    assert not ok and "pitch_kp" in reason
    assert verdict("controller", pitch_kp=1.6)[0]
    assert verdict("controller", law="roll", actuator="generator_torque")[0]
    assert plant.poll() is None and controller.poll() is None
    assert nodes.stop(controller) == 0 and nodes.stop(plant) == 0
