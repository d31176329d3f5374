"""Supervision of the plant's inputs: commands and disturbance samples filed by stamp,
whether their senders are present, the watchdog and its fallback.

The bookkeeping classes take no ROS; `InputSupervisor` is what the node's callbacks (the
executor thread) and its step loop (the main thread) share, behind one lock.
"""

from __future__ import annotations

import math
import threading
import time

from fowt_msgs_py import topics
from fowt_msgs_py.units import NS

from ..runtime.presence import Presence
from ..runtime.samples import StampBuffer

RESEND_PERIOD = 0.2        # s wall: how often a waiting lockstep plant re-announces its step


# What the plant says when a command arrives in each watchdog state; the first command too,
# so a rig's builder sees when a remote controller is in the loop.
CLOSED_LOOP = {"fallback": "commands resumed: closed loop", "waiting": "first command: closed loop"}


class CommandSupervisor:
    """Validated commands by stamp, the last good one, the watchdog (no ROS here).

    Ages are in the caller's clock: wall seconds in realtime, simulated otherwise.
    """

    def __init__(self, fallback: tuple[float, float], timeout: float):
        self.fallback = fallback
        self.timeout = timeout
        self.by_stamp: dict[int, tuple[float, float]] = {}
        self.last: tuple[float, float] | None = None
        self.last_stamp = -1
        self.last_time = -math.inf
        self.received = self.rejected = self.fallbacks = 0
        self.state = "waiting"          # waiting (none yet) | ok | fallback
        self.last_reason = ""

    def offer(self, stamp_ns: int, value: tuple[float, float] | None, now: float,
              reason: str = "") -> bool:
        self.received += 1
        if value is None:
            self.rejected += 1
            self.last_reason = reason
            return False
        self.by_stamp[stamp_ns] = value
        if len(self.by_stamp) > 256:
            for key in sorted(self.by_stamp)[:-128]:
                del self.by_stamp[key]
        if stamp_ns >= self.last_stamp:
            self.last, self.last_stamp, self.last_time = value, stamp_ns, now
        return True

    def current(self, now: float) -> tuple[tuple[float, float], str | None]:
        """The command to hold now and, when the watchdog state changes, what to say."""
        if self.last is not None and now - self.last_time <= self.timeout:
            said = CLOSED_LOOP.get(self.state)
            self.state = "ok"
            return self.last, said
        said = None
        if self.state == "ok":
            self.state = "fallback"
            self.fallbacks += 1
            said = (f"no command for {self.timeout:g} s: falling back to the operating point "
                    f"(blade pitch {self.fallback[0]:g} deg, torque {self.fallback[1]:g} kN*m)")
        return self.fallback, said

    def take(self, stamp_ns: int, now: float):
        """The command stamped exactly stamp_ns (lockstep), marking it fresh, or None."""
        value = self.by_stamp.pop(stamp_ns, None)
        if value is not None:
            self.last_time = max(self.last_time, now)
        return value

    def trip(self) -> str | None:
        """Lockstep: the sender has been absent for `timeout`."""
        if self.state != "fallback":
            self.state = "fallback"
            self.fallbacks += 1
            return (f"no controller for {self.timeout:g} s (no live publisher of the command): "
                    f"falling back to the operating point (blade pitch {self.fallback[0]:g} deg, "
                    f"torque {self.fallback[1]:g} kN*m)")
        return None


