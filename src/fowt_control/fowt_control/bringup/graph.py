"""What a validated `fowt launch` runs: each node's ROS parameters (shared with the launch
file), its command line and environment, the nodes of this host in start order."""

from __future__ import annotations

import json
import os
import shlex
import sys
from pathlib import Path

from fowt_msgs_py import topics, transport
from fowt_sim.run_arguments import scenario_config

from .supervision import Child

LOCKSTEP_LEAD = 0.5            # s: an open-loop controller's lead in lockstep (10 ticks at 0.05 s)
PROGRESS_PERIOD = 1.0         # s wall between the plant's progress lines
MODULES = {
    "recorder": "fowt_sim.nodes.recorder_node",
    "disturbance": "fowt_sim.nodes.disturbance_node",
    "controller": "fowt_control.nodes.controller_node",
    "plant": "fowt_sim.nodes.plant_node",
    "plant+controller": "fowt_control.nodes.container",
}
NODES = ("plant", "disturbance", "controller", "recorder")     # what --nodes selects from


def _ros_value(value) -> str:
    """A `-p name:=value` right-hand side whose ROS type is unambiguous.

    rcl reads it as YAML: a float must keep its decimal point (30 would declare an
    integer and a double parameter would refuse it) and a string is double-quoted so
    that '300:1', 'true' or '6' stay strings.
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    return json.dumps(str(value))


def ros_args(params: dict) -> list[str]:
    """`--ros-args -p name:=value ...` (None values left to the node's default)."""
    out = ["--ros-args"]
    for name, value in params.items():
        if value is not None:
            out += ["-p", f"{name}:={_ros_value(value)}"]
    return out


def child_env(domain_id: int, discovery_range: str, base: dict | None = None,
              transport_name: str = "default") -> dict:
    env = dict(os.environ if base is None else base)
    env.update(transport.environment(transport_name, env))
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = discovery_range
    # the deprecated variable would override the range with a warning in every node
    env.pop("ROS_LOCALHOST_ONLY", None)
    env["PYTHONUNBUFFERED"] = "1"       # lines reach the prefixer as they are printed
    # rclpy from PyPI finds its typesupport libraries through the ament index in the venv
    prefix = sys.prefix
    if (Path(prefix) / "share" / "ament_index").is_dir():
        paths = [p for p in env.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
        if prefix not in paths:
            env["AMENT_PREFIX_PATH"] = os.pathsep.join(paths + [prefix])
    return env


def recorded_topics(args):
    """The topics the launched graph publishes, which a recording must hold from the start."""
    graph = [topics.PLATFORM_POSE, topics.PLATFORM_TWIST, topics.ROTOR_JOINTS, topics.WAVE, topics.WIND,
             topics.MARKERS]      # the plant's markers_period is on by default
    if args.mode != "realtime":
        graph.append(topics.CLOCK)
    if args.controller != "none":
        graph.append(topics.ACTUATOR_CMD)
    return graph


def _scenario_parameters(args) -> dict:
    """The scenario as the disturbance node (or an OpenFAST plant) takes it."""
    sea_state = scenario_config(args, args.duration).sea_state
    return {
        # -1: the node takes hs and tp as given (as fowt simulate does without --sea-state)
        "sea_state": -1 if sea_state is None else sea_state, "hs": args.hs,
        "tp": args.tp, "gamma": args.gamma, "heading": float(args.heading), "waves": args.waves,
        "wind": float(args.wind), "wind_steps": args.wind_steps or None,
        "turbulence": args.turbulence, "seed": args.seed,
        "wave_file": args.wave_file, "wind_file": args.wind_file}


def _openfast_parameters(args) -> dict:
    if args.plant != "openfast":
        return {}
    return {"backend": "openfast", "openfast_deck": args.deck, "openfast_run_dir": args.openfast_run_dir,
            "openfast_sea": args.openfast_sea, "openfast_wind": args.openfast_wind,
            **_scenario_parameters(args)}


def node_parameters(args, params_file: str) -> dict[str, dict]:
    """ROS parameters of each node (None: leave the node's default); shared with the launch file."""
    sim_time = args.mode != "realtime"      # fast/lockstep: the plant's /clock is the time
    return {
        # not on sim time: its topic-discovery timer would wait for a /clock that the plant
        # only starts once the recorder has subscribed (wait_for_subscribers); its log_time
        # is the receive time anyway
        "recorder": {},
        "disturbance": {
            **_scenario_parameters(args),
            # the span the random components repeat over: the run's, as in fowt simulate, so
            # the same seed gives the same waves and wind
            "duration": max(float(args.duration), 1.0),
            "params_file": params_file, "dt": args.exchange_period or args.dt, "mode": args.mode,
            "lead": args.disturbance_lead, "use_sim_time": sim_time},
        "controller": {
            "law": args.controller, "period": args.control_period, "seed": args.seed,
            "lead": ((LOCKSTEP_LEAD if args.controller_lead is None else args.controller_lead)
                     if args.mode == "lockstep" else None),
            "excitation": args.excitation if args.excitation != "none" else None,
            "chirp_pitch_amplitude": args.chirp_pitch_amplitude,
            "duration": max(float(args.duration), 1.0),     # the chirp's span, as the scenario's
            "params_file": params_file, "pd_gains": args.pd_gains, "use_sim_time": sim_time},
        "plant": {
            "params_file": params_file, "dt": args.dt, "mode": args.mode,
            "real_time_factor": args.real_time_factor, "duration": args.duration,
            "control_period": args.control_period, "command_timeout": args.command_timeout,
            "allow_fallback": True if args.allow_fallback else None,
            "publish_period": args.exchange_period or None,
            "disturbance_period": args.exchange_period or None,
            # step 0 waits until the controller (and the recorder) listen: nothing is lost
            "wait_for_subscribers": ((args.controller != "none") + bool(args.record)) or None
            if sim_time else None,
            "wait_for_recorder": "fowt_recorder" if args.record else None,
            # the disturbance and controller may still be starting: name their topics too
            "wait_for_topics": ",".join(t.name for t in recorded_topics(args)) if args.record else None,
            "progress_period": None if args.quiet else PROGRESS_PERIOD,
            **_openfast_parameters(args)},
    }


def container_arguments(nodes: dict[str, dict]) -> list[str]:
    """The `fowt_control container` arguments for node name -> its parameters, in order."""
    out = []
    for name, params in nodes.items():
        out += [name, *ros_args(params), "--"]
    return out


def run_nodes(args) -> list[str]:
    """The nodes the run has, in start order (the plant last: the others are listening)."""
    names = (["recorder"] if args.record else []) + ["disturbance", "controller", "plant"]
    if args.controller == "none":
        names.remove("controller")
    if args.plant == "openfast":        # OpenFAST has its own sea and wind, the plant sends them
        names.remove("disturbance")
    return names


def processes(args) -> list[str]:
    """The node processes of this host (--nodes), in run_nodes' order; with --compose the plant
    and the controller share one, "plant+controller". The launch file starts the same."""
    names = [n for n in run_nodes(args) if args.nodes is None or n in args.nodes]
    if args.compose:
        names[-2:] = ["plant+controller"]
    return names


def recorder_arguments(args) -> list[str]:
    """The recorder's own arguments (its file, absolute: the nodes run in another cwd)."""
    return ["-o", str(Path(args.record).resolve())] + (["--overwrite"] if args.overwrite else [])


def build_children(args, params_file: str) -> list[Child]:
    """The node commands of this host, `processes(args)`."""
    params = node_parameters(args, params_file)
    children = []
    for name in processes(args):
        argv = [sys.executable, "-m", MODULES[name]]
        if name == "recorder":
            argv += recorder_arguments(args)
        if "+" in name:             # nodes sharing one process
            argv += container_arguments({node: params[node] for node in name.split("+")})
        else:
            argv += ros_args(params[name])
        children.append(Child(name, argv))
    return children


def format_commands(children: list[Child], env: dict) -> str:
    keys = ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_STATIC_PEERS", "AMENT_PREFIX_PATH",
            *transport.PROFILE_VARIABLES)
    lines = [f"export {k}={shlex.quote(env[k])}" for k in keys if env.get(k)]
    lines += [f"{shlex.join(c.argv)} &  # {c.name}" for c in children]
    return "\n".join(lines)
