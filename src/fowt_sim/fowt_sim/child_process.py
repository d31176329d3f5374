"""Child processes that end when the process that started them ends, however it ends.

`popen` starts a child in a session (and process group) of its own, so that a normal stop
signals the group and a Ctrl-C in the terminal reaches only the parent, and asks the kernel
(Linux `PR_SET_PDEATHSIG`) to send the child `death_signal` when its parent dies: a parent
killed with SIGKILL cannot stop its children itself, and a node left behind (parent PID 1)
would keep a lockstep loop spinning on its domain. Used by `fowt launch` and by the test
fixtures. No rclpy here.

A child killed with SIGKILL cannot remove its Fast DDS shared-memory files: `shm_files` and
`owned_shm_segments` find them (the one scan of /proc for them) so the killer can.
"""

from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

PR_SET_PDEATHSIG = 1        # <linux/prctl.h>
SHM = Path("/dev/shm")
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


def group_pids(pgid: int) -> list[int]:
    """The processes of the process group `pgid`."""
    pids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            # the fields after the parenthesised command: state ppid pgrp ...
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        if int(fields[2]) == pgid:
            pids.append(int(stat.parent.name))
    return pids


def shm_files(pid: int, mapped: bool = True) -> set[Path]:
    """The Fast DDS files in /dev/shm (segments, port segments, their lock files and
    semaphores) process `pid` holds open and, with `mapped`, maps."""
    found = set()
    if mapped:
        try:
            maps = Path(f"/proc/{pid}/maps").read_text()
        except OSError:
            maps = ""
        for line in maps.splitlines():
            parts = line.split()
            if len(parts) >= 6 and parts[-1].startswith(f"{SHM}/") and "fastrtps" in parts[-1]:
                found.add(Path(parts[-1]))
    try:
        fds = list(Path(f"/proc/{pid}/fd").iterdir())
    except OSError:
        fds = []
    for fd in fds:
        try:
            target = Path(os.readlink(fd))
        except OSError:
            continue
        if target.parent == SHM and "fastrtps" in target.name:
            found.add(target)
    return found


def owned_shm_segments(pids) -> set[Path]:
    """The Fast DDS shared-memory segments these processes own.

    A participant keeps its own segment's lock file `/dev/shm/fastrtps_<id>_el` open;
    segments of other processes it only maps, and the shared port files
    (`fastrtps_port<N>`) belong to everyone, so neither is touched.
    """
    owned = set()
    for pid in pids:
        for path in shm_files(pid, mapped=False):
            name = path.name
            if name.startswith("fastrtps_") and name.endswith("_el") and not name.startswith("fastrtps_port"):
                base = name[:-3]
                owned |= {SHM / base, path, SHM / f"sem.{base}_mutex"}
    return owned
