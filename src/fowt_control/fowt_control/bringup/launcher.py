"""`fowt launch`: the ROS 2 graph as separate processes, supervised without ROS.

    fowt launch --mode realtime|fast|lockstep --duration S [--controller LAW|none]
                [--control-period S] [--exchange-period S] [--compose] [--record FILE.mcap [--overwrite]]
                [--params FILE] [--dt S]
                [--real-time-factor X] [--command-timeout S] [--allow-fallback] [--domain-id N]
                [--discovery-range LOCALHOST|SUBNET|OFF|SYSTEM_DEFAULT] [--timeout S]
                [--nodes plant,disturbance,controller,recorder] [--transport default|udp]
                [--print-commands] + the disturbance flags of fowt simulate

Everything is validated before anything starts (a bad flag or parameter file: one line,
exit 2). Then recorder (if any), disturbance, controller and plant start, each as
`python -m <module>` in its own process group, ended with this supervisor however it ends
(fowt_sim.child_process; with --compose the controller shares the
plant's process, `fowt_control.nodes.container`), so a Ctrl-C in the terminal reaches only
this supervisor and the nodes stop in the order chosen here: the recorder last, so it
receives everything and closes its file. The run ends when the plant has simulated the
duration (it exits 0 by itself), on SIGINT/SIGTERM, or when any node fails or exits early
(a run without its controller is not the run asked for); every node then
gets SIGINT, SIGTERM, SIGKILL in turn. Exit status: 0 done, 1 a node failed (named, with
the reason a node gave, e.g. "not deterministic: N steps on fallback"), 2 bad arguments
(also a configuration a node refused at start, such as a deck OpenFAST does not accept),
130/143 interrupted. This module imports no rclpy: it runs anywhere
the core does, and the nodes bring ROS in themselves.

With --nodes only those nodes start: the graph split over hosts, each host launching its part
with the same flags (docs/guides/hil.md, "Two computers"); a part without the plant runs
until a signal (exit 130/143 then) or until one of its nodes ends.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shlex
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from fowt_control.design import load_gains
from fowt_control.laws import NODE_LAWS, describe
from fowt_msgs_py import transport
from fowt_msgs_py.checks import InputError, check_number
from fowt_msgs_py.topics import COMMAND_AHEAD_S
from fowt_sim import child_process
from fowt_sim.commandline import Parser, fail, number
from fowt_sim.core.params import load_params, params_path
from fowt_sim.core.realtime import not_a_multiple
from fowt_sim.core.scenario import Scenario
from fowt_sim.nodes.plant.table import PLANT_PARAMETERS
from fowt_sim.nodes.runtime.spec import MODES
from fowt_sim.progress import Progress
from fowt_sim.run_arguments import (
    add_plant_arguments,
    add_scenario_arguments,
    resolve_plant_arguments,
    scenario_config,
)

PROG = "fowt launch"
DEFAULT_DOMAIN_ID = 42         # the project's own, away from the common 0
LOCKSTEP_LEAD = 0.5            # s: an open-loop controller's lead in lockstep (10 ticks at 0.05 s)

DISCOVERY_RANGES = ("LOCALHOST", "SUBNET", "OFF", "SYSTEM_DEFAULT")
SIGINT_GRACE = 5.0             # s a node gets to stop on SIGINT (the recorder drains, closes)
SIGTERM_GRACE = 3.0            # s after SIGTERM, before SIGKILL
KILL_WAIT = 5.0                # s for a group to be gone after SIGKILL
# s a node that has not printed its first line gets: it keeps a stop that comes while it
# imports (nodes/runtime/early_stop) and ends once it is up, which takes seconds under load
STARTING_GRACE = 30.0
# the recorder closes its file within 2 s of SIGINT (recorder_node.STOP_BUDGET), then ends
# its ROS side, which takes seconds on a loaded machine: killing it then would call a
# complete recording a failure
RECORDER_SIGINT_GRACE = 15.0
PROGRESS_PERIOD = 1.0         # s wall between the plant's progress lines
RECORDER_READY_TIMEOUT = 10.0  # s to wait for the recorder's first line before starting the rest
# exit statuses of a node stopped by us that count as a clean stop
CLEAN_STOP = {0, 130, 143, -signal.SIGINT, -signal.SIGTERM}
MODULES = {
    "recorder": "fowt_sim.nodes.recorder_node",
    "disturbance": "fowt_sim.nodes.disturbance_node",
    "controller": "fowt_control.nodes.controller_node",
    "plant": "fowt_sim.nodes.plant_node",
    "plant+controller": "fowt_control.nodes.container",
}
NODES = ("plant", "disturbance", "controller", "recorder")     # what --nodes selects from


def add_exchange_arguments(p) -> None:
    """How often the nodes exchange messages, and how far ahead the open-loop inputs go."""
    p.add_argument("--exchange-period", type=number(0, 10.0, unit="s"), default=0.0, metavar="S",
                   help="period of the messages between the nodes: plant outputs, /clock, wave and "
                        "wind (each disturbance sample held until the next) [s]; a multiple of --dt "
                        "that divides --control-period; the plant still steps at --dt "
                        "(default: --dt, every step)")
    p.add_argument("--disturbance-lead", type=number(0, 10.0, unit="s"), default=None, metavar="S",
                   help="fast/lockstep: how far ahead of the plant's /clock the disturbance node "
                        "publishes wave and wind [s] (the node's `lead`, default 0.5; the plant files "
                        "them by stamp, so the run is the same for any lead; 0: each sample only when "
                        "the plant reaches its step, a round trip through the disturbance every step)")
    p.add_argument("--controller-lead", type=number(0, COMMAND_AHEAD_S, unit="s"), default=None,
                   metavar="S",
                   help="lockstep, open-loop controllers (chirp, nominal, off): how far ahead of the "
                        "plant's stamp the controller publishes its commands [s] (default "
                        f"{LOCKSTEP_LEAD:g}; the plant files them by stamp, so the run is the same for "
                        "any lead; 0: each command only once the plant published its step, a round "
                        "trip every tick)")


def _plant_range(name: str, unit: str = "s"):
    """The flag's range is the plant parameter's, from the plant's table (one place)."""
    spec = PLANT_PARAMETERS[name]
    return number(spec.low, spec.high, unit=unit)


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog=PROG, description="Start disturbance + plant + controller (+ recorder) "
                "as separate processes and stop them cleanly.")
    p.add_argument("--mode", choices=MODES, required=True)
    p.add_argument("--duration", type=number(0, 1e6, low_open=True, unit="s"), required=True, metavar="S",
                   help="simulated time [s]; the run ends when the plant has done it")
    p.add_argument("--controller", choices=(*NODE_LAWS, "none"),
                   default=None,
                   help=f"control law (default pd; chirp with --excitation chirp): {describe(NODE_LAWS)}; "
                        "none: start no controller, the commands come from elsewhere (a "
                        "hardware-in-the-loop rig)")
    p.add_argument("--control-period", type=number(0, 10.0, low_open=True, unit="s"), default=0.05,
                   metavar="S",
                   help="controller period [s] (default 0.05)")
    p.add_argument("--dt", type=_plant_range("dt"), default=None, metavar="S",
                   help="plant step [s] (default 0.01; with --plant openfast the deck's DT, which "
                        "must divide it)")
    add_plant_arguments(p)
    add_exchange_arguments(p)
    p.add_argument("--real-time-factor", type=_plant_range("real_time_factor", unit=""), default=0.0,
                   metavar="X",
                   help="fast mode: target speed-up, 0 = as fast as possible (default)")
    p.add_argument("--command-timeout", type=_plant_range("command_timeout"),
                   default=PLANT_PARAMETERS["command_timeout"].default, metavar="S",
                   help="plant watchdog: fall back to nominal actuators after S [s] without commands")
    p.add_argument("--allow-fallback", action="store_true",
                   help="lockstep: succeed even when the plant ran steps on the watchdog fallback "
                        "(the run is then not deterministic; by default that fails the run)")
    p.add_argument("--params", default=None, metavar="FILE",
                   help="model parameter file (default: the bundled NREL 5-MW ITI barge)")
    p.add_argument("--pd-gains", default=None, metavar="FILE",
                   help="pd, rosco+pd: the PD's gains from this file (fowt design --gains; default: "
                        "the PD designed on the parameter file)")
    p.add_argument("--compose", action="store_true",
                   help="run the controller in the plant's process (fowt_control container): the "
                        "plant -> controller -> plant round trip takes Fast DDS's intra-process "
                        "path; the disturbance and the recorder keep their own processes")
    p.add_argument("--record", default=None, metavar="FILE.mcap", help="record every topic to FILE")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --record file")
    p.add_argument("--domain-id", type=number(0, transport.MAX_DOMAIN_ID, integer=True), default=None,
                   metavar="N",
                   help=f"ROS_DOMAIN_ID (default: $ROS_DOMAIN_ID, else {DEFAULT_DOMAIN_ID})")
    p.add_argument("--discovery-range", choices=DISCOVERY_RANGES, default="LOCALHOST",
                   help="ROS_AUTOMATIC_DISCOVERY_RANGE (default LOCALHOST: this host only; "
                        "SUBNET to reach a hardware-in-the-loop rig)")
    add_host_arguments(p)
    p.add_argument("--timeout", type=number(0, unit="s"), default=0.0, metavar="S",
                   help="wall-clock limit [s]: stop and fail if the run takes longer (0: none)")
    p.add_argument("--quiet", action="store_true",
                   help="no progress bar (on a terminal) or progress lines (every few seconds otherwise)")
    p.add_argument("--print-commands", action="store_true",
                   help="validate, print the environment and the node commands, start nothing")
    add_scenario_arguments(p)
    return p


