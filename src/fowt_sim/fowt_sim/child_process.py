"""Child processes that end when the process that started them ends, however it ends.

`popen` starts a child in a session (and process group) of its own, so that a normal stop
signals the group and a Ctrl-C in the terminal reaches only the parent, and asks the kernel
(Linux `PR_SET_PDEATHSIG`) to send the child `death_signal` when its parent dies: a parent
killed with SIGKILL cannot stop its children itself, and a node left behind (parent PID 1)
would keep a lockstep loop spinning on its domain. Used by `fowt launch` and by the test
fixtures. No rclpy here.

`stop_groups` is the one stop of such groups: SIGINT, SIGTERM, SIGKILL, each while the group
is still there. A child killed with SIGKILL cannot remove its Fast DDS shared-memory files:
`shm_files` and `owned_shm_segments` find them (the one scan of /proc for them) so the killer
(`stop_groups` among them) can.
"""

from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

PR_SET_PDEATHSIG = 1        # <linux/prctl.h>
SHM = Path("/dev/shm")
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGKILL)
GROUP_POLL = 0.05           # s between looks at a group whose leader has ended (no event to wait on)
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


def die_with_parent(death_signal: int = signal.SIGTERM) -> None:
    """In a worker process forked by a pool (its `initializer`): `death_signal` when the
    process that forked it ends, however it ends (a pool's own cleanup runs only when its
    parent exits through Python)."""
    if _prctl is not None:
        _die_with(os.getppid(), death_signal)()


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


class Stopped(NamedTuple):
    """How one group's stop went. `signal`: the last one sent (None: the group had ended before
    any); `ended`: the group is gone; `returncode`: its leader's, for a Popen (None for a bare
    process group id, or while it runs); `shm_removed`: the Fast DDS files of the processes a
    SIGKILL ended, which they could not remove themselves."""
    signal: int | None
    ended: bool
    returncode: int | None
    shm_removed: int = 0


def stop_groups(groups, signals=STOP_SIGNALS, wait: float | Sequence[float] = 5.0) -> list[Stopped]:
    """Stop the process groups `groups`: each signal of `signals` to every group still there,
    then at most `wait` s (one for all signals or one per signal) for them to end. A group is
    a Popen of ours (its leader is reaped) or the id of a group whose leader is not our child
    (one of ours would stay there as a zombie); a Popen reaped long before is better left
    out (once its group has emptied, its pid may be a stranger's group).

    All at once, not one after another: a stuck group does not delay the others' signals, and
    the worst case is the sum of the waits, not that times the number of groups. No threads:
    this also runs at interpreter exit. A group that has ended already, or ends between a look
    and the signal, is no error; nor is one not ours to signal (EPERM: it is waited on as any).
    """
    groups = list(groups)
    waits = [wait] * len(signals) if isinstance(wait, (int, float)) else list(wait)
    sent: dict[int, int] = {}
    removed = [0] * len(groups)
    left = [i for i, group in enumerate(groups) if not _gone_by(group, time.monotonic())]
    for sig, ceiling in zip(signals, waits, strict=True):
        for i in left:
            sent[i] = sig
            removed[i] += _signal_group(_pgid(groups[i]), sig)
        deadline = time.monotonic() + ceiling
        left = [i for i in left if not _gone_by(groups[i], deadline)]
    return [Stopped(sent.get(i), i not in left, None if isinstance(g, int) else g.returncode, removed[i])
            for i, g in enumerate(groups)]


def _pgid(group) -> int:
    return group if isinstance(group, int) else group.pid


def _signal_group(pgid: int, sig: int) -> int:
    """`sig` to the group; with SIGKILL, the Fast DDS files its processes own removed (found
    before the kill, while their /proc entries last): how many."""
    segments = owned_shm_segments(group_pids(pgid)) if sig == signal.SIGKILL else set()
    try:
        os.killpg(pgid, sig)
    except (ProcessLookupError, PermissionError):   # ended meanwhile / not ours: the wait tells
        pass
    for path in segments:
        path.unlink(missing_ok=True)
    return len(segments)


def _gone_by(group, deadline: float) -> bool:
    """The group has ended by `deadline` (time.monotonic()), waited for until then. A Popen's
    leader is waited on (reaped: a zombie still counts in its group); the rest of the group,
    not our children, can only be looked at."""
    if not isinstance(group, int):
        try:
            group.wait(timeout=max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            return False
    while group_pids(_pgid(group)):
        if time.monotonic() >= deadline:
            return False
        time.sleep(GROUP_POLL)
    return True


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
    """The Fast DDS shared-memory files these processes own: their segments and the ports
    they listen on.

    A participant keeps the lock file `_el` of its own segment (`/dev/shm/fastrtps_<id>_el`)
    and of each port it listens on (`fastrtps_port<N>_el`) open; the segments of other
    processes and the ports it sends to it only maps, so those are not touched.
    """
    owned = set()
    for pid in pids:
        for path in shm_files(pid, mapped=False):
            name = path.name
            if name.startswith("fastrtps_") and name.endswith("_el"):
                base = name[:-3]
                owned |= {SHM / base, path, SHM / f"sem.{base}_mutex"}
    return owned
