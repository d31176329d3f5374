"""`fowt launch` (fowt_control.bringup.launcher) and the ros2 launch file.

Validation runs in-process with subprocess.Popen replaced by a trap, so "nothing started"
is checked, not assumed. The supervision tests start the real nodes over real DDS, each
in a ROS domain of its own (90-101, claimed with an flock), and check by pid and process
group that nothing is left behind.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
import types
from pathlib import Path

import numpy as np
import pytest
from support import assert_bulk_decodes_as_mcap_ros2, claim_domain_id, spawn

from fowt_control.bringup import launcher
from fowt_msgs_py.checks import InputError
from fowt_sim import child_process

REPO = Path(__file__).resolve().parent.parent
LAUNCH_FILE = REPO / "src" / "fowt_control" / "launch" / "fowt.launch.py"
PYTHON = sys.executable
MCAP_MAGIC = b"\x89MCAP0\r\n"
STARTED = re.compile(r"\[launch\] started ([\w+]+) \(pid (\d+)\)")


# ---------------------------------------------------------------------------- helpers


@pytest.fixture
def domain_id():
    with claim_domain_id(range(90, 102)) as did:
        yield did


def _env(did: int) -> dict:
    env = dict(os.environ)
    env.update(ROS_DOMAIN_ID=str(did), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               AMENT_PREFIX_PATH=str(Path(PYTHON).parent.parent), PYTHONUNBUFFERED="1")
    return env


def _gone(pid: int) -> bool:
    """Neither the process nor any member of its process group exists."""
    for probe in (os.kill, os.killpg):
        try:
            probe(pid, 0)
            return False
        except ProcessLookupError:
            pass
    return True


class Run:
    """`python -m fowt_control.bringup.launcher ...` in the background, output to files."""

    def __init__(self, tmp_path: Path, did: int, *args: str):
        self.out, self.err = tmp_path / "stdout.txt", tmp_path / "stderr.txt"
        with open(self.out, "wb") as out, open(self.err, "wb") as err:
            self.proc = spawn(
                [PYTHON, "-m", "fowt_control.bringup.launcher", "--domain-id", str(did), *args],
                env=_env(did), stdout=out, stderr=err, cwd=tmp_path)

    def stdout(self) -> str:
        return self.out.read_text(errors="replace")

    def stderr(self) -> str:
        return self.err.read_text(errors="replace")

    def children(self) -> dict[str, int]:
        return {name: int(pid) for name, pid in STARTED.findall(self.stdout())}

    def wait_for(self, pattern: str, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and self.proc.poll() is None:
            if re.search(pattern, self.stdout() + self.stderr()):
                return True
            time.sleep(0.1)
        return bool(re.search(pattern, self.stdout() + self.stderr()))

    def finish(self, timeout: float) -> int:
        try:
            return self.proc.wait(timeout=timeout)
        finally:
            # a launcher that failed its job must not leave the graph running for the next test
            child_process.stop_groups([self.proc, *self.children().values()], (signal.SIGKILL,))


def _assert_all_gone(run: Run, expected: set[str]) -> None:
    children = run.children()
    assert set(children) == expected, run.stdout()
    left = {name: pid for name, pid in children.items() if not _gone(pid)}
    assert not left, f"left behind: {left}"


# ---------------------------------------------------------------------------- validation


@pytest.fixture
def no_spawn(monkeypatch):
    def trap(*args, **kwargs):
        raise AssertionError(f"a process was started: {args[0] if args else kwargs}")

    monkeypatch.setattr(launcher.subprocess, "Popen", trap)


def _bad_params(tmp_path: Path) -> str:
    good = launcher.params_path(None).read_text()
    path = tmp_path / "bad.yaml"
    path.write_text(good + "\nnot_a_key: 1\n")
    return str(path)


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
])
def test_bad_value_one_line_exit_2_nothing_started(flags, words, tmp_path, capsys, no_spawn):
    flags = [_bad_params(tmp_path) if f == "BAD" else f for f in flags]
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
    assert f"export ROS_DOMAIN_ID={launcher.DEFAULT_DOMAIN_ID}" in lines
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
    env = launcher.child_env(7, "SUBNET")
    assert env["ROS_DOMAIN_ID"] == "7" and env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET"
    assert "ROS_LOCALHOST_ONLY" not in env


def test_exchange_period_reaches_plant_and_disturbance(capsys, no_spawn):
    assert launcher.launch_main(["--mode", "lockstep", "--duration", "30", "--exchange-period", "0.05",
                                 "--print-commands"]) == 0
    cmds = {line.rsplit("# ", 1)[1]: line for line in capsys.readouterr().out.splitlines() if "  # " in line}
    assert "publish_period:=0.05" in cmds["plant"] and "disturbance_period:=0.05" in cmds["plant"]
    assert "dt:=0.01" in cmds["plant"] and "dt:=0.05" in cmds["disturbance"]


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
    _, actions = _launch_graph(monkeypatch, mode="lockstep", duration="30", compose="true")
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
        _, actions = _launch_graph(monkeypatch, mode="lockstep", duration="5", allow_fallback=value)
        plant = next(a.kwargs for a in actions if type(a).__name__ == "Node"
                     and a.kwargs["executable"] == "plant")
        assert plant["parameters"][0].get("allow_fallback") is given


BROKEN_PLANT = """
import sys
print("[INFO] [1.0] [plant]: lockstep mode", flush=True)
print("[ERROR] [2.0] [plant]: done after 500 steps (5 s simulated, real-time factor 3.0); "
      "not deterministic: 12 steps on fallback; lost: 3 dropped on /fowt/wave", file=sys.stderr)
