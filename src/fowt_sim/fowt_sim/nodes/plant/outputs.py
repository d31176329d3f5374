"""What the plant publishes of step k: the outputs y_k (pose, twist, rotor joints), /clock
(fast and lockstep), the turbine markers, the rotor azimuth the joints and markers carry, and
the wave and wind of a plant with a sea of its own (OpenFAST's, read at its start).

Faster than real time every writer goes through a `runtime.outbox.Outbox` (no sample lost
while a reader is matched; what is lost is counted as `dropped <topic>`); realtime publishes
directly and keeps the last samples. Pose, twist, joints and clock go out serialized
(runtime.serialized: the messages convert builds, without building them), the markers as
message objects.
"""

from __future__ import annotations

from geometry_msgs.msg import PoseStamped, TwistStamped, Vector3Stamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from visualization_msgs.msg import MarkerArray

from fowt_msgs_py import convert, topics

from ..runtime import serialized
from ..runtime.outbox import Outbox
from ..runtime.qos import deep_qos


class Outputs:
    """The plant's writers. `plant` (a core.plant.Plant) gives the actuators applied up to t_k."""

    def __init__(self, node, mode: str, plant, gearbox: float, markers: bool, stop,
                 disturbance: bool = False):
        def publisher(msg_type, topic):
            return node.create_publisher(msg_type, topic.name, deep_qos(topic, mode))
        self.pose = publisher(PoseStamped, topics.PLATFORM_POSE)
        self.twist = publisher(TwistStamped, topics.PLATFORM_TWIST)
        self.joints = publisher(JointState, topics.ROTOR_JOINTS)
        self.clock = publisher(Clock, topics.CLOCK) if mode != "realtime" else None
        self.markers = publisher(MarkerArray, topics.MARKERS) if markers else None
        self.wave = publisher(Vector3Stamped, topics.WAVE) if disturbance else None
        self.wind = publisher(Vector3Stamped, topics.WIND) if disturbance else None
        self.outbox = Outbox(node.get_logger(), stop)
        self._send = self.outbox.publish if mode != "realtime" else (lambda pub, msg: pub.publish(msg))
        self.plant, self.gearbox, self.azimuth = plant, gearbox, 0.0
        self._last = (-1, ())            # (stamp_ns, its pose, twist and joints) last published

    def measured(self, y, stamp_ns: int) -> None:
        """y_k, what the controller reads; the joints also carry the actuators applied up to t_k
        (a law such as ROSCO reads them)."""
        plant = self.plant
        sent = (serialized.pose(y, stamp_ns), serialized.twist(y, stamp_ns),
                serialized.joints(y, plant.beta, plant.beta_rate, plant.tau, self.azimuth, self.gearbox,
                                  stamp_ns))
        for pub, data in zip((self.pose, self.twist, self.joints), sent):
            self._send(pub, data)
        self._last = (stamp_ns, sent)

    def publish_clock(self, stamp_ns: int) -> None:
        if self.clock is not None:
            self._send(self.clock, serialized.clock(stamp_ns))

    def publish_disturbance(self, sample, stamp_ns: int):
        """The plant's own (elevation m, rate m/s, heading deg, wind m/s) of t_k, as the
        disturbance node would send them; returns them held for the step: ((wave), wind)."""
        elevation, rate, heading, wind = sample
        self._send(self.wave, serialized.wave(elevation, rate, heading, stamp_ns))
        self._send(self.wind, serialized.wind(wind, stamp_ns))
        return (elevation, rate, heading), wind

    def publish_markers(self, y, stamp_ns: int) -> None:
        stamp = convert.stamp_from_ns(stamp_ns)
        self._send(self.markers, convert.markers_from_outputs(y, self.azimuth, stamp))

    def advance_azimuth(self, y, dt: float) -> None:
        """The rotor turns at the speed of y_k over the step."""
        self.azimuth = convert.next_azimuth(self.azimuth, y, dt)

    def republish(self, stamp_ns: int) -> None:
        """A waiting lockstep plant re-announces step k: /clock and, if step k published them,
        the very outputs it sent (once the step moved on, its azimuth has)."""
        self.publish_clock(stamp_ns)
        published, sent = self._last
        if published != stamp_ns:         # a step between publish ticks: /clock only
            return
        for pub, data in zip((self.pose, self.twist, self.joints), sent):
            self._send(pub, data)

    def dropped(self) -> dict:
        """The /diagnostics entries `dropped <topic>` of every writer."""
        return {f"dropped {pub.topic_name}": self.outbox.dropped.get(pub.topic_name, 0)
                for pub in self._writers() if pub is not None}

    def _writers(self):
        return self.pose, self.twist, self.joints, self.clock, self.markers, self.wave, self.wind

    def drain(self, diagnostics) -> None:
        """Every reader served before exit, the `diagnostics` writer's too."""
        self.outbox.drain([pub for pub in (*self._writers(), diagnostics) if pub is not None])
