"""The plant node: the core's `Plant` stepped on ROS 2 topics.

The node translates messages and parameters; its parts are in `nodes/plant/`: the inputs'
supervision (watchdog, presence), the pacing per mode, the diagnostics.

Every step k publishes the outputs y_k stamped t_k (pose, twist and rotor joints, then,
once the command for [t_k, t_k+1) is taken, `/clock` in fast/lockstep; with
`publish_period` only every that many seconds and at every control tick), then takes
the disturbance for [t_k, t_k+1) and calls `Plant.step` (plant.py's timing convention).
Every `markers_period` of simulated time the turbine goes out as markers (/fowt/markers,
fowt_msgs_py.markers) for a 3D viewer, after the step's command: off the lockstep round trip.

Modes (parameter `mode`, fixed at start):
- realtime: steps on absolute wall-clock deadlines (realtime.DeadlineScheduler) in
  the main thread while an executor thread takes messages; stamps are the deadlines
  in system time, aligned to a multiple of `control_period`; the newest disturbance
  and command are used.
- fast: as fast as possible (`real_time_factor` 0) or paced at a factor; stamps are
  simulated time from 0; the newest command is used, the disturbance stamped t_k if
  the disturbance node delivers it in time.
- lockstep: deterministic. Step k waits for the wave and wind stamped t_k and, when
  k*dt is a multiple of `control_period`, for the command stamped t_k, however long,
  as long as their sender is present: a matched publisher whose liveliness (lease
  topics.LIVELINESS_LEASE) is not lost. While it waits it republishes /clock (and at
  ticks the outputs) every 0.2 s wall: the disturbance node treats a repeated /clock
  as "resend from here", the controller answers a repeated stamp with its cached
  command, so a discovery race or a restarted controller cannot stall the run.

Safety: malformed commands, waves and winds are rejected (`rejected <topic>`, logged,
last good one kept). The watchdog falls back to the operating point (beta_nom, tau0)
and says so: in realtime and fast mode after `command_timeout` without a good command;
in lockstep only after the sender has been absent for `command_timeout` (the
disturbance likewise: the last sample is held). A lockstep step on a fallback is not
the deterministic trajectory: such steps are counted (`fallback steps`), named in the
closing line, and the node exits 1 unless `allow_fallback`. Faster than real time the
writers never drop a sample while a reader is matched (runtime.outbox.Outbox); what is
lost anyway is counted (`dropped <topic>`), and with `wait_for_recorder` set the node
exits 1. The core's actuator range and rate limits apply and are counted. Everything
is reported on /diagnostics.
"""

from __future__ import annotations

import math
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, TwistStamped, Vector3Stamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.duration import Duration
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from visualization_msgs.msg import MarkerArray

from fowt_msgs_py import convert, topics, units

from ..core.params import DEFAULT_PARAMS, load_params
from ..core.plant import Plant
from ..core.realtime import not_a_multiple
from .plant import diagnostics, stepping
from .plant.supervision import InputSupervisor
from .runtime.outbox import Outbox
from .runtime.parameters import MODES, Spec, declare_all, refuse
from .runtime.process import StopFlag, run
from .runtime.qos import deep_qos
from .runtime.rejections import Rejections

NS = convert.NS

