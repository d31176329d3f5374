"""The hub wind a rosco law reads at a tick, from the /fowt/wind samples by stamp (no ROS here;
the controller node files the samples and asks at each tick)."""

from __future__ import annotations

from fowt_msgs_py import convert
from fowt_sim.nodes.runtime.presence import Presence

WALL_STAMP = 10**8 * convert.NS    # stamps beyond ~3 years are system time, not simulated time


class HubWind:
    """On simulated time (stamps below WALL_STAMP) a tick takes the sample holding at its stamp
    (the newest stamped at or before it) once one stamped at or after it has come: the
    disturbance node sends in stamp order, a coarser disturbance period included. Until then
    the tick waits as long as the publisher is present (`Presence.present`, no grace once it
    has sent; before its first sample `startup_wait` wall seconds for start-up discovery). On
    system time (a realtime plant and disturbance stamp by their own deadlines) the newest
    sample. Without a sample or a publisher: `constant`, counted."""

    def __init__(self, constant: float, startup_wait: float):
        self.constant, self.startup_wait = constant, startup_wait
        self.samples: dict[int, float] = {}
        self.presence = Presence()
        self.constant_ticks = 0
        self.source: str | None = None          # of the last tick: "topic" or "constant"

    def put(self, stamp_ns: int, value: float) -> None:
        if stamp_ns >= WALL_STAMP:
            self.samples.clear()                # only the newest is used
        self.samples[stamp_ns] = value
        self.presence.heard()

    def at(self, stamp_ns: int, matched: int, now: float) -> float | None:
        """The wind of tick `stamp_ns` (`matched` publishers, `now` wall s); None: wait."""
        samples, realtime = self.samples, stamp_ns >= WALL_STAMP
        if samples and (realtime or max(samples) >= stamp_ns):
            held = max((s for s in samples if s <= stamp_ns), default=min(samples))
            for old in [s for s in samples if s < held]:
                del samples[old]
            self.source = "topic"
            return samples[held]
        if not realtime and self.presence.present(matched, now, startup_wait=self.startup_wait):
            return None
        self.constant_ticks += 1
        self.source = "constant"
        return self.constant
