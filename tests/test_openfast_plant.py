"""OpenFAST as a plant without ROS (fowt_sim.core.openfast.plant): the library `make openfast`
builds, in a child process. Skipped with the reason where it is not built; CI builds it."""

from __future__ import annotations

import math
import os
import signal
from pathlib import Path

import numpy as np
import pytest
import support

from fowt_sim.core.openfast import OpenFastError, read_out
from fowt_sim.core.openfast.deck import DEFAULT_DECK, DeckError, Sea, Wind, series_grid
from fowt_sim.core.openfast.library import LibraryMissing, find_library
from fowt_sim.core.openfast.options import OpenFastConfig
from fowt_sim.core.openfast.plant import OpenFastPlant
from fowt_sim.core.params import load_params
from fowt_sim.core.schema import STATE_NAMES

PARAMS = load_params(None)
GRID = series_grid(30.0, 0.125)
STILL = Sea("series", heading=30.0, time=GRID, elevation=np.zeros(len(GRID)))
STEADY = Wind("steady", speed=14.0)


@pytest.fixture(scope="module", autouse=True)
def library():
    return support.openfast_library()


def _plant(tmp_path, duration, dt=0.05, sea=STILL, **kwargs):
    config = OpenFastConfig(str(DEFAULT_DECK), str(tmp_path), None, sea, STEADY, **kwargs)
    return OpenFastPlant(PARAMS, config, dt, duration)


def _run(plant, n, pitch=lambda t: 8.0, torque=lambda t: 43.09355):
    rows = []
    for _ in range(n):
        rows.append(plant.outputs())
        plant.step(0.0, 0.0, 0.0, pitch(plant.time), torque(plant.time))
    rows.append(plant.outputs())
    return np.array(rows)


def test_a_pitch_step_slows_the_rotor_and_openfast_applies_it(tmp_path):
    """Physics: 2 deg more blade pitch at rated wind takes aerodynamic torque away, so the rotor
    decelerates; OpenFAST's BldPitch1 is the commanded pitch (external control, PCMode 4)."""
    rotor = STATE_NAMES.index("rotor")
    with _plant(tmp_path / "step", 10.0) as plant:
        y = _run(plant, 200, pitch=lambda t: 8.0 if t < 3.0 else 10.0)
        assert plant.channel("BldPitch1") == pytest.approx(10.0, abs=1e-9)
        assert plant.openfast_time == pytest.approx(10.0)
    with _plant(tmp_path / "hold", 10.0) as plant:
        held = _run(plant, 200)
    assert np.array_equal(y[:61], held[:61])            # the same until the step acts
    # ~15 % of the rated aerodynamic torque taken away: about 0.14 rpm/s over the 7 s after
    assert held[-1, rotor] - y[-1, rotor] > 0.5


def test_a_relative_run_folder_is_the_callers(tmp_path, monkeypatch):
    """`fowt verify --out out/verify`'s step test gave OpenFAST a relative folder, which its
    process (in the deck's folder) could not find: the plant resolves it against the caller's."""
    monkeypatch.chdir(tmp_path)
    with _plant(Path("out") / "step", 1.0) as plant:
        _run(plant, 20)
        assert plant.out_path.is_relative_to((tmp_path / "out" / "step").resolve())
    assert (tmp_path / "out" / "step" / "openfast.log").is_file()


def test_two_runs_give_the_same_bits_and_its_own_out_file(tmp_path):
    def chirp(t):
        return 8.0 + math.sin(0.5 * t)
    runs = []
    for name in ("a", "b"):
        with _plant(tmp_path / name, 5.0) as plant:
            runs.append(_run(plant, 100, pitch=chirp))
            out_path = plant.out_path
    assert np.array_equal(runs[0], runs[1])
    out = read_out(out_path)          # OpenFAST's own output, written at the plant's step
    assert len(out.time) == 101 and out.time[-1] == pytest.approx(5.0)
    for name, channel in (("pitch", "PtfmPitch"), ("rotor", "RotSpeed"), ("surge", "PtfmSurge")):
        column = runs[0][:, STATE_NAMES.index(name)]
        # ES15.7E2: 8 significant digits
        assert np.allclose(out[channel], column, rtol=1e-7, atol=1e-9 * np.max(np.abs(column)))


def test_the_projects_sea_is_the_sea_openfast_feels(tmp_path):
    """An SSN 6 sea of the project as SeaState's elevation series (WaveMod 5): OpenFAST's
    Wave1Elev at the platform is the scenario's elevation within SeaState's linear
    interpolation of its 0.125 s grid (under a millimetre), its mean included."""
    from fowt_sim.core.openfast.options import sea_and_wind
    from fowt_sim.core.scenario import Scenario, ScenarioConfig

    scenario = Scenario(ScenarioConfig(seed=3, duration=15.0), PARAMS)
    sea, wind = sea_and_wind(scenario, 15.0)
    assert (sea.kind, wind.kind, wind.speed) == ("series", "steady", 14.0)
    config = OpenFastConfig(str(DEFAULT_DECK), str(tmp_path), None, sea, wind)
    with OpenFastPlant(PARAMS, config, 0.05, 15.0) as plant:
        seen = []
        for _ in range(300):
            seen.append(plant.disturbance())
            plant.step(0, 0, 0, 8.0, 43.09355)
    seen = np.array(seen)
    expected = np.array([scenario.wave(k * 0.05)[0] for k in range(300)])
    assert np.std(expected[100:]) > 0.5                   # a developed sea after the ramp
    assert np.max(np.abs(seen[:, 0] - expected)) < 1e-3
    assert np.all(seen[:, 2] == 30.0) and np.all(seen[:, 3] == 14.0)


