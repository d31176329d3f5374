"""What the fowt subcommands share beyond the command-line convention of
fowt_sim.commandline: --heading, JSON output."""

from __future__ import annotations

import json
import sys

from fowt_sim.commandline import positive

# --heading wherever a command takes one: a finite angle, in deg.
HEADING = positive("heading", -360.0, 360.0, low_open=False)


def print_json(data) -> None:
    json.dump(data, sys.stdout, indent=2, default=float)
    sys.stdout.write("\n")
