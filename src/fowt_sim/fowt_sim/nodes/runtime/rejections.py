"""Bad messages: counted, logged and dropped; a node never dies of a message."""

from __future__ import annotations

import traceback

import rclpy
from rclpy.node import Node

from fowt_msgs_py import topics
from fowt_msgs_py.convert import MalformedMessage, clock_from_msg

REJECTION_LOG_PERIOD = 2.0     # s: at most one line per topic this often


class Rejections:
    """The guard every subscription callback of a FOWT node runs in, and its counts.

    A `MalformedMessage` is counted per topic (`rejected <topic>`), logged (throttled per
    topic) and dropped: the node keeps its last good value. Any other exception is a bug; it
    must not end the node either: the message is dropped and counted the same way, the
    traceback logged once per topic, and `callback errors` counts it."""

    def __init__(self, node: Node):
        self.node = node
        self.logger_name = node.get_logger().name
        self.counts: dict[str, int] = {}
        self.errors = 0
        self._guarded: set = set()

    def subscribe(self, msg_type, topic, callback, event_callbacks=None):
        """A subscription to a topic of the table, with its QoS, its callback guarded."""
        return self.node.create_subscription(msg_type, topic.name, self.guard(topic.name, callback),
                                             topics.qos_profile(topic), event_callbacks=event_callbacks)

    def guard(self, topic: str, callback, with_info: bool = False, count: bool = True):
        """`callback` guarded (taking (msg, info) if `with_info`: rclpy passes the message info to
        a callback of two parameters). count=False: a second subscription of a topic whose
        messages another one counts already."""
        if count:
            self.counts.setdefault(topic, 0)
        # A logger object of its own per topic: rclpy throttles per logger and call site.
        logger = rclpy.logging.get_logger(self.logger_name)

        def run(msg, *info):
            try:
                callback(msg, *info)
            except MalformedMessage as exc:
                if count:
                    self.counts[topic] += 1
                    logger.warning(f"rejected {topic}: {exc}; keeping the last good value "
                                   f"({self.counts[topic]} rejected)",
                                   throttle_duration_sec=REJECTION_LOG_PERIOD)
            except Exception:  # noqa: BLE001 - a node never dies of a message
                self.errors += 1
                if count:
                    self.counts[topic] += 1
                logger.error(f"{topic}: message dropped, unexpected error in its callback (the node "
                             f"goes on; {self.errors} so far):\n{traceback.format_exc()}", once=True)

        guarded = (lambda msg, info: run(msg, info)) if with_info else (lambda msg: run(msg))
        self._guarded.add(guarded)
        return guarded

    def guard_sim_clock(self) -> None:
        """rclpy's own /clock subscription (use_sim_time) raises on a negative time and so ends
        the spin loop: check its messages first. Call after the node's own subscriptions: a
        node that subscribes to /clock itself counts each message there, once."""
        for sub in self.node.subscriptions:
            if sub.topic_name == topics.CLOCK.name and sub.callback not in self._guarded:
                original = sub.callback

                def checked(msg, _original=original):
                    clock_from_msg(msg)
                    _original(msg)
                sub.callback = self.guard(topics.CLOCK.name, checked,
                                          count=topics.CLOCK.name not in self.counts)

    def values(self) -> dict:
        """The /diagnostics entries: `rejected <topic>` per subscribed topic, `callback errors`."""
        return {**{f"rejected {t}": n for t, n in self.counts.items()}, "callback errors": self.errors}

    def summary(self) -> str:
        """For a closing line: 'rejected 3 messages (2 on /a, 1 on /b), 0 callback errors'."""
        bad = {t: n for t, n in self.counts.items() if n}
        detail = f" ({', '.join(f'{n} on {t}' for t, n in bad.items())})" if bad else ""
        return f"rejected {sum(bad.values())} messages{detail}, {self.errors} callback errors"
