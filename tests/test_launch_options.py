"""`fowt launch`'s flags and checks (fowt_control.bringup.options) and the node parameters and
commands they give (bringup.graph): in-process, with subprocess.Popen replaced by a trap, so
"nothing started" is checked, not assumed."""

from __future__ import annotations

import subprocess

import pytest
from support import bad_params_file
from test_launch_file import launch_graph

from fowt_control.bringup import graph, launcher, options


@pytest.fixture
def no_spawn(monkeypatch):
    def trap(*args, **kwargs):
        raise AssertionError(f"a process was started: {args[0] if args else kwargs}")

    monkeypatch.setattr(subprocess, "Popen", trap)


@pytest.mark.parametrize("flags, words", [
    (["--mode", "fast", "--duration", "10", "--dt", "0"], "--dt"),
    (["--mode", "slow", "--duration", "10"], "--mode"),
    (["--mode", "fast"], "--duration"),
    (["--mode", "fast", "--duration", "nan"], "--duration"),
    (["--mode", "fast", "--duration", "10", "--controller", "pid"], "--controller"),
    (["--mode", "fast", "--duration", "10", "--control-period", "0.001"], "--control-period"),
    (["--mode", "lockstep", "--duration", "10", "--real-time-factor", "2"], "--real-time-factor"),
    (["--mode", "fast", "--duration", "10", "--controller-lead", "0.2"], "--controller-lead"),
    (["--mode", "lockstep", "--duration", "10", "--controller-lead", "2"], "--controller-lead"),
    (["--mode", "lockstep", "--duration", "10", "--exchange-period", "0.015"],
     "--exchange-period: 0.015 s is not a multiple of --dt"),
    (["--mode", "lockstep", "--duration", "10", "--exchange-period", "0.02"],
     "--control-period: 0.05 s is not a multiple of --exchange-period"),
    (["--mode", "fast", "--duration", "10", "--params", "/nonexistent.yaml"], "/nonexistent.yaml"),
    (["--mode", "fast", "--duration", "10", "--params", "BAD"], "not_a_key"),
    (["--mode", "fast", "--duration", "10", "--hs", "4"], "--hs"),
    (["--mode", "fast", "--duration", "10", "--hs", "99", "--tp", "10"], "hs"),
    (["--mode", "fast", "--duration", "10", "--wind-steps", "300"], "--wind-steps"),
    (["--mode", "fast", "--duration", "10", "--record", "/nonexistent/dir/x.mcap"], "/nonexistent"),
    (["--mode", "fast", "--duration", "10", "--domain-id", "500"], "--domain-id"),
    (["--mode", "fast", "--duration", "10", "--excitation", "chirp", "--controller", "pd"],
     "--excitation"),
    (["--mode", "lockstep", "--duration", "10", "--compose", "--controller", "none"], "--compose"),
    (["--mode", "fast", "--duration", "10", "--controller", "chirp", "--chirp-pitch-amplitude", "6"],
     "chirp_pitch_amplitude"),
])
def test_bad_value_one_line_exit_2_nothing_started(flags, words, tmp_path, capsys, no_spawn):
    flags = [bad_params_file(tmp_path) if f == "BAD" else f for f in flags]
    assert launcher.launch_main(flags) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.count("\n") == 1 and err.startswith("fowt launch: error: "), err
    assert words in err, err


def test_existing_record_file_needs_overwrite(tmp_path, capsys, no_spawn):
    target = tmp_path / "run.mcap"
    target.write_bytes(b"x")
    assert launcher.launch_main(["--mode", "fast", "--duration", "5", "--record", str(target)]) == 2
    assert "--overwrite" in capsys.readouterr().err


def test_print_commands(tmp_path, capsys, monkeypatch, no_spawn):
    monkeypatch.delenv("ROS_DOMAIN_ID", raising=False)
    monkeypatch.setenv("ROS_LOCALHOST_ONLY", "1")
    rc = launcher.launch_main(["--mode", "lockstep", "--duration", "30", "--hs", "4", "--tp", "9",
                               "--heading", "45", "--wind-steps", "10:1", "--record",
                               str(tmp_path / "r.mcap"), "--print-commands"])
    assert rc == 0
    lines = capsys.readouterr().out.splitlines()
    assert f"export ROS_DOMAIN_ID={options.DEFAULT_DOMAIN_ID}" in lines
    assert "export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST" in lines
    cmds = {line.rsplit("# ", 1)[1]: line for line in lines if "  # " in line}
    assert list(cmds) == ["recorder", "disturbance", "controller", "plant"]
    assert f"-m fowt_sim.nodes.recorder_node -o {tmp_path / 'r.mcap'}" in cmds["recorder"]
    dist = cmds["disturbance"]
    # typed for rcl: floats keep their point, strings are quoted, hs/tp replace the preset
    for part in ("sea_state:=-1", "hs:=4.0", "heading:=45.0", "'wind_steps:=\"10:1\"'",
                 "'mode:=\"lockstep\"'", "use_sim_time:=true", "duration:=30.0"):
        assert part in dist, dist
    assert "'law:=\"pd\"'" in cmds["controller"] and "period:=0.05" in cmds["controller"]
    assert "wait_for_subscribers:=2" in cmds["plant"] and "duration:=30.0" in cmds["plant"]
    env = graph.child_env(7, "SUBNET")
    assert env["ROS_DOMAIN_ID"] == "7" and env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET"
    assert "ROS_LOCALHOST_ONLY" not in env


