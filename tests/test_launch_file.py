"""The ros2 launch file (fowt_control/launch/fowt.launch.py) on stubbed `launch` modules: its
arguments are fowt launch's flags (bringup.launch_surface), its graph is the launcher's, its
checks the same."""

from __future__ import annotations

import sys
import types
from pathlib import Path

import pytest
from support import bad_params_file

from fowt_control.bringup import options, supervision
from fowt_msgs_py.checks import InputError

REPO = Path(__file__).resolve().parent.parent
LAUNCH_FILE = REPO / "src" / "fowt_control" / "launch" / "fowt.launch.py"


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


def launch_graph(monkeypatch, **overrides):
    entities = _launch_entities(monkeypatch)
    declared = _declared(entities, "default_value")
    opaque = [e for e in entities if type(e).__name__ == "OpaqueFunction"]
    context = types.SimpleNamespace(launch_configurations={**declared, **overrides})
    return declared, opaque[0].kwargs["function"](context)


def _launch_descriptions(monkeypatch) -> dict:
    return _declared(_launch_entities(monkeypatch), "description")


def test_launch_file_declares_every_flag_of_fowt_launch(monkeypatch):
    declared = _launch_descriptions(monkeypatch)
    flags = {a.dest for a in options.build_parser()._actions if a.option_strings}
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
    for parser in (options.build_parser(), simulate.build_parser()):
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
    for parser in (options.build_parser(), simulate.build_parser()):
        controller = next(a for a in parser._actions if a.dest == "controller")
        assert "pd: a PD worth reading" in controller.help, controller.help


