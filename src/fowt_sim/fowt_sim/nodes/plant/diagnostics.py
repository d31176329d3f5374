"""What the plant counts and reports: steps on a fallback or at an actuator limit, the
command round trip, the /diagnostics values and status, the closing line and its exit status
(no ROS here)."""

from __future__ import annotations

import math
import threading
import time

from ...core.actuators import BETA_RANGE, BETA_RATE, TAU_RANGE, TAU_RATE
from ...core.realtime import TimingStats

LIMIT_KEYS = {BETA_RANGE: "limited_blade_pitch_range", BETA_RATE: "limited_blade_pitch_rate",
              TAU_RANGE: "limited_generator_torque_range", TAU_RATE: "limited_generator_torque_rate"}


class StepCounters:
    """Steps on a fallback command or disturbance, and steps the actuator limits changed."""

    def __init__(self):
        self.fallback_steps = 0
        self.limited_steps = 0
        self.limited = dict.fromkeys(LIMIT_KEYS, 0)

    def count(self, flags: int, on_fallback: bool) -> None:
        """One step: `flags` as Plant.step returns them."""
        if on_fallback:
            self.fallback_steps += 1
        if flags:
            self.limited_steps += 1
            for bit in self.limited:
                if flags & bit:
                    self.limited[bit] += 1

    def limit_values(self) -> dict:
        return {"limited_steps": self.limited_steps,
                **{key: self.limited[bit] for bit, key in LIMIT_KEYS.items()}}


class RoundTrip:
    """Outputs of a control tick published -> the command stamped with it received [ms]."""

    def __init__(self):
        self.lock = threading.Lock()
        self.sent_at: dict[int, float] = {}      # tick stamp -> perf_counter at publish
        self.stats = TimingStats()

    def sent(self, stamp_ns: int) -> None:
        with self.lock:
            self.sent_at[stamp_ns] = time.perf_counter()
            if len(self.sent_at) > 64:
                self.sent_at.pop(min(self.sent_at))

    def answered(self, stamp_ns: int) -> None:
        with self.lock:
            sent = self.sent_at.pop(stamp_ns, None)
            if sent is not None:
                self.stats.add((time.perf_counter() - sent) * 1e3)

    def values(self) -> dict:
        with self.lock:
            rt = self.stats.summary()
            return {"round_trip_p50_ms": rt["p50"], "round_trip_p99_ms": rt["p99"],
                    "round_trip_max_ms": rt["max"], "round_trips": self.stats.count}


class Every:
    """Due once every `period` wall seconds (0: never); change `period` at will."""

    def __init__(self, period: float):
        self.period = period
        self.restart()

    def restart(self) -> None:
        self.next = time.monotonic() + self.period

    def due(self) -> bool:
        now = time.monotonic()
        if not self.period or now < self.next:
            return False
        self.next = now + self.period
        return True


def command_values(commands) -> dict:
    """The watchdog's entries (a supervision.CommandSupervisor; caller holds its lock)."""
    return {"commands_received": commands.received, "commands_rejected": commands.rejected,
            "last_rejection": commands.last_reason, "watchdog": commands.state,
            "fallbacks": commands.fallbacks}


def status(values: dict, command_fallback: bool, disturbance_fallback: bool,
           failure: str = "") -> tuple[int, str]:
    """The /diagnostics level (0 ok, 1 warn, 2 error) and message."""
    if failure:
        return 2, failure
    if not values["state_finite"]:
        return 2, "non-finite plant state"
    if command_fallback:
        return 1, "watchdog: no command, holding the operating point"
    if disturbance_fallback:
        return 1, "watchdog: no disturbance, holding the last sample"
    if values["overruns"]:
        return 1, f"{values['overruns']} overruns"
    return 0, "ok"


def closing_line(summary: str, lockstep: bool, fallback_steps: int, allow_fallback: bool,
                 lost: str, recording: bool, done: bool, dropped: bool,
                 failure: str = "") -> tuple[str, bool]:
    """The closing line after `summary` ('done after ...') and whether a guarantee asked for
    is broken: the plant failed (its OpenFAST process ended), lockstep steps on a fallback
    (unless allowed), samples lost while recording."""
    line, broken = summary, bool(failure)
    if failure:
        line += f"; failed: {failure}"
    if fallback_steps and lockstep:
        line += f"; not deterministic: {fallback_steps} steps on fallback"
        line += " (allowed)" if allow_fallback else ""
        broken = not allow_fallback
    elif fallback_steps:
        line += f"; {fallback_steps} steps on fallback"
    if lost:
        line += f"; {lost}" + ("" if recording else " (no recording asked for)")
        # Stopped by a signal, the whole graph stops with the plant: a reader leaving with
        # samples pending is expected then (the recorder keeps what had arrived by its own
        # signal), a dropped sample is not.
        broken = broken or bool(recording and (done or dropped))
    return line, broken


class Report:
    """The run as /diagnostics values and a closing line, from `plant` (core.plant.Plant),
    `pacing` (stepping.Pacing), `supervision` (supervision.InputSupervisor) and what is counted
    here: the steps, the command round trip, the wall time since `start()`."""

    def __init__(self, mode: str, plant, pacing, supervision):
        self.mode, self.plant, self.pacing, self.supervision = mode, plant, pacing, supervision
        self.counters, self.round_trip = StepCounters(), RoundTrip()
        self.run_start: float | None = None

    def start(self) -> None:
        self.run_start = time.monotonic()

    def rtf(self) -> float:
        """Simulated seconds per wall second since start()."""
        wall = time.monotonic() - self.run_start if self.run_start is not None else 0.0
        return self.plant.time / wall if wall > 0 else 0.0

    def values(self, dropped: dict, rejected: dict, failure: str = "") -> tuple[dict, int, str]:
        """The /diagnostics values, level and message; `dropped` and `rejected` are the entries
        of the writers (runtime.outbox) and of the subscriptions (runtime.rejections), `failure`
        why the plant stopped stepping (OpenFAST ended), if it did."""
        sup, plant = self.supervision, self.plant
        values = {"mode": self.mode, "step_count": plant.step_count, "sim_time": plant.time,
                  "real_time_factor": self.rtf(), **self.pacing.diagnostics(), **self.round_trip.values()}
        with sup.lock:
            values.update(command_values(sup.commands))
            watchdog = sup.commands.state
        values["fallback steps"] = self.counters.fallback_steps
        values.update(dropped)
        values.update(rejected)
        values.update(self.counters.limit_values())
        values.update(getattr(plant, "diagnostics", dict)())     # OpenFAST's own step time
        values["state_finite"] = all(math.isfinite(v) for v in plant.outputs().tolist())
        level, message = status(values, watchdog == "fallback", sup.disturbance_fallback, failure)
        return values, level, message

    def closing(self, done: bool, lost: str, dropped: bool, allow_fallback: bool,
                recording: bool, failure: str = "") -> tuple[str, bool]:
        """The closing line and whether a guarantee asked for is broken (closing_line): `done`
        the duration was reached, `lost` the outbox's report, `dropped` whether it dropped."""
        return closing_line(
            f"{'done' if done else 'stopped'} after {self.plant.step_count} steps "
            f"({self.plant.time:g} s simulated, real-time factor {self.rtf():.1f})",
            lockstep=self.mode == "lockstep", fallback_steps=self.counters.fallback_steps,
            allow_fallback=allow_fallback, lost=lost, recording=recording, done=done, dropped=dropped,
            failure=failure)
