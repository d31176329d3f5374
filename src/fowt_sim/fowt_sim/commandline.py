"""The command-line convention every `fowt` command and node entry point keeps: a parser that
fails in one line, user errors as one line on stderr with exit status 2.

In fowt_sim (ROS-free, below everything that has a command line) so that `fowt record` and
`fowt replay` here and the fowt_control commands share one convention.
"""

from __future__ import annotations

import argparse
import functools
import math
import sys

from .core.params import ParameterError


class CommandError(Exception):
    """A user error: printed as one line, exit code 2."""


class Parser(argparse.ArgumentParser):
    def error(self, message):       # one clear line, exit status 2 (argparse prints usage too)
        raise CommandError(message)


def split_ros_args(argv) -> tuple[list[str], list[str]]:
    """(the command's own arguments, `--ros-args ...` onward, which rclpy.init takes)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    cut = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    return argv[:cut], argv[cut:]


def fail(prog: str, exc: BaseException) -> int:
    """Report a user error as one line on stderr; the exit status 2."""
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    print(f"{prog}: error: {text}", file=sys.stderr)
    return 2


def positive(name: str, low: float = 0.0, high: float = math.inf, low_open: bool = True):
    """argparse type: a finite float in (low, high], or [low, high] when not low_open."""

    def parse(text):
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if not (math.isfinite(value) and (low < value if low_open else low <= value) and value <= high):
            raise argparse.ArgumentTypeError(
                f"{value} outside the allowed range {'(' if low_open else '['}{low}, {high}]")
        return value

    parse.__name__ = name
    return parse


def command(prog: str):
    """Decorator: run main(argv), turning user errors into one line on stderr and exit 2.
    Keyword arguments go to main as they are (a caller in Python, such as fowt experiment,
    handing over what it already has)."""

    def wrap(func):
        @functools.wraps(func)
        def run(argv=None, **kwargs):
            try:
                return func(sys.argv[1:] if argv is None else list(argv), **kwargs) or 0
            except (CommandError, ParameterError, ValueError, OSError, KeyError) as exc:
                return fail(prog, exc)
            except KeyboardInterrupt:
                print(f"{prog}: interrupted", file=sys.stderr)
                return 130

        return run

    return wrap
