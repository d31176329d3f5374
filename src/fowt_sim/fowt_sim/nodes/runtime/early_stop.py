"""A stop asked for while a node process is still importing (rclpy, numpy, scipy: seconds on a
loaded machine) is kept, not fatal.

Until `process.StopFlag` (or the recorder's and replayer's own handlers) exists, SIGINT would
end the node with a KeyboardInterrupt traceback and SIGTERM without any cleanup. The
`__init__` of fowt_sim.nodes (which fowt_control.nodes imports first) calls
`install_if_node_main()` before anything heavy is imported: in a node process it installs
a handler that only records the signal, which the stop handler adopts (`hand_over`) when
main() creates it, so the node starts, sees the stop at once and shuts down as on any stop.
Any other process importing the nodes (pytest, `fowt record`) keeps its own handlers. Only
the standard library here.
"""

from __future__ import annotations

import os
import select
import signal
import stat
import sys
from pathlib import Path

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
# the node console scripts (setup.py of fowt_sim and fowt_control; `ros2 run`, the launch file)
NODE_SCRIPTS = frozenset({"plant", "disturbance", "recorder", "replayer", "controller", "container"})

_pending: list[int] = []
_parent: int | None = None        # the parent when the handler was installed: the process's start
_saved: dict = {}                 # the handlers install() replaced (Python's own, in a node)


def _main_is_a_node() -> bool:
    # While Python locates the module of `python -m <module>`, argv[0] is "-m" and only that
    # module's packages are imported: the caller, a node package, holds it.
    return sys.argv[:1] == ["-m"] or Path(sys.argv[0] if sys.argv else "").name in NODE_SCRIPTS


def _record(signum, _frame) -> None:
    _pending.append(signum)


def install_if_node_main() -> None:
    """Record SIGINT/SIGTERM from here on, if this process runs a node."""
    if _main_is_a_node():
        install()


def install() -> None:
    """Record SIGINT/SIGTERM from here on (idempotent), saving the handlers it replaces."""
    global _parent
    if _parent is None:
        _parent = os.getppid()
        _saved.update({sig: signal.signal(sig, _record) for sig in STOP_SIGNALS})


def hand_over(handler) -> dict:
    """Install `handler(signum, frame)` for SIGINT and SIGTERM, then call it for each stop
    signal received before it, in order (installed first, so that none falls between).
    Returns the handlers to restore afterwards: those it replaced, the recording one
    replaced by what was there before install() (so that a later stop is not swallowed)."""
    replaced = {sig: signal.signal(sig, handler) for sig in STOP_SIGNALS}
    while _pending:
        handler(_pending.pop(0), None)
    return {sig: _saved[sig] if old is _record else old for sig, old in replaced.items()}


def release() -> None:
    """The handlers install() replaced again, for a node script's path that runs no node
    (`recorder --repair`): a stop recorded meanwhile ends the process now, by that signal
    and without a traceback. A no-op where nothing was installed."""
    if _parent is None:
        return
    for sig, old in _saved.items():
        signal.signal(sig, old)
    if _pending:
        signal.signal(_pending[0], signal.SIG_DFL)
        os.kill(os.getpid(), _pending[0])


def finished(restore: dict) -> None:
    """The stop handler's work is done. In a node process (install ran), stop signals are
    ignored from here on: Python's finalization restores their default action, and the tail
    of a burst would kill the process as it exits (status -15, not its own). Elsewhere (`fowt
    record` in the fowt command's process) the handlers in `restore` come back."""
    if _parent is None:
        for sig, old in restore.items():
            signal.signal(sig, old)
        return
    for sig in STOP_SIGNALS:
        signal.signal(sig, signal.SIG_IGN)


def parent() -> int:
    """The process's parent at its start: one that died during the imports is not mistaken
    for the parent (the orphan guard compares with it)."""
    return os.getppid() if _parent is None else _parent


def orphaned() -> bool:
    """Whether the parent this process started with is gone; then also `leave_dead_pipes`.
    Safe in a signal handler."""
    gone = os.getppid() != parent()
    if gone:
        leave_dead_pipes()
    return gone


def closing_line(text: str, file=None) -> None:
    """A node's line after its stop (what it wrote, how it closed): printed, or, where the
    reader of that pipe died meanwhile (its launcher killed between the stop and this line),
    the pipe left for /dev/null: the work is done, a reader that is gone is not a failure."""
    file = sys.stdout if file is None else file
    try:
        print(text, file=file, flush=True)
    except BrokenPipeError:
        leave_dead_pipes()


def leave_dead_pipes() -> None:
    """stdout and stderr, where each is a pipe whose reader has gone (a killed launcher's), to
    /dev/null: a print must not end a shutdown nobody watches with BrokenPipeError. A file or
    a live reader keeps its output. System calls only, no lock: safe in a signal handler."""
    for fd in (1, 2):
        try:
            if not stat.S_ISFIFO(os.fstat(fd).st_mode):
                continue
            poller = select.poll()
            poller.register(fd, select.POLLOUT)
            if not any(events & select.POLLERR for _, events in poller.poll(0)):
                continue
            null = os.open(os.devnull, os.O_WRONLY)
            os.dup2(null, fd)
            os.close(null)
        except OSError:
            pass
