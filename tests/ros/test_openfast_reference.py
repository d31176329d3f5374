"""OpenFAST behind ROS against OpenFAST's own result: the reference run (ITIBarge_chirp.out,
OpenFAST v5.0.0 with a Bladed-style DLL giving its chirps every 0.0125 s glue step) driven
instead through ROS in lockstep by the controller node's `excitation:=reference` chirps at the
0.05 s control period, on the deck's own sea and wind. Needs the library `make openfast`
builds and the reference run (../shared/reference).

What may differ, and by how much (the expectations):
- the wave elevation and the wind: nothing (the deck's sea and wind), to the file's 8 digits;
- the blade pitch: the command is held over the 0.05 s control period where the DLL set it
  every glue step. OpenFAST extrapolates its modules' inputs (InterpOrder 2), so a command that
  changes every glue step shows at an output time as the command of that time, a held one as
  the one held since the last tick: at most the chirp's largest rate times 0.05 s;
- the generator torque: likewise, with the torque chirp's rate; and at t = 0, where OpenFAST's
  C interface starts from zero torque (FAST_Start takes no inputs; ServoDyn's external torque
  is 0 until the first FAST_Update), a start-up transient the DLL run does not have;
- the platform and the rotor: what those two make of them, after the start-up transient
  (`SETTLED`): a small fraction of each channel's own motion."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import support

DURATION, DT, SETTLED = 70.0, 0.05, 30.0
HOLD_LAG = DT               # s: the command OpenFAST shows is this much older than the DLL's
pytestmark = [support.needs_reference, pytest.mark.long]


@pytest.fixture(scope="module", autouse=True)
def library():
    return support.openfast_library()


def test_a_lockstep_run_through_ros_reproduces_the_reference_run(tmp_path, node_domain):
    from fowt_sim.core.openfast import read_out

    run_dir = tmp_path / "of"
    done = subprocess.run(
        [sys.executable, "-m", "fowt_control.cli", "launch", "--plant", "openfast", "--mode", "lockstep",
         "--duration", str(DURATION), "--dt", str(DT), "--control-period", str(DT),
         "--openfast-sea", "deck", "--openfast-wind", "deck", "--controller", "chirp",
         "--excitation", "reference", "--openfast-run-dir", str(run_dir),
         "--domain-id", str(node_domain[0]), "--quiet"],
        env=node_domain[1], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    ours = read_out(run_dir / "chirp" / "ITIBarge_dll.out")
    ref = read_out(support.REFERENCE_OUT)
    n = len(ours.time)
    assert n == round(DURATION / DT) + 1 and np.allclose(ref.time[:n], ours.time, atol=1e-9)
    diff = {c: np.abs(ours[c] - ref[c][:n]) for c in ref.channels if c != "Time"}
    digits = {c: 1e-7 * np.abs(ref[c][:n]) + 1e-9 for c in diff}        # ES15.7E2
    for channel in ("Wave1Elev", "Wind1VelX"):
        assert np.all(diff[channel] <= digits[channel]), channel
    settled = ours.time >= SETTLED
    for channel in ("BldPitch1", "GenTq"):
        rate = np.max(np.abs(np.diff(ref[channel][:n]))) / DT       # the chirp's largest rate
        assert np.all(diff[channel][1:] <= rate * HOLD_LAG * 1.1 + digits[channel][1:]), channel
        assert np.max(diff[channel][1:]) > 0.1 * rate * HOLD_LAG    # the hold shows: not a copy
    for channel in ("PtfmSurge", "PtfmSway", "PtfmHeave", "PtfmRoll", "PtfmPitch", "PtfmYaw", "RotSpeed"):
        motion = np.ptp(ref[channel][:n][settled])
        assert np.max(diff[channel][settled]) < 0.01 * motion, (channel, diff[channel][settled].max(), motion)