def add_host_arguments(p) -> None:
    """--nodes and --transport: a graph split over hosts (docs/guides/hil.md)."""
    p.add_argument("--nodes", type=_node_list, default=None, metavar="A,B",
                   help="start only these of plant, disturbance, controller, recorder (default: "
                        "all the run needs); the rest run on another host with the same flags")
    p.add_argument("--transport", choices=transport.TRANSPORTS, default="default",
                   help="udp: Fast DDS over UDPv4 only, with the bundled profile that repairs a lost "
                        "sample in milliseconds (fowt_msgs_py/fastdds_udp.xml), for a graph split "
                        "over hosts; default: Fast DDS's own (shared memory on one host) with a 50 ms "
                        "heartbeat (fowt_msgs_py/fastdds_local.xml; a profile file your environment "
                        "names is kept)")


@dataclass
class Child:
    name: str
    argv: list[str]
    proc: subprocess.Popen | None = None
    threads: list[threading.Thread] = field(default_factory=list)
    first_line: threading.Event = field(default_factory=threading.Event)
    stopping: bool = False          # we asked it to stop: its exit status is not its own failure
    killed: bool = False
    failure: str = ""
    verdict: str = ""               # why the node says it failed (its closing line), if it did


# ---------------------------------------------------------------------------- validation


