"""The plant node: the core's `Plant` stepped on ROS 2 topics.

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
writers never drop a sample while a reader is matched (node_runtime.Outbox); what is
lost anyway is counted (`dropped <topic>`), and with `wait_for_recorder` set the node
exits 1. The core's actuator range and rate limits apply and are counted. Everything
is reported on /diagnostics.
"""

from __future__ import annotations

import math
import sys
import threading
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

from ..core.actuators import BETA_RANGE, BETA_RATE, TAU_RANGE, TAU_RATE
from ..core.params import DEFAULT_PARAMS, load_params
from ..core.plant import Plant
from ..core.realtime import DeadlineScheduler, TimingStats, not_a_multiple
from . import node_runtime
from .node_runtime import MODES, Outbox, Spec, StopFlag, declare_all, deep_qos, refuse, run

RESEND_PERIOD = 0.2        # s wall: how often a waiting lockstep plant re-announces its step
STARTUP_ABSENCE = 30.0     # s wall a lockstep sender may be absent before its first message (start-up)
NS = convert.NS
# ----------------------------------------------------------------------------- bookkeeping
class CommandSupervisor:
    """Validated commands by stamp, the last good one, the watchdog (no ROS here).

    Ages are in the caller's clock: wall seconds in realtime, simulated otherwise.
    """

    def __init__(self, fallback: tuple[float, float], timeout: float):
        self.fallback = fallback
        self.timeout = timeout
        self.by_stamp: dict[int, tuple[float, float]] = {}
        self.last: tuple[float, float] | None = None
        self.last_stamp = -1
        self.last_time = -math.inf
        self.received = self.rejected = self.fallbacks = 0
        self.state = "waiting"          # waiting (none yet) | ok | fallback
        self.last_reason = ""

    def offer(self, stamp_ns: int, value: tuple[float, float] | None, now: float,
              reason: str = "") -> bool:
        self.received += 1
        if value is None:
            self.rejected += 1
            self.last_reason = reason
            return False
        self.by_stamp[stamp_ns] = value
        if len(self.by_stamp) > 256:
            for key in sorted(self.by_stamp)[:-128]:
                del self.by_stamp[key]
        if stamp_ns >= self.last_stamp:
            self.last, self.last_stamp, self.last_time = value, stamp_ns, now
        return True

    def current(self, now: float) -> tuple[tuple[float, float], str | None]:
        """The command to hold now and, when the watchdog state changes, what to say."""
        if self.last is not None and now - self.last_time <= self.timeout:
            said = "commands resumed: closed loop" if self.state == "fallback" else None
            self.state = "ok"
            return self.last, said
        said = None
        if self.state == "ok":
            self.state = "fallback"
            self.fallbacks += 1
            said = (f"no command for {self.timeout:g} s: falling back to the operating point "
                    f"(blade pitch {self.fallback[0]:g} deg, torque {self.fallback[1]:g} kN*m)")
        return self.fallback, said

    def take(self, stamp_ns: int, now: float):
        """The command stamped exactly stamp_ns (lockstep), marking it fresh, or None."""
        value = self.by_stamp.pop(stamp_ns, None)
        if value is not None:
            self.last_time = max(self.last_time, now)
        return value

    def trip(self) -> str | None:
        """Lockstep: the sender has been absent for `timeout`."""
        if self.state != "fallback":
            self.state = "fallback"
            self.fallbacks += 1
            return (f"no controller for {self.timeout:g} s (no live publisher of the command): "
                    f"falling back to the operating point (blade pitch {self.fallback[0]:g} deg, "
                    f"torque {self.fallback[1]:g} kN*m)")
        return None


