"""`fowt launch`'s flags and every check made before anything starts (a bad flag, file or
combination: one InputError line, exit 2). Imports no rclpy."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from fowt_control.design import load_gains
from fowt_control.laws import NODE_LAWS, describe
from fowt_control.nodes.controller_table import CONTROLLER_PARAMETERS
from fowt_msgs_py import transport
from fowt_msgs_py.checks import InputError, check_number
from fowt_sim.commandline import Parser, number
from fowt_sim.core.params import load_params, params_path
from fowt_sim.core.realtime import not_a_multiple
from fowt_sim.core.scenario import Scenario
from fowt_sim.nodes.disturbance_table import DISTURBANCE_PARAMETERS
from fowt_sim.nodes.plant.table import PLANT_PARAMETERS
from fowt_sim.nodes.runtime.spec import MODES
from fowt_sim.recordings import read_recording
from fowt_sim.run_arguments import (
    add_plant_arguments,
    add_scenario_arguments,
    resolve_plant_arguments,
    scenario_config,
)

from .graph import LOCKSTEP_LEAD, NODES, run_nodes

PROG = "fowt launch"
DEFAULT_DOMAIN_ID = 42         # the project's own, away from the common 0
DISCOVERY_RANGES = ("LOCALHOST", "SUBNET", "OFF", "SYSTEM_DEFAULT")


def add_exchange_arguments(p) -> None:
    """How often the nodes exchange messages, and how far ahead the open-loop inputs go."""
    p.add_argument("--exchange-period", type=_node_range("publish_period"), default=0.0, metavar="S",
                   help="period of the messages between the nodes: plant outputs, /clock, wave and "
                        "wind (each disturbance sample held until the next) [s]; a multiple of --dt "
                        "that divides --control-period; the plant still steps at --dt "
                        "(default: --dt, every step)")
    p.add_argument("--disturbance-lead", type=_node_range("lead", table=DISTURBANCE_PARAMETERS), default=None,
                   metavar="S",
                   help=_node_help("lead", DISTURBANCE_PARAMETERS, "; 0: each sample only when the "
                                   "plant reaches its step, a round trip through the disturbance "
                                   "every step"))
    p.add_argument("--controller-lead", type=_node_range("lead", table=CONTROLLER_PARAMETERS), default=None,
                   metavar="S", help=_node_help("lead", CONTROLLER_PARAMETERS, default=LOCKSTEP_LEAD))


def _node_range(name: str, unit: str = "s", table=PLANT_PARAMETERS, low_open: bool = False):
    """The flag's range is its node parameter's, from the node's table (one place)."""
    spec = table[name]
    return number(spec.low, spec.high, unit=unit, low_open=low_open)


def _node_help(name: str, table=PLANT_PARAMETERS, extra: str = "", default=None) -> str:
    """The flag's help is its node parameter's description and default, from the node's table;
    `extra` what the flag adds, `default` where `fowt launch` sets another value than the node."""
    spec = table[name]
    return f"{spec.description}{extra} (default {spec.default if default is None else default:g})"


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
    p.add_argument("--control-period", type=_node_range("period", table=CONTROLLER_PARAMETERS, low_open=True),
                   default=CONTROLLER_PARAMETERS["period"].default,
                   metavar="S", help=_node_help("period", CONTROLLER_PARAMETERS))
    p.add_argument("--dt", type=_node_range("dt"), default=None, metavar="S",
                   help=_node_help("dt", extra="; with --plant openfast the deck's DT (the default "
                                   "there), which must divide it"))
    add_plant_arguments(p)
    add_exchange_arguments(p)
    p.add_argument("--real-time-factor", type=_node_range("real_time_factor", unit=""),
                   default=PLANT_PARAMETERS["real_time_factor"].default, metavar="X",
                   help=_node_help("real_time_factor"))
    p.add_argument("--command-timeout", type=_node_range("command_timeout"),
                   default=PLANT_PARAMETERS["command_timeout"].default, metavar="S",
                   help=_node_help("command_timeout", extra="; then the plant falls back to "
                                   "nominal actuators"))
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


def _node_list(text: str) -> tuple[str, ...]:
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    unknown = [n for n in names if n not in NODES]
    if unknown or not names:
        raise argparse.ArgumentTypeError(f"{','.join(unknown) or repr(text)}: a comma-separated list "
                                         f"of {', '.join(NODES)}")
    return names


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
    Scenario(scenario_config(args, args.duration), load_params(args.params), read_recording)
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
