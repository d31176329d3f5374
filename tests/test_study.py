"""`fowt study`: a grid of runs into Parquet, the same rows in-process and on a real Dask
LocalCluster of processes, resumable, a failed run as an error row, bad files refused."""

from __future__ import annotations

import os
import signal
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import yaml
from support import Terminal
from threadpoolctl import threadpool_limits

from fowt_control.commands import study as study_cmd
from fowt_control.study import (
    dask_cluster,
    expand,
    in_process,
    load_study,
    local_cluster,
    process_pool,
    run_study,
)
from fowt_control.study import run as run_module
from fowt_sim.child_process import group_pids, stop_groups

# Four runs of 60 s: the strong PD in 9 m seas drives blade pitch into its limits (step
# loop), the paper's same gain in sea state 1 stays inside them (exact LTI path).
TINY = {
    "name": "tiny", "duration": 60.0, "dt": 0.05, "transient": 10.0,
    "sea_states": [1, 9], "headings": [30],
    "wind": [{"mean": 14}], "seeds": [0, 1],
    "controllers": [{"name": "paper", "law": "pd"}],
    "runs_per_task": 1,
}


def _write(tmp_path, data, name="study.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def _rows(out):
    rows = pq.read_table(out / "runs.parquet").to_pylist()
    for r in rows:
        r.pop("wall_s")
    return rows


@pytest.fixture
def tiny(tmp_path):
    return load_study(_write(tmp_path, TINY))


def test_progress_on_stderr_counts_the_runs_resumed_too(tiny, tmp_path, monkeypatch):
    import sys

    for expected in ("4/4 runs", "4/4 runs"):          # the second: a resume, all skipped
        shown = Terminal()
        monkeypatch.setattr(sys, "stderr", shown)
        assert run_study(tiny, tmp_path / "p", quiet=False).complete
        assert "fowt study: 100%|" in shown.getvalue() and expected in shown.getvalue(), shown.getvalue()
    monkeypatch.setattr(sys, "stderr", shown := Terminal())
    run_study(tiny, tmp_path / "p", quiet=True)
    assert shown.getvalue() == ""


def test_in_process_rows_and_summary(tiny, tmp_path):
    outcome = run_study(tiny, tmp_path / "a")
    rows = _rows(tmp_path / "a")
    assert outcome.complete and outcome.failed_runs == 0
    assert [r["run_id"] for r in rows] == [0, 1, 2, 3]
    assert [r["seed"] for r in rows] == [0, 1, 0, 1]
    assert {r["step_loop"] for r in rows} == {True, False}
    limited = [r for r in rows if r["step_loop"]]
    assert all(r["blade_pitch_limit_hits"] > 0 for r in limited)
    assert all(r["pitch_min"] <= r["pitch_mean"] <= r["pitch_max"] and r["pitch_std"] > 0 for r in rows)
    summary = pq.read_table(tmp_path / "a" / "summary.parquet").to_pylist()
    assert [s["runs"] for s in summary] == [2, 2]
    first = [r["pitch_std"] for r in rows if r["sea_state"] == 1]
    match = [s for s in summary if s["sea_state"] == 1][0]
    assert match["pitch_std_mean_over_seeds"] == pytest.approx(sum(first) / 2)


def test_local_cluster_and_pool_equal_in_process(tiny, tmp_path):
    run_study(tiny, tmp_path / "inproc")
    with local_cluster(2) as address:
        outcome = run_study(tiny, tmp_path / "dask", dask_cluster(address))
    assert outcome.complete and not outcome.lost_chunks
    run_study(tiny, tmp_path / "pool", process_pool(2))
    assert _rows(tmp_path / "dask") == _rows(tmp_path / "inproc")
    assert _rows(tmp_path / "pool") == _rows(tmp_path / "inproc")


def test_rows_are_bit_identical_whatever_blas_threads_the_caller_allows(tiny):
    """A multi-threaded BLAS splits its sums by thread count: the rows must not follow the
    caller's pool (Dask's nanny gives a worker one thread, a process here has every core)."""
    runs = expand(tiny)
    with threadpool_limits(limits=1):
        single = run_module.run_chunk(tiny, runs)
    with threadpool_limits(limits=max(2, os.cpu_count() or 2)):
        many = run_module.run_chunk(tiny, runs)
    for a, b in zip(single, many, strict=True):
        numbers = [k for k, v in a.items() if isinstance(v, float) and k != "wall_s"]
        assert np.array_equal([a[k] for k in numbers], [b[k] for k in numbers]), a["run_id"]


def test_resume_runs_only_what_is_missing(tiny, tmp_path):
    def stops_after_two(study, chunks):
        for i, item in enumerate(in_process(study, chunks)):
            if i == 2:
                raise KeyboardInterrupt
            yield item

    assert run_study(tiny, tmp_path / "r", stops_after_two).interrupted
    assert [r["run_id"] for r in _rows(tmp_path / "r")] == [0, 1]
    ran = []

    def counting(study, chunks):
        ran.extend(r["run_id"] for c in chunks for r in c)
        yield from in_process(study, chunks)

    outcome = run_study(tiny, tmp_path / "r", counting)
    assert ran == [2, 3] and outcome.skipped == 2 and outcome.complete
    run_study(tiny, tmp_path / "full")
    assert _rows(tmp_path / "r") == _rows(tmp_path / "full")


def _running(pid: int) -> bool:
    """Alive and not a zombie (an orphan's zombie waits for whoever reaps it here)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] not in "ZX"
    except OSError:
        return False


def _wait_for(what: str, ready, ceiling: float = 60.0):
    import time

    end = time.monotonic() + ceiling
    while time.monotonic() < end:
        value = ready()
        if value:
            return value
        time.sleep(0.1)
    raise AssertionError(f"waited {ceiling:g} s for {what}")


@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 130), (signal.SIGKILL, -9)])
def test_the_pool_ends_with_the_study_however_it_ends(tmp_path, sig, code):
    """`fowt study --workers 2` started in the background (SIGINT ignored): SIGTERM stops it as
    Ctrl-C does (exit 130), and its workers end with it; SIGKILL leaves no worker behind either
    (they die with their parent, PR_SET_PDEATHSIG)."""
    import subprocess
    import sys

    import support

    slow = {**TINY, "duration": 1800.0, "dt": 0.005, "sea_states": [9], "seeds": list(range(8)),
            "controllers": [{"name": "strong", "law": "pd", "kp": 4.0, "kd": 4.0}]}
    path = _write(tmp_path, slow)
    ignoring_sigint = ("import signal, sys; signal.signal(signal.SIGINT, signal.SIG_IGN); "
                       "from fowt_control.cli import main; sys.exit(main())")
    proc = support.spawn([sys.executable, "-c", ignoring_sigint, "study", str(path), "--out",
                          str(tmp_path / "out"), "--workers", "2", "--quiet"],
                         stderr=subprocess.PIPE, text=True)
    try:
        # the workers share the study's process group (fork keeps it)
        workers = _wait_for("the pool's two workers", lambda: (lambda k: k if len(k) >= 2 else None)(
            set(group_pids(proc.pid)) - {proc.pid}))
        os.kill(proc.pid, sig)
        assert proc.wait(timeout=60) == code, proc.stderr.read()
        _wait_for("the workers to end", lambda: not any(_running(w) for w in workers))
    finally:        # what the study left (a failing run of this test)
        stop_groups([proc.pid], (signal.SIGKILL,), wait=5.0)


def test_a_lost_task_leaves_its_runs_for_the_restart(tiny, tmp_path, capsys):

    def loses_the_first(study, chunks):
        for i, (chunk, rows) in enumerate(in_process(study, chunks)):
            yield chunk, (OSError("worker died") if i == 0 else rows)

    outcome = run_study(tiny, tmp_path / "l", loses_the_first)
    assert not outcome.complete and outcome.lost_chunks == [(1, "OSError: worker died")]
    assert [r["run_id"] for r in _rows(tmp_path / "l")] == [1, 2, 3]
    path = _write(tmp_path, TINY)
    assert study_cmd.main([str(path), "--out", str(tmp_path / "l"), "--quiet"]) == 0
    assert "3 kept from before" in capsys.readouterr().err
    assert [r["run_id"] for r in _rows(tmp_path / "l")] == [0, 1, 2, 3]


def test_a_failing_run_is_an_error_row(tmp_path, monkeypatch, capsys):
    real = run_module.simulate

    def fails_in_high_seas(params, inputs, **kw):
        if inputs.wave_elevation.std() > 2.0:     # sea state 9 only
            raise RuntimeError("solver refused")
        return real(params, inputs, **kw)

    monkeypatch.setattr(run_module, "simulate", fails_in_high_seas)
    path = _write(tmp_path, TINY)
    assert study_cmd.main([str(path), "--out", str(tmp_path / "e"), "--quiet"]) == 1
    rows = _rows(tmp_path / "e")
    assert [r["error"] for r in rows] == [None, None, "RuntimeError: solver refused",
                                          "RuntimeError: solver refused"]
    assert rows[2]["pitch_std"] is None and rows[0]["pitch_std"] > 0
    assert "2 failed" in capsys.readouterr().err


def test_another_study_in_the_same_folder_is_refused(tmp_path, capsys):
    out = tmp_path / "o"
    assert study_cmd.main([str(_write(tmp_path, {**TINY, "seeds": [0]})), "--out", str(out), "--quiet"]) == 0
    assert study_cmd.main([str(_write(tmp_path, {**TINY, "seeds": [5]}, "b.yaml")), "--out", str(out)]) == 2
    assert "holds the results of another study" in capsys.readouterr().err


def test_kept_recordings_are_the_runs_the_rows_describe(tiny, tmp_path):
    """keep: recordings writes each run as the recorder would (run-NNNNN.mcap): read back, a
    run's pitch after the transient has the row's std and max; the key changes no row and no
    fingerprint, so a folder resumes with or without it."""
    from fowt_control.identification.data import load_series

    run_study(tiny, tmp_path / "plain")
    kept = {**tiny, "keep": ["recordings"]}
    run_study(kept, tmp_path / "kept")
    assert _rows(tmp_path / "kept") == _rows(tmp_path / "plain")
    files = sorted(p.name for p in (tmp_path / "kept" / "recordings").iterdir())
    assert files == [f"run-{i:05d}.mcap" for i in range(4)]
    for row in _rows(tmp_path / "kept"):
        series = load_series(tmp_path / "kept" / "recordings" / f"run-{row['run_id']:05d}.mcap")
        pitch = series["pitch"][series.index(tiny["transient"]):]
        assert (pitch.std(), pitch.max()) == pytest.approx((row["pitch_std"], row["pitch_max"]), rel=1e-12)
    assert run_study(kept, tmp_path / "plain").skipped == 4        # same fingerprint: resumed


@pytest.mark.parametrize("change, message", [
    ({"sea_state": 3}, "sea_state: unknown key"),
    ({"sea_states": [3, 12]}, "sea_states[1]: 12, need an integer in [0, 9]"),
    ({"sea_states": [{"hs": 2.0}]}, "sea_states[0].tp: missing"),
    ({"wind": [{"mean": 55}]}, "wind[0].mean: 55, need a finite number in [0, 40] m/s"),
    ({"wind": [{"mean": 14, "turbulence": "D"}]}, "wind[0].turbulence: 'D' is not one of A, B, C"),
    ({"controllers": [{"name": "x", "law": "pd", "kq": 1.0}]}, "controllers[0].kq: not a gain of pd"),
    ({"controllers": [{"name": "x", "law": "lqr"}]}, "controllers[0].law: 'lqr' is not one of"),
    ({"seeds": 0}, "seeds: 0, need an integer in [1, 1000000]"),
    ({"models": ["nowhere.yaml"]}, "models[0]: "),
    ({"channels": ["pitch", "tilt"]}, "channels[1]: 'tilt' is not one of"),
    ({"dt": 0}, "dt: 0, need a finite number in (0, 1] s"),
    ({"transient": 60.0}, "transient: 60.0 s leaves nothing"),
    ({"sea_states": None, "wind": [6, 18], "sea_by_wind": {6: {"hs": 1.2, "tp": 7.0}}},
     "sea_by_wind: no sea for wind[1] = 18 m/s (the table has 6)"),
    ({"wind": [6], "sea_by_wind": {6: 3}}, "sea_by_wind: give it or sea_states, not both"),
    ({"sea_states": None, "wind": [6], "sea_by_wind": {6: {"hs": 1.2}}}, "sea_by_wind.6.tp: missing"),
    ({"keep": "everything"}, "keep: 'everything' is not one of recordings"),
])
def test_bad_study_files_are_refused_naming_the_key(tmp_path, capsys, change, message):
    data = {k: v for k, v in {**TINY, **change}.items() if v is not None}
    path = _write(tmp_path, data)
    assert study_cmd.main([str(path), "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and str(path) in err
    assert not (tmp_path / "x").exists()


def test_a_sea_by_wind_pairs_each_wind_with_its_own_sea(tmp_path):
    """A design-load-case grid: 3 winds, each with its sea from the table, x 2 controllers x 2
    seeds = 12 runs (not 3 x 3 x ...), seeds innermost, each run's sea its wind's."""
    table = {6: {"hs": 1.2, "tp": 7.0}, 14: 5, 22: {"hs": 4.0, "tp": 10.5, "gamma": 2.0}}
    data = {k: v for k, v in TINY.items() if k != "sea_states"}
    data.update(wind=[6, 14, 22], sea_by_wind=table, seeds=[0, 1],
                controllers=[{"name": "paper", "law": "pd"}, {"name": "off", "law": "off"}])
    runs = expand(load_study(_write(tmp_path, data)))
    assert len(runs) == 3 * 2 * 2 and [r["run_id"] for r in runs] == list(range(12))
    by_wind = {r["wind"]: (r["sea_state"], r["hs"], r["tp"], r["gamma"]) for r in runs}
    assert by_wind == {6.0: (None, 1.2, 7.0, None), 14.0: (5, None, None, None), 22.0: (None, 4.0, 10.5, 2.0)}
    assert [(r["wind"], r["controller"], r["seed"]) for r in runs[:4]] == [
        (6.0, "paper", 0), (6.0, "paper", 1), (6.0, "off", 0), (6.0, "off", 1)]


def test_rosco_in_a_study_runs_and_a_library_that_does_not_load_stops_it(tmp_path, capsys):
    """ROSCO (the rosco wheel's library) as a study's baseline beside rosco+pd with its gains:
    rows without error, the PD (the paper's, on the paper's model) cutting the pitch std; a
    library that does not load is one line naming the controller, exit 2, before any run."""
    data = {**TINY, "sea_states": [6], "seeds": [0],
            "controllers": [{"name": "rosco", "law": "rosco"},
                            {"name": "rosco-pd", "law": "rosco+pd", "kp": 1.12, "kd": 1.12}]}
    out = tmp_path / "out"
    assert study_cmd.main([str(_write(tmp_path, data)), "--out", str(out), "--quiet"]) == 0
    rows, _ = {r["controller"]: r for r in _rows(out)}, capsys.readouterr()
    assert [rows[c]["error"] for c in ("rosco", "rosco-pd")] == [None, None]
    assert rows["rosco-pd"]["pitch_std"] < 0.9 * rows["rosco"]["pitch_std"]     # the PD damps pitch
    (tmp_path / "libnot.so").write_text("not a library")
    data["controllers"] = [{"name": "mine", "law": "rosco", "library": str(tmp_path / "libnot.so")}]
    path = _write(tmp_path, data, "bad.yaml")
    assert study_cmd.main([str(path), "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "controllers[0]: " in err and "libnot.so" in err
    assert not (tmp_path / "x").exists()


def test_the_dlc_study_is_valid():
    from importlib import resources

    study = load_study(resources.files("fowt_control") / "studies" / "dlc12_openfast.yaml")
    runs = expand(study)
    assert len(runs) == 5 * 2 * 2 and {r["plant"] for r in runs} == {"openfast"}
    assert [(r["wind"], r["sea_state"], r["hs"]) for r in runs[::4]] == [
        (6.0, None, 1.5), (10.0, None, 2.25), (14.0, 5, None), (18.0, None, 4.25), (22.0, 6, None)]


def test_example_study_is_valid():
    from importlib import resources

    path = resources.files("fowt_control") / "studies" / "example.yaml"
    study = load_study(path)
    # by hand from the file: 1 model x 2 sea states x 2 headings x 2 winds x 3 controllers x 4 seeds
    assert len(expand(study)) == 1 * 2 * 2 * 2 * 3 * 4
    raw = yaml.safe_load(path.read_text())
    assert [c["controller"] for c in study["controllers"]] == [c["name"] for c in raw["controllers"]]
    assert study["seeds"] == list(range(raw["seeds"]))
