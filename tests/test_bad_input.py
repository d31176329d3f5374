"""Bad input through the command line: every refusal is exit 2 and one line on stderr naming
the file, the column and the row (issue 11, items 6 and 7, and its "smaller" list)."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import numpy as np
import pytest
from support import REFERENCE_DIR, needs_reference

from fowt_control.cli import main
from fowt_sim.core.io_tables import write_table
from fowt_sim.core.params import load_params
from fowt_sim.core.scenario import Scenario, ScenarioConfig
from fowt_sim.core.schema import COLUMN_UNITS
from fowt_sim.core.simulate import simulate

TUTORIAL = (Path(__file__).resolve().parents[1] / "docs" / "tutorials" / "identify-openfast.md").read_text()
DT, N = 0.05, 6000            # 300 s: enough for ARX at 0.1 s on one equation


@pytest.fixture(scope="module")
def columns():
    params = load_params()
    res = simulate(params, Scenario(ScenarioConfig(excitation="chirp", seed=3), params).inputs(N, DT),
                   apply_limits=False)
    return res.columns()


def write(path, columns, **changes):
    """A copy of the run's table with some cells or columns changed (None drops a column)."""
    cols = {k: np.array(v, dtype=float) for k, v in columns.items()}
    for name, change in changes.items():
        if change is None:
            del cols[name]
        else:
            change(cols[name])
    write_table(path, cols, COLUMN_UNITS)
    return str(path)


def refused(capsys, argv, *words):
    """Run `fowt ARGV`: exit 2 and one stderr line holding every word (regex) in order."""
    capsys.readouterr()
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert re.search(".*".join(words), err[0]), err[0]
    assert "Traceback" not in err[0]
    return err[0]


def _set(i, value):
    def change(a):
        a[i] = value
    return change


# The CSV's line of data row i (0-based): the units comment and the header come first.
def line(i):
    return rf"line {i + 3}\b"


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_identify_refuses_broken_tables(columns, tmp_path, capsys, suffix):
    rows = (lambda i: line(i)) if suffix == ".csv" else (lambda i: rf"data row {i + 1}\b")
    out = ["--out", str(tmp_path / "id.yaml")]
    path = write(tmp_path / f"nan_time{suffix}", columns, time=_set(10, np.nan))
    refused(capsys, ["identify", path, *out], re.escape(path), "column 'time'", rows(10), "nan",
            "not finite")
    path = write(tmp_path / f"back{suffix}", columns, time=_set(20, 0.0))
    refused(capsys, ["identify", path, *out], re.escape(path), "column 'time'", rows(20),
            "strictly increasing")
    path = write(tmp_path / f"inf{suffix}", columns, surge=_set(7, np.inf))
    refused(capsys, ["identify", path, *out], re.escape(path), "column 'surge'", rows(7), "inf",
            "allowed: finite")
    path = write(tmp_path / f"nopitch{suffix}", columns, pitch=None)
    refused(capsys, ["identify", path, *out], re.escape(path), "no column 'pitch'", r"has: time")


def test_csv_text_errors_name_the_line(columns, tmp_path, capsys):
    good = write(tmp_path / "good.csv", columns)
    lines = open(good).read().splitlines()
    out = ["--out", str(tmp_path / "id.yaml")]
    bad = tmp_path / "word.csv"
    bad.write_text("\n".join(lines[:5] + [lines[5].replace(lines[5].split(",")[3], "fast", 1)]
                             + lines[6:]) + "\n")
    refused(capsys, ["identify", str(bad), *out], re.escape(str(bad)), "line 6", "'fast' is not a number")
    short = tmp_path / "short.csv"
    short.write_text("\n".join(lines[:4] + ["1.0,2.0"] + lines[5:]) + "\n")
    refused(capsys, ["identify", str(short), *out], "short.csv: line 5: 2 values for the")
    empty = tmp_path / "empty.csv"
    empty.write_text("# nothing\n")
    refused(capsys, ["identify", str(empty), *out], "empty.csv: empty file")
    header = tmp_path / "header.csv"
    header.write_text(lines[1] + "\n")
    refused(capsys, ["validate", str(header), "--params", "nrel5mw_itibarge.yaml"],
            "header.csv: no data rows")


def test_npz_shape_and_garbage(columns, tmp_path, capsys):
    cols = dict(columns, wave_elevation=np.zeros((len(columns["time"]), 2)))
    path = tmp_path / "shape.npz"
    np.savez(path, **cols)
    refused(capsys, ["validate", str(path), "--params", "nrel5mw_itibarge.yaml"],
            "shape.npz: column 'wave_elevation' has shape", r"expected \(6000,\)")
    garbage = tmp_path / "garbage.npz"
    garbage.write_bytes(b"\x00garbage" * 10)
    refused(capsys, ["validate", str(garbage), "--params", "nrel5mw_itibarge.yaml"],
            "garbage.npz: not an NPZ file")


def test_openfast_out_non_finite_names_channel_and_line(tmp_path, capsys):
    names = ["Time", "PtfmPitch"]
    body = [f"{0.05 * k:g} {0.1 * k:g}" for k in range(30)]
    body[12] = "0.6 NaN"
    path = tmp_path / "nan.out"
    path.write_text("OpenFAST\nfree text\n" + " ".join(names) + "\n(s) (deg)\n" + "\n".join(body) + "\n")
    refused(capsys, ["validate", str(path), "--params", "nrel5mw_itibarge.yaml"],
            "nan.out: column 'PtfmPitch', line 17: nan is not finite")


