"""OpenFAST behind the same topics (the plant node's backend:=openfast). In lockstep with the
paper's PD in another process every step equals OpenFAST driven by the same law without ROS
(fowt_sim.core.simulate.run_plant on an OpenFastPlant) and two runs give the same bits; a
`fowt launch --plant openfast --record` run holds the sea OpenFAST had and leaves its .out;
fast and realtime run it too; OpenFAST ending mid-run fails the launch, not the recording.
Needs the library `make openfast` builds (skipped with the reason where it is missing)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import support

DT, PERIOD, DURATION, SEED = 0.05, 0.05, 8.0, 5
N = int(round(DURATION / DT))


@pytest.fixture(scope="module", autouse=True)
def library():
    return support.openfast_library()


def without_ros(run_dir):
    """The same plant and law, stepped by the core (no messages)."""
    from fowt_control.laws import PitchPD
    from fowt_sim.core.openfast.deck import DEFAULT_DECK
    from fowt_sim.core.openfast.options import OpenFastConfig, sea_and_wind
    from fowt_sim.core.openfast.plant import OpenFastPlant
    from fowt_sim.core.params import load_params
    from fowt_sim.core.scenario import Scenario, ScenarioConfig
    from fowt_sim.core.simulate import run_plant

    params = load_params(None)
    scenario = Scenario(ScenarioConfig(seed=SEED, duration=DURATION), params)
    sea, wind = sea_and_wind(scenario, DURATION)
    with OpenFastPlant(params, OpenFastConfig(str(DEFAULT_DECK), str(run_dir), None, sea, wind),
                       DT, DURATION) as plant:
        return run_plant(plant, scenario.inputs(N, DT), PitchPD(period=PERIOD))


def through_nodes(nodes, probe, run_dir) -> np.ndarray:
    with probe.lock:
        probe.pitch.clear()
        probe.received.clear()
    controller = nodes.start("controller", law="pd", period=PERIOD)
    plant = nodes.start("plant", backend="openfast", mode="lockstep", dt=DT, duration=DURATION,
                        control_period=PERIOD, wait_for_subscribers=2, seed=SEED,
                        openfast_run_dir=str(run_dir))
    assert plant.wait(timeout=300) == 0, nodes.output(plant)
    probe.wait_for(lambda: probe.pose_count() >= N, timeout=10)
    assert nodes.stop(controller) == 0, nodes.output(controller)
    with probe.lock:
        assert sorted(probe.pitch) == [k * int(DT * 1e9) for k in range(N)]
        return np.array([probe.pitch[s] for s in sorted(probe.pitch)])


@pytest.mark.long
def test_openfast_through_ros_is_openfast_without_ros(nodes, probe, tmp_path):
    reference = without_ros(tmp_path / "direct")
    assert np.std(reference["pitch"]) > 0.05                # a moving platform, not a flat line
    first = through_nodes(nodes, probe, tmp_path / "ros1")
    diag = probe.last_diagnostics()
    assert diag["fallback steps"] == "0" and int(diag["round_trips"]) == N, diag
    assert float(diag["openfast_step_p50_ms"]) > 0 and int(diag["openfast_glue_steps"]) == 4 * N
    # the controller reads the pose and twist in rad: a few ulp from the deg OpenFAST gives
    np.testing.assert_allclose(first, reference["pitch"], rtol=0, atol=1e-9)
    second = through_nodes(nodes, probe, tmp_path / "ros2")
    assert np.array_equal(first, second)


@pytest.mark.long
def test_fowt_launch_records_openfasts_sea_and_leaves_its_out(tmp_path, node_domain):
    from fowt_sim.core.openfast import read_out
    from fowt_sim.mcap_io.reader import read_run

    bag = tmp_path / "run.mcap"
    done = subprocess.run(
        [sys.executable, "-m", "fowt_control.cli", "launch", "--plant", "openfast", "--mode", "lockstep",
         "--duration", str(DURATION), "--dt", str(DT), "--controller", "pd", "--seed", str(SEED),
         "--record", str(bag), "--domain-id", str(node_domain[0]), "--quiet"],
        env=node_domain[1], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "disturbance" not in done.stdout.split("started plant")[0]     # OpenFAST has its own sea
    run = read_run(bag)
    reference = without_ros(tmp_path / "direct")
    np.testing.assert_allclose(run.columns["pitch"][:N], reference["pitch"], rtol=0, atol=1e-9)
    for column in ("wave_elevation", "wind_speed"):       # the plant sends OpenFAST's own
        np.testing.assert_allclose(run.columns[column][:N], reference[column], rtol=0, atol=1e-12)
    out = read_out(tmp_path / "run.openfast" / "chirp" / "ITIBarge_dll.out")      # beside the recording
    np.testing.assert_allclose(out["PtfmPitch"][:N], reference["pitch"], rtol=1e-7, atol=1e-9)


def _openfast_child(run_dir) -> int | None:
    """The pid of the OpenFAST child whose deck is in run_dir (it runs in the deck's folder)."""
    from pathlib import Path

    for cmdline in Path("/proc").glob("[0-9]*/cmdline"):
        try:
            argv = cmdline.read_bytes().split(b"\0")
            folder = (cmdline.parent / "cwd").resolve()
        except OSError:
            continue
        if b"fowt_sim.core.openfast.child" in argv and folder.is_relative_to(Path(run_dir).resolve()):
            return int(cmdline.parent.name)
    return None


@pytest.mark.long
def test_openfast_ending_mid_run_fails_the_launch_and_keeps_the_recording(tmp_path, node_domain):
    """As a fatal OpenFAST error that calls EXIT would: the OpenFAST process ends mid-run. The
    plant says why on /diagnostics and in its closing line, fowt launch exits 1, the recording
    closes readable."""
    import os
    import signal
    import time

    from fowt_sim.mcap_io.reader import read_run

    bag, run_dir = tmp_path / "run.mcap", tmp_path / "of"
    launch = support.spawn(
        [sys.executable, "-m", "fowt_control.cli", "launch", "--plant", "openfast", "--mode", "lockstep",
         "--duration", "600", "--dt", str(DT), "--controller", "pd", "--record", str(bag),
         "--openfast-run-dir", str(run_dir), "--domain-id", str(node_domain[0]), "--quiet"],
        env=node_domain[1], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        out = run_dir / "chirp" / "ITIBarge_dll.out"
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and not (out.exists() and out.stat().st_size > 20_000):
            time.sleep(0.2)          # OpenFAST is stepping: its .out grows
        child = _openfast_child(run_dir)
        assert child is not None, "no OpenFAST child found"
        os.kill(child, signal.SIGKILL)
        output, _ = launch.communicate(timeout=120)
    finally:
        if launch.poll() is None:
            launch.kill()
            launch.wait()
    assert launch.returncode == 1, output[-3000:]
    assert "failed: OpenFAST ended while stepping (exit status -9)" in output, output[-3000:]
    assert "FAILED plant: exited with status 1" in output
    run = read_run(bag)                     # closed readable, with what came before
    assert len(run.time) > 10


@pytest.mark.parametrize("mode", ["fast", "realtime"])
def test_fast_and_realtime_modes_step_openfast(nodes, probe, tmp_path, mode):
    """Realtime at the deck's own 0.0125 s step: a loaded machine misses deadlines (counted on
    /diagnostics, never fatal), the run ends after its steps all the same."""
    dt = 0.0125 if mode == "realtime" else DT
    controller = nodes.start("controller", law="pd", period=PERIOD, use_sim_time=mode == "fast")
    plant = nodes.start("plant", backend="openfast", mode=mode, dt=dt, duration=3.0, control_period=PERIOD,
                        openfast_run_dir=str(tmp_path / "of"), wait_for_subscribers=2)
    # (2: the controller and the probe; a fast run of 3 s can end before the probe has found
    # the plant, and with it its last /diagnostics)
    assert plant.wait(timeout=300) == 0, nodes.output(plant)
    assert nodes.stop(controller) == 0, nodes.output(controller)
    steps = int(round(3.0 / dt))
    assert f"done after {steps} steps" in nodes.output(plant)
    assert probe.wait_for(lambda: "openfast_glue_steps" in probe.last_diagnostics(), 10)
    diag = probe.last_diagnostics()
    assert int(diag["step_count"]) == steps and float(diag["openfast_step_p50_ms"]) > 0, diag
    if mode == "realtime":
        assert "overruns" in diag and "latency_p99_ms" in diag


@pytest.mark.long
def test_the_experiment_runs_on_openfast(tmp_path, node_domain):
    """`fowt experiment --plant openfast`, shortened to 240 s and ARX, without the verification
    (tests/ros/test_openfast_verify.py runs it; the 2400 s run with OE is the docs' measured
    one): recorded, identified after OpenFAST's start (train 60-150 s), the
    identified and the bundled file re-simulated against the run, the report says the plant."""
    import json

    out = tmp_path / "exp"
    done = subprocess.run([sys.executable, "-m", "fowt_control.cli", "experiment", "--plant", "openfast",
                           "--duration", "240", "--method", "arx", "--verify-duration", "0",
                           "--out", str(out),
                           "--domain-id", str(node_domain[0]), "--quiet"],
                          env=node_domain[1], capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert "identify Eqs. (26)-(32) by ARX (train 60-150 s, validate 150-240 s)" in done.stdout
    summary = json.loads((out / "identification.json").read_text())
    assert summary["train"] == [60.0, 150.0]
    bundled = json.loads((out / "validation_bundled.json").read_text())
    assert set(bundled["fits"]) >= {"pitch", "roll", "rotor_speed"}
    assert "OpenFAST itself behind the topics" in (out / "report.html").read_text()
    assert next((out / "openfast").rglob("*.out")).stat().st_size > 0