class InputSupervisor:
    """The inputs of step k: the command held over [t_k, t_k+1) and the disturbance for it.

    Lockstep waits for the ones stamped t_k as long as their sender is present (republishing
    step k every RESEND_PERIOD while it waits) and falls back only on absence (the start-up
    wait ends at a sender's first message, a refused command or one of another stamp too; for
    the wave and the wind each at its own: `Presence.heard`); realtime and fast take the
    newest (fast waits briefly for the stamped disturbance). `matched(topic)`
    counts the matched publishers of an input, `publishers(topic)` those in the graph;
    `spin_once()` is the shared executor when the step loop spins it itself, else None (the
    callbacks run in an executor thread and notify the conditions)."""

    def __init__(self, mode: str, fallback: tuple[float, float], timeout: float, default_wave,
                 default_wind: float, logger, stop, republish, matched, publishers, executor):
        self.mode, self.logger, self.stop = mode, logger, stop
        self.commands = CommandSupervisor(fallback, timeout)
        self.wave, self.wind = StampBuffer(), StampBuffer()
        self.default_wave, self.default_wind = default_wave, default_wind
        self.presence = {t.name: Presence() for t in (topics.WAVE, topics.WIND, topics.ACTUATOR_CMD)}
        self._republish, self._matched, self._publishers = republish, matched, publishers
        self._executor = executor
        # One lock, two conditions: a disturbance sample must not wake a wait for a command.
        self.lock = threading.RLock()
        self.got_disturbance = threading.Condition(self.lock)
        self.got_command = threading.Condition(self.lock)
        self.t0_ns = 0                 # stamp of step 0 (set when the step loop starts)
        self.held = self.commands.fallback
        self.command_fallback = self.disturbance_fallback = False
        self._wave_pub_seen, self._wave_pub_checked = False, -math.inf

    @property
    def on_fallback(self) -> bool:
        """The step about to run uses a fallback command or disturbance."""
        return self.command_fallback or self.disturbance_fallback

    # -- filed by the callbacks (executor thread)
    def wave_arrived(self, stamp_ns: int, value) -> None:
        self._disturbance_arrived(self.wave, topics.WAVE.name, stamp_ns, value)

    def wind_arrived(self, stamp_ns: int, value) -> None:
        self._disturbance_arrived(self.wind, topics.WIND.name, stamp_ns, value)

    def _disturbance_arrived(self, buffer: StampBuffer, topic: str, stamp_ns: int, value) -> None:
        with self.lock:
            buffer.put(stamp_ns, value)
            if self.mode == "realtime":
                buffer.keep_newest()        # realtime reads the newest sample only
            self.presence[topic].heard()
            self.got_disturbance.notify()

    def command_arrived(self, stamp_ns: int, value, reason: str) -> None:
        """A command, or None with the reason it was refused."""
        with self.lock:
            self.commands.offer(stamp_ns, value, self._watchdog_now(stamp_ns), reason)
            self.presence[topics.ACTUATOR_CMD.name].heard()
            self.got_command.notify()

    def _watchdog_now(self, stamp_ns: int) -> float:
        # realtime: wall receipt time; otherwise the command's own simulated time.
        if self.mode == "realtime":
            return time.monotonic()
        return (stamp_ns - self.t0_ns) / NS

    def present(self, *names: str) -> bool:
        """Lockstep: whether a wait for these inputs goes on (`Presence.present`: each sender
        there, absent for less than the watchdog's timeout, or still starting)."""
        now, grace = time.monotonic(), self.commands.timeout
        return all([self.presence[n].present(self._matched(n), now, grace) for n in names])

    # -- taken by the step loop (main thread)
    def command(self, stamp_ns: int, tick: bool):
        """The command held over [t_k, t_k+1); None if stopped while waiting."""
        if self.mode != "lockstep":
            return self._newest_command(stamp_ns)
        if not tick:
            return self.held
        sup = self.commands
        with self.lock:
            value = self._await(self.got_command, lambda: sup.take(stamp_ns, (stamp_ns - self.t0_ns) / NS),
                                stamp_ns, lambda: not self.present(topics.ACTUATOR_CMD.name),
                                "the command")
        if value is None and self.stop:
            return None
        if value is not None:
            if sup.state in CLOSED_LOOP:
                self.logger.info(CLOSED_LOOP[sup.state])
            sup.state = "ok"
            self.held = value
        else:
            said = sup.trip()
            if said:
                self.logger.warning(said)
            self.held = sup.fallback
        self.command_fallback = value is None
        return self.held

    def _newest_command(self, stamp_ns: int):
        """Realtime and fast: the newest command while fresh, else the fallback."""
        sup = self.commands
        now = time.monotonic() if self.mode == "realtime" else (stamp_ns - self.t0_ns) / NS
        with self.lock:
            value, said = sup.current(now)
        if said and sup.state == "fallback":
            self.logger.warning(said)
        elif said:      # (rclpy refuses one call site logging at two severities)
            self.logger.info(said)
        self.command_fallback = sup.state == "fallback"
        return value

    def disturbance(self, stamp_ns: int):
        """(wave, wind) for [t_k, t_k+1): by exact stamp in lockstep (waiting as long as the
        disturbance node is present), fast (briefly waiting while a disturbance node is
        there), the newest sample in realtime."""
        if self.mode == "fast" and time.monotonic() - self._wave_pub_checked > 1.0:
            self._wave_pub_seen = self._publishers(topics.WAVE.name) > 0
            self._wave_pub_checked = time.monotonic()
        with self.lock:
            def stamped():
                pair = self.wave.get(stamp_ns), self.wind.get(stamp_ns)
                return pair if pair[0] is not None and pair[1] is not None else None
            if self.mode == "realtime":
                pair = None
            elif self.mode == "fast":
                limit, start = (0.05 if self._wave_pub_seen else 0.0), time.monotonic()
                pair = self._await(self.got_disturbance, stamped, stamp_ns,
                                   lambda: time.monotonic() - start >= limit, "the disturbance")
            else:
                pair = self._await(self.got_disturbance, stamped, stamp_ns,
                                   lambda: not self.present(topics.WAVE.name, topics.WIND.name),
                                   "the disturbance")
                self._disturbance_watchdog(pair is None and not self.stop)
            wave, wind = pair if pair is not None else (self.wave.newest, self.wind.newest)
            if self.mode != "realtime":     # realtime prunes as samples arrive (keep_newest)
                self.wave.drop_before(stamp_ns)
                self.wind.drop_before(stamp_ns)
        return (wave if wave is not None else self.default_wave,
                wind if wind is not None else self.default_wind)

    def _disturbance_watchdog(self, absent: bool) -> None:
        """Lockstep: say when the disturbance falls back (the last sample held) and resumes."""
        if absent and not self.disturbance_fallback:
            self.logger.warning(f"no disturbance node for {self.commands.timeout:g} s (no live "
                                "publisher of the wave and wind): holding the last sample")
        elif not absent and self.disturbance_fallback:
            self.logger.info("disturbance resumed")
        self.disturbance_fallback = absent

    def _await(self, cond: threading.Condition, take, stamp_ns: int, gone, what: str):
        """Wait (lock held) until take() gives a value; None once gone() (checked after a spin,
        so the graph's news is in) or when stopped. Step stamp_ns is re-announced every
        RESEND_PERIOD while waiting."""
        start = time.monotonic()
        resend, timeout = start + RESEND_PERIOD, 0.0
        while not self.stop:
            value = take()
            if value is not None:
                return value
            if timeout and gone():
                return None
            now = time.monotonic()
            if now >= resend:
                self._republish(stamp_ns)
                resend = now + RESEND_PERIOD
                if now - start > 5.0:
                    self.logger.warning(f"lockstep: waiting for {what} stamped {stamp_ns / NS:.3f} s",
                                        throttle_duration_sec=5.0)
            self._wait(cond, timeout)
            timeout = 0.05
        return None

    def _wait(self, cond: threading.Condition, timeout: float) -> None:
        """Wait (lock held) for a callback to change what cond guards, at most `timeout` s."""
        executor = self._executor()
        if executor is None:
            cond.wait(timeout=timeout)
        else:
            executor.spin_once(timeout_sec=timeout)   # callbacks run here (RLock)
