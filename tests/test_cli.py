"""The fowt command line: what a user types, what comes back, and one clear line on errors."""

import contextlib
import io
import json
import subprocess
import sys
import types

import numpy as np
import pytest

from fowt_control import cli
from fowt_sim.core.io_tables import read_table


def fowt(*args):
    """`fowt ARGS` through its entry point in this process: what the console script does,
    without a Python start-up per case (the script itself: test_colcon_layout; a real
    process's pipes and signals: the last tests here)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli.main(list(args))
    return types.SimpleNamespace(returncode=code, stdout=out.getvalue(), stderr=err.getvalue())


def test_simulate_writes_csv_with_units_and_prints_summary(tmp_path):
    out = tmp_path / "run.csv"
    res = fowt("simulate", "--duration", "120", "--sea-state", "6", "--controller", "pd",
               "--seed", "3", "--out", str(out), "--json")
    assert res.returncode == 0, res.stderr
    summary = json.loads(res.stdout)["summary"]
    for dof in ("surge", "sway", "heave", "roll", "pitch", "yaw", "rotor_speed"):
        assert set(summary[dof]) >= {"mean", "std", "unit"}
    assert summary["pitch"]["unit"] == "deg" and summary["rotor_speed"]["unit"] == "rpm"
    first = out.read_text().splitlines()[:2]
    assert "pitch [deg]" in first[0] and "generator_torque [kN*m]" in first[0]
    assert first[1].split(",") == ["time", "surge", "sway", "heave", "roll", "pitch", "yaw",
                                   "rotor_speed", "wave_elevation", "wave_elevation_rate",
                                   "wind_speed", "blade_pitch", "generator_torque"]
    table = read_table(out)
    assert len(table["time"]) == 12000
    assert abs(table["rotor_speed"].mean() - 12.1) < 0.5          # absolute values
    assert np.std(table["pitch"]) == pytest.approx(summary["pitch"]["std"], rel=1e-6)
    assert table["blade_pitch"].min() >= 0 and table["blade_pitch"].max() <= 16


def test_simulate_npz_and_excitation(tmp_path):
    out = tmp_path / "run.npz"
    res = fowt("simulate", "--duration", "60", "--hs", "2", "--tp", "8", "--excitation", "chirp",
               "--turbulence", "B", "--out", str(out))
    assert res.returncode == 0, res.stderr
    data = np.load(out)
    assert np.std(data["blade_pitch"]) > 0.05 and np.std(data["wind_speed"]) > 0.5


def test_same_seed_same_summary():
    a = fowt("simulate", "--duration", "60", "--seed", "9", "--json")
    b = fowt("simulate", "--duration", "60", "--seed", "9", "--json")
    c = fowt("simulate", "--duration", "60", "--seed", "10", "--json")
    sa, sb, sc = (json.loads(r.stdout)["summary"] for r in (a, b, c))
    assert sa == sb and sa["pitch"]["std"] != sc["pitch"]["std"]


@pytest.mark.parametrize("args, words", [
    (["simulate", "--duration", "-5"], ["--duration: -5", "need a finite number in (0, 1000000] s"]),
    (["simulate", "--dt", "0"], ["dt"]),
    (["simulate", "--dt", "abc"], ["--dt: 'abc', need a finite number"]),
    (["simulate", "--sea-state", "12"], ["sea", "12"]),
    (["simulate", "--controller", "magic"], ["controller", "magic"]),
    (["simulate", "--heading", "1000"], ["heading"]),
    (["simulate", "--wind-steps", "oops"], ["wind-steps", "oops"]),
    (["simulate", "--params", "/nonexistent/p.yaml"], ["cannot read"]),
    (["simulate", "--out", "/tmp/x.txt", "--duration", "1"], ["csv", "npz"]),
    (["frobnicate"], ["unknown command"]),
    (["analyze", "nothing"], ["unknown analysis"]),
])
def test_bad_flags_give_one_clear_line(args, words):
    res = fowt(*args)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert "Traceback" not in res.stderr
    for word in words:
        assert word.lower() in lines[0].lower()


def test_invalid_parameter_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("pitch: {D_phi: 1}\n")
    res = fowt("simulate", "--params", str(bad))
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1
    assert "bad.yaml" in res.stderr


def test_analyze_pitch_loop_json():
    """The command prints the analysis's numbers (the paper's are test_analysis's to judge)."""
    from fowt_control.analysis import pitch_loop_analysis
    from fowt_sim.core.params import load_params

    res = fowt("analyze", "pitch-loop", "--json")
    assert res.returncode == 0, res.stderr
    data = json.loads(res.stdout)
    want = pitch_loop_analysis(load_params()).to_dict()
    for key in ("open_loop", "closed_loop"):
        assert data[key] == pytest.approx(want[key], rel=1e-12)
    assert (data["std_ratio"], data["energy_ratio"]) == pytest.approx((want["std_ratio"],
                                                                      want["energy_ratio"]), rel=1e-12)


INTERRUPTED_WHILE_IMPORTING = """
import os, signal, sys
from fowt_control import cli
signal.signal(signal.SIGINT, signal.default_int_handler)    # Python's own, whatever was inherited
real = cli.importlib.import_module

def import_module(name):        # Ctrl-C while the command's modules are still being imported
    os.kill(os.getpid(), signal.SIGINT)
    return real(name)

cli.importlib.import_module = import_module
sys.exit(cli.main(["launch", "--mode", "lockstep", "--duration", "1"]))
"""


def test_ctrl_c_before_a_command_is_up_is_one_line_and_130():
    proc = subprocess.run([sys.executable, "-c", INTERRUPTED_WHILE_IMPORTING], capture_output=True,
                          text=True, timeout=120)
    assert (proc.returncode, proc.stderr) == (130, "fowt launch: interrupted\n"), proc


def test_a_closed_stdout_ends_quietly_with_the_shells_status():
    """`fowt simulate --json | head -1` whose reader has left: no traceback, and the shell's
    128 + SIGPIPE as the status (a broken pipe is not an error of the user's). The pipe's
    reading end is closed before the command writes, so every write meets a broken pipe."""
    import os

    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        done = subprocess.run([sys.executable, "-m", "fowt_control.cli", "simulate", "--duration", "20",
                               "--json", "--quiet"], stdout=write_end, stderr=subprocess.PIPE, text=True,
                              timeout=120)
    finally:
        os.close(write_end)
    assert done.returncode == 141, done.stderr
    assert done.stderr == ""


def test_stop_signals_takes_both_signals_even_an_ignored_sigint_and_gives_them_back():
    """The one way a long command takes SIGINT and SIGTERM (fowt study, fowt launch): inside
    the block both reach its handler, also a SIGINT set to ignored as under `nohup ... &`;
    after it the caller's handlers are back."""
    import os
    import signal

    from fowt_sim.commandline import stop_signals

    seen = []
    term = signal.getsignal(signal.SIGTERM)           # (the test session's own)
    before = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with stop_signals(lambda signum, frame: seen.append(signum)):
            os.kill(os.getpid(), signal.SIGINT)
            os.kill(os.getpid(), signal.SIGTERM)
        assert seen == [signal.SIGINT, signal.SIGTERM]
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
        assert signal.getsignal(signal.SIGTERM) is term
    finally:
        signal.signal(signal.SIGINT, before)