def test_exchange_period_reaches_plant_and_disturbance(capsys, no_spawn):
    assert launcher.launch_main(["--mode", "lockstep", "--duration", "30", "--exchange-period", "0.05",
                                 "--print-commands"]) == 0
    cmds = {line.rsplit("# ", 1)[1]: line for line in capsys.readouterr().out.splitlines() if "  # " in line}
    assert "publish_period:=0.05" in cmds["plant"] and "disturbance_period:=0.05" in cmds["plant"]
    assert "dt:=0.01" in cmds["plant"] and "dt:=0.05" in cmds["disturbance"]


def test_chirp_amplitude_reaches_the_controller(capsys, no_spawn):
    assert launcher.launch_main(["--mode", "lockstep", "--duration", "30", "--controller", "chirp",
                                 "--chirp-pitch-amplitude", "3", "--print-commands"]) == 0
    cmds = {line.rsplit("# ", 1)[1]: line for line in capsys.readouterr().out.splitlines() if "  # " in line}
    assert "chirp_pitch_amplitude:=3.0" in cmds["controller"]


def test_compose_puts_the_controller_in_the_plant_process(capsys, monkeypatch, no_spawn):
    assert launcher.launch_main(["--mode", "lockstep", "--duration", "30", "--compose",
                                 "--controller", "roll", "--print-commands"]) == 0
    cmds = {line.rsplit("# ", 1)[1]: line for line in capsys.readouterr().out.splitlines() if "  # " in line}
    assert list(cmds) == ["disturbance", "plant+controller"]
    line = cmds["plant+controller"]
    assert "-m fowt_control.nodes.container plant --ros-args " in line
    plant, controller = line.split(" -- controller --ros-args ")
    # each node its own parameters: the plant's duration is the run, the law is the controller's
    assert "duration:=30.0" in plant and "'mode:=\"lockstep\"'" in plant and "law:=" not in plant
    assert "'law:=\"roll\"'" in controller and "control_period" not in controller
    assert "wait_for_subscribers:=1" in plant and controller.endswith(" -- &  # plant+controller")
    _, actions = launch_graph(monkeypatch, mode="lockstep", duration="30", compose="true")
    nodes = {a.kwargs["executable"]: a.kwargs for a in actions if type(a).__name__ == "Node"}
    assert set(nodes) == {"disturbance", "container"}
    assert nodes["container"]["package"] == "fowt_control" and "parameters" not in nodes["container"]
    arguments = nodes["container"]["arguments"]
    assert arguments[:2] == ["plant", "--ros-args"] and "controller" in arguments
    handlers = [a for a in actions if type(a).__name__ == "RegisterEventHandler"]
    assert [h.args[0].kwargs["target_action"].kwargs["executable"] for h in handlers] == [
        "disturbance", "container"]


def test_realtime_uses_wall_time_and_env_domain(capsys, monkeypatch, no_spawn):
    monkeypatch.setenv("ROS_DOMAIN_ID", "17")
    assert launcher.launch_main(["--mode", "realtime", "--duration", "5", "--print-commands"]) == 0
    out = capsys.readouterr().out
    assert "export ROS_DOMAIN_ID=17" in out
    assert "use_sim_time:=false" in out and "use_sim_time:=true" not in out
    assert "recorder" not in out and "wait_for_subscribers" not in out


def test_allow_fallback_reaches_the_plant_only(capsys, monkeypatch, no_spawn):
    for flags, given in (([], False), (["--allow-fallback"], True)):
        assert launcher.launch_main(["--mode", "lockstep", "--duration", "5", *flags,
                                     "--print-commands"]) == 0
        cmds = {line.rsplit("# ", 1)[1]: line for line in capsys.readouterr().out.splitlines()
                if "  # " in line}
        assert ("allow_fallback:=true" in cmds["plant"]) is given, cmds["plant"]
        assert "allow_fallback" not in cmds["controller"] + cmds["disturbance"]
    for value, given in (("false", None), ("true", True)):
        _, actions = launch_graph(monkeypatch, mode="lockstep", duration="5", allow_fallback=value)
        plant = next(a.kwargs for a in actions if type(a).__name__ == "Node"
                     and a.kwargs["executable"] == "plant")
        assert plant["parameters"][0].get("allow_fallback") is given


def test_quiet_launch_asks_the_plant_for_no_progress(capsys, no_spawn):
    for flags, period in (([], "progress_period:=1.0"), (["--quiet"], None)):
        launcher.launch_main(["--mode", "fast", "--duration", "5", "--print-commands", *flags])
        plant = capsys.readouterr().out.splitlines()[-1]
        assert (period in plant) if period else "progress_period" not in plant, plant


def test_controller_none_leaves_the_commands_to_a_rig(capsys, monkeypatch, no_spawn):
    assert launcher.launch_main(["--mode", "lockstep", "--duration", "5", "--controller", "none",
                                 "--print-commands"]) == 0
    out = capsys.readouterr().out
    assert "controller" not in out and "fowt_sim.nodes.plant_node" in out
    assert "wait_for_subscribers" not in out        # no local listener to wait for
    _, actions = launch_graph(monkeypatch, mode="realtime", duration="5", controller="none")
    assert {a.kwargs["executable"] for a in actions if type(a).__name__ == "Node"} == {
        "disturbance", "plant"}
