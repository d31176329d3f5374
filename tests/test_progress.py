"""fowt_sim.progress: what a person sees of long work (no ROS)."""

from __future__ import annotations

import io

from support import Terminal

from fowt_sim.progress import Progress


def _run(stream, quiet=False, steps=12, every=5.0):
    clock = [0.0]
    with Progress("fowt launch", 600.0, "s simulated", quiet=quiet, stream=stream, every=every,
                  clock=lambda: clock[0]) as progress:
        for i in range(1, steps + 1):
            clock[0] = float(i)                  # 1 s wall per 50 s simulated
            progress.update(50.0 * i, "real-time factor 50")
    return stream.getvalue()


def test_a_file_gets_a_plain_line_every_few_seconds_and_a_closing_one():
    lines = _run(io.StringIO()).splitlines()
    assert lines == ["fowt launch: 250/600 s simulated (42%), real-time factor 50, 7 s left",
                     "fowt launch: 500/600 s simulated (83%), real-time factor 50, 2 s left",
                     "fowt launch: 600/600 s simulated (100%), real-time factor 50, 0 s left"]


def test_short_work_and_quiet_work_say_nothing():
    assert _run(io.StringIO(), steps=4) == ""
    assert _run(io.StringIO(), quiet=True) == ""
    assert _run(Terminal(), quiet=True) == ""


def test_a_terminal_gets_a_bar():
    shown = _run(Terminal())
    assert "fowt launch: 100%|" in shown and "600/600 s simulated" in shown, shown
    assert "real-time factor 50" in shown


def test_sweep_progress_goes_to_stderr_and_json_stays_clean(capsys, monkeypatch):
    import json

    from fowt_control.commands.analyze import main as analyze

    for quiet in ([], ["--quiet"]):
        shown = Terminal()
        monkeypatch.setattr("sys.stderr", shown)
        assert analyze(["sweep", "--kp", "0:2:5", "--kd", "0:2:5", "--json", *quiet]) == 0
        assert json.loads(capsys.readouterr().out)["n_designs"] == 25
        assert ("25/25 designs" in shown.getvalue()) is not bool(quiet), shown.getvalue()


def test_experiment_quiet_reaches_the_run_and_the_identification(tmp_path, monkeypatch, capsys):
    from fowt_control.bringup import launcher
    from fowt_control.commands import experiment
    from fowt_control.commands import identify as cli
    from fowt_control.identification import data

    asked = {}
    monkeypatch.setattr(launcher, "launch_main", lambda argv: asked.setdefault("launch", argv) and 0)
    monkeypatch.setattr(data, "load_series", lambda path: "the run, read once")
    monkeypatch.setattr(cli, "identify_main", lambda argv, **kw: asked.setdefault("identify", (argv, kw))
                        and 3)
    for quiet in ([], ["--quiet"]):
        asked.clear()
        assert experiment.main(["--out", str(tmp_path), *quiet]) == 3     # stops after identify
        assert [("--quiet" in asked["launch"]), ("--quiet" in asked["identify"][0])] == [bool(quiet)] * 2
        assert asked["identify"][1]["run"] == "the run, read once"


def test_controllers_comparison_reports_every_run():
    from fowt_control.analysis.controllers import compare_controllers
    from fowt_sim.core.params import load_params
    from fowt_sim.core.scenario import ScenarioConfig

    calls = []
    compare_controllers(load_params(), lambda name, wind: None, ScenarioConfig(duration=20.0), (1, 2),
                        0.05, controllers=("off",), progress=lambda *a: calls.append(a))
    assert calls == [(1, "seed 1 off done"), (2, "seed 2 off done")]


def test_simulate_progress_through_the_step_loop_on_stderr(capsys, monkeypatch):
    """`fowt simulate` with a law run in the step loop (a control period of 5 steps): the bar
    follows the simulated time; --quiet silences it; stdout holds only the JSON."""
    import json

    from fowt_control.commands.simulate import main as simulate

    for quiet in ([], ["--quiet"]):
        shown = Terminal()
        monkeypatch.setattr("sys.stderr", shown)
        assert simulate(["--duration", "20", "--controller", "pd", "--control-period", "0.05",
                         "--waves", "none", "--json", *quiet]) == 0
        assert json.loads(capsys.readouterr().out)["duration_s"] == 20
        drawn = shown.getvalue().count("/20 s simulated")       # once per update of the bar
        assert (drawn > 100 and "20/20 s simulated" in shown.getvalue()) if not quiet else drawn == 0