PLANT_PARAMETERS = {
    "params_file": Spec(DEFAULT_PARAMS, "model parameter file: a path or a bundled name",
                        read_only=True),
    "dt": Spec(0.01, "plant step [s]", 1e-4, 1.0, read_only=True),
    "mode": Spec("realtime", "realtime | fast | lockstep", choices=MODES, read_only=True),
    "real_time_factor": Spec(0.0, "fast mode: simulated s per wall s (0 = as fast as possible)",
                             0.0, 10000.0),
    "duration": Spec(0.0, "simulated time to run [s] (0 = until stopped); the node exits 0 when done",
                     0.0, 1e7),
    "control_period": Spec(0.05, "control period [s], a multiple of dt (0 = every step); lockstep "
                           "waits for a command stamped t_k at each multiple", 0.0, 100.0),
    "publish_period": Spec(0.0, "period of the outputs and /clock [s], a multiple of dt that divides "
                           "control_period (0 = every step); control ticks are always published",
                           0.0, 100.0, read_only=True),
    "disturbance_period": Spec(0.0, "period of the wave and wind samples [s], a multiple of dt "
                               "(the disturbance node's dt; 0 = every step); each sample is held "
                               "until the next", 0.0, 100.0, read_only=True),
    "markers_period": Spec(0.2, "period of the turbine markers on /fowt/markers [s simulated], a "
                           "multiple of dt (0 = none)", 0.0, 100.0, read_only=True),
    "command_timeout": Spec(0.5, "watchdog [s]: wall seconds without a command in realtime, "
                            "simulated seconds in fast mode; in lockstep, wall seconds the command "
                            "or disturbance sender has been absent", 0.001, 3600.0),
    "allow_fallback": Spec(False, "lockstep: exit 0 even when steps ran on a fallback (the run is "
                           "then not deterministic)"),
    "apply_limits": Spec(True, "apply the actuator range and rate limits of the parameter file"),
    "diagnostics_period": Spec(1.0, "period of /diagnostics [wall s]", 0.01, 3600.0),
    "progress_period": Spec(0.0, "log `progress: T s simulated of D s, real-time factor X` every "
                            "that many wall seconds (fowt launch draws its progress bar from it; "
                            "0 = never)", 0.0, 3600.0),
    "wait_for_subscribers": Spec(0, "fast/lockstep: wait (up to 30 s) until the pose topic has this "
                                 "many subscribers before step 0", 0, 100, read_only=True),
    "wait_for_recorder": Spec("", "node name of a recorder that must subscribe to every published "
                              "topic of the graph before step 0 (up to 30 s); empty: none",
                              read_only=True),
    "wait_for_topics": Spec("", "comma-separated topics the recorder must have subscribed to "
                            "(default: every topic that has a publisher at the start)", read_only=True),
}


