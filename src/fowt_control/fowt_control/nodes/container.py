"""Several FOWT nodes in one process, on one executor: ROS 2 composition, the rclpy way.

    ros2 run fowt_control container plant --ros-args -p mode:=lockstep -p control_period:=0.01 -- \\
        controller --ros-args -p law:=pd -p period:=0.01 --

A `--ros-args ... [--]` section right after a node's name is that node's own (rclpy's
`Node(cli_args=...)`); a section anywhere else applies to every node, as it would in a
process of one node (`--params-file` with a section per node name, `--log-level`, ...).

Why: between nodes of one process a message takes Fast DDS's intra-process path, and a
lockstep plant spins the shared executor itself, so the controller's callbacks run in the
plant's thread: the round trip plant -> controller -> plant has no transport and no
wake-up of another process (docs/reference/speed.md). The nodes are the same classes as in
their own processes and still talk to every other process over DDS. At most one node of
a container may run its own loop (the plant; a realtime disturbance).
"""

from __future__ import annotations

import importlib
import sys

from fowt_msgs_py.checks import InputError
from fowt_sim.commandline import guarded
from fowt_sim.nodes.runtime.process import run_nodes

PROG = "container"
NODES = {
    "plant": "fowt_sim.nodes.plant_node:PlantNode",
    "disturbance": "fowt_sim.nodes.disturbance_node:DisturbanceNode",
    "controller": "fowt_control.nodes.controller_node:ControllerNode",
}
USAGE = (f"usage: {PROG} [--ros-args ... --] NODE [--ros-args ... --] [NODE ...]; "
         f"NODE one of {', '.join(NODES)}")


def split_arguments(argv: list[str]) -> tuple[list[str], dict[str, list[str]]]:
    """(ROS arguments for every node, node name -> its own ROS arguments), in start order.
    ValueError names what is wrong."""
    shared: list[str] = []
    own: dict[str, list[str]] = {}
    named = None             # the node named by the previous token, if it was a name
    i = 0
    while i < len(argv):
        token = argv[i]
        if token == "--ros-args":
            end = next((j for j in range(i, len(argv)) if argv[j] == "--"), len(argv))
            (own[named] if named else shared).extend(argv[i:end])
            i, named = end + 1, None
            continue
        if token not in NODES:
            raise InputError(f"{token!r} is not a node here; {USAGE}")
        if token in own:
            raise InputError(f"{token} named twice (one node of each kind per container)")
        own[token], named = [], token
        i += 1
    if not own:
        raise InputError(f"no node named; {USAGE}")
    return shared, own


def node_class(name: str):
    module, cls = NODES[name].split(":")
    return getattr(importlib.import_module(module), cls)


def main(argv=None) -> int:
    return guarded(PROG, _main, list(sys.argv[1:] if argv is None else argv))


def _main(argv: list[str]) -> int:
    if argv[:1] in (["-h"], ["--help"]):
        print(USAGE)
        return 0
    shared, own = split_arguments(argv)
    factories = {name: node_class(name) for name in own}
    return run_nodes(factories, PROG, [PROG, *shared], own)


if __name__ == "__main__":
    sys.exit(main())