class StampBuffer:
    """Disturbance samples by stamp (ns), the newest kept for realtime."""

    def __init__(self):
        self.by_stamp: dict[int, object] = {}
        self.newest = None
        self.newest_stamp = -1

    def put(self, stamp_ns: int, value) -> None:
        self.by_stamp[stamp_ns] = value
        if stamp_ns >= self.newest_stamp:
            self.newest, self.newest_stamp = value, stamp_ns

    def get(self, stamp_ns: int):
        return self.by_stamp.get(stamp_ns)

    def drop_before(self, stamp_ns: int) -> None:
        if len(self.by_stamp) > 64:
            for key in [k for k in self.by_stamp if k < stamp_ns]:
                del self.by_stamp[key]


class Presence:
    """Whether the sender of a lockstep input is there, a matched publisher whose liveliness
    is not lost, and for how long it has not been: the watchdog acts on absence, never on
    slowness. Times are wall seconds: absence is a fact of the graph, not of the trajectory."""

    def __init__(self):
        self.alive: int | None = None     # live publishers, from the liveliness events
        self.absent_since: float | None = None

    def on_liveliness(self, info) -> None:
        self.alive = info.alive_count

    def heard(self) -> None:
        """A message from the sender: it is there (an absence seen earlier has ended)."""
        self.absent_since = None

    def absence(self, matched: int, now: float) -> float:
        """Seconds the sender has been absent (0 while it is present), as last observed."""
        if matched > 0 and (self.alive is None or self.alive > 0):
            self.absent_since = None
            return 0.0
        if self.absent_since is None:
            self.absent_since = now
        return now - self.absent_since