class PlantNode(Node):
    drives = True       # run() is the step loop

    def __init__(self, stop: StopFlag, **node_options):
        super().__init__("plant", **node_options)
        self.stop = stop
        p = declare_all(self, PLANT_PARAMETERS)
        reason = self._cross_check(p, p)
        if reason:
            raise ValueError(reason)
        self.model_params = load_params(p["params_file"])     # ParameterError: one line, exit 2
        self.mode, self.dt = p["mode"], p["dt"]
        self.spins_itself = self.mode == "lockstep"   # it blocks on every exchange anyway
        self.executor_here = None
        self.dt_ns = int(round(self.dt * NS))
        self.plant = Plant(self.model_params, self.dt, p["apply_limits"])
        self.gearbox = float(self.model_params.gyroscopic["gearbox_ratio"])
        self._keep_parameters(p)
        self.pacing = stepping.pacing_for(self.mode, self.dt, p["real_time_factor"], stop)
        self.supervision = self._supervision(p["command_timeout"])
        self.counters, self.round_trip = diagnostics.StepCounters(), diagnostics.RoundTrip()
        self.diag_every = diagnostics.Every(p["diagnostics_period"])
        self.progress_every = diagnostics.Every(p["progress_period"])
        self.t0_ns, self.run_start, self.azimuth = 0, None, 0.0
        self._last_outputs = (None, -1)          # (y, stamp) last published
        self.add_on_set_parameters_callback(self._on_set)
        self._create_publishers()
        self.rejections = Rejections(self)
        self.inputs = {t.name: self._input(t, msg_type, callback) for t, msg_type, callback in (
            (topics.WAVE, Vector3Stamped, self._on_wave), (topics.WIND, Vector3Stamped, self._on_wind),
            (topics.ACTUATOR_CMD, JointState, self._on_command))}
        self.rejections.guard_sim_clock()
        self.get_logger().info(
            f"{self.mode} mode, dt {self.dt:g} s, control period {self.control_period:g} s, "
            f"parameters {self.model_params.source or p['params_file']}")

    def _keep_parameters(self, p: dict) -> None:
        self.duration = p["duration"]
        self.control_period = p["control_period"]
        self.publish_period = p["publish_period"]
        self.disturbance_period = p["disturbance_period"]
        self.markers_every = int(round(p["markers_period"] / self.dt))
        self._derive_counts()
        self.wait_subs = p["wait_for_subscribers"]
        self.wait_recorder = p["wait_for_recorder"]
        self.wait_topics = p["wait_for_topics"]
        self.allow_fallback = p["allow_fallback"]

    def _supervision(self, timeout: float) -> InputSupervisor:
        op = self.model_params.operating_point
        return InputSupervisor(
            self.mode, (op["blade_pitch"], op["generator_torque"]), timeout,
            default_wave=(0.0, 0.0, op["wave_heading"]), default_wind=op["wind_speed"],
            logger=self.get_logger(), stop=self.stop, republish=self._republish,
            matched=lambda name: self.inputs[name].get_publisher_count(),
            publishers=self.count_publishers, executor=lambda: self.executor_here)

    def _create_publishers(self) -> None:
        def publisher(msg_type, topic):
            return self.create_publisher(msg_type, topic.name, deep_qos(topic, self.mode))
        self.pub_pose = publisher(PoseStamped, topics.PLATFORM_POSE)
        self.pub_twist = publisher(TwistStamped, topics.PLATFORM_TWIST)
        self.pub_joints = publisher(JointState, topics.ROTOR_JOINTS)
        self.pub_clock = publisher(Clock, topics.CLOCK) if self.mode != "realtime" else None
        self.pub_markers = publisher(MarkerArray, topics.MARKERS) if self.markers_every else None
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS.name,
                                              topics.qos_profile(topics.DIAGNOSTICS))
        self.outbox = Outbox(self.get_logger(), self.stop)
        self._send = self.outbox.publish if self.mode != "realtime" else (lambda pub, msg: pub.publish(msg))
        self._clock_msg = Clock()
        self._pose_msg, self._twist_msg, self._joints_msg = PoseStamped(), TwistStamped(), JointState()

    def _input(self, topic, msg_type, callback):
        """The subscription of an input. Lockstep requests the senders' liveliness lease and
        follows their liveliness; the other modes accept any publisher (a replayer)."""
        profile = topics.qos_profile(topic)
        events = None
        if self.mode == "lockstep":
            def incompatible(info, name=topic.name):
                self.get_logger().error(
                    f"{name}: a publisher's QoS does not match (lockstep needs reliable and a "
                    f"liveliness lease <= {topic.lease:g} s, as fowt_msgs_py.topics gives): ignored",
                    throttle_duration_sec=10.0)
            presence = self.supervision.presence[topic.name]
            events = SubscriptionEventCallbacks(liveliness=presence.on_liveliness,
                                                incompatible_qos=incompatible)
        else:
            profile.liveliness_lease_duration = Duration()    # default: infinite, any publisher
        return self.create_subscription(msg_type, topic.name, self.rejections.guard(topic.name, callback),
                                        profile, event_callbacks=events)

    # -- parameters
    @staticmethod
    def _cross_check(new: dict, current: dict) -> str | None:
        """Periods against the step grid: `new` values, the others from `current` (which holds
        the read-only dt and publish_period)."""
        dt, publish = current["dt"], current["publish_period"]
        period = new.get("control_period")
        for name, value, base, base_name in (("publish_period", new.get("publish_period"), dt, "dt"),
                                             ("disturbance_period", new.get("disturbance_period"), dt, "dt"),
                                             ("markers_period", new.get("markers_period"), dt, "dt"),
                                             ("control_period", period, dt, "dt"),
                                             ("control_period", period, publish, "publish_period")):
            reason = value and base and not_a_multiple(name, value, base, base_name)
            if reason:
                return reason
        if publish and period == 0 and publish != dt:
            return f"control_period: 0 (every step) needs publish_period 0 or dt, not {publish} s"
        return None

    def _derive_counts(self) -> None:
        """Step counts of the duration and control period (not recomputed every step)."""
        self.n_end = int(round(self.duration / self.dt)) if self.duration > 0 else None
        self.every = max(1, int(round(self.control_period / self.dt))) if self.control_period else 1
        self.publish_every = max(1, int(round(self.publish_period / self.dt))) if self.publish_period else 1
        self.disturbance_every = (max(1, int(round(self.disturbance_period / self.dt)))
                                  if self.disturbance_period else 1)

    def _on_set(self, params) -> SetParametersResult:
        fixed = {"dt": self.dt, "publish_period": self.publish_period}
        result = refuse(PLANT_PARAMETERS, params, lambda new: self._cross_check(new, fixed))
        if result.successful:
            for prm in params:
                if prm.name == "real_time_factor":
                    self.pacing.set_factor(prm.value)
                elif prm.name == "duration":
                    self.duration = prm.value
                    self._derive_counts()
                elif prm.name == "control_period":
                    self.control_period = prm.value
                    self._derive_counts()
                elif prm.name == "command_timeout":
                    self.supervision.commands.timeout = prm.value
                elif prm.name == "apply_limits":
                    self.plant.apply_limits = prm.value
                elif prm.name == "diagnostics_period":
                    self.diag_every.period = prm.value
                elif prm.name == "progress_period":
                    self.progress_every.period = prm.value
        return result

    # -- subscriptions (executor thread; a MalformedMessage is counted and logged by the guard)
    def _window(self, ahead_s: float) -> convert.StampWindow:
        """The stamps a message may carry: around the system time in realtime, else from 0 to
        the step the plant is at."""
        if self.mode == "realtime":
            return convert.StampWindow.around(time.time_ns(), ahead_s, convert.REALTIME_BEHIND_S)
        return convert.StampWindow.around(self.t0_ns + self.plant.step_count * self.dt_ns, ahead_s)

    def _on_wave(self, msg):
        value = convert.wave_from_msg(msg, self._window(convert.SAMPLE_AHEAD_S))
        self.supervision.wave_arrived(convert.ns_from_stamp(msg.header.stamp), value)

    def _on_wind(self, msg):
        value = convert.wind_from_msg(msg, self._window(convert.SAMPLE_AHEAD_S))
        self.supervision.wind_arrived(convert.ns_from_stamp(msg.header.stamp), value)

    def _on_command(self, msg):
        stamp = convert.ns_from_stamp(msg.header.stamp)
        try:
            value, reason = convert.command_from_msg(msg, self._window(convert.COMMAND_AHEAD_S)), ""
        except convert.MalformedMessage as exc:
            value, reason = None, str(exc)
        self.round_trip.answered(stamp)
        self.supervision.command_arrived(stamp, value, reason)
        if value is None:
            raise convert.MalformedMessage(reason)

    # -- the step loop (main thread)
    def run(self) -> int:
        self._start()
        while not self.stop:
            k = self.plant.step_count
            if self.n_end is not None and k >= self.n_end:
                break
            self.pacing.before(k)
            if not self._step(k):       # stopped while waiting
                break
            if self.diag_every.due():
                self._publish_diagnostics()
            if self.progress_every.due():
                self.get_logger().info(f"progress: {self.plant.time:.3f} s simulated of {self.duration:g} s, "
                                       f"real-time factor {self._rtf():.2f}")
        return self._finish()

    def _start(self) -> None:
        """The readers asked for, then the stamp of step 0."""
        if self.mode != "realtime" and self.wait_subs:
            stepping.wait_for_subscribers(self.pub_pose, self.wait_subs, self.stop)
        if self.wait_recorder:
            stepping.wait_for_recorder(self, self.wait_recorder, self.wait_topics, self.stop)
        self.t0_ns = self.supervision.t0_ns = self.pacing.start(self.control_period)
        self.run_start = time.monotonic()
        self.diag_every.restart()
        self.progress_every.restart()

    def _step(self, k: int) -> bool:
        """Step k: outputs out, the command in, the disturbance, Plant.step; False if stopped
        while waiting for the command."""
        stamp_ns = self.t0_ns + k * self.dt_ns
        tick = k % self.every == 0
        y = self.plant.outputs().tolist()
        # What the controller reads goes out first and its answer is awaited; /clock
        # follows (nothing waits for it: the disturbance node runs ahead).
        published = tick or k % self.publish_every == 0
        if published:
            stamp = convert.stamp_from_ns(stamp_ns)
            self._publish_measured(y, stamp_ns, stamp, tick)
        command = self.supervision.command(stamp_ns, tick)
        if command is None:
            return False
        if published:
            self._publish_clock(stamp)
        if self.markers_every and k % self.markers_every == 0:     # after the command: off the round trip
            self._send(self.pub_markers, convert.markers_from_outputs(y, self.azimuth,
                                                                      convert.stamp_from_ns(stamp_ns)))
        self._advance_azimuth(y)
        if k % self.disturbance_every == 0:
            self._held_disturbance = self.supervision.disturbance(stamp_ns)
        wave, wind = self._held_disturbance
        flags = self.plant.step(wave[0], wave[2], wind, *command)
        self.counters.count(flags, self.supervision.on_fallback)
        return True

    def _finish(self) -> int:
        """The last diagnostics, every reader served, the closing line; 1 if a guarantee asked
        for is broken (diagnostics.closing_line)."""
        self._publish_diagnostics()
        self.outbox.drain([pub for pub in (self.pub_pose, self.pub_twist, self.pub_joints, self.pub_diag,
                                           self.pub_clock, self.pub_markers) if pub is not None])
        done = self.n_end is not None and self.plant.step_count >= self.n_end
        line, broken = diagnostics.closing_line(
            f"{'done' if done else 'stopped'} after {self.plant.step_count} steps "
            f"({self.plant.time:g} s simulated, real-time factor {self._rtf():.1f})",
            lockstep=self.mode == "lockstep", fallback_steps=self.counters.fallback_steps,
            allow_fallback=self.allow_fallback, lost=self.outbox.report(),
            recording=bool(self.wait_recorder), done=done, dropped=bool(self.outbox.dropped))
        if broken:
            self.get_logger().error(line)
        else:
            self.get_logger().info(line)
        return 1 if broken else 0

    # -- publishing
    def _publish_measured(self, y, stamp_ns: int, stamp, tick: bool) -> None:
        if tick:
            self.round_trip.sent(stamp_ns)
        self._send(self.pub_pose, convert.pose_from_outputs(y, stamp, out=self._pose_msg))
        self._send(self.pub_twist, convert.twist_from_outputs(y, stamp, out=self._twist_msg))
        self._send(self.pub_joints, self._joints(y, stamp))
        self._last_outputs = (y, stamp_ns)

    def _joints(self, y, stamp, out=None):
        """Rotor speed and the actuators applied up to t_k (a law such as ROSCO reads them)."""
        return convert.joints_from_outputs(y, self.plant.beta, self.plant.beta_rate, self.plant.tau,
                                           self.azimuth, self.gearbox, stamp, out=out or self._joints_msg)

    def _publish_clock(self, stamp) -> None:
        if self.pub_clock is not None:
            self._clock_msg.clock = stamp
            self._send(self.pub_clock, self._clock_msg)

    def _advance_azimuth(self, y) -> None:
        self.azimuth = math.fmod(self.azimuth + y[convert.ROTOR] * units.RPM_TO_RAD_S * self.dt,
                                 2.0 * math.pi)

    def _republish(self, stamp_ns: int) -> None:
        """A waiting lockstep plant re-announces step k (clock and outputs, same stamp)."""
        stamp = convert.stamp_from_ns(stamp_ns)
        self._publish_clock(stamp)
        y, published = self._last_outputs
        if published != stamp_ns:         # a step between publish ticks: /clock only
            return
        self._send(self.pub_pose, convert.pose_from_outputs(y, stamp))
        self._send(self.pub_twist, convert.twist_from_outputs(y, stamp))
        self._send(self.pub_joints, self._joints(y, stamp, out=JointState()))

    # -- diagnostics
    def _rtf(self) -> float:
        wall = time.monotonic() - self.run_start if self.run_start is not None else 0.0
        return self.plant.time / wall if wall > 0 else 0.0

    def _publish_diagnostics(self) -> None:
        sup = self.supervision
        values = {"mode": self.mode, "step_count": self.plant.step_count, "sim_time": self.plant.time,
                  "real_time_factor": self._rtf(), **self.pacing.diagnostics(), **self.round_trip.values()}
        with sup.lock:
            values.update(diagnostics.command_values(sup.commands))
            watchdog = sup.commands.state
        values["fallback steps"] = self.counters.fallback_steps
        if self.mode != "realtime":      # (realtime writers keep the last samples: no waiting)
            values.update({f"dropped {pub.topic_name}": self.outbox.dropped.get(pub.topic_name, 0)
                           for pub in (self.pub_pose, self.pub_twist, self.pub_joints, self.pub_clock,
                                       self.pub_markers) if pub is not None})
        values.update(self.rejections.values())
        values.update(self.counters.limit_values())
        values["state_finite"] = all(math.isfinite(v) for v in self.plant.outputs().tolist())
        level, message = diagnostics.status(values, watchdog == "fallback", sup.disturbance_fallback)
        stamp = convert.stamp_from_ns(self.t0_ns + self.plant.step_count * self.dt_ns)
        self.pub_diag.publish(convert.diagnostic_array("fowt plant", "plant", level, message, values, stamp))


def main(argv=None) -> int:
    return run(PlantNode, "plant", argv)


if __name__ == "__main__":
    sys.exit(main())
