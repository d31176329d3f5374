"""Whether the sender of an input is there (no ROS here): the one rule a waiting reader (the
lockstep plant, the controller's hub wind) ends its wait by. Absence ends a wait, never
slowness; times are wall seconds, as absence is a fact of the graph, not of the trajectory."""

from __future__ import annotations

STARTUP_ABSENCE = 30.0     # s wall a sender may be absent before its first message (start-up)


class Presence:
    """A sender is there while a publisher is matched and its liveliness is not lost; before
    its first message it may be absent for a start-up wait (a process start and discovery)."""

    def __init__(self):
        self.alive: int | None = None     # live publishers, from the liveliness events
        self.absent_since: float | None = None
        self.has_sent = False

    def on_liveliness(self, info) -> None:
        self.alive = info.alive_count

    def heard(self) -> None:
        """A message from the sender: it is there (an absence seen earlier has ended). Any
        message ends the start-up wait, one refused or stamped for another step too: a sender
        that has sent is there, and from then on its absence, never its slowness, ends a wait."""
        self.absent_since = None
        self.has_sent = True

    def absence(self, matched: int, now: float) -> float:
        """Seconds the sender has been absent (0 while it is there), as last observed."""
        if matched > 0 and (self.alive is None or self.alive > 0):
            self.absent_since = None
            return 0.0
        if self.absent_since is None:
            self.absent_since = now
        return now - self.absent_since

    def present(self, matched: int, now: float, grace: float = 0.0,
                startup_wait: float = STARTUP_ABSENCE) -> bool:
        """Whether a wait for the sender goes on: it is there, or absent for less than `grace`
        (less than `startup_wait`, if longer, before its first message)."""
        absent = self.absence(matched, now)
        allowed = grace if self.has_sent else max(grace, startup_wait)
        return self.absent_since is None or absent < allowed