def _node_list(text: str) -> tuple[str, ...]:
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    unknown = [n for n in names if n not in NODES]
    if unknown or not names:
        raise argparse.ArgumentTypeError(f"{','.join(unknown) or repr(text)}: a comma-separated list "
                                         f"of {', '.join(NODES)}")
    return names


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


def domain_id_of(args) -> int:
    """--domain-id, else $ROS_DOMAIN_ID, else DEFAULT_DOMAIN_ID."""
    if args.domain_id is not None:
        return args.domain_id
    text = os.environ.get("ROS_DOMAIN_ID", "").strip()
    if not text:
        return DEFAULT_DOMAIN_ID
    try:
        value = int(text)
    except ValueError:
        value = text
    return check_number("ROS_DOMAIN_ID", value, 0, transport.MAX_DOMAIN_ID, integer=True)


def _openfast(args) -> None:
    """--plant openfast: the deck, its step; the run folder beside --record by default."""
    if args.plant == "openfast" and args.openfast_run_dir is None and args.record:
        args.openfast_run_dir = str(Path(args.record).with_suffix(".openfast"))
    resolve_plant_arguments(args)     # InputError naming the flag: a bad deck, step or library


def _check_selection(args) -> None:
    """--nodes against the run: a node the run has, the recorder exactly with --record."""
    if args.nodes is None:
        return
    if ("recorder" in args.nodes) != bool(args.record):
        raise InputError("--nodes: the recorder runs where --record is given: name both or neither")
    why_absent = {"controller": "--controller none", "disturbance": "--plant openfast"}
    absent = sorted(set(args.nodes) - set(run_nodes(args)))
    if absent:
        raise InputError(f"--nodes {absent[0]}: this run has no {absent[0]} ({why_absent[absent[0]]})")
    if args.compose and not {"plant", "controller"} <= set(args.nodes):
        raise InputError("--compose runs plant and controller in one process: --nodes needs both")