# ----------------------------------------------------------------------------- the node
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
        op = self.model_params.operating_point
        self.gearbox = float(self.model_params.gyroscopic["gearbox_ratio"])
        self.commands = CommandSupervisor((op["blade_pitch"], op["generator_torque"]),
                                          p["command_timeout"])
        self.wave = StampBuffer()
        self.wind = StampBuffer()
        self.default_wave = (0.0, 0.0, op["wave_heading"])
        self.default_wind = op["wind_speed"]
        # One lock, two conditions: a disturbance sample must not wake a wait for a command.
        self.lock = threading.RLock()
        self.got_disturbance = threading.Condition(self.lock)
        self.got_command = threading.Condition(self.lock)
        self.sent_at: dict[int, float] = {}      # tick stamp -> perf_counter at publish
        self.round_trip = TimingStats()          # ms, outputs published -> command for them
        self.limited = {BETA_RANGE: 0, BETA_RATE: 0, TAU_RANGE: 0, TAU_RATE: 0}
        self.limited_steps = 0
        self.duration, self.rtf = p["duration"], p["real_time_factor"]
        self.control_period = p["control_period"]
        self.publish_period = p["publish_period"]
        self.disturbance_period = p["disturbance_period"]
        self.markers_every = int(round(p["markers_period"] / self.dt))
        self._derive_counts()
        self.diag_period = p["diagnostics_period"]
        self.progress_period = p["progress_period"]
        self.wait_subs = p["wait_for_subscribers"]
        self.wait_recorder = p["wait_for_recorder"]
        self.wait_topics = p["wait_for_topics"]
        self.scheduler = DeadlineScheduler(self.dt)
        self.t0_ns = 0
        self.azimuth = 0.0
        self.wall_start = None
        self._held = self.commands.fallback
        self.allow_fallback = p["allow_fallback"]
        self.fallback_steps = 0                  # steps on a fallback command or disturbance
        self._command_fallback = self._disturbance_fallback = False
        self._wave_pub_seen, self._wave_pub_checked = False, -math.inf
        self.add_on_set_parameters_callback(self._on_set)

        qos = topics.qos_profile
        self.pub_pose = self.create_publisher(PoseStamped, topics.PLATFORM_POSE.name,
                                              self._output_qos(topics.PLATFORM_POSE))
        self.pub_twist = self.create_publisher(TwistStamped, topics.PLATFORM_TWIST.name,
                                               self._output_qos(topics.PLATFORM_TWIST))
        self.pub_joints = self.create_publisher(JointState, topics.ROTOR_JOINTS.name,
                                                self._output_qos(topics.ROTOR_JOINTS))
        self.pub_clock = (self.create_publisher(Clock, topics.CLOCK.name, self._output_qos(topics.CLOCK))
                          if self.mode != "realtime" else None)
        self.pub_markers = (self.create_publisher(MarkerArray, topics.MARKERS.name,
                                                  self._output_qos(topics.MARKERS))
                            if self.markers_every else None)
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS.name,
                                              qos(topics.DIAGNOSTICS))
        self.rejections = node_runtime.Rejections(self)
        self.inputs = {t.name: self._input(t, msg_type, callback) for t, msg_type, callback in (
            (topics.WAVE, Vector3Stamped, self._on_wave), (topics.WIND, Vector3Stamped, self._on_wind),
            (topics.ACTUATOR_CMD, JointState, self._on_command))}
        self.outbox = Outbox(self.get_logger(), stop)
        self._send = self.outbox.publish if self.mode != "realtime" else (lambda pub, msg: pub.publish(msg))
        self.rejections.guard_sim_clock()
        self._clock_msg = Clock()
        self._pose_msg, self._twist_msg, self._joints_msg = PoseStamped(), TwistStamped(), JointState()
        self.get_logger().info(
            f"{self.mode} mode, dt {self.dt:g} s, control period {self.control_period:g} s, "
            f"parameters {self.model_params.source or p['params_file']}")

    def _output_qos(self, topic):
        return deep_qos(topic, self.mode)

    def _input(self, topic, msg_type, callback):
        """(subscription, Presence) of an input. Lockstep requests the senders' liveliness lease
        and follows their liveliness; the other modes accept any publisher (a replayer)."""
        presence = Presence()
        profile = topics.qos_profile(topic)
        events = None
        if self.mode == "lockstep":
            def incompatible(info, name=topic.name):
                self.get_logger().error(
                    f"{name}: a publisher's QoS does not match (lockstep needs reliable and a "
                    f"liveliness lease <= {topic.lease:g} s, as fowt_msgs_py.topics gives): ignored",
                    throttle_duration_sec=10.0)
            events = SubscriptionEventCallbacks(liveliness=presence.on_liveliness,
                                                incompatible_qos=incompatible)
        else:
            profile.liveliness_lease_duration = Duration()    # default: infinite, any publisher
        sub = self.create_subscription(msg_type, topic.name, self.rejections.guard(topic.name, callback),
                                       profile, event_callbacks=events)
        return sub, presence

    def _absence(self, *names: str) -> float:
        """Lockstep: wall seconds the longest-absent sender of these inputs has been absent."""
        now = time.monotonic()
        return max(presence.absence(sub.get_publisher_count(), now)
                   for sub, presence in (self.inputs[n] for n in names))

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
                    self.rtf = prm.value
                    self.wall_start = None           # re-anchor the pacing
                elif prm.name == "duration":
                    self.duration = prm.value
                    self._derive_counts()
                elif prm.name == "control_period":
                    self.control_period = prm.value
                    self._derive_counts()
                elif prm.name == "command_timeout":
                    self.commands.timeout = prm.value
                elif prm.name == "apply_limits":
                    self.plant.apply_limits = prm.value
                elif prm.name == "diagnostics_period":
                    self.diag_period = prm.value
                elif prm.name == "progress_period":
                    self.progress_period = prm.value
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
        with self.lock:
            self.wave.put(convert.ns_from_stamp(msg.header.stamp), value)
            self.inputs[topics.WAVE.name][1].heard()
            self.got_disturbance.notify()

    def _on_wind(self, msg):
        value = convert.wind_from_msg(msg, self._window(convert.SAMPLE_AHEAD_S))
        with self.lock:
            self.wind.put(convert.ns_from_stamp(msg.header.stamp), value)
            self.inputs[topics.WIND.name][1].heard()
            self.got_disturbance.notify()

    def _on_command(self, msg):
        stamp = convert.ns_from_stamp(msg.header.stamp)
        try:
            value, reason = convert.command_from_msg(msg, self._window(convert.COMMAND_AHEAD_S)), ""
        except convert.MalformedMessage as exc:
            value, reason = None, str(exc)
        with self.lock:
            sent = self.sent_at.pop(stamp, None)
            if sent is not None:
                self.round_trip.add((time.perf_counter() - sent) * 1e3)
            self.commands.offer(stamp, value, self._now_for_watchdog(stamp), reason)
            self.inputs[topics.ACTUATOR_CMD.name][1].heard()
            self.got_command.notify()
        if value is None:
            raise convert.MalformedMessage(reason)

    def _now_for_watchdog(self, stamp_ns: int) -> float:
        # realtime: wall receipt time; otherwise the command's own simulated time.
        if self.mode == "realtime":
            return time.monotonic()
        return (stamp_ns - self.t0_ns) / NS

    # -- the step loop (main thread)
    def run(self) -> int:
        if self.mode != "realtime" and self.wait_subs:
            deadline = time.monotonic() + 30.0
            while (self.pub_pose.get_subscription_count() < self.wait_subs and not self.stop
                   and time.monotonic() < deadline):
                time.sleep(0.01)
        if self.wait_recorder:
            self._wait_for_recorder(self.wait_recorder)
        if self.mode == "realtime":
            # Stamps = deadlines in system time, starting on a multiple of the control period so
            # that every node agrees on which stamps are control ticks.
            grid = int(round((self.control_period or self.dt) * NS))
            now_ns = time.time_ns()
            self.t0_ns = (now_ns // grid + 2) * grid
            self.scheduler.start(time.monotonic() + (self.t0_ns - now_ns) / NS)
        self.run_start = time.monotonic()
        next_diag = time.monotonic() + self.diag_period
        next_progress = time.monotonic() + self.progress_period
        self.wall_start = None
        while not self.stop:
            k = self.plant.step_count
            if self.n_end is not None and k >= self.n_end:
                break
            if self.mode == "realtime":
                self.scheduler.wait()
            elif self.mode == "fast" and self.rtf > 0:
                self._pace(k)
            stamp_ns = self.t0_ns + k * self.dt_ns
            tick = k % self.every == 0
            y = self.plant.outputs().tolist()
            # What the controller reads goes out first and its answer is awaited; /clock
            # follows (nothing waits for it: the disturbance node runs ahead).
            published = tick or k % self.publish_every == 0
            if published:
                stamp = convert.stamp_from_ns(stamp_ns)
                self._publish_measured(y, stamp_ns, stamp, tick)
            command = self._command(k, stamp_ns, tick, y)
            if command is None:      # stopped while waiting
                break
            if published:
                self._publish_clock(stamp)
            if self.markers_every and k % self.markers_every == 0:     # after the command: off the round trip
                self._send(self.pub_markers, convert.markers_from_outputs(y, self.azimuth,
                                                                          convert.stamp_from_ns(stamp_ns)))
            self._advance_azimuth(y)
            if k % self.disturbance_every == 0:
                self._held_disturbance = self._disturbance(k, stamp_ns)
            wave, wind = self._held_disturbance
            flags = self.plant.step(wave[0], wave[2], wind, *command)
            if self._command_fallback or self._disturbance_fallback:
                self.fallback_steps += 1
            if flags:
                self.limited_steps += 1
                for bit in self.limited:
                    if flags & bit:
                        self.limited[bit] += 1
            if time.monotonic() >= next_diag:
                self._publish_diagnostics()
                next_diag = time.monotonic() + self.diag_period
            if self.progress_period and time.monotonic() >= next_progress:
                self.get_logger().info(f"progress: {self.plant.time:.3f} s simulated of {self.duration:g} s, "
                                       f"real-time factor {self._rtf():.2f}")
                next_progress = time.monotonic() + self.progress_period
        return self._finish()

    def _finish(self) -> int:
        """The last diagnostics, every reader served, the closing line; 1 if a guarantee asked
        for is broken: lockstep steps on a fallback (unless allow_fallback), samples lost
        while recording (wait_for_recorder)."""
        self._publish_diagnostics()
        self.outbox.drain([pub for pub in (self.pub_pose, self.pub_twist, self.pub_joints, self.pub_diag,
                                           self.pub_clock, self.pub_markers) if pub is not None])
        done = self.n_end is not None and self.plant.step_count >= self.n_end
        line = (f"{'done' if done else 'stopped'} after {self.plant.step_count} steps "
                f"({self.plant.time:g} s simulated, real-time factor {self._rtf():.1f})")
        broken = False
        if self.fallback_steps and self.mode == "lockstep":
            line += f"; not deterministic: {self.fallback_steps} steps on fallback"
            line += " (allowed)" if self.allow_fallback else ""
            broken = not self.allow_fallback
        elif self.fallback_steps:
            line += f"; {self.fallback_steps} steps on fallback"
        lost = self.outbox.report()
        if lost:
            line += f"; {lost}" + ("" if self.wait_recorder else " (no recording asked for)")
            # Stopped by a signal, the whole graph stops with the plant: a reader leaving with
            # samples pending is expected then (the recorder keeps what had arrived by its own
            # signal), a dropped sample is not.
            broken = broken or bool(self.wait_recorder and (done or self.outbox.dropped))
        if broken:
            self.get_logger().error(line)
        else:
            self.get_logger().info(line)
        return 1 if broken else 0

    def _wait_for_recorder(self, name: str, timeout_s: float = 30.0) -> None:
        """Until `name` subscribes to every topic of `wait_for_topics` (default: each topic that
        has a publisher now): a recording then holds the run from its first message (the
        disturbance and the controller publish only after /clock starts)."""
        listed = [t for t in self.wait_topics.split(",") if t]
        wanted = listed or [t.name for t in topics.ALL_TOPICS if t.name != topics.DIAGNOSTICS.name]
        deadline = time.monotonic() + timeout_s
        while not self.stop:
            missing = [n for n in wanted if (n in listed or self.count_publishers(n) > 0) and not any(
                info.node_name == name for info in self.get_subscriptions_info_by_topic(n))]
            if not missing:
                time.sleep(0.2)      # graph info first, endpoint matching right behind it
                return
            if time.monotonic() > deadline:
                self.get_logger().warning(f"recorder {name!r} not subscribed to {', '.join(missing)}")
                return
            time.sleep(0.02)

    def _pace(self, k: int) -> None:
        if self.wall_start is None:
            self.wall_start = (time.monotonic(), k)
        t_wall = self.wall_start[0] + (k - self.wall_start[1]) * self.dt / self.rtf
        while not self.stop:
            left = t_wall - time.monotonic()
            if left <= 0:
                return
            time.sleep(min(left, 0.05))

    def _publish_measured(self, y, stamp_ns: int, stamp, tick: bool) -> None:
        if tick:
            with self.lock:
                self.sent_at[stamp_ns] = time.perf_counter()
                if len(self.sent_at) > 64:
                    self.sent_at.pop(min(self.sent_at))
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
        if self.pub_clock is not None:
            self._clock_msg.clock = stamp
            self._send(self.pub_clock, self._clock_msg)
        y, published = self._last_outputs
        if published != stamp_ns:         # a step between publish ticks: /clock only
            return
        self._send(self.pub_pose, convert.pose_from_outputs(y, stamp))
        self._send(self.pub_twist, convert.twist_from_outputs(y, stamp))
        self._send(self.pub_joints, self._joints(y, stamp, out=JointState()))

    def _disturbance(self, k: int, stamp_ns: int):
        """(wave, wind) for [t_k, t_k+1): by exact stamp in lockstep (waiting as long as the
        disturbance node is present), fast (briefly waiting while a disturbance node is
        there), the newest sample in realtime."""
        if self.mode == "fast" and time.monotonic() - self._wave_pub_checked > 1.0:
            self._wave_pub_seen = self.count_publishers(topics.WAVE.name) > 0
            self._wave_pub_checked = time.monotonic()
        with self.lock:
            def stamped():
                pair = self.wave.get(stamp_ns), self.wind.get(stamp_ns)
                return pair if pair[0] is not None and pair[1] is not None else None
            if self.mode == "realtime":
                pair = None
            elif self.mode == "fast":
                limit, start = (0.05 if self._wave_pub_seen else 0.0), time.monotonic()
                pair = self._await(self.got_disturbance, stamped, stamp_ns,
                                   lambda: time.monotonic() - start >= limit, "the disturbance")
            else:
                first = self.wave.newest is None or self.wind.newest is None
                allowed = max(self.commands.timeout, STARTUP_ABSENCE) if first else self.commands.timeout
                pair = self._await(self.got_disturbance, stamped, stamp_ns,
                                   lambda: self._absence(topics.WAVE.name, topics.WIND.name) >= allowed,
                                   "the disturbance")
                self._disturbance_watchdog(pair is None and not self.stop)
            wave, wind = pair if pair is not None else (self.wave.newest, self.wind.newest)
            if self.mode != "realtime":
                self.wave.drop_before(stamp_ns)
                self.wind.drop_before(stamp_ns)
        return (wave if wave is not None else self.default_wave,
                wind if wind is not None else self.default_wind)

    def _disturbance_watchdog(self, absent: bool) -> None:
        """Lockstep: say when the disturbance falls back (the last sample held) and resumes."""
        if absent and not self._disturbance_fallback:
            self.get_logger().warning(f"no disturbance node for {self.commands.timeout:g} s (no live "
                                      "publisher of the wave and wind): holding the last sample")
        elif not absent and self._disturbance_fallback:
            self.get_logger().info("disturbance resumed")
        self._disturbance_fallback = absent

    def _command(self, k: int, stamp_ns: int, tick: bool, y):
        """The command held over [t_k, t_k+1); None if stopped while waiting."""
        sup = self.commands
        if self.mode != "lockstep":
            now = time.monotonic() if self.mode == "realtime" else (stamp_ns - self.t0_ns) / NS
            with self.lock:
                value, said = sup.current(now)
            if said and sup.state == "fallback":
                self.get_logger().warning(said)
            elif said:      # (rclpy refuses one call site logging at two severities)
                self.get_logger().info(said)
            self._command_fallback = sup.state == "fallback"
            return value
        if not tick:
            return self._held
        with self.lock:
            # The first command may take a process start and discovery: its sender may be
            # absent longer before the watchdog falls back.
            allowed = max(sup.timeout, STARTUP_ABSENCE) if sup.state == "waiting" else sup.timeout
            value = self._await(self.got_command, lambda: sup.take(stamp_ns, (stamp_ns - self.t0_ns) / NS),
                                stamp_ns, lambda: self._absence(topics.ACTUATOR_CMD.name) >= allowed,
                                "the command")
        if value is None and self.stop:
            return None
        if value is not None:
            if sup.state == "fallback":
                self.get_logger().info("commands resumed: closed loop")
            sup.state = "ok"
            self._held = value
        else:
            said = sup.trip()
            if said:
                self.get_logger().warning(said)
            self._held = sup.fallback
        self._command_fallback = value is None
        return self._held

    def _await(self, cond: threading.Condition, take, stamp_ns: int, gone, what: str):
        """Wait (lock held) until take() gives a value; None once gone() (checked after a spin,
        so the graph's news is in) or when stopped. Step stamp_ns is re-announced every
        RESEND_PERIOD while waiting."""
        start = time.monotonic()
        resend, timeout = start + RESEND_PERIOD, 0.0
        while not self.stop:
            value = take()
            if value is not None:
                return value
            if timeout and gone():
                return None
            now = time.monotonic()
            if now >= resend:
                self._republish(stamp_ns)
                resend = now + RESEND_PERIOD
                if now - start > 5.0:
                    self.get_logger().warning(f"lockstep: waiting for {what} stamped {stamp_ns / NS:.3f} s",
                                              throttle_duration_sec=5.0)
            self._wait(cond, timeout)
            timeout = 0.05
        return None

    def _wait(self, cond: threading.Condition, timeout: float) -> None:
        """Wait (lock held) for a callback to change what cond guards, at most `timeout` s."""
        if self.executor_here is None:
            cond.wait(timeout=timeout)
        else:
            self.executor_here.spin_once(timeout_sec=timeout)   # callbacks run here (RLock)

    # -- diagnostics
    def _rtf(self) -> float:
        wall = time.monotonic() - getattr(self, "run_start", time.monotonic())
        return self.plant.time / wall if wall > 0 else 0.0

    def _publish_diagnostics(self) -> None:
        sup = self.commands
        values = {"mode": self.mode, "step_count": self.plant.step_count, "sim_time": self.plant.time,
                  "real_time_factor": self._rtf()}
        if self.mode == "realtime":
            s = self.scheduler.summary()
            values.update({"overruns": s["overruns"],
                           "latency_p50_ms": s["latency_p50_ms"], "latency_p99_ms": s["latency_p99_ms"],
                           "latency_max_ms": s["latency_max_ms"], "jitter_p50_ms": s["jitter_p50_ms"],
                           "jitter_p99_ms": s["jitter_p99_ms"], "jitter_max_ms": s["jitter_max_ms"],
                           "late_2ms_share": s["late_2ms_share"]})
        else:
            values["overruns"] = 0
        with self.lock:
            rt = self.round_trip.summary()
            values.update({"round_trip_p50_ms": rt["p50"], "round_trip_p99_ms": rt["p99"],
                           "round_trip_max_ms": rt["max"], "round_trips": self.round_trip.count,
                           "commands_received": sup.received, "commands_rejected": sup.rejected,
                           "last_rejection": sup.last_reason,
                           "watchdog": sup.state, "fallbacks": sup.fallbacks,
                           "fallback steps": self.fallback_steps})
        if self.mode != "realtime":      # (realtime writers keep the last samples: no waiting)
            values.update({f"dropped {pub.topic_name}": self.outbox.dropped.get(pub.topic_name, 0)
                           for pub in (self.pub_pose, self.pub_twist, self.pub_joints, self.pub_clock,
                                       self.pub_markers) if pub is not None})
        values.update(self.rejections.values())
        values.update({"limited_steps": self.limited_steps,
                       "limited_blade_pitch_range": self.limited[BETA_RANGE],
                       "limited_blade_pitch_rate": self.limited[BETA_RATE],
                       "limited_generator_torque_range": self.limited[TAU_RANGE],
                       "limited_generator_torque_rate": self.limited[TAU_RATE]})
        finite = all(math.isfinite(v) for v in self.plant.outputs().tolist())
        values["state_finite"] = finite
        level, message = 0, "ok"
        if sup.state == "fallback":
            level, message = 1, "watchdog: no command, holding the operating point"
        elif self._disturbance_fallback:
            level, message = 1, "watchdog: no disturbance, holding the last sample"
        elif values["overruns"]:
            level, message = 1, f"{values['overruns']} overruns"
        if not finite:
            level, message = 2, "non-finite plant state"
        stamp = convert.stamp_from_ns(self.t0_ns + self.plant.step_count * self.dt_ns)
        self.pub_diag.publish(convert.diagnostic_array("fowt plant", "plant", level, message, values, stamp))


def main(argv=None) -> int:
    return run(PlantNode, "plant", argv)


if __name__ == "__main__":
    sys.exit(main())
