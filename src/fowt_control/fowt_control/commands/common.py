"""What the fowt subcommands share beyond the command-line convention of
fowt_sim.commandline: --heading, JSON output."""

from __future__ import annotations

import json
import sys

from fowt_sim.commandline import number
from fowt_sim.core.scenario import RANGES


def scenario_value(name: str):
    """argparse type of a scenario value (hs, tp, gamma, wind, heading): its one allowed range."""
    low, high, unit = RANGES[name]
    return number(low, high, unit=unit)


# --heading wherever a command takes one: a finite angle, in deg.
HEADING = scenario_value("heading")


def print_json(data) -> None:
    json.dump(data, sys.stdout, indent=2, default=float)
    sys.stdout.write("\n")
