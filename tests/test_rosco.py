"""ROSCO (a Bladed-style DISCON library) in the loop: regulation, independent instances, refusals.

The rosco wheel exists for Linux x86_64 and Python >= 3.11 (the Makefile installs it there);
elsewhere these tests skip and the law refuses in one line (test_refusal_where_no_wheel)."""

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest
from support import needs_rosco_wheel

from fowt_control.commands.simulate import main as simulate_main
from fowt_control.discon import DEFAULT_INFILE, DisconError
from fowt_control.laws import hub_wind, make_law
from fowt_sim.core.params import load_params
from fowt_sim.core.plant import Plant
from fowt_sim.core.scenario import Scenario, ScenarioConfig
from fowt_sim.core.schema import STATE_NAMES
from fowt_sim.core.simulate import simulate

DT = 0.05


@pytest.fixture(scope="module")
def params():
    return load_params()


def turbulent_inputs(params, duration, seed=1):
    """SSN 6 at 30 deg and IEC class-B turbulence around 14 m/s (the issue's case)."""
    config = ScenarioConfig(sea_state=6, turbulence="B", wind=14.0, seed=seed, duration=duration)
    return Scenario(config, params).inputs(int(round(duration / DT)), DT)


def run(params, inputs, name, **discon):
    law = make_law(name, params, None, DT, (discon.get("library"), discon.get("infile")),
                          hub_wind(inputs.wind_speed, DT))
    try:
        return simulate(params, inputs, controller=law)
    finally:
        getattr(law, "close", lambda: None)()


def cli(capsys, *args):
    """`fowt simulate --controller rosco ...` in this process: (exit code, stdout, stderr)."""
    code = simulate_main(["--duration", "5", "--controller", "rosco", *args])
    out, err = capsys.readouterr()
    return code, out, err


@needs_rosco_wheel
def test_rosco_regulates_rotor_speed_where_fixed_actuators_do_not(params):
    # With pitch and torque fixed the rotor speed follows the wind through the rotor's own
    # time constant (I / |dQ/dOmega| = 4.4e7 / 4.6e6 = 10 s), i.e. all of the turbulence below
    # ~0.016 Hz, where the class-B spectrum holds most of its energy. A pitch PI loop rejects
    # what lies below its bandwidth (ROSCO's NREL-5MW tuning: about 0.2 rad/s), most of it;
    # the limits (0..16 deg, 8 deg/s, +/- 15 kN*m) and dips below rated leave part of it.
    inputs = turbulent_inputs(params, 600.0)
    open_loop, rosco = run(params, inputs, "off"), run(params, inputs, "rosco")
    assert np.std(rosco["rotor_speed"]) < 0.6 * np.std(open_loop["rotor_speed"])
    assert np.max(rosco["rotor_speed"]) < np.max(open_loop["rotor_speed"]) - 2.0     # rpm
    assert np.ptp(rosco["blade_pitch"]) > 4.0                                          # it acts


@needs_rosco_wheel
def test_the_pitch_pd_on_rosco_damps_platform_pitch(params):
    # ROSCO without floating feedback (Fl_Mode 0) reads only rotor speed: Eq. (36) added on
    # its collective pitch is what damps the platform.
    inputs = turbulent_inputs(params, 600.0)
    rosco, both = run(params, inputs, "rosco"), run(params, inputs, "rosco+pd")
    assert np.std(both["pitch"]) < 0.95 * np.std(rosco["pitch"])


@needs_rosco_wheel
def test_batch_run_equals_the_plant_step_by_step(params):
    inputs = turbulent_inputs(params, 60.0)
    batch = run(params, inputs, "rosco")
    law = make_law("rosco", params, None, DT, wind=hub_wind(inputs.wind_speed, DT))
    plant, rows = Plant(params, DT), [STATE_NAMES.index(n) for n in law.measured]
    law.reset()
    rotor = []
    for k in range(inputs.n_steps):
        y = plant.outputs()
        rotor.append(y[STATE_NAMES.index("rotor")])
        cmd = law.update(k * DT, [float(y[i]) for i in rows])
        plant.step(inputs.wave_elevation[k], inputs.wave_heading, inputs.wind_speed[k], *cmd)
    law.close()
    assert np.max(abs(batch["rotor_speed"] - rotor)) < 1e-9


