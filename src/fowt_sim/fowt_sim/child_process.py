"""Child processes that end when the process that started them ends, however it ends.

`popen` starts a child in a session (and process group) of its own, so that a normal stop
signals the group and a Ctrl-C in the terminal reaches only the parent, and asks the kernel
(Linux `PR_SET_PDEATHSIG`) to send the child `death_signal` when its parent dies: a parent
killed with SIGKILL cannot stop its children itself, and a node left behind (parent PID 1)
would keep a lockstep loop spinning on its domain. Used by `fowt launch` and by the test
fixtures. No rclpy here.
"""

from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import sys
import threading

PR_SET_PDEATHSIG = 1        # <linux/prctl.h>
# Resolved before any fork: the child between fork and exec only calls it.
_prctl = getattr(ctypes.CDLL(None, use_errno=True), "prctl", None) if sys.platform == "linux" else None


def _die_with(parent: int, sig: int):
    """The child's pre-exec step: `sig` on the parent's death, also if it died already."""
    def preexec() -> None:
        if _prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0) != 0:
            raise OSError(ctypes.get_errno(), "prctl(PR_SET_PDEATHSIG) failed")
        if os.getppid() != parent:      # the parent died before prctl: no signal would come
            os._exit(128 + int(sig))
    return preexec


def popen(argv, death_signal: int = signal.SIGTERM, **kwargs) -> subprocess.Popen:
    """subprocess.Popen(argv, **kwargs) in a new session, sent `death_signal` when this process
    ends. SIGTERM (the default) lets a node close its files and shared memory; the kernel
    sends it when the *thread* that forked exits, so only the main thread may start children.
    """
    if threading.current_thread() is not threading.main_thread():
        raise RuntimeError("child_process.popen: start child processes from the main thread "
                           "(the death signal follows the thread that forked)")
    if _prctl is not None:
        kwargs["preexec_fn"] = _die_with(os.getpid(), death_signal)
    return subprocess.Popen(argv, start_new_session=True, **kwargs)
