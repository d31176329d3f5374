"""The FOWT graph under `ros2 launch`: disturbance + plant + controller (+ recorder).

    ros2 launch fowt_control fowt.launch.py mode:=lockstep duration:=600 controller:=pd \\
        record:=run.mcap sea_state:=6 wind:=14.0 seed:=0 [compose:=true]

The same graph as `fowt launch`, with the same checks: the launch arguments are `fowt
launch`'s flags (fowt_control.bringup.launch_surface, generated from its parser), turned back
into flags and validated by fowt_control.bringup.options (a bad value or parameter file stops
the launch before any node starts), and the node parameters come from the same function,
typed in Python (a launch substitution would make `heading:=30` an integer).
The plant exits by itself after `duration` of simulated time; its exit shuts the launch
down, and so does any other node's exit before it (a node that dies would otherwise leave
the rest waiting); the nodes launch stops after that are reported as stopped, not failed.
Discovery follows the shell's ROS_DOMAIN_ID / ROS_AUTOMATIC_DISCOVERY_RANGE unless
domain_id:=N / discovery_range:=R are given.
"""

import os

from launch import LaunchDescription
from launch.actions import (
    DeclareLaunchArgument,
    EmitEvent,
    LogInfo,
    OpaqueFunction,
    RegisterEventHandler,
    SetEnvironmentVariable,
)
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch_ros.actions import Node


def _graph(context, *args, **kwargs):
    from fowt_control.bringup import graph, options
    from fowt_control.bringup.launch_surface import launch_flags
    from fowt_msgs_py import transport
    from fowt_msgs_py.checks import InputError

    try:
        # --quiet: no progress lines from the plant (launch draws no progress bar)
        flags = launch_flags(context.launch_configurations) + ["--quiet"]
        parsed = options.build_parser().parse_args(flags)
        params_file, _ = options.validate(parsed)
    except InputError as exc:
        raise RuntimeError(f"fowt.launch.py: {exc}") from None
    params = graph.node_parameters(parsed, params_file)
    actions = []
    domain_id = context.launch_configurations.get("domain_id", "")
    if domain_id:
        actions.append(SetEnvironmentVariable("ROS_DOMAIN_ID", str(int(domain_id))))
    discovery = context.launch_configurations.get("discovery_range", "")
    if discovery:
        actions.append(SetEnvironmentVariable("ROS_AUTOMATIC_DISCOVERY_RANGE", discovery))
    # as fowt launch: the Fast DDS profile of transport:= (the one-host profile by default,
    # unless the environment names one; udp for a graph split over hosts)
    actions += [SetEnvironmentVariable(k, v)
                for k, v in transport.environment(parsed.transport, os.environ).items()]
    # the processes fowt launch would start (graph.processes: the same selection and order)
    named = {name: _node(name, parsed, params) for name in graph.processes(parsed)}
    nodes = list(named.values())
    plant = next((node for name, node in named.items() if "plant" in name.split("+")), None)
    finished = []         # the plant has exited: the nodes stopped after it are no failures
    for node in nodes:
        actions.append(RegisterEventHandler(OnProcessExit(
            target_action=node, on_exit=_on_exit(node is plant, finished))))
    return actions + nodes


def _node(name: str, parsed, params: dict):
    """The launch_ros Node of one of fowt launch's processes (bringup.graph.MODULES' names)."""
    from fowt_control.bringup import graph, supervision

    if "+" in name:
        # one process, each node with its own --ros-args section (launch_ros `parameters`
        # would apply to every node of the process)
        return Node(package="fowt_control", executable="container", output="screen",
                    arguments=graph.container_arguments({n: params[n] for n in name.split("+")}))
    typed = [{k: v for k, v in params[name].items() if v is not None}]   # None: the node's default
    package = "fowt_control" if name == "controller" else "fowt_sim"
    if name != "recorder":
        return Node(package=package, executable=name, parameters=typed, output="screen")
    # launch signals every process at once at shutdown; the recorder writes what had arrived
    # and closes its file within 2 s of SIGINT, then ends its ROS side, which a loaded machine
    # makes slow: it gets the grace `fowt launch` gives it
    return Node(package=package, executable=name, arguments=graph.recorder_arguments(parsed),
                parameters=typed, output="screen",
                sigterm_timeout=str(supervision.RECORDER_SIGINT_GRACE),
                sigkill_timeout=str(supervision.SIGTERM_GRACE))


def _on_exit(is_plant: bool, finished: list):
    """What launch does when a node exits (event: launch's ProcessExited): the plant's exit ends
    the launch; another node's exit does too, and is reported as one, unless the plant had
    finished or the launch was already shutting down (launch stops every node then)."""
    def handler(event, context):
        name = event.name        # the process's name, e.g. recorder-1
        if is_plant:
            finished.append(event.returncode)
            reason = ("plant finished the duration" if event.returncode == 0
                      else f"plant failed (exit code {event.returncode}): see its closing line")
        elif finished or context.is_shutdown:
            return [LogInfo(msg=f"{name} stopped (exit code {event.returncode})")]
        else:
            reason = f"{name} exited (code {event.returncode}) before the plant finished"
        return [LogInfo(msg=reason), EmitEvent(event=Shutdown(reason=reason))]
    return handler


def generate_launch_description():
    from fowt_control.bringup.launch_surface import launch_arguments

    declared = [DeclareLaunchArgument(name, default_value=default, description=doc)
                for name, default, doc in launch_arguments()]
    return LaunchDescription(declared + [OpaqueFunction(function=_graph)])