@needs_rosco_wheel
def test_two_instances_in_one_process_are_independent(params):
    # Interleaved calls on different signals give what each gives alone: every instance runs
    # its own copy of the library (one controller state per loaded file).
    def signals(scale):
        k = np.arange(400)
        return [(0.3 * scale * np.sin(0.05 * k[i]), scale * np.cos(0.03 * k[i]),
                 12.1 + 1.5 * scale * np.sin(0.02 * k[i])) for i in range(len(k))]

    a_in, b_in = signals(1.0), signals(-0.7)
    alone = make_law("rosco", params, None, DT)
    a_alone = [alone.update(k * DT, y) for k, y in enumerate(a_in)]
    alone.close()
    a, b = make_law("rosco", params, None, DT), make_law("rosco", params, None, DT)
    a_mixed, b_mixed = [], []
    for k, (ya, yb) in enumerate(zip(a_in, b_in)):
        a_mixed.append(a.update(k * DT, ya))
        b_mixed.append(b.update(k * DT, yb))
    a.close(), b.close()
    assert a_mixed == a_alone
    assert b_mixed != a_mixed
    assert len({round(beta, 6) for beta, _ in a_alone}) > 50      # the signals moved it


@needs_rosco_wheel
def test_reset_starts_the_controller_again(params):
    law = make_law("rosco", params, None, DT)
    first = [law.update(k * DT, (0.0, 1.0, 12.1 + 0.01 * k)) for k in range(100)]
    law.reset()
    again = [law.update(k * DT, (0.0, 1.0, 12.1 + 0.01 * k)) for k in range(100)]
    law.close()
    assert first == again


@needs_rosco_wheel
def test_a_missing_measurement_is_refused_before_the_library_sees_it(params):
    law = make_law("rosco", params, None, DT)
    with pytest.raises(DisconError, match="rotor speed"):
        law.update(0.0, (0.0, 0.0, float("nan")))
    assert np.isfinite(law.update(0.0, (0.0, 0.0, 12.1))).all()
    law.close()


@needs_rosco_wheel
def test_bad_library_and_input_are_refused_in_one_line(tmp_path, capsys):
    not_a_library = tmp_path / "libnot.so"
    not_a_library.write_text("hello")
    bad_infile = tmp_path / "DISCON.IN"
    text = DEFAULT_INFILE.read_text()
    assert "\n0                   ! Fl_Mode" in text
    bad_infile.write_text(text.replace("\n0                   ! Fl_Mode", "\n7                   ! Fl_Mode"))
    shutil.copy(DEFAULT_INFILE.parent / "Cp_Ct_Cq.NREL5MW.txt", tmp_path)
    cases = [(["--discon-library", str(not_a_library)], "cannot load it"),
             (["--discon-library", shutil.which("true") or "/bin/true"], "cannot load it"),
             (["--discon-library", str(tmp_path / "absent.so")], "no such file"),
             (["--discon-infile", str(bad_infile)], "the controller refused it (ROSCO:"),
             (["--discon-infile", str(tmp_path / "absent.IN")], "no such file"),
             (["--control-period", "0.05", "--dt", "0.03"], "not a multiple of --dt")]
    for args, expected in cases:
        code, out, err = cli(capsys, *args)
        assert code == 2, (args, err)
        assert expected in err and len(err.strip().splitlines()) == 1 and out == "", err


@needs_rosco_wheel
def test_a_library_named_relative_to_the_working_directory_is_that_file(tmp_path, monkeypatch, capsys):
    """`--discon-library libdiscon.so` in the folder that holds it loads that file: dlopen searches
    the library path for a name without a slash, so a relative name must not reach it bare."""
    from fowt_control.discon import default_library
    shutil.copy(default_library(), tmp_path / "libmine.so")
    (tmp_path / "libempty.so").write_text("")
    monkeypatch.chdir(tmp_path)
    code, out, err = cli(capsys, "--discon-library", "libmine.so", "--json")
    assert code == 0 and err == "", err
    code, out, err = cli(capsys, "--discon-library", "libempty.so")
    assert code == 2 and "libempty.so: file too short" in err, err