sys.exit(1)
"""


def test_the_reason_a_plant_gives_for_failing_is_named(capsys):
    """The plant's closing line says why it exits 1; fowt launch repeats it (no ROS needed)."""
    child = launcher.Child("plant", [PYTHON, "-c", BROKEN_PLANT])
    assert launcher.supervise([child], dict(os.environ)) == 1
    err = capsys.readouterr().err
    assert ("FAILED plant: exited with status 1: not deterministic: 12 steps on fallback; "
            "lost: 3 dropped on /fowt/wave") in err, err


PROGRESSING_PLANT = """
for t in (1.0, 2.0):
    print(f"[INFO] [1.0] [plant]: progress: {t:.3f} s simulated of 4 s, real-time factor 3.50", flush=True)
print("[INFO] [2.0] [plant]: done after 400 steps", flush=True)
"""


def test_the_plants_progress_lines_become_the_progress_report(capsys):
    import io

    from fowt_sim.progress import Progress

    shown = io.StringIO()      # not a terminal: a plain line (every 0 s here) instead of a bar
    child = launcher.Child("plant", [PYTHON, "-c", PROGRESSING_PLANT])
    progress = Progress("fowt launch", 4.0, "s simulated", stream=shown, every=0.0, clock=lambda: 0.0)
    assert launcher.supervise([child], dict(os.environ), progress=progress) == 0
    out = capsys.readouterr().out
    assert "progress:" not in out and "[plant] [INFO] [2.0] [plant]: done after 400 steps" in out, out
    lines = shown.getvalue().splitlines()
    assert lines[:2] == ["fowt launch: 1/4 s simulated (25%), real-time factor 3.50",
                         "fowt launch: 2/4 s simulated (50%), real-time factor 3.50, 0 s left"], lines


def test_quiet_launch_asks_the_plant_for_no_progress(capsys, no_spawn):
    for flags, period in (([], "progress_period:=1.0"), (["--quiet"], None)):
        launcher.launch_main(["--mode", "fast", "--duration", "5", "--print-commands", *flags])
        plant = capsys.readouterr().out.splitlines()[-1]
        assert (period in plant) if period else "progress_period" not in plant, plant


# ---------------------------------------------------------------------------- launch file


def _stub_launch_modules(monkeypatch) -> None:
    """Just enough of `launch` / `launch_ros` (not on PyPI) to run the launch file."""

    class Action:
        def __init__(self, *args, **kwargs):
            self.args, self.kwargs = args, kwargs

    names = {
        "launch": ["LaunchDescription"],
        "launch.actions": ["DeclareLaunchArgument", "EmitEvent", "LogInfo", "OpaqueFunction",
                           "RegisterEventHandler", "SetEnvironmentVariable"],
        "launch.event_handlers": ["OnProcessExit"],
        "launch.events": ["Shutdown"],
        "launch_ros": [],
        "launch_ros.actions": ["Node"],
    }
    for module, classes in names.items():
        mod = types.ModuleType(module)
        for cls in classes:
            setattr(mod, cls, type(cls, (Action,), {}))
        monkeypatch.setitem(sys.modules, module, mod)


def _launch_entities(monkeypatch) -> list:
    """What the launch file's generate_launch_description gives, on the stubbed modules."""
    _stub_launch_modules(monkeypatch)
    namespace: dict = {}
    exec(compile(LAUNCH_FILE.read_text(), str(LAUNCH_FILE), "exec"), namespace)
    return namespace["generate_launch_description"]().args[0]