def test_openfast_ending_is_one_line_and_the_parent_goes_on(tmp_path):
    with _plant(tmp_path / "tmax", 0.1) as plant:      # OpenFAST's TMax is 0.15 s
        for _ in range(3):
            plant.step(0, 0, 0, 8.0, 43.09355)
        with pytest.raises(OpenFastError, match="OpenFAST: FAST_Update: no step past"):
            plant.step(0, 0, 0, 8.0, 43.09355)
    with _plant(tmp_path / "killed", 5.0) as plant:    # as a Fortran EXIT would end it
        os.kill(plant.process.proc.pid, signal.SIGKILL)
        with pytest.raises(OpenFastError, match=r"OpenFAST ended while stepping \(exit status -9\)"):
            plant.step(0, 0, 0, 8.0, 43.09355)


def test_a_deck_openfast_refuses_is_openfasts_own_message(tmp_path):
    import shutil
    deck = tmp_path / "deck"
    shutil.copytree(DEFAULT_DECK, deck, symlinks=True)
    elasto = deck / "chirp" / "ITIBarge_ElastoDyn.dat"
    elasto.write_text(elasto.read_text().replace("NRELOffshrBsline5MW_ITIBarge4_ElastoDyn_Tower.dat",
                                                 "gone.dat"))
    with pytest.raises(OpenFastError) as refused:
        OpenFastPlant(PARAMS, OpenFastConfig(str(deck), str(tmp_path / "run"), None, STILL, STEADY),
                      0.05, 5.0)
    message = str(refused.value)
    assert "\n" not in message and "gone.dat" in message and message.startswith("OpenFAST: FAST_Sizes")
    with pytest.raises(DeckError, match="dt: 0.01 s is not a multiple of the deck's DT"):
        _plant(tmp_path / "dt", 5.0, dt=0.01)


def test_no_library_names_make_openfast(tmp_path):
    with pytest.raises(LibraryMissing,
                       match=r"no OpenFAST library at .*nowhere\.so: build it once with `make openfast`"):
        find_library(str(tmp_path / "nowhere.so"))


def test_the_commands_refuse_in_one_line(tmp_path, capsys, monkeypatch):
    """No library, a deck OpenFAST refuses, a step off the deck's grid: one line, exit 2."""
    import shutil

    from fowt_control.bringup.launcher import launch_main
    from fowt_control.commands.simulate import main as simulate_main

    deck = tmp_path / "deck"
    shutil.copytree(DEFAULT_DECK, deck, symlinks=True)
    servo = deck / "chirp" / "ITIBarge_ServoDyn.dat"
    servo.write_text(servo.read_text().replace("   94.4   GenEff", "  194.4   GenEff"))
    cases = [(["--deck", str(deck)], "OpenFAST: FAST_Sizes"),
             (["--dt", "0.02"], "--dt: 0.02 s is not a multiple of the deck's DT 0.0125 s")]
    for args, expected in cases:
        code = simulate_main(["--plant", "openfast", "--duration", "1", "--openfast-run-dir",
                              str(tmp_path / "run"), *args])
        err = capsys.readouterr().err
        assert code == 2 and expected in err and len(err.strip().splitlines()) == 1, err
    monkeypatch.setenv("FOWT_OPENFAST_LIB", str(tmp_path / "none.so"))
    for main in (simulate_main, launch_main):
        code = main(["--plant", "openfast", "--duration", "1", *(["--mode", "lockstep"] if main is launch_main
                                                                  else [])])
        err = capsys.readouterr().err
        assert code == 2 and "build it once with `make openfast`" in err, err
        assert len(err.strip().splitlines()) == 1, err


@support.needs_rosco_wheel
def test_fowt_simulate_steps_openfast_without_ros(tmp_path, capsys):
    """`fowt simulate --plant openfast`: the deck's step by default, ROSCO stepping OpenFAST, the
    run's OpenFAST files in the folder asked for."""
    import json

    from fowt_control.commands.simulate import main as simulate_main

    code = simulate_main(["--plant", "openfast", "--duration", "2", "--controller", "rosco", "--json",
                          "--openfast-run-dir", str(tmp_path / "of"), "--quiet"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and (out["plant"], out["dt_s"], out["controller"]) == ("openfast", 0.0125, "rosco")
    assert out["summary"]["rotor_speed"]["mean"] == pytest.approx(12.1, abs=0.5)
    assert read_out(tmp_path / "of" / "chirp" / "ITIBarge_dll.out").time[-1] == pytest.approx(2.0)
