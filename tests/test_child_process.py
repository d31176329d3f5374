"""fowt_sim.child_process.stop_groups: the one stop of a process group, on real children."""

import signal
import subprocess
import sys
import time

from fowt_sim import child_process
from fowt_sim.child_process import Stopped, stop_groups

# SIGINT's default action, not Python's KeyboardInterrupt: a child that heeds it ends in the
# kernel at once, not after a traceback and the interpreter's exit (over a second under load)
IGNORING = ("import signal, sys, time\n"
            "signal.signal(signal.SIGINT, signal.SIG_DFL)\n"
            "for name in sys.argv[1:]: signal.signal(getattr(signal, name), signal.SIG_IGN)\n"
            "print('up', flush=True)\n"
            "time.sleep(60)\n")


def _ignoring(*names: str) -> subprocess.Popen:
    """A child that ignores the signals `names`, once its handlers are in place."""
    proc = child_process.popen([sys.executable, "-c", IGNORING, *names], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline() == "up\n"
    proc.stdout.close()
    return proc


def test_a_child_that_ignores_sigint_ends_on_sigterm():
    proc = _ignoring("SIGINT")
    t0 = time.monotonic()
    assert stop_groups([proc], wait=(0.5, 10.0, 10.0)) == [Stopped(signal.SIGTERM, True, -signal.SIGTERM)]
    assert time.monotonic() - t0 < 10.0         # the SIGTERM's wait ends on the exit, not its ceiling


def test_a_child_that_ignores_sigint_and_sigterm_is_killed():
    proc = _ignoring("SIGINT", "SIGTERM")
    assert stop_groups([proc], wait=(0.5, 0.5, 10.0)) == [Stopped(signal.SIGKILL, True, -signal.SIGKILL)]
    assert not child_process.group_pids(proc.pid)


def test_groups_stop_together_each_on_its_own_signal():
    """Both get SIGINT at once: the one that heeds it is not held up by the other."""
    heeds, ignores = _ignoring(), _ignoring("SIGINT")
    t0 = time.monotonic()
    assert stop_groups([ignores, heeds], (signal.SIGINT, signal.SIGTERM), wait=(3.0, 10.0)) == [
        Stopped(signal.SIGTERM, True, -signal.SIGTERM), Stopped(signal.SIGINT, True, -signal.SIGINT)]
    assert time.monotonic() - t0 < 13.0


def test_an_ended_group_is_no_error_and_gets_no_signal():
    proc = child_process.popen([sys.executable, "-c", "pass"])
    proc.wait(timeout=60)
    assert stop_groups([proc, proc.pid]) == [Stopped(None, True, 0), Stopped(None, True, None)]


def test_a_group_not_ours_to_signal_is_waited_on(monkeypatch):
    """EPERM (a member of another user's) is no error: the group is still there, so it is said so."""
    def refused(pgid, sig):
        raise PermissionError(1, "Operation not permitted")

    proc = _ignoring()
    try:
        monkeypatch.setattr(child_process.os, "killpg", refused)
        end = stop_groups([proc], signals=(signal.SIGINT,), wait=0.2)
        assert end == [Stopped(signal.SIGINT, False, None)]
    finally:
        monkeypatch.undo()
        assert stop_groups([proc])[0].ended
