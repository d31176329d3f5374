"""The command-line convention every `fowt` command and node entry point keeps: a parser that
fails in one line, user errors (`InputError`) as one line on stderr with exit status 2, Ctrl-C
as one line and exit status 130; any other exception is a bug and stays a traceback; and the
one way a command that runs for long takes SIGINT and SIGTERM (`stop_signals`; a node's is
nodes.runtime.process.StopFlag).

In fowt_sim (ROS-free, below everything that has a command line) so that `fowt record` and
`fowt replay` here and the fowt_control commands share one convention.
"""

from __future__ import annotations

import argparse
import functools
import math
import os
import signal
import sys
import threading
from contextlib import contextmanager

from fowt_msgs_py.checks import InputError, verdict

INTERRUPTED = 130           # the shell's 128 + SIGINT
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
BROKEN_PIPE = 141           # the shell's 128 + SIGPIPE: `fowt simulate --json | head`


class Parser(argparse.ArgumentParser):
    def error(self, message):       # one clear line, exit status 2 (argparse prints usage too)
        raise InputError(message.removeprefix("argument "))


def split_ros_args(argv) -> tuple[list[str], list[str]]:
    """(the command's own arguments, `--ros-args ...` onward, which rclpy.init takes)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    cut = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    return argv[:cut], argv[cut:]


def fail(prog: str, error, status: int = 2) -> int:
    """Report an error (an exception or a text) as one line on stderr; return `status`."""
    text = str(error).strip()
    text = text.splitlines()[0] if text else type(error).__name__
    print(f"{prog}: error: {text}", file=sys.stderr, flush=True)
    return status


def number(low: float = -math.inf, high: float = math.inf, *, low_open: bool = False,
           high_open: bool = False, integer: bool = False, unit: str = ""):
    """argparse type: a finite number (an integer when `integer`) in the range, refused in the
    one message form of fowt_msgs_py.checks ('--dt: 0, need a finite number in (0, 1]')."""

    def parse(text):
        try:
            value = int(text) if integer else float(text)
        except ValueError:
            value = text
        why = verdict(value, low, high, low_open=low_open, high_open=high_open, integer=integer,
                      unit=unit)
        if why:
            raise argparse.ArgumentTypeError(why)
        return value

    parse.__name__ = "integer" if integer else "number"
    return parse


def guarded(prog: str, func, *args) -> int:
    """func(*args)'s exit status; an InputError is one line and 2, Ctrl-C one line and 130."""
    try:
        return int(func(*args) or 0)
    except InputError as exc:
        return fail(prog, exc)
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr, flush=True)
        return INTERRUPTED
    except BrokenPipeError:
        # the reader of stdout is gone: end quietly, as a shell tool does; stdout goes to
        # /dev/null so that the interpreter's own flush at exit finds no pipe to fail on
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return BROKEN_PIPE


@contextmanager
def stop_signals(handler):
    """Inside the block SIGINT and SIGTERM go to handler(signum, frame) — also a SIGINT that a
    background start inherited as ignored (`nohup fowt study ... &`); the caller's handlers are
    back after. Outside the main thread (where Python sets no handler) nothing changes."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {sig: signal.signal(sig, handler) for sig in STOP_SIGNALS}
    try:
        yield
    finally:
        for sig, previous in old.items():     # (None: a handler not set from Python)
            signal.signal(sig, signal.SIG_DFL if previous is None else previous)


def interrupt(signum, frame):
    """A stop_signals handler: stop as Ctrl-C does (KeyboardInterrupt: `guarded` makes it 130)."""
    raise KeyboardInterrupt


def command(prog: str):
    """Decorator: run main(argv) guarded (one line and exit 2 for a user error). Keyword
    arguments go to main as they are (a caller in Python, such as fowt experiment, handing
    over what it already has)."""

    def wrap(func):
        @functools.wraps(func)
        def run(argv=None, **kwargs):
            return guarded(prog, lambda a: func(a, **kwargs), sys.argv[1:] if argv is None else list(argv))

        return run

    return wrap
