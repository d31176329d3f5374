"""`fowt`: one command-line tool for the whole workflow.

Each subcommand lives in its own module with a `main(argv) -> int`; it is imported
only when asked for, so `fowt simulate` never loads rclpy or matplotlib.
"""

from __future__ import annotations

import importlib
import sys

from fowt_msgs_py.checks import InputError
from fowt_sim.commandline import fail, guarded

COMMANDS = {
    "simulate": ("fowt_control.commands.simulate", "main", "headless batch run of the model"),
    "analyze": ("fowt_control.commands.analyze", "main",
                "section 6: frequency, root-locus, pitch-loop, compare, sweep"),
    "launch": ("fowt_control.bringup.launcher", "launch_main", "start the ROS 2 graph as processes"),
    "record": ("fowt_sim.nodes.recorder_node", "record_main", "record topics to a rosbag2 MCAP"),
    "replay": ("fowt_sim.nodes.replayer_node", "replay_main", "publish an MCAP's messages again"),
    "identify": ("fowt_control.commands.identify", "identify_main", "ARX / OE identification"),
    "validate": ("fowt_control.commands.validate", "validate_main", "compare the model with a run"),
    "report": ("fowt_control.commands.report", "report_main", "HTML page of tables and figures"),
    "experiment": ("fowt_control.commands.experiment", "main",
                   "the paper's identification experiment end to end"),
    "design": ("fowt_control.commands.verify", "design_main",
               "section 6.2: the pitch PD designed on a model"),
    "verify": ("fowt_control.commands.verify", "verify_main",
               "the designed PD on OpenFAST, open loop beside (Fig. 14)"),
    "study": ("fowt_control.commands.study", "main", "a grid of runs into Parquet (local or Dask)"),
}


def usage() -> str:
    lines = ["usage: fowt COMMAND [options]   (fowt COMMAND --help for its options)", "", "commands:"]
    lines += [f"  {name:<11} {doc}" for name, (_, _, doc) in COMMANDS.items()]
    return "\n".join(lines)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(usage())
        return 0 if argv else 2
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        return fail("fowt", f"unknown command {name!r} (one of {', '.join(COMMANDS)})")
    # guarded from the import on: it takes seconds under load, and a Ctrl-C during it is the
    # same one line and 130 as one while the command runs
    return guarded(f"fowt {name}", _run, name, rest)


def _run(name: str, argv: list[str]) -> int:
    module, func, _ = COMMANDS[name]
    try:
        entry = getattr(importlib.import_module(module), func)
    except ImportError as exc:      # a package the command needs is not installed (rclpy, ...)
        raise InputError(f"not available ({exc})") from None
    return entry(argv)


if __name__ == "__main__":
    sys.exit(main())
