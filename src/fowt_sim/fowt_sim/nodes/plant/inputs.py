"""The plant's inputs as messages: the wave, wind and command subscriptions, and what a
message of them may carry. A valid one goes to the `supervision.InputSupervisor`; a malformed
one raises convert.MalformedMessage, which the subscription's guard (runtime.rejections)
counts as `rejected <topic>` and logs, the last good value kept.

The callbacks run in the executor thread.
"""

from __future__ import annotations

import time

from geometry_msgs.msg import Vector3Stamped
from rclpy.duration import Duration
from rclpy.event_handler import SubscriptionEventCallbacks
from sensor_msgs.msg import JointState

from fowt_msgs_py import convert, topics


class Inputs:
    """`step_stamp_ns()` is the stamp of the step the plant is at; `round_trip` (a
    diagnostics.RoundTrip) times the commands' answers; `disturbance` False: no wave and
    wind subscriptions (a plant with a sea of its own publishes them)."""

    def __init__(self, node, mode: str, supervision, rejections, round_trip, step_stamp_ns,
                 disturbance: bool = True):
        self.node, self.mode, self.supervision, self.round_trip = node, mode, supervision, round_trip
        self._step_stamp_ns = step_stamp_ns
        wanted = [(topics.ACTUATOR_CMD, JointState, self._on_command)]
        if disturbance:
            wanted += [(topics.WAVE, Vector3Stamped, self._on_wave),
                       (topics.WIND, Vector3Stamped, self._on_wind)]
        self.subscriptions = {t.name: self._subscribe(rejections, t, msg_type, callback)
                              for t, msg_type, callback in wanted}

    def matched(self, topic: str) -> int:
        """The publishers matched with the subscription of an input."""
        return self.subscriptions[topic].get_publisher_count()

    def _subscribe(self, rejections, topic, msg_type, callback):
        """Lockstep requests the senders' liveliness lease and follows their liveliness; the
        other modes accept any publisher (a replayer)."""
        profile = topics.qos_profile(topic)
        events = None
        if self.mode == "lockstep":
            def incompatible(info, name=topic.name):
                self.node.get_logger().error(
                    f"{name}: a publisher's QoS does not match (lockstep needs reliable and a "
                    f"liveliness lease <= {topic.lease:g} s, as fowt_msgs_py.topics gives): ignored",
                    throttle_duration_sec=10.0)
            presence = self.supervision.presence[topic.name]
            events = SubscriptionEventCallbacks(liveliness=presence.on_liveliness,
                                                incompatible_qos=incompatible)
        else:
            profile.liveliness_lease_duration = Duration()    # default: infinite, any publisher
        return self.node.create_subscription(msg_type, topic.name, rejections.guard(topic.name, callback),
                                             profile, event_callbacks=events)

    def _window(self, ahead_s: float) -> convert.StampWindow:
        """The stamps a message may carry: around the system time in realtime, else from 0 to
        the step the plant is at."""
        if self.mode == "realtime":
            return convert.StampWindow.around(time.time_ns(), ahead_s, convert.REALTIME_BEHIND_S)
        return convert.StampWindow.around(self._step_stamp_ns(), ahead_s)

    def _on_wave(self, msg):
        value = convert.wave_from_msg(msg, self._window(topics.SAMPLE_AHEAD_S))
        self.supervision.wave_arrived(convert.ns_from_stamp(msg.header.stamp), value)

    def _on_wind(self, msg):
        value = convert.wind_from_msg(msg, self._window(topics.SAMPLE_AHEAD_S))
        self.supervision.wind_arrived(convert.ns_from_stamp(msg.header.stamp), value)

    def _on_command(self, msg):
        """A refused command still answers the round trip of its stamp, and the supervisor
        counts it (`commands_rejected`, `last_rejection`) before the guard does."""
        stamp = convert.ns_from_stamp(msg.header.stamp)
        try:
            value, reason = convert.command_from_msg(msg, self._window(topics.COMMAND_AHEAD_S)), ""
        except convert.MalformedMessage as exc:
            value, reason = None, str(exc)
        self.round_trip.answered(stamp)
        self.supervision.command_arrived(stamp, value, reason)
        if value is None:
            raise convert.MalformedMessage(reason)
