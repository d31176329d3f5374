"""ROSCO checked against OpenFAST's own coupling: OpenFAST with ROSCO's libdiscon.so loaded by
ServoDyn itself (PCMode/VSContrl 5, the reference way to run ROSCO) against the OpenFAST plant
driven through ROS in lockstep by the controller node's law rosco, with the same sea, wind and
seed. The expectation: the run through ROS at the 0.05 s control period differs from ServoDyn's
at DLL_DT 0.05 s by no more than ServoDyn's own run differs between DLL_DT 0.0125 s and 0.05 s,
channel by channel: what the control period explains. Needs the library `make openfast` builds
and the rosco wheel."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import support

DURATION, SEED, FROM = 60.0, 7, 20.0
CHANNELS = ("RotSpeed", "BldPitch1", "GenTq", "GenPwr")
pytestmark = [support.needs_rosco_wheel, pytest.mark.long]


@pytest.fixture(scope="module", autouse=True)
def library():
    return support.openfast_library()


def servodyn_runs_rosco(run_dir, dll_dt: float):
    """OpenFAST alone, ServoDyn calling ROSCO every dll_dt s: its .out."""
    from fowt_control.discon import DEFAULT_INFILE, default_library
    from fowt_sim.core.openfast import read_out
    from fowt_sim.core.openfast.deck import DEFAULT_DECK, Control
    from fowt_sim.core.openfast.options import OpenFastConfig, sea_and_wind
    from fowt_sim.core.openfast.plant import OpenFastPlant
    from fowt_sim.core.params import load_params
    from fowt_sim.core.scenario import Scenario, ScenarioConfig

    params = load_params(None)
    sea, wind = sea_and_wind(Scenario(ScenarioConfig(seed=SEED, turbulence="B", duration=DURATION), params),
                             DURATION)
    control = Control("discon", str(default_library()), str(DEFAULT_INFILE), dll_dt)
    with OpenFastPlant(params, OpenFastConfig(str(DEFAULT_DECK), str(run_dir), None, sea, wind, control),
                       0.05, DURATION) as plant:
        for _ in range(int(round(DURATION / 0.05))):
            plant.step(0, 0, 0, 8.0, 43.09)        # (ServoDyn's DLL commands; these are not used)
    return read_out(plant.out_path)                # complete once OpenFAST has ended


def test_rosco_through_ros_is_rosco_in_servodyn_to_the_control_period(tmp_path, node_domain):
    from fowt_sim.core.openfast import read_out

    done = subprocess.run(
        [sys.executable, "-m", "fowt_control.cli", "launch", "--plant", "openfast", "--mode", "lockstep",
         "--duration", str(DURATION), "--dt", "0.05", "--control-period", "0.05", "--controller", "rosco",
         "--turbulence", "B", "--seed", str(SEED), "--openfast-run-dir", str(tmp_path / "ros"),
         "--domain-id", str(node_domain[0]), "--quiet"],
        env=node_domain[1], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    ros = read_out(tmp_path / "ros" / "chirp" / "ITIBarge_dll.out")
    fine, coarse = (servodyn_runs_rosco(tmp_path / f"dll{dt}", dt) for dt in (0.0125, 0.05))
    keep = ros.time >= FROM
    assert np.ptp(ros["BldPitch1"][keep]) > 2.0             # ROSCO pitches: a real comparison

    def rms(a, b, channel):
        return float(np.sqrt(np.mean((a[channel][keep] - b[channel][keep]) ** 2)))
    for channel in CHANNELS:
        assert rms(ros, coarse, channel) <= rms(fine, coarse, channel), channel