def test_launch_file_builds_the_same_graph(monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    declared, actions = launch_graph(monkeypatch, mode="lockstep", duration="60", heading="30",
                                      record="run.mcap", controller="roll", domain_id="95")
    nodes = {a.kwargs["executable"]: a.kwargs for a in actions if type(a).__name__ == "Node"}
    assert set(nodes) == {"recorder", "disturbance", "controller", "plant"}
    assert nodes["controller"]["package"] == "fowt_control"
    assert nodes["recorder"]["arguments"] == ["-o", str(tmp_path / "run.mcap")]
    # launch's own escalation (5 s to SIGTERM, 5 s to SIGKILL) would kill a recorder ending
    # its ROS side on a loaded machine after it closed its file: it gets fowt launch's grace
    assert float(nodes["recorder"]["sigterm_timeout"]) == supervision.RECORDER_SIGINT_GRACE >= 10
    assert float(nodes["recorder"]["sigkill_timeout"]) == supervision.SIGTERM_GRACE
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
    _, actions = launch_graph(monkeypatch, mode="lockstep", duration="60", record="run.mcap")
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
        options.build_parser().parse_args(run + ["--command-timeout", "0.0005"])
    with pytest.raises(InputError, match=r"--real-time-factor: 20000, need .* in \[0, 10000\]"):
        options.build_parser().parse_args(run + ["--real-time-factor", "20000"])
    monkeypatch.setitem(PLANT_PARAMETERS, "command_timeout", Spec(0.5, "watchdog [s]", 0.25, 60.0))
    with pytest.raises(InputError, match=r"need a finite number in \[0.25, 60\] s"):
        options.build_parser().parse_args(run + ["--command-timeout", "0.1"])
    with pytest.raises(RuntimeError, match=r"--command-timeout: 0.1, need .* in \[0.25, 60\]"):
        launch_graph(monkeypatch, mode="fast", duration="10", command_timeout="0.1")


def test_the_controller_and_disturbance_tables_are_the_flags_ranges(monkeypatch):
    """--control-period, --controller-lead and --disturbance-lead take their ranges from the
    controller's and the disturbance node's tables (the nodes declare the same objects):
    narrow an entry and the flag and the launch argument refuse by it."""
    from fowt_control.nodes import controller_table
    from fowt_sim.nodes import disturbance_table
    from fowt_sim.nodes.runtime.spec import Spec

    run = ["--mode", "lockstep", "--duration", "1"]
    assert options.build_parser().parse_args(run + ["--controller-lead", "0.3"]).controller_lead == 0.3
    monkeypatch.setitem(controller_table.CONTROLLER_PARAMETERS, "lead", Spec(0.0, "lead [s]", 0.0, 0.2))
    monkeypatch.setitem(controller_table.CONTROLLER_PARAMETERS, "period", Spec(0.05, "period [s]", 0.0, 1.0))
    monkeypatch.setitem(disturbance_table.DISTURBANCE_PARAMETERS, "lead", Spec(0.5, "lead [s]", 0.0, 2.0))
    narrowed = (("--controller-lead", "0.3", r"\[0, 0.2\]"), ("--control-period", "2", r"\(0, 1\]"),
                ("--disturbance-lead", "3", r"\[0, 2\]"))
    for flag, value, span in narrowed:
        with pytest.raises(InputError, match=rf"{flag}: {value}, need .* in {span} s"):
            options.build_parser().parse_args(run + [flag, value])
    # the help too: the table's description and default
    monkeypatch.setitem(disturbance_table.DISTURBANCE_PARAMETERS, "lead", Spec(0.7, "ahead [s]", 0.0, 2.0))
    helps = {a.dest: a.help for a in options.build_parser()._actions}
    lead = helps["disturbance_lead"]
    assert lead.startswith("ahead [s]") and lead.endswith("(default 0.7)")
    assert helps["control_period"] == "period [s] (default 0.05)"
    with pytest.raises(RuntimeError, match=r"--controller-lead: 0.3, need .* in \[0, 0.2\]"):
        launch_graph(monkeypatch, mode="lockstep", duration="10", controller_lead="0.3")


def test_launch_file_refuses_bad_values(monkeypatch, tmp_path):
    with pytest.raises(RuntimeError, match="--dt"):
        launch_graph(monkeypatch, mode="fast", duration="10", dt="-1")
    with pytest.raises(RuntimeError, match="not_a_key"):
        launch_graph(monkeypatch, mode="fast", duration="10", params_file=bad_params_file(tmp_path))


def test_launch_file_runs_openfast_without_a_disturbance_node(monkeypatch, tmp_path):
    """plant:=openfast: the plant node's backend, the deck's step, no disturbance node (OpenFAST
    has its own sea and wind; the plant sends them). The library need only be there."""
    library = tmp_path / "libopenfastlib.so"
    library.write_bytes(b"")
    monkeypatch.setenv("FOWT_OPENFAST_LIB", str(library))
    monkeypatch.chdir(tmp_path)
    _, actions = launch_graph(monkeypatch, mode="lockstep", duration="60", plant="openfast",
                               record="run.mcap", openfast_sea="jonswap", seed="4")
    nodes = {a.kwargs["executable"]: a.kwargs for a in actions if type(a).__name__ == "Node"}
    assert set(nodes) == {"recorder", "controller", "plant"}
    plant = nodes["plant"]["parameters"][0]
    assert (plant["backend"], plant["dt"], plant["openfast_sea"], plant["seed"]) == ("openfast", 0.0125,
                                                                                     "jonswap", 4)
    assert plant["openfast_run_dir"] == str(tmp_path / "run.openfast")     # beside the recording
    assert plant["openfast_deck"].endswith("ITIBarge_dll.fst")


def test_launch_file_takes_the_transport_and_the_node_selection(monkeypatch, tmp_path):
    """transport:=udp loads the UDP profile and nodes:= starts only those nodes, as `fowt launch
    --transport udp --nodes` does (the graph split over two hosts, docs/guides/hil.md)."""
    from fowt_msgs_py import transport

    monkeypatch.chdir(tmp_path)
    _, actions = launch_graph(monkeypatch, mode="lockstep", duration="10", transport="udp",
                              nodes="plant,controller")
    env = {a.args[0]: a.args[1] for a in actions if type(a).__name__ == "SetEnvironmentVariable"}
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(transport.PROFILES["udp"])
    nodes = [a.kwargs["executable"] for a in actions if type(a).__name__ == "Node"]
    assert nodes == ["controller", "plant"]
