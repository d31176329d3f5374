"""fowt.launch.py's arguments, generated from `fowt launch`'s parser: the parser is the one
table of the launch surface (names, defaults, help, choices), so a flag added, renamed or
re-ranged there is the same under `ros2 launch`, and the launcher checks both alike."""

from __future__ import annotations

import argparse

from .options import build_parser

# Flags a `ros2 launch` user has no use for: launch draws no progress (the file passes
# --quiet), prints no node commands and keeps no wall-clock limit of its own.
NOT_LAUNCH_ARGUMENTS = ("help", "quiet", "print_commands", "timeout")
# The launch file's defaults for the two flags fowt launch requires.
LAUNCH_DEFAULTS = {"mode": "lockstep", "duration": "600.0"}
# These set the nodes' environment under launch ('' keeps the shell's), not a flag.
ENVIRONMENT_ARGUMENTS = ("domain_id", "discovery_range")
TRUE = ("1", "true", "yes")


def _launch_actions() -> list[tuple[str, argparse.Action]]:
    # argparse has no public list of a parser's arguments; `_actions` is the documented
    # attribute every argparse extension reads.
    actions = [a for a in build_parser()._actions
               if a.option_strings and a.dest not in NOT_LAUNCH_ARGUMENTS]
    # `params_file`, the ROS 2 name of a parameter file, is the launch name of --params
    return [("params_file" if a.dest == "params" else a.dest, a) for a in actions]


def _is_switch(action: argparse.Action) -> bool:
    return isinstance(action, argparse._StoreTrueAction)


def _default(name: str, action: argparse.Action) -> str:
    if name in LAUNCH_DEFAULTS:
        return LAUNCH_DEFAULTS[name]
    if _is_switch(action):
        return "false"
    if action.default is None or name in ENVIRONMENT_ARGUMENTS:
        return ""                   # the launcher's (or the shell's) own default
    return str(action.default)


def launch_arguments() -> list[tuple[str, str, str]]:
    """(name, default, description) of every launch argument, in the parser's order."""
    out = []
    for name, action in _launch_actions():
        choices = f" ({' | '.join(map(str, action.choices))})" if action.choices else ""
        out.append((name, _default(name, action), (action.help or "") + choices))
    return out


def launch_flags(values: dict[str, str]) -> list[str]:
    """The launch arguments' values as `fowt launch` flags (empty ones left out)."""
    argv = []
    for name, action in _launch_actions():
        value = str(values.get(name, ""))
        if value == "" or name in ENVIRONMENT_ARGUMENTS:
            continue
        flag = action.option_strings[0]
        if _is_switch(action):
            argv += [flag] if value.lower() in TRUE else []
        else:
            argv += [flag, value]
    return argv
