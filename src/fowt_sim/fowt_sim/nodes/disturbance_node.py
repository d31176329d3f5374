"""The disturbance node: wave (elevation, rate, heading) and hub wind from the core's Scenario.

realtime: one sample per `dt` on absolute wall-clock deadlines, stamped with the deadline
(system time) and evaluated at the time since start.
fast / lockstep: follows the plant's /clock. The disturbance does not depend on the
plant, so on /clock t it publishes every sample up to t + `lead` not yet sent, stamped
k*dt; the plant buffers them by stamp and never waits for this node after the start. A
/clock value that does not advance means the plant is stuck waiting for it: the
samples from there on are sent again (this covers samples published before discovery).
A /clock is checked (convert.clock_from_msg); a malformed one is counted on /diagnostics
(`rejected /clock`, 1 Hz wall) and changes nothing.
"""

from __future__ import annotations

import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped
from rclpy.clock import Clock as WallClock
from rclpy.clock import ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from fowt_msgs_py import convert, topics

from ..core.params import load_params
from ..core.realtime import DeadlineScheduler
from ..core.scenario import Scenario
from ..recordings import read_recording
from .disturbance_table import DISTURBANCE_PARAMETERS
from .runtime import serialized
from .runtime.outbox import Outbox
from .runtime.parameters import declare_all, help_text, refuse
from .runtime.process import StopFlag, run
from .runtime.qos import deep_qos
from .runtime.rejections import Rejections
from .runtime.scenario_parameters import scenario_config

NS = convert.NS


class DisturbanceNode(Node):
    def __init__(self, stop: StopFlag, **node_options):
        super().__init__("disturbance", **node_options)
        self.stop = stop
        p = declare_all(self, DISTURBANCE_PARAMETERS)
        # Scenario refuses a bad configuration (ValueError naming the option) before any publisher.
        self.scenario = Scenario(scenario_config(p, p["duration"]), load_params(p["params_file"]),
                                 read_recording)
        self.mode, self.dt = p["mode"], p["dt"]
        self.drives = self.mode == "realtime"    # its own loop; on sim time it only answers /clock
        self.dt_ns = int(round(self.dt * NS))
        self.lead_steps = int(round(p["lead"] / self.dt))
        self.add_on_set_parameters_callback(self._on_set)
        qos = topics.qos_profile
        self.pub_wave = self.create_publisher(Vector3Stamped, topics.WAVE.name,
                                              deep_qos(topics.WAVE, self.mode))
        self.pub_wind = self.create_publisher(Vector3Stamped, topics.WIND.name,
                                              deep_qos(topics.WIND, self.mode))
        self.outbox = Outbox(self.get_logger(), stop)
        self.published = 0
        self.next_k = 0          # first sample not yet published
        self.clock_ns = -1       # last /clock seen
        self.rejections = Rejections(self)
        if self.mode != "realtime":
            self.rejections.subscribe(Clock, topics.CLOCK, self._on_clock)
        self.rejections.guard_sim_clock()
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS.name,
                                              qos(topics.DIAGNOSTICS))
        # Wall time: on simulated time a timer would stop with the plant.
        self.create_timer(1.0, self._publish_diagnostics, clock=WallClock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"{self.mode} mode, dt {self.dt:g} s, seed {p['seed']}")

    def _on_set(self, params):
        result = refuse(DISTURBANCE_PARAMETERS, params)
        if result.successful:
            for prm in params:
                if prm.name == "lead":
                    self.lead_steps = int(round(prm.value / self.dt))
        return result

    def publish_sample(self, k: int, stamp_ns: int) -> None:
        t = k * self.dt                       # the batch grid's time, exactly
        elevation, rate, heading = self.scenario.wave(t)
        # serialized (runtime.serialized: convert.wave_msg and wind_msg without the objects)
        self.outbox.publish(self.pub_wave, serialized.wave(elevation, rate, heading, stamp_ns))
        self.outbox.publish(self.pub_wind, serialized.wind(self.scenario.wind(t), stamp_ns))
        self.published += 1

    def _on_clock(self, msg: Clock) -> None:
        clock_ns = convert.clock_from_msg(msg)
        k = clock_ns // self.dt_ns            # the sample holding at the plant's time
        # Not advancing: the plant is waiting, send again from k. Ahead of what was sent: the
        # samples before k are behind the plant (and a jump must not mean a burst of them).
        self.next_k = k if clock_ns <= self.clock_ns else max(self.next_k, k)
        self.clock_ns = clock_ns
        last = k + self.lead_steps
        while self.next_k <= last:
            self.publish_sample(self.next_k, self.next_k * self.dt_ns)
            self.next_k += 1

    def _publish_diagnostics(self) -> None:
        values = {"mode": self.mode, "next_sample": self.next_k, **self.rejections.values()}
        self.pub_diag.publish(convert.diagnostic_array("fowt disturbance", "disturbance", 0, "ok", values,
                                                       self.get_clock().now().to_msg()))

    def run(self) -> int:
        scheduler = DeadlineScheduler(self.dt)
        now_ns = time.time_ns()
        t0_ns = (now_ns // self.dt_ns + 2) * self.dt_ns
        scheduler.start(time.monotonic() + (t0_ns - now_ns) / NS)
        while not self.stop:
            k = scheduler.k
            scheduler.wait(idle=lambda left: self.stop.wait(min(left, 0.1)))
            if self.stop:
                break
            self.publish_sample(k, t0_ns + k * self.dt_ns)
        return 0

    def finish(self) -> int:
        """Before exit: every matched reader acknowledged everything; the closing line.
        1 if samples were dropped (a recorder lacks them; a reader that left with samples
        pending is reported only: when the plant stops first, that is the end of the run)."""
        self.outbox.drain((self.pub_wave, self.pub_wind))
        lost = self.outbox.report()
        if lost:
            self.get_logger().error(f"stopped after {self.published} samples; {lost}")
        else:
            self.get_logger().info(f"stopped after {self.published} samples")
        return 1 if self.outbox.dropped else 0


def main(argv=None) -> int:
    usage = help_text("fowt_sim", "disturbance", DISTURBANCE_PARAMETERS)
    return run(DisturbanceNode, "disturbance", argv, usage)


if __name__ == "__main__":
    sys.exit(main())