def validate(args) -> tuple[str, int]:
    """Check every value; return (absolute parameter file, domain id). Raises InputError."""
    _openfast(args)
    grids = [("--control-period", args.control_period, args.dt, "--dt")]
    if args.exchange_period:
        grids += [("--exchange-period", args.exchange_period, args.dt, "--dt"),
                  ("--control-period", args.control_period, args.exchange_period, "--exchange-period")]
    for grid in grids:
        reason = not_a_multiple(*grid)
        if reason:
            raise InputError(reason)
    if args.real_time_factor > 0 and args.mode != "fast":
        raise InputError("--real-time-factor applies to --mode fast only")
    if args.controller_lead is not None and args.mode != "lockstep":
        raise InputError("--controller-lead applies to --mode lockstep only (a fast or realtime plant "
                         "holds the newest command it has)")
    if args.excitation != "none":
        if args.controller not in (None, "chirp"):
            raise InputError(f"--excitation {args.excitation} drives the actuators open loop: it "
                             f"needs --controller chirp, not {args.controller}")
        args.controller = "chirp"
    args.controller = args.controller or "pd"
    if args.compose and args.controller == "none":
        raise InputError("--compose puts the controller in the plant's process: it needs a "
                       "controller, not --controller none")
    _check_selection(args)
    for flag in ("wave_file", "wind_file"):
        if getattr(args, flag):
            path = Path(getattr(args, flag))
            if not path.is_file():
                raise InputError(f"--{flag.replace('_', '-')}: {path} is not a file")
            setattr(args, flag, str(path.resolve()))     # the nodes run in another cwd
    Scenario(scenario_config(args, args.duration), load_params(args.params))
    if args.pd_gains:
        load_gains(args.pd_gains)                       # refused here, before anything starts
        args.pd_gains = str(Path(args.pd_gains).resolve())
    if args.record:
        out = Path(args.record)
        if not out.parent.resolve().is_dir():
            raise InputError(f"--record: directory {out.parent} does not exist")
        if out.exists() and not args.overwrite:
            raise InputError(f"--record: {out} exists (add --overwrite to replace it)")
    return str(params_path(args.params).resolve()), domain_id_of(args)


# ---------------------------------------------------------------------------- the graph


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
    from fowt_msgs_py import topics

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


def build_children(args, params_file: str) -> list[Child]:
    """The node commands of this host (--nodes), in run_nodes' order."""
    params = node_parameters(args, params_file)
    names = [n for n in run_nodes(args) if args.nodes is None or n in args.nodes]
    if args.compose:
        names[-2:] = ["plant+controller"]
    children = []
    for name in names:
        argv = [sys.executable, "-m", MODULES[name]]
        if name == "recorder":
            argv += ["-o", str(Path(args.record).resolve())] + (["--overwrite"] if args.overwrite else [])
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


# ---------------------------------------------------------------------------- supervision

_print_lock = threading.Lock()
_progress = Progress("", quiet=True)    # of the run being supervised: its bar steps aside for lines


def say(text: str, stream=None) -> None:
    with _print_lock, _progress.printing():
        print(f"[launch] {text}", file=stream or sys.stdout, flush=True)