@needs_rosco_wheel
@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler to build a fake library")
def test_a_non_finite_command_is_refused(tmp_path, capsys):
    source = tmp_path / "nan.c"
    source.write_text("#include <math.h>\nvoid DISCON(float *s, int *fail, const char *i, const char *o,"
                      " char *m) { s[44] = NAN; s[46] = 43000.0f; *fail = 0; }\n")
    library = tmp_path / "libnan.so"
    subprocess.run(["cc", "-shared", "-fPIC", "-o", str(library), str(source)], check=True)
    code, out, err = cli(capsys, "--discon-library", str(library))
    assert code == 2
    assert "non-finite command (blade pitch nan" in err and len(err.strip().splitlines()) == 1, err


def test_refusal_where_no_wheel(monkeypatch):
    monkeypatch.setattr(sys, "platform", "darwin")
    from fowt_control.discon import default_library
    with pytest.raises(DisconError, match="Linux x86_64 and Python >= 3.11 only"):
        default_library()


@needs_rosco_wheel
def test_analyze_controllers_table(capsys):
    import json

    from fowt_control.commands.analyze import main as analyze_main

    code = analyze_main(["controllers", "--duration", "300", "--seeds", "1,2", "--t-from", "50", "--json"])
    table = json.loads(capsys.readouterr().out)["controllers"]
    assert code == 0 and list(table) == ["off", "pd", "rosco", "rosco+pd"]
    assert table["off"]["blade_pitch_travel"]["mean"] == 0.0
    assert table["pd"]["pitch_std"]["mean"] < 0.7 * table["off"]["pitch_std"]["mean"]
    assert table["rosco"]["rotor_speed_std"]["mean"] < 0.7 * table["off"]["rotor_speed_std"]["mean"]
    assert all(len(table[n]["power_mean"]["runs"]) == 2 for n in table)


@needs_rosco_wheel
@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler to build a fake library")
def test_a_librarys_console_output_is_said_once_per_kind(tmp_path, capsys):
    """A library that writes the same warning (with a changing number) at every call: the
    terminal gets it once and how often it came, stdout stays the command's own."""
    source = tmp_path / "chatty.c"
    source.write_text(
        "#include <stdio.h>\n#include <string.h>\n#include <unistd.h>\n"
        "void DISCON(float *s, int *fail, const char *i, const char *o, char *m) {\n"
        "  char line[80]; int n = snprintf(line, sizeof line, \"WSE: estimate %.3f m/s is off\\n\", s[1]);\n"
        "  write(1, line, n); s[44] = 0.13962634f; s[46] = 43090.0f; *fail = 0; }\n")
    library = tmp_path / "libchatty.so"
    subprocess.run(["cc", "-shared", "-fPIC", "-o", str(library), str(source)], check=True)
    code, out, err = cli(capsys, "--discon-library", str(library), "--duration", "10",
                         "--control-period", "0.05", "--json")
    assert code == 0 and json.loads(out)["controller"] == "rosco"
    said = [line for line in err.splitlines() if line.startswith("libchatty.so:")]
    # 200 calls, one a tick (the initialising call before the first is dropped)
    assert said == ["libchatty.so: WSE: estimate 0.000 m/s is off",
                    "libchatty.so: said 200 times in this run: 'WSE: estimate 0.000 m/s is off'"], err
    # a second run in the same process: the kind was told already, only its count
    code, out, err = cli(capsys, "--discon-library", str(library), "--duration", "1",
                         "--control-period", "0.05")
    said = [line for line in err.splitlines() if line.startswith("libchatty.so:")]
    assert said == ["libchatty.so: said 20 times in this run: 'WSE: estimate 0.000 m/s is off'"], err
