"""fowt_control.nodes.container's command line: which ROS arguments belong to which node."""

from __future__ import annotations

import importlib
import re

import pytest

from fowt_control.nodes import container

P = ["-p", "mode:=lockstep"]


def test_a_section_after_a_name_is_that_nodes_own():
    shared, own = container.split_arguments(
        ["plant", "--ros-args", *P, "--", "controller", "--ros-args", "-p", "law:=pd"])
    assert shared == []
    assert own == {"plant": ["--ros-args", *P], "controller": ["--ros-args", "-p", "law:=pd"]}
    assert list(own) == ["plant", "controller"]          # start order kept


def test_a_section_anywhere_else_is_shared():
    # launch_ros appends its own --ros-args after the node's arguments
    shared, own = container.split_arguments(
        ["--ros-args", "--log-level", "warn", "--", "plant", "controller", "--ros-args", "-p", "law:=off",
         "--", "--ros-args", "--params-file", "x.yaml"])
    assert shared == ["--ros-args", "--log-level", "warn", "--ros-args", "--params-file", "x.yaml"]
    assert own == {"plant": [], "controller": ["--ros-args", "-p", "law:=off"]}


@pytest.mark.parametrize("argv, words", [
    ([], "no node named"),
    (["--ros-args", *P], "no node named"),
    (["plant", "recorder"], "'recorder' is not a node here"),
    (["plant", "--ros-args", *P, "--", "plant"], "plant named twice"),
])
def test_bad_command_lines_are_refused_with_the_reason(argv, words):
    with pytest.raises(ValueError, match=words):
        container.split_arguments(argv)


def test_main_refuses_before_ros_starts(capsys):
    assert container.main(["plant", "planet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "'planet'" in err and "plant, disturbance, controller" in err


@pytest.mark.parametrize("module, package", [("fowt_sim.nodes.plant_node", "fowt_sim"),
                                             ("fowt_sim.nodes.disturbance_node", "fowt_sim"),
                                             ("fowt_control.nodes.controller_node", "fowt_control")])
def test_a_node_executable_lists_its_parameters_and_refuses_a_flag(module, package, capsys):
    """`ros2 run PKG plant --help` lists every parameter it declares; `plant --mode lockstep`
    (a flag where a parameter is meant) is refused in one line instead of running the defaults."""
    node = importlib.import_module(module)
    executable = module.rsplit(".", 1)[1].removesuffix("_node")
    assert node.main(["--help"]) == 0
    text = capsys.readouterr().out
    assert text.startswith(f"usage: ros2 run {package} {executable} [--ros-args")
    declared = re.findall(r"^  (\w+) \(default ", text, flags=re.MULTILINE)
    if executable == "plant":
        assert {"mode", "dt", "duration", "control_period", "command_timeout"} <= set(declared)
        assert "  mode (default 'realtime'; one of realtime, fast, lockstep; read-only)" in text
    assert len(declared) == len(set(declared)) >= 3
    assert node.main(["--mode", "lockstep"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'--mode'" in err[0] and "--ros-args" in err[0], err