def _declared(entities, key: str) -> dict:
    return {e.args[0]: e.kwargs[key] for e in entities if type(e).__name__ == "DeclareLaunchArgument"}


def _launch_graph(monkeypatch, **overrides):
    entities = _launch_entities(monkeypatch)
    declared = _declared(entities, "default_value")
    opaque = [e for e in entities if type(e).__name__ == "OpaqueFunction"]
    context = types.SimpleNamespace(launch_configurations={**declared, **overrides})
    return declared, opaque[0].kwargs["function"](context)


def _launch_descriptions(monkeypatch) -> dict:
    return _declared(_launch_entities(monkeypatch), "description")


def test_launch_file_declares_every_flag_of_fowt_launch(monkeypatch):
    declared = _launch_descriptions(monkeypatch)
    flags = {a.dest for a in launcher.build_parser()._actions if a.option_strings}
    # every flag but those launch has no use for, --params under its ROS 2 name
    assert set(declared) == (flags - {"help", "quiet", "print_commands", "timeout", "params"}
                             | {"params_file"})
    assert {"transport", "nodes", "controller_lead", "deck"} <= set(declared)    # issue 27's missing ones
    assert "rosco+pd" in declared["controller"] and "roll" in declared["controller"]


def test_one_range_entry_is_seen_by_both_commands_and_the_launch_file(monkeypatch, capsys):
    """The scenario's RANGES table is the one place of a range: edit one entry and `fowt
    launch -h`, `fowt simulate -h` and the launch file's argument all say the new one."""
    from fowt_control.commands import simulate
    from fowt_sim.core import scenario

    monkeypatch.setitem(scenario.RANGES, "hs", (0.0, 12.5, "m"))
    assert "0-12.5 m" in _launch_descriptions(monkeypatch)["hs"]
    for parser in (launcher.build_parser(), simulate.build_parser()):
        hs = next(a for a in parser._actions if a.dest == "hs")
        assert "0-12.5 m" in hs.help, hs.help
    with pytest.raises(InputError, match="hs"):
        scenario.ScenarioConfig(hs=13.0, sea_state=None, tp=8.0).validate()


def test_a_laws_help_comes_from_the_law_registry_everywhere(monkeypatch):
    """laws._FACTORY is the one table of the laws: change one law's help there and `fowt
    simulate -h`, `fowt launch -h` and the launch file's `controller` argument say it."""
    from fowt_control import laws
    from fowt_control.commands import simulate

    monkeypatch.setitem(laws._FACTORY, "pd", laws._FACTORY["pd"]._replace(help="a PD worth reading"))
    assert "pd: a PD worth reading" in _launch_descriptions(monkeypatch)["controller"]
    for parser in (launcher.build_parser(), simulate.build_parser()):
        controller = next(a for a in parser._actions if a.dest == "controller")
        assert "pd: a PD worth reading" in controller.help, controller.help


