"""Publishing without losing a sample, and counting what is lost anyway."""

from __future__ import annotations

import math
import time

from rclpy._rclpy_pybind11 import RCLError
from rclpy.duration import Duration


def publish_waiting(pub, msg, give_up=None) -> bool:
    """Publish on a KEEP_ALL writer without losing the sample while a reliable reader is
    matched. When a reader has left the history full for Fast DDS's blocking time (100 ms; a
    recorder writing a chunk, a busy core), publish fails: that is backpressure, so wait and
    try again, however long (the run slows). False (not published) only when no reader is
    matched any more or `give_up()` says so (a second stop signal)."""
    while True:
        try:
            pub.publish(msg)
            return True
        except RCLError:
            if pub.get_subscription_count() == 0 or (give_up is not None and give_up()):
                return False
            time.sleep(0.002)


class Outbox:
    """What a node's writers could not deliver, per topic: samples dropped by `publish`
    (publish_waiting gave up) and readers that left, or were given up on at a forced stop,
    with samples unacknowledged (`drain`, the end of a run). Nodes report it on /diagnostics
    (`dropped <topic>`) and in their closing line."""

    def __init__(self, logger, stop=None):
        self.logger, self.stop = logger, stop
        self.dropped: dict[str, int] = {}
        self.unacknowledged: dict[str, int] = {}

    def _forced(self) -> bool:
        return self.stop is not None and self.stop.forced

    def publish(self, pub, msg) -> bool:
        if publish_waiting(pub, msg, self._forced):
            return True
        topic = pub.topic_name
        self.dropped[topic] = self.dropped.get(topic, 0) + 1
        why = "stopped by force" if self._forced() else "no reader matched any more"
        self.logger.error(f"{topic}: sample dropped ({why}); {self.dropped[topic]} dropped so far",
                          throttle_duration_sec=5.0)
        return False

    def drain(self, pubs, step_s: float = 0.1) -> None:
        """Wait until every matched reliable reader of `pubs` acknowledged everything, as long
        as readers stay matched (a second stop signal ends it); count a reader that left while
        samples were pending, and every reader still pending when forced."""
        for pub in pubs:
            readers, pending = pub.get_subscription_count(), False
            said = time.monotonic() + 1.0
            while readers:
                if pending and time.monotonic() > said:     # a reader killed stays matched ~20 s
                    self.logger.info(f"{pub.topic_name}: waiting for {readers} reader(s) to acknowledge "
                                     "before exit (a second stop signal ends the wait)")
                    said = math.inf
                acked = pub.wait_for_all_acked(Duration(seconds=step_s))
                now = pub.get_subscription_count()
                left = readers - now if pending or not acked else 0
                if not acked and self._forced():
                    left = readers
                if left > 0:
                    self.unacknowledged[pub.topic_name] = self.unacknowledged.get(pub.topic_name, 0) + left
                if acked or self._forced():
                    break
                readers, pending = now, True

    @property
    def lost(self) -> bool:
        return bool(self.dropped or self.unacknowledged)

    def report(self) -> str:
        """'lost: ...' naming every topic with a loss, or ''."""
        parts = [f"{n} dropped on {topic}" for topic, n in sorted(self.dropped.items())]
        parts += [f"{n} reader{'s' if n > 1 else ''} of {topic} with samples unacknowledged"
                  for topic, n in sorted(self.unacknowledged.items())]
        return "lost: " + ", ".join(parts) if parts else ""
