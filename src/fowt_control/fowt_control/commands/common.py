"""What the fowt subcommands share beyond the command-line convention of
fowt_sim.commandline: --heading, scenario values, where a result goes (--plots, --json,
--summary), JSON output."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from fowt_msgs_py.checks import user_file
from fowt_msgs_py.transport import MAX_DOMAIN_ID, free_domain
from fowt_sim.commandline import number
from fowt_sim.core.scenario import RANGES


def scenario_value(name: str):
    """argparse type of a scenario value (hs, tp, gamma, wind, heading): its one allowed range."""
    low, high, unit = RANGES[name]
    return number(low, high, unit=unit)


# --heading wherever a command takes one: a finite angle, in deg.
HEADING = scenario_value("heading")
DOMAIN_ID = number(0, MAX_DOMAIN_ID, integer=True)     # --domain-id


def print_json(data) -> None:
    json.dump(data, sys.stdout, indent=2, default=float)
    sys.stdout.write("\n")


def output_arguments(p, plots: str) -> None:
    """--plots DIR (`plots` says what is drawn), --json, --summary FILE."""
    p.add_argument("--plots", metavar="DIR", help=f"write {plots} here")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--summary", metavar="FILE", help="also write the result as JSON here")


def write_summary(path, data: dict) -> None:
    """--summary FILE: the result as JSON (a file that cannot be written: one line)."""
    with user_file(path):
        Path(path).write_text(json.dumps(data, indent=2, default=float))


def graph_domain(args) -> int:
    """The ROS domain for the graphs a command launches one after another: --domain-id, else the
    first free one from $ROS_DOMAIN_ID (or the launcher's default) on, said on stderr — two runs
    of a command on one domain would take each other's messages."""
    # late: the launcher's options import the laws and the design, which only the commands
    # that launch a graph need
    from fowt_control.bringup.options import domain_id_of

    if args.domain_id is not None:
        return args.domain_id
    wanted = domain_id_of(args)
    did = free_domain(wanted)
    if did != wanted:
        print(f"ROS_DOMAIN_ID {wanted} has a DDS participant on this host: the graphs run on {did}",
              file=sys.stderr)
    return did