def test_compare_refuses_time_backwards_and_nan(columns, tmp_path, capsys):
    good = write(tmp_path / "open.csv", columns)
    back = write(tmp_path / "back.npz", columns, time=_set(100, 1.0))
    refused(capsys, ["analyze", "compare", good, back], "back.npz: column 'time', data row 101: 1 follows",
            "strictly increasing")
    nan = write(tmp_path / "nan.csv", columns, blade_pitch=_set(4, np.nan))
    refused(capsys, ["analyze", "compare", nan, good], "nan.csv: column 'blade_pitch'", line(4),
            "not finite")
    assert main(["analyze", "compare", good, good]) == 0


def test_simulate_refuses_a_broken_wind_file(tmp_path, capsys):
    wind = tmp_path / "wind.csv"
    wind.write_text("time,wind_speed\n0,14\nnan,14\n2,14\n")
    refused(capsys, ["simulate", "--duration", "1", "--wind-file", str(wind)],
            "wind.csv: column 'time', line 3: nan is not finite")
    wave = tmp_path / "wave.csv"
    wave.write_text("time,wave_elevation,wave_elevation_rate\n0,0,0\n1,0,nan\n")
    refused(capsys, ["simulate", "--duration", "1", "--wave-file", str(wave)],
            "wave.csv: column 'wave_elevation_rate', line 3")
    # fowt launch refuses it before it starts a node
    refused(capsys, ["launch", "--mode", "fast", "--duration", "1", "--wind-file", str(wind)],
            "wind.csv: column 'time', line 3: nan is not finite")


@pytest.mark.parametrize("argv", [
    ["validate", "RUN", "--params", "nrel5mw_itibarge.yaml", "--heading", "nan"],
    ["identify", "RUN", "--out", "x.yaml", "--heading", "inf"],
    ["analyze", "frequency", "--heading", "nan"],
    ["analyze", "pitch-loop", "--heading=-inf"],
    ["simulate", "--duration", "1", "--heading", "nan"],
    ["launch", "--mode", "fast", "--duration", "1", "--heading", "nan"],
])
def test_non_finite_heading_is_refused(columns, tmp_path, capsys, argv):
    run = write(tmp_path / "run.csv", columns)
    refused(capsys, [run if a == "RUN" else a for a in argv], "heading: ", "(nan|inf)",
            r"need a finite number in \[-360, 360\] deg")


def test_recorded_nan_heading_is_refused(columns, tmp_path, capsys):
    run = write(tmp_path / "run.csv", dict(columns, wave_heading=np.full(N, np.nan)))
    refused(capsys, ["validate", run, "--params", "nrel5mw_itibarge.yaml"],
            r"wave heading \(--heading or the run's wave_heading\): nan, need a finite number in")


def test_identification_that_identifies_nothing_is_an_error(columns, tmp_path, capsys):
    run = write(tmp_path / "run.csv", columns)
    args = ["identify", run, "--train", "0:150", "--validate", "150:300", "--dofs", "pitch",
            "--out", str(tmp_path / "id.yaml")]
    refused(capsys, [*args, "--dt-id", "1000"], "pitch: could not identify its equation",
            "only 0 samples at Ts 1000 s", "--allow-prior pitch")
    assert main([*args, "--dt-id", "1000", "--allow-prior", "pitch"]) == 0
    err = capsys.readouterr().err
    assert "pitch: not identified, the prior's equation is written (--allow-prior)" in err
    assert load_params(tmp_path / "id.yaml").coefficients["pitch"] == \
        load_params().coefficients["pitch"]
    assert main(args) == 0          # the same run identifies at the default --dt-id


def test_unknown_names_are_refused(columns, tmp_path, capsys):
    run = write(tmp_path / "run.csv", columns)
    out = ["--out", str(tmp_path / "id.yaml"), "--dofs", "pitch,roll"]
    refused(capsys, ["identify", run, *out, "--extra-terms", "Fd_phi,Th_nope"],
            "--extra-terms: 'Th_nope' is no term of pitch, roll", r"allowed: D_phi, K_phi, .*Fd_phi")
    refused(capsys, ["identify", run, *out, "--allow-prior", "pich"],
            "--allow-prior: unknown DoF 'pich'", "allowed: surge, sway")
    refused(capsys, ["identify", run, *out, "--dt-id", "nan"], "--dt-id: nan, need a finite number > 0 s")


def test_experiment_errors_go_to_stderr(monkeypatch, tmp_path, capsys):
    import fowt_control.bringup.launcher

    monkeypatch.setattr(fowt_control.bringup.launcher, "launch_main", lambda argv: 1)
    # a domain given: the shell's may be busy (a graph beside the suite), which adds a line
    assert main(["experiment", "--out", str(tmp_path), "--domain-id", "97"]) == 1
    captured = capsys.readouterr()
    assert captured.err.strip() == "fowt experiment: error: the ROS graph failed (exit 1)"
    assert "=== 1/4" in captured.out and "error:" not in captured.out


@pytest.mark.long
@needs_reference
def test_tutorial_openfast_identify_command_exits_0(tmp_path):
    """The tutorial's command needs --allow-prior (the run's sway is not identifiable)."""
    text = TUTORIAL.split(".venv/bin/fowt identify ../shared/reference/openfast_itibarge/", 1)[1]
    argv = shlex.split(text.split("\n```", 1)[0].replace("\\\n", " "))
    argv[0] = str(REFERENCE_DIR / argv[0])
    argv[argv.index("--out") + 1] = str(tmp_path / "of.yaml")
    argv[argv.index("--plots") + 1] = str(tmp_path / "figs")
    assert "--allow-prior" in argv
    assert main(["identify", *argv]) == 0