def test_launch_file_builds_the_same_graph(monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    declared, actions = _launch_graph(monkeypatch, mode="lockstep", duration="60", heading="30",
                                      record="run.mcap", controller="roll", domain_id="95")
    nodes = {a.kwargs["executable"]: a.kwargs for a in actions if type(a).__name__ == "Node"}
    assert set(nodes) == {"recorder", "disturbance", "controller", "plant"}
    assert nodes["controller"]["package"] == "fowt_control"
    assert nodes["recorder"]["arguments"] == ["-o", str(tmp_path / "run.mcap")]
    # launch's own escalation (5 s to SIGTERM, 5 s to SIGKILL) would kill a recorder ending
    # its ROS side on a loaded machine after it closed its file: it gets fowt launch's grace
    assert float(nodes["recorder"]["sigterm_timeout"]) == launcher.RECORDER_SIGINT_GRACE >= 10
    assert float(nodes["recorder"]["sigkill_timeout"]) == launcher.SIGTERM_GRACE
    dist = nodes["disturbance"]["parameters"][0]
    assert dist["heading"] == 30.0 and isinstance(dist["heading"], float)
    assert dist["use_sim_time"] is True and dist["sea_state"] == 6 and "hs" not in dist
    plant = nodes["plant"]["parameters"][0]
    assert plant["duration"] == 60.0 and plant["mode"] == "lockstep"
    assert nodes["controller"]["parameters"][0]["law"] == "roll"
    handlers = [a for a in actions if type(a).__name__ == "RegisterEventHandler"]
    targets = [h.args[0].kwargs["target_action"].kwargs["executable"] for h in handlers]
    assert "plant" in targets       # the plant's exit shuts the launch down
    env = [a.args for a in actions if type(a).__name__ == "SetEnvironmentVariable"]
    assert ("ROS_DOMAIN_ID", "95") in env


def test_launch_file_reports_only_nodes_that_exit_before_the_plant(monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    _, actions = _launch_graph(monkeypatch, mode="lockstep", duration="60", record="run.mcap")
    handlers = {h.args[0].kwargs["target_action"].kwargs["executable"]: h.args[0].kwargs["on_exit"]
                for h in actions if type(h).__name__ == "RegisterEventHandler"}
    running = types.SimpleNamespace(is_shutdown=False)

    def exit_of(name, returncode, context=running):
        said = handlers[name](types.SimpleNamespace(name=f"{name}-1", returncode=returncode), context)
        return [a.kwargs["msg"] for a in said if type(a).__name__ == "LogInfo"], \
            [a for a in said if type(a).__name__ == "EmitEvent"]

    # a node dying mid-run is named and ends the launch
    logged, shutdown = exit_of("controller", -9)
    assert logged == ["controller-1 exited (code -9) before the plant finished"] and shutdown
    # after a user's Ctrl-C (launch shutting down) a stopped node is no failure
    logged, shutdown = exit_of("disturbance", -2, types.SimpleNamespace(is_shutdown=True))
    assert logged == ["disturbance-1 stopped (exit code -2)"] and not shutdown
    logged, shutdown = exit_of("plant", 0)
    assert logged == ["plant finished the duration"] and shutdown
    # the plant has finished: every node launch stops then is reported as stopped
    for name in ("recorder", "disturbance", "controller"):
        logged, shutdown = exit_of(name, 0)
        assert logged == [f"{name}-1 stopped (exit code 0)"] and not shutdown


def test_the_plants_table_is_the_range_of_the_flag_and_the_launch_argument(monkeypatch):
    """fowt launch's --command-timeout, --real-time-factor and --dt take their ranges from the
    plant's parameter table (issue 27: the flag accepted (0, 3600] where the plant needs
    >= 0.001): narrow one entry and both the flag and the launch argument refuse by it."""
    from fowt_sim.nodes.plant.table import PLANT_PARAMETERS
    from fowt_sim.nodes.runtime.spec import Spec

    run = ["--mode", "fast", "--duration", "1"]
    with pytest.raises(InputError, match=r"--command-timeout: 0.0005, need .* in \[0.001, 3600\]"):
        launcher.build_parser().parse_args(run + ["--command-timeout", "0.0005"])
    with pytest.raises(InputError, match=r"--real-time-factor: 20000, need .* in \[0, 10000\]"):
        launcher.build_parser().parse_args(run + ["--real-time-factor", "20000"])
    monkeypatch.setitem(PLANT_PARAMETERS, "command_timeout", Spec(0.5, "watchdog [s]", 0.25, 60.0))
    with pytest.raises(InputError, match=r"need a finite number in \[0.25, 60\] s"):
        launcher.build_parser().parse_args(run + ["--command-timeout", "0.1"])
    with pytest.raises(RuntimeError, match=r"--command-timeout: 0.1, need .* in \[0.25, 60\]"):
        _launch_graph(monkeypatch, mode="fast", duration="10", command_timeout="0.1")


def test_launch_file_refuses_bad_values(monkeypatch, tmp_path):
    with pytest.raises(RuntimeError, match="--dt"):
        _launch_graph(monkeypatch, mode="fast", duration="10", dt="-1")
    with pytest.raises(RuntimeError, match="not_a_key"):
        _launch_graph(monkeypatch, mode="fast", duration="10", params_file=_bad_params(tmp_path))


# ---------------------------------------------------------------------------- real processes


def test_lockstep_run_finishes_and_leaves_nothing(tmp_path, domain_id):
    run = Run(tmp_path, domain_id, "--mode", "lockstep", "--duration", "5", "--record", "run.mcap",
              "--timeout", "60")
    rc = run.finish(timeout=90)
    out = run.stdout()
    assert rc == 0, out[-3000:] + run.stderr()[-3000:]
    assert "plant finished the duration" in out
    for name in ("plant", "controller", "disturbance", "recorder"):
        assert re.search(rf"^\[{name}\] ", out + run.stderr(), re.M), f"no output from {name}"
    _assert_all_gone(run, {"recorder", "disturbance", "controller", "plant"})
    data = (tmp_path / "run.mcap").read_bytes()
    assert data.startswith(MCAP_MAGIC) and data.endswith(MCAP_MAGIC)   # closed complete
    _assert_markers_follow_the_pose(tmp_path / "run.mcap", duration=5.0)
    # what the graph recorded (Fast DDS's CDR) decodes in bulk as mcap_ros2 decodes it
    assert assert_bulk_decodes_as_mcap_ros2(tmp_path / "run.mcap") > 500 * 5


RUN_TOPICS = ("/fowt/platform/pose", "/fowt/platform/twist", "/fowt/rotor/joint_states",
              "/fowt/cmd/actuators", "/fowt/wave", "/fowt/wind", "/clock")


def _stamped_samples(path: Path) -> dict:
    """topic -> {stamp ns: every field of the sample}; a stamp sent again (a waiting plant's
    resend, the disturbance's) must carry the same values."""
    from fowt_sim.mcap_io.bulk import read_tables

    out = {}
    for topic, table in read_tables(path, RUN_TOPICS).items():
        samples, stamps = {}, table.stamp_ns()
        for g in table.groups:
            for j, row in enumerate(g.rows):
                values = (tuple(sorted(g.strings.items())),
                          tuple((k, np.atleast_1d(v[j]).tobytes()) for k, v in sorted(g.fields.items())))
                assert samples.setdefault(int(stamps[row]), values) == values, (topic, int(stamps[row]))
        out[topic] = samples
    return out


@pytest.mark.long
def test_inputs_ahead_of_the_clock_change_no_sample(tmp_path, domain_id):
    """Lockstep with the disturbance and the open-loop controller (the experiment's chirp)
    publishing up to their default leads ahead of the plant, and with both leads 0 (each
    sample and command only once the plant is at its step): every stamped sample of the
    run's own topics is the same, bit for bit."""
    runs = {}
    for lead in ("0", None):
        folder = tmp_path / f"lead_{lead}"
        folder.mkdir()
        run = Run(folder, domain_id, "--mode", "lockstep", "--duration", "10", "--dt", "0.05",
                  "--control-period", "0.05", "--seed", "3", "--excitation", "chirp", "--record", "run.mcap",
                  "--timeout", "90",
                  *(["--disturbance-lead", lead, "--controller-lead", lead] if lead is not None else []))
        assert run.finish(timeout=120) == 0, run.stdout()[-3000:] + run.stderr()[-3000:]
        runs[lead] = _stamped_samples(folder / "run.mcap")
    zero, default = runs["0"], runs[None]
    steps = set(range(0, 200 * 50_000_000, 50_000_000))         # 10 s at 0.05 s
    for topic in RUN_TOPICS:
        common = set(zero[topic]) & set(default[topic])
        assert steps <= common, (topic, sorted(steps - common)[:5])
        assert all(zero[topic][s] == default[topic][s] for s in common), topic
    for topic in ("/fowt/wave", "/fowt/cmd/actuators"):             # they did run ahead
        assert len(default[topic]) > len(zero[topic]), topic
    pitch = {dict(zero["/fowt/cmd/actuators"][s][1])["position"] for s in steps}
    assert len(pitch) > len(steps) / 3                 # the chirps (from 5 s of 10): a new pitch each tick


def _pose_values(pose) -> tuple:
    p, q = pose.position, pose.orientation
    return p.x, p.y, p.z, q.x, q.y, q.z, q.w


def _assert_markers_follow_the_pose(path: Path, duration: float) -> None:
    """The turbine markers, decoded by the independent reader (mcap_ros2), one set every
    0.2 s of simulated time, the barge at the platform pose of the same stamp, the rotor turning."""
    from mcap_ros2.reader import read_ros2_messages

    poses, marker_sets = {}, {}
    for m in read_ros2_messages(str(path), topics=["/fowt/platform/pose", "/fowt/markers"]):
        if m.channel.topic == "/fowt/platform/pose":
            stamp = m.ros_msg.header.stamp
            poses[(stamp.sec, stamp.nanosec)] = m.ros_msg.pose
        else:
            stamp = m.ros_msg.markers[0].header.stamp
            marker_sets[(stamp.sec, stamp.nanosec)] = m.ros_msg.markers
    assert len(marker_sets) == round(duration / 0.2), sorted(marker_sets)
    barges = set()
    for stamp, markers in marker_sets.items():
        assert [mk.id for mk in markers] == list(range(7))
        assert {mk.header.frame_id for mk in markers} == {"world"}
        barge, pose = _pose_values(markers[0].pose), _pose_values(poses[stamp])
        assert barge == pose, stamp
        barges.add(barge)
    assert len(barges) > len(marker_sets) / 2       # the platform moves in the waves
    blades = {(mk.pose.orientation.x, mk.pose.orientation.w)
              for markers in marker_sets.values() for mk in markers if mk.id == 4}
    assert len(blades) == len(marker_sets)          # the blade is somewhere else every time


@pytest.mark.long
def test_composed_lockstep_run_records_the_closed_loop(tmp_path, domain_id):
    from fowt_sim.mcap_io.reader import read_messages

    run = Run(tmp_path, domain_id, "--mode", "lockstep", "--duration", "5", "--compose",
              "--record", "run.mcap", "--timeout", "60")
    rc = run.finish(timeout=90)
    out = run.stdout() + run.stderr()
    assert rc == 0, out[-3000:]
    assert re.search(r"^\[plant\+controller\] .*\[controller\]: law pd", out, re.M), out[-3000:]
    _assert_all_gone(run, {"recorder", "disturbance", "plant+controller"})
    stamps = {"/fowt/platform/pose": set(), "/fowt/cmd/actuators": set()}
    for m in read_messages(tmp_path / "run.mcap", stamps):
        stamps[m.topic].add((m.msg.header.stamp.sec, m.msg.header.stamp.nanosec))
    # 5 s: 500 plant steps, a command every 0.05 s, all recorded from the other process (a
    # lockstep plant that waits re-announces its step: a stamp may come twice)
    counts = {topic: len(s) for topic, s in stamps.items()}
    assert counts == {"/fowt/platform/pose": 500, "/fowt/cmd/actuators": 100}, counts


def test_sigint_stops_every_child(tmp_path, domain_id):
    run = Run(tmp_path, domain_id, "--mode", "realtime", "--duration", "120", "--record", "rt.mcap")
    assert run.wait_for(r"\[launch\] started plant", 40), run.stdout() + run.stderr()
    assert run.wait_for(r"\[plant\] ", 20), run.stdout() + run.stderr()
    time.sleep(1.0)
    children = run.children()
    assert all(not _gone(pid) for pid in children.values()), children
    run.proc.send_signal(signal.SIGINT)
    rc = run.finish(timeout=30)
    assert rc == 128 + signal.SIGINT, run.stdout()[-3000:] + run.stderr()[-3000:]
    assert "FAILED" not in run.stderr(), run.stderr()
    _assert_all_gone(run, {"recorder", "disturbance", "controller", "plant"})
    data = (tmp_path / "rt.mcap").read_bytes()
    assert data.endswith(MCAP_MAGIC)


class _Seen:
    """A stream for one child's output pumps: keeps the text, notes when `pattern` is written."""

    def __init__(self, pattern: str):
        self.pattern, self.event, self.parts = re.compile(pattern), threading.Event(), []

    def write(self, text: str) -> None:
        self.parts.append(text)
        if self.pattern.search(text):
            self.event.set()

    def flush(self) -> None:
        pass

    def text(self) -> str:
        return "".join(self.parts)


# `python -X importtime` writes a line as each module is imported: this one comes when a node
# package has installed its early stop handler, before the node module imports rclpy and numpy
NODE_PACKAGE_IMPORTED = r"\|\s+fowt_(sim|control)\.nodes\n"


def test_a_node_stopped_while_importing_stops_cleanly(tmp_path, domain_id, monkeypatch):
    """The launcher stops the whole graph as soon as each node's package is imported (its early
    stop handler installed, the node module's imports maybe not yet done): each ends as on any
    stop (exit 0, no traceback), and none is called failed."""
    for key, value in _env(domain_id).items():
        monkeypatch.setenv(key, value)
    args = launcher.build_parser().parse_args(
        ["--mode", "lockstep", "--duration", "5", "--record", str(tmp_path / "r.mcap"), "--quiet"])
    children = launcher.build_children(args, launcher.validate(args)[0])
    seen = {}
    try:
        for child in children:
            child.argv[1:1] = ["-X", "importtime"]
            seen[child.name] = _Seen(NODE_PACKAGE_IMPORTED)
            with monkeypatch.context() as streams:       # the pumps write where sys.std* point now
                streams.setattr(sys, "stdout", seen[child.name])
                streams.setattr(sys, "stderr", seen[child.name])
                launcher.start(child, dict(os.environ))
        for child in children:
            assert seen[child.name].event.wait(120), seen[child.name].text()[-3000:]
        launcher.stop(children, sigint_grace=60, sigterm_grace=30, recorder_grace=60)
    finally:
        child_process.stop_groups([c.proc for c in children if c.proc is not None], (signal.SIGKILL,))
    for child in children:
        text = seen[child.name].text()
        assert child.proc.returncode == 0 and "Traceback" not in text, text[-3000:]
        assert not child.failure and not child.killed, (child.name, child.failure)
    assert {c.name for c in children} == {"recorder", "disturbance", "controller", "plant"}


# The controller's script: its package imported, a SIGTERM, then the node module imported and run.
SIGTERM_WHILE_IMPORTING = (
    "import sys; sys.argv[0] = 'controller'; import fowt_control.nodes, os, signal; "
    "os.kill(os.getpid(), signal.SIGTERM); import runpy; "
    "runpy.run_module('fowt_control.nodes.controller_node', run_name='__main__')")


def test_sigterm_while_importing_is_a_clean_stop(domain_id):
    """A SIGTERM before the node module (rclpy, numpy) is imported: the node starts, sees the
    stop and ends as on any stop."""
    proc = subprocess.run([PYTHON, "-c", SIGTERM_WHILE_IMPORTING], env=_env(domain_id),
                          capture_output=True, text=True, timeout=120)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-3000:]
    assert "Traceback" not in out and "[controller]: law pd" in out, out[-3000:]


def test_the_early_stop_handler_knows_every_node_script():
    """A console script runs a node when early_stop.NODE_SCRIPTS names it (ros2 run, the launch file)."""
    from fowt_sim.nodes.runtime import early_stop

    scripts = set()
    for package in ("fowt_sim", "fowt_control"):
        setup = (REPO / "src" / package / "setup.py").read_text()
        scripts |= set(re.findall(r'"(\w+) = fowt_\w+\.nodes\.\w+:main"', setup))
    assert "plant" in scripts and scripts == early_stop.NODE_SCRIPTS


def test_a_failing_node_is_named_and_the_rest_stopped(tmp_path, domain_id):
    run = Run(tmp_path, domain_id, "--mode", "realtime", "--duration", "120")
    # Every node up before the kill: the failure is one of a running graph (the controller's
    # shared-memory segments exist to be removed, the others are stopped running, not starting).
    for node in ("controller", "disturbance", "plant"):
        assert run.wait_for(rf"\[{node}\] .*(law |realtime mode)", 60), run.stdout() + run.stderr()
    pid = run.children()["controller"]
    segments = child_process.owned_shm_segments([pid])
    os.kill(pid, signal.SIGKILL)
    try:
        rc = run.finish(timeout=30)
    finally:
        for path in segments:          # what the killed controller cannot remove itself
            path.unlink(missing_ok=True)
    assert rc == 1
    err = run.stderr()
    assert re.search(r"FAILED controller: exited with status -9", err), err
    assert "failed: controller" in err and "FAILED plant" not in err
    _assert_all_gone(run, {"disturbance", "controller", "plant"})


STUBBORN_NODE = """
import signal, sys, time
import rclpy
signal.signal(signal.SIGINT, signal.SIG_IGN)
signal.signal(signal.SIGTERM, signal.SIG_IGN)
rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
node = rclpy.create_node("stubborn")
print("up", flush=True)
time.sleep(120)
"""


def test_a_node_that_ignores_signals_is_killed_and_its_shm_removed(tmp_path, domain_id, monkeypatch):
    script = tmp_path / "stubborn.py"
    script.write_text(STUBBORN_NODE)
    for key, value in _env(domain_id).items():
        monkeypatch.setenv(key, value)
    child = launcher.Child("stubborn", [PYTHON, str(script)])
    launcher.start(child, dict(os.environ))
    assert child.first_line.wait(30), "stand-in node did not start"
    segments = child_process.owned_shm_segments([child.proc.pid])
    assert segments and all(p.exists() for p in segments if not p.name.startswith("sem."))
    t0 = time.monotonic()
    launcher.stop([child], sigint_grace=0.5, sigterm_grace=0.5)
    assert time.monotonic() - t0 < 30      # a hang check (graces 0.5 + 0.5 s), not a speed check
    assert child.killed and "killed" in child.failure
    assert _gone(child.proc.pid)
    assert not [p for p in segments if p.exists()], segments


def test_controller_none_leaves_the_commands_to_a_rig(capsys, monkeypatch, no_spawn):
    assert launcher.launch_main(["--mode", "lockstep", "--duration", "5", "--controller", "none",
                                 "--print-commands"]) == 0
    out = capsys.readouterr().out
    assert "controller" not in out and "fowt_sim.nodes.plant_node" in out
    assert "wait_for_subscribers" not in out        # no local listener to wait for
    _, actions = _launch_graph(monkeypatch, mode="realtime", duration="5", controller="none")
    assert {a.kwargs["executable"] for a in actions if type(a).__name__ == "Node"} == {
        "disturbance", "plant"}


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_node_script_path_that_runs_no_node_gets_its_stop_back(sig):
    """`recorder --repair` runs no node: a stop recorded during the imports ends it at
    release(), by that signal, without a traceback."""
    code = ("import os, signal\nfrom fowt_sim.nodes.runtime import early_stop\nearly_stop.install()\n"
            f"os.kill(os.getpid(), {int(sig)})\nprint('recorded', flush=True)\n"
            "early_stop.release()\nprint('not reached')\n")
    proc = subprocess.run([PYTHON, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == -sig, proc
    assert proc.stdout.split() == ["recorded"] and "Traceback" not in proc.stderr, proc


def test_the_handlers_a_node_restores_after_its_stop_handler_are_python_s_own():
    """What hand_over returns (what `fowt record` restores) is what was there before install():
    a later SIGTERM ends the process instead of being recorded for no one. (Compared with what
    the process had at its start: SIGINT is inherited as ignored under nohup.)"""
    code = ("import os, signal\nfrom fowt_sim.nodes.runtime import early_stop\n"
            "inherited = signal.getsignal(signal.SIGINT)\nearly_stop.install()\n"
            "old = early_stop.hand_over(lambda *_: print('stop', flush=True))\n"
            "[signal.signal(s, h) for s, h in old.items()]\n"
            "print(old[signal.SIGINT] is inherited is signal.getsignal(signal.SIGINT), flush=True)\n"
            "os.kill(os.getpid(), signal.SIGTERM)\nprint('not reached')\n")
    proc = subprocess.run([PYTHON, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == -signal.SIGTERM, proc
    assert proc.stdout.split() == ["True"], proc


STARTING_NODE = """
import signal, sys, time
from fowt_sim.nodes.runtime import early_stop
early_stop.install()                        # as a node package does before its heavy imports
open(sys.argv[1], "w").close()
time.sleep(3.0)                             # still importing: nothing printed yet
print("up", flush=True)
sys.exit(0 if early_stop._pending else 3)   # started, saw the stop: a clean exit
"""


def test_a_node_still_starting_gets_the_time_to_come_up_and_stop(tmp_path):
    """A stop while a node imports is kept, not escalated to SIGKILL after the usual graces."""
    script = tmp_path / "starting.py"
    script.write_text(STARTING_NODE)
    installed = tmp_path / "installed"
    child = launcher.Child("disturbance", [PYTHON, str(script), str(installed)])
    launcher.start(child, dict(os.environ))
    t0 = time.monotonic()
    while not installed.exists():
        assert child.proc.poll() is None and time.monotonic() - t0 < 60, "stand-in did not start"
        time.sleep(0.05)
    launcher.stop([child], sigint_grace=0.2, sigterm_grace=0.2)
    assert child.proc.returncode == 0 and not child.killed and not child.failure, child


def test_launch_file_runs_openfast_without_a_disturbance_node(monkeypatch, tmp_path):
    """plant:=openfast: the plant node's backend, the deck's step, no disturbance node (OpenFAST
    has its own sea and wind; the plant sends them). The library need only be there."""
    library = tmp_path / "libopenfastlib.so"
    library.write_bytes(b"")
    monkeypatch.setenv("FOWT_OPENFAST_LIB", str(library))
    monkeypatch.chdir(tmp_path)
    _, actions = _launch_graph(monkeypatch, mode="lockstep", duration="60", plant="openfast",
                               record="run.mcap", openfast_sea="jonswap", seed="4")
    nodes = {a.kwargs["executable"]: a.kwargs for a in actions if type(a).__name__ == "Node"}
    assert set(nodes) == {"recorder", "controller", "plant"}
    plant = nodes["plant"]["parameters"][0]
    assert (plant["backend"], plant["dt"], plant["openfast_sea"], plant["seed"]) == ("openfast", 0.0125,
                                                                                     "jonswap", 4)
    assert plant["openfast_run_dir"] == str(tmp_path / "run.openfast")     # beside the recording
    assert plant["openfast_deck"].endswith("ITIBarge_dll.fst")