# What a node's closing line says about a guarantee it broke (plant_node, runtime.outbox.Outbox)
VERDICT = re.compile(r"not deterministic: \d+ steps on fallback|lost: [^;]*")
# The plant's progress line (plant_node, `progress_period`): drawn as the bar, not echoed
PROGRESS = re.compile(r"progress: ([\d.]+) s simulated of ([\d.]+) s, (real-time factor [\d.]+)")


def _pump(child: Child, pipe, stream) -> None:
    prefix = f"[{child.name}] "
    for raw in iter(pipe.readline, b""):
        child.first_line.set()
        line = raw.decode(errors="replace").rstrip("\n")
        found = VERDICT.findall(line)
        if found:
            child.verdict = "; ".join(found)
        progress = PROGRESS.search(line) if "plant" in child.name.split("+") else None
        if progress:
            with _print_lock:
                _progress.update(float(progress[1]), progress[3])
            continue
        with _print_lock, _progress.printing():
            stream.write(prefix + line + "\n")
            stream.flush()
    pipe.close()


def start(child: Child, env: dict) -> None:
    # own process group and session; ended by the kernel if this supervisor dies (SIGKILL)
    child.proc = child_process.popen(child.argv, env=env, stdin=subprocess.DEVNULL,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    for pipe, stream in ((child.proc.stdout, sys.stdout), (child.proc.stderr, sys.stderr)):
        t = threading.Thread(target=_pump, args=(child, pipe, stream), daemon=True)
        t.start()
        child.threads.append(t)
    say(f"started {child.name} (pid {child.proc.pid})")


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
        return True
    except ProcessLookupError:
        return False
    except PermissionError:
        return True


def _alive(child: Child) -> bool:
    """The node or anything it started in its process group is still running."""
    if child.proc is None:
        return False
    return child.proc.poll() is None or _group_alive(child.proc.pid)


def _killed(child: Child, shm_removed: int) -> None:
    child.killed = True
    child.failure = child.failure or "did not stop on SIGINT or SIGTERM: killed"
    say(f"{child.name}: did not stop, killed (removed {shm_removed} shared-memory files)", sys.stderr)


def stop(children: list[Child], sigint_grace=SIGINT_GRACE, sigterm_grace=SIGTERM_GRACE,
         recorder_grace=RECORDER_SIGINT_GRACE) -> None:
    """SIGINT, SIGTERM, SIGKILL; the nodes first, the recorder after them."""
    nodes = [c for c in children if c.name != "recorder"]
    last = [c for c in children if c.name == "recorder"]
    for group, grace in ((nodes, sigint_grace), (last, recorder_grace)):
        alive = [c for c in group if _alive(c)]
        if not all(c.first_line.is_set() for c in alive):
            grace = max(grace, STARTING_GRACE)
        for c in alive:
            c.stopping = c.stopping or c.proc.poll() is None
        ends = child_process.stop_groups([c.proc for c in alive], wait=(grace, sigterm_grace, KILL_WAIT))
        for c, end in zip(alive, ends):
            if end.signal == signal.SIGKILL:
                _killed(c, end.shm_removed)
    for c in children:
        if c.proc is None:
            continue
        c.proc.wait()
        for t in c.threads:
            t.join(timeout=2.0)
        rc = c.proc.returncode
        if not c.failure and c.stopping and rc not in CLEAN_STOP:
            c.failure = f"exited with status {rc} while stopping" + _because(c)


def _because(child: Child) -> str:
    for t in child.threads:         # its last lines are read before they are quoted
        t.join(timeout=2.0)
    return f": {child.verdict}" if child.verdict else ""


def supervise(children: list[Child], env: dict, timeout: float = 0.0,
              progress: Progress | None = None) -> int:
    """Start the children, wait for the plant to finish, stop them all; the exit status.
    `progress`: shows the plant's progress lines (its bar or lines on stderr)."""
    global _progress
    interrupted = {"signal": 0}
    _progress = progress or _progress

    def on_signal(signum, frame):
        interrupted["signal"] = interrupted["signal"] or signum

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    t0 = time.monotonic()
    try:
        _start_all(children, env, interrupted)
        _watch_plant(children, timeout, t0, interrupted)
        if interrupted["signal"]:
            say(f"{signal.Signals(interrupted['signal']).name}: stopping every node")
    finally:
        with _print_lock:
            _progress.close()
            _progress = Progress("", quiet=True)
        stop(children)      # also when starting one failed: none of them is left behind
        for s, h in old.items():
            signal.signal(s, h)
    failed = [c for c in children if c.failure]
    for c in failed:
        say(f"FAILED {c.name}: {c.failure}", sys.stderr)
    if failed:
        say(f"failed: {', '.join(c.name for c in failed)}", sys.stderr)
        # status 2 from every failed node: each refused its configuration at start (e.g. an
        # OpenFAST deck that OpenFAST does not accept, its message above): bad input, as ours
        return 2 if all(c.proc is not None and c.proc.returncode == 2 for c in failed) else 1
    if interrupted["signal"]:
        return 128 + interrupted["signal"]
    say(f"done in {time.monotonic() - t0:.1f} s wall")
    return 0


def _start_all(children: list[Child], env: dict, interrupted: dict) -> None:
    """Start the children in order until a signal; a recorder first gets its subscriptions up."""
    for child in children:
        if interrupted["signal"]:
            return
        start(child, env)
        if child.name == "recorder":
            # its subscriptions should exist before the first message is published
            deadline = time.monotonic() + RECORDER_READY_TIMEOUT
            while (not child.first_line.wait(0.05) and child.proc.poll() is None
                   and time.monotonic() < deadline and not interrupted["signal"]):
                pass
            if child.proc.poll() is not None:
                child.failure = f"exited with status {child.proc.returncode} at start"
                return


def _watch_plant(children: list[Child], timeout: float, t0: float, interrupted: dict) -> None:
    """Until the plant exits (where it runs here), a child fails, --timeout passes or a signal
    comes."""
    plant = next((c for c in children if "plant" in c.name.split("+")), None)
    while not interrupted["signal"] and not any(c.failure for c in children):
        if plant is not None and plant.proc is not None and plant.proc.poll() is not None:
            rc = plant.proc.returncode
            if rc == 0:
                say("plant finished the duration")
            else:
                plant.failure = f"exited with status {rc}" + _because(plant)
            return
        for c in children:
            if c is not plant and c.proc is not None and c.proc.poll() is not None:
                c.failure = f"exited with status {c.proc.returncode} before the plant finished"
        if timeout and time.monotonic() - t0 > timeout:
            (plant or children[0]).failure = f"did not finish within --timeout {timeout:g} s"
            return
        time.sleep(0.05)


def launch_main(argv=None) -> int:
    """The `fowt launch` command. Returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args = build_parser().parse_args(argv)
        params_file, domain_id = validate(args)
    except InputError as exc:     # a flag value or file that makes the run impossible
        return fail(PROG, exc)
    except SystemExit as exc:       # --help
        return int(exc.code or 0)
    env = child_env(domain_id, args.discovery_range, transport_name=args.transport)
    children = build_children(args, params_file)
    if not args.print_commands and transport.domain_in_use(domain_id):
        say(f"warning: ROS_DOMAIN_ID={domain_id} already has a DDS participant on this host; a second "
            f"graph there mixes its topics with this one's: --domain-id "
            f"{transport.free_domain(domain_id)} is free")
    if args.print_commands:
        print(format_commands(children, env))
        return 0
    say(f"mode {args.mode}, {args.duration:g} s, plant {args.plant}, controller {args.controller}, "
        f"ROS_DOMAIN_ID={domain_id}, discovery {args.discovery_range}, transport {args.transport}"
        + (f", nodes {','.join(c.name for c in children)}" if args.nodes else "")
        + (f", recording to {args.record}" if args.record else ""))
    return supervise(children, env, args.timeout, Progress(PROG, args.duration, "s simulated", args.quiet))


if __name__ == "__main__":
    sys.exit(launch_main())
