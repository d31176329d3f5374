"""The hub wind a rosco law reads at a tick, from the /fowt/wind samples by stamp (no ROS here;
the controller node files the samples and asks at each tick)."""

from __future__ import annotations

from fowt_msgs_py.units import NS
from fowt_sim.nodes.runtime.presence import Presence
from fowt_sim.nodes.runtime.samples import StampBuffer

WALL_STAMP = 10**8 * NS    # stamps beyond ~3 years are system time, not simulated time


class HubWind:
    """On simulated time (stamps below WALL_STAMP) a tick takes the sample holding at its stamp
    (`StampBuffer.holding`: the controller does not know the disturbance period, so a coarser
    one is held). Until then the tick waits as long as the publisher is present
    (`Presence.present`: no grace once it has sent, `startup_wait` wall seconds for start-up
    discovery before). On system time (a realtime plant and disturbance stamp by their own
    deadlines) the newest sample. Without a sample or a publisher: `constant`, counted."""

    def __init__(self, constant: float, startup_wait: float):
        self.constant, self.startup_wait = constant, startup_wait
        self.samples = StampBuffer()
        self.presence = Presence()
        self.constant_ticks = 0
        self.source: str | None = None          # of the last tick: "topic" or "constant"

    def put(self, stamp_ns: int, value: float) -> None:
        self.samples.put(stamp_ns, value)
        if stamp_ns >= WALL_STAMP:
            self.samples.keep_newest()             # system time: at() reads the newest
        self.presence.heard()

    def at(self, stamp_ns: int, matched: int, now: float) -> float | None:
        """The wind of tick `stamp_ns` (`matched` publishers, `now` wall s); None: wait."""
        realtime = stamp_ns >= WALL_STAMP
        value = self.samples.newest if realtime else self.samples.holding(stamp_ns)
        if value is not None:
            self.source = "topic"
            return value
        if not realtime and self.presence.present(matched, now, startup_wait=self.startup_wait):
            return None
        self.constant_ticks += 1
        self.source = "constant"
        return self.constant
