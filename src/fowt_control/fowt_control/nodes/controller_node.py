"""The controller node: a control law of laws.py on the plant's pose and twist.

For every plant stamp that is a control tick (stamp a multiple of `period`; 0 = every
stamp) it waits for the pose and the twist of that stamp, converts them to paper units,
calls the law and publishes the command stamped with the same plant stamp, which is
what a lockstep plant waits for. A stamp seen again (a waiting plant re-announcing its
step) gets the cached answer: the law is called once per tick, so runs stay
deterministic.

An open-loop law (chirp, nominal, off: laws' `open_loop`) reads nothing of the plant, so
with a lockstep plant its commands need not wait for the outputs they would answer: with
`lead` > 0, on a pose of stamp s the node publishes every tick up to s + `lead` not yet
sent (the plant files commands by stamp, so the command round trip leaves the step's
critical path and any lead gives the same run), and it subscribes to the pose only. A pose
stamp that does not advance (a waiting plant) sends the ticks from there again. `lead` 0
(the default; fowt launch --mode lockstep gives 0.5 s) answers each tick on its pose, as a
closed-loop law does.

Laws (`law`): every law of laws.LAWS, the factory's list: pd (Eq. 36, PitchPD), roll-pitch
and roll-torque (RollLoop; `roll` picks one by `actuator`), off and nominal (Nominal: the
node commands the nominal actuators), chirp (the Fig. 4 excitation, Scenario.commands with
`seed`), rosco and rosco+pd (a Bladed-style library, `discon_library` with `discon_infile`;
laws.Rosco). A library that
fails at a tick (non-finite command, aviFAIL < 0) gets no command sent for that tick
(counted: `discon failures`).

The rosco laws read the hub wind of /fowt/wind, as `fowt simulate` gives the library the
run's series: a tick also waits for the wind sample of its stamp (hub_wind.HubWind). Without a
disturbance node the library gets the parameter file's constant hub wind, said in the log
when the source changes and counted (`constant wind ticks`). Time passed to the law is
the stamp in seconds; for wall-clock stamps (realtime plant) it is counted from the
first stamp seen, so a chirp starts at its beginning.
"""

from __future__ import annotations

import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, TwistStamped, Vector3Stamped
from rclpy.clock import Clock as WallClock
from rclpy.clock import ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from sensor_msgs.msg import JointState

from fowt_control.design import designed_gains, load_gains
from fowt_control.discon import DisconError
from fowt_control.laws import Rosco, make_law, nominal_settings
from fowt_control.nodes.controller_table import CONTROLLER_PARAMETERS, FROM_FILE
from fowt_control.nodes.hub_wind import WALL_STAMP, HubWind
from fowt_msgs_py import convert, topics
from fowt_msgs_py.checks import InputError
from fowt_sim.core.params import load_params
from fowt_sim.core.schema import STATE_NAMES
from fowt_sim.nodes.runtime import serialized
from fowt_sim.nodes.runtime.outbox import Outbox
from fowt_sim.nodes.runtime.parameters import Spec, declare_all, descriptor, help_text, refuse
from fowt_sim.nodes.runtime.process import StopFlag, run
from fowt_sim.nodes.runtime.qos import deep_qos
from fowt_sim.nodes.runtime.rejections import Rejections

NS = convert.NS

def build_law(p: dict, wind=None, say=None):
    """The control law of the parameters (InputError with the reason if they don't fit); `wind(t)`:
    the hub wind a rosco law reads (m/s; None: the parameter file's), `say(text)` where its
    library's console output goes (the node's log)."""
    period, params = p["period"] or None, load_params(p["params_file"])
    name = p["law"]
    if name == "roll":
        name = "roll-pitch" if p["actuator"] == "blade_pitch" else "roll-torque"
    name = "nominal" if name == "off" else name        # a node answers every tick
    pd = {"kp": p["pitch_kp"], "kd": p["pitch_kd"], "pitch_ref": p["pitch_ref"]}
    nominal = {"beta_nom": p["beta_nom"], "tau_nom": p["tau_nom"]}
    roll = {"kp": p["roll_kp"], "kd": p["roll_kd"], "margin": p["roll_margin"], "rate": p["roll_rate"],
            **nominal}
    fields = {"pd": {**pd, **nominal, "beta_range": p["beta_range"], "beta_rate": p["beta_rate"]},
              "roll-pitch": roll, "roll-torque": roll, "nominal": nominal, "rosco+pd": pd,
              "chirp": {"seed": p["seed"], "duration": p["duration"], "excitation": p["excitation"],
                        "chirp_pitch_amplitude": p["chirp_pitch_amplitude"]}}
    return make_law(name, params, period, discon=(p["discon_library"] or None, p["discon_infile"] or None),
                    wind=wind, say=say, **fields.get(name, {}))


class ControllerNode(Node):
    def __init__(self, stop: StopFlag, **node_options):
        super().__init__("controller", **node_options)
        self.stop = stop
        # The parameter file gives the nominal actuators, limits and pitch set point; a value
        # given on the command line (or set later) overrides it.
        specs = dict(CONTROLLER_PARAMETERS)
        files = {name: self.declare_parameter(name, specs[name].default,
                                              descriptor(name, specs.pop(name))).value
                 for name in ("params_file", "pd_gains")}
        params = load_params(files["params_file"])
        settings = nominal_settings(params)
        self.wind_nom = self.hub_wind = settings["wind_nom"]    # the wind a rosco law reads this tick
        kp, kd = load_gains(files["pd_gains"]) if files["pd_gains"] else designed_gains(params)
        settings.update(pitch_kp=kp, pitch_kd=kd)
        for name, key in FROM_FILE.items():
            old = specs[name]
            specs[name] = Spec(float(settings[key]), old.description + " (default: the parameter file's)",
                               old.low, old.high)
        self.values = dict(declare_all(self, specs), **files)
        # On sim time (fast, lockstep) the command writer keeps every sample (see deep_qos);
        # in realtime a slow reader must not block the controller.
        self.mode = "fast" if self.get_parameter("use_sim_time").value else "realtime"
        self._configure(self.values)
        self.add_on_set_parameters_callback(self._on_set)
        qos = topics.qos_profile
        self.pub_cmd = self.create_publisher(JointState, topics.ACTUATOR_CMD.name,
                                             deep_qos(topics.ACTUATOR_CMD, self.mode))
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS.name,
                                              qos(topics.DIAGNOSTICS))
        self.outbox = Outbox(self.get_logger(), stop)
        self.rejections = Rejections(self)
        self.rejections.subscribe(PoseStamped, topics.PLATFORM_POSE, self._on_pose)
        self.needs_twist = not self.ahead
        if self.needs_twist:
            self.rejections.subscribe(TwistStamped, topics.PLATFORM_TWIST, self._on_twist)
        if self.needs_joints:
            self.rejections.subscribe(JointState, topics.ROTOR_JOINTS, self._on_joints)
        self.wind = HubWind(self.wind_nom, self.values["wind_startup_wait"])
        if self.needs_wind:
            events = SubscriptionEventCallbacks(liveliness=self.wind.presence.on_liveliness)
            self.sub_wind = self.rejections.subscribe(Vector3Stamped, topics.WIND, self._on_wind, events)
            # A tick waiting for a wind publisher that may be gone is looked at again (wall time:
            # on simulated time a waiting plant's clock stands still).
            self.create_timer(0.2, self._retry_ticks, clock=WallClock(clock_type=ClockType.STEADY_TIME))
        self.rejections.guard_sim_clock()
        # Checked values (convert.pose_from_msg, twist_from_msg, rotor_speed_from_msg) by stamp;
        # a tick is answered once all the law reads for that stamp is there.
        self.pose: dict[int, tuple] = {}
        self.twist: dict[int, tuple] = {}
        self.rotor: dict[int, float] = {}
        self.pending = (self.pose, self.twist) + ((self.rotor,) if self.needs_joints else ())
        self.answered_stamp = -1
        self.answer = None
        self.sent_ahead: dict[int, tuple] = {}    # open-loop ticks published ahead, by stamp
        self.next_tick, self.pose_stamp = 0, -1
        self.ticks = self.repeats = self.discon_failures = 0
        self.origin_ns = None
        self.create_timer(1.0, self._publish_diagnostics)
        self.get_logger().info(f"law {self.values['law']}, period {self.values['period']:g} s")

    def _configure(self, values: dict) -> None:
        law = build_law(values, self._law_wind, self._library_said)
        getattr(getattr(self, "law", None), "close", lambda: None)()
        self.law = law
        self.rows = [STATE_NAMES.index(n) for n in self.law.measured]
        self.needs_joints = any(n.startswith("rotor") for n in self.law.measured)
        self.needs_wind = isinstance(self.law, Rosco)
        self.period_ns = int(round(values["period"] * NS))
        self.lead_ns = int(round(values["lead"] * NS))
        self.ahead = self._answers_ahead(self.law, values)

    def _answers_ahead(self, law, values: dict) -> bool:
        """Whether `law` with these values publishes its ticks ahead of the pose (it then needs
        no twist): open loop, on simulated time, with a control period and a lead."""
        return (getattr(law, "open_loop", False) and self.mode != "realtime"
                and round(values["period"] * NS) > 0 and round(values["lead"] * NS) > 0)

    def _library_said(self, text: str) -> None:
        """A DISCON library's console output: into this node's log, once per kind (ConsoleLog)."""
        self.get_logger().warning(f"controller library: {text}")

    def _on_set(self, params):
        def rebuild(new: dict) -> str | None:
            values = dict(self.values, **new)
            try:
                law = build_law(values, self._law_wind, self._library_said)
            except InputError as exc:
                return str(exc)
            if any(n.startswith("rotor") for n in law.measured) and not self.needs_joints:
                return f"law {values['law']}: reads the rotor, restart the node to subscribe to it"
            if isinstance(law, Rosco) and not self.needs_wind:
                return f"law {values['law']}: reads the hub wind, restart the node to subscribe to it"
            if not self._answers_ahead(law, values) and not self.needs_twist:
                return (f"law {values['law']}, lead {values['lead']:g}: answers each tick on its pose "
                        "and twist, restart the node to subscribe to the twist")
            self.values = values
            self._configure(values)
            return None
        return refuse(CONTROLLER_PARAMETERS, params, rebuild)

    def _is_tick(self, stamp_ns: int) -> bool:
        return self.period_ns == 0 or stamp_ns % self.period_ns == 0

    def _window(self) -> convert.StampWindow:
        """Stamps from 0 (simulated or system time: see WALL_STAMP) to a little ahead of the
        node's clock; a stamp beyond it would make every later tick look stale."""
        return convert.StampWindow.around(self.get_clock().now().nanoseconds,
                                          topics.SAMPLE_AHEAD_S + self.values["period"])

    # (A MalformedMessage from these is counted and logged by the guard; nothing is stored.)
    def _on_pose(self, msg):
        values = convert.pose_from_msg(msg, self._window())
        stamp = convert.ns_from_stamp(msg.header.stamp)
        if self.ahead:
            self._answer_ahead(stamp)
        elif self._is_tick(stamp):
            self.pose[stamp] = values
            self._try(stamp)

    def _answer_ahead(self, stamp: int) -> None:
        """An open-loop law on the plant's pose of `stamp`: every tick up to stamp + lead."""
        first = -(-stamp // self.period_ns) * self.period_ns       # the first tick at or after it
        # Not advancing: the plant is waiting, send again from there (as the disturbance does).
        self.next_tick = first if stamp <= self.pose_stamp else max(self.next_tick, first)
        self.pose_stamp = stamp
        for old in [s for s in self.sent_ahead if s < first]:
            del self.sent_ahead[old]
        while self.next_tick <= stamp + self.lead_ns:
            tick = self.next_tick
            answer = self.sent_ahead.get(tick)
            if answer is None:
                self.ticks += 1
                answer = self.sent_ahead[tick] = self.law.update(tick / NS, ())
            else:
                self.repeats += 1
            self.answered_stamp = max(self.answered_stamp, tick)
            self.outbox.publish(self.pub_cmd, serialized.command(*answer, tick))
            self.next_tick += self.period_ns

    def _on_twist(self, msg):
        values = convert.twist_from_msg(msg, self._window())
        stamp = convert.ns_from_stamp(msg.header.stamp)
        if self._is_tick(stamp):
            self.twist[stamp] = values
            self._try(stamp)

    def _on_joints(self, msg):
        value = convert.rotor_speed_from_msg(msg, self._window())
        stamp = convert.ns_from_stamp(msg.header.stamp)
        if self._is_tick(stamp):
            self.rotor[stamp] = value
            self._try(stamp)

    def _on_wind(self, msg):
        value = convert.wind_from_msg(msg, self._window())
        self.wind.put(convert.ns_from_stamp(msg.header.stamp), value)
        self._retry_ticks()

    def _retry_ticks(self) -> None:
        for tick in sorted(self.pose):               # ticks waiting for their wind
            self._try(tick)

    def _law_wind(self, t: float) -> float:
        """`wind(t)` of a rosco law: the hub wind of the tick being answered (_try sets it)."""
        return self.hub_wind

    def _hub_wind(self, stamp: int) -> float | None:
        """The tick's hub wind (HubWind.at); the log says when its source changes."""
        before = self.wind.source
        value = self.wind.at(stamp, self.sub_wind.get_publisher_count(), time.monotonic())
        if value is None or self.wind.source == before:
            return value
        if self.wind.source == "constant":
            self.get_logger().warning(
                f"no publisher of {topics.WIND.name} at stamp {stamp / NS:.3f} s: the controller library "
                f"gets the parameter file's constant hub wind {self.wind_nom:g} m/s (counted: constant "
                "wind ticks)")
        else:
            self.get_logger().info(f"hub wind from {topics.WIND.name} from stamp {stamp / NS:.3f} s")
        return value

    def _try(self, stamp: int) -> None:
        if any(stamp not in pending for pending in self.pending):
            return
        if self.needs_wind and stamp > self.answered_stamp:
            wind = self._hub_wind(stamp)
            if wind is None:
                return                               # wait for the disturbance's sample
            self.hub_wind = wind
        pose, twist = self.pose.pop(stamp), self.twist.pop(stamp)
        rotor_speed = self.rotor.pop(stamp, None)
        for pending in self.pending:                # a lost partner never completes: forget it
            for old in [s for s in pending if s < stamp]:
                del pending[old]
        if stamp == self.answered_stamp:
            self.repeats += 1
        elif stamp > self.answered_stamp:
            if self.origin_ns is None:
                self.origin_ns = stamp if stamp >= WALL_STAMP else 0
            y = convert.outputs_from_values(pose, twist, rotor_speed)
            t = (stamp - self.origin_ns) / NS
            self.answered_stamp = stamp
            self.ticks += 1
            try:
                self.answer = self.law.update(t, [y[i] for i in self.rows])
            except DisconError as exc:
                self.answer = None
                self.discon_failures += 1
                self.get_logger().warning(str(exc), throttle_duration_sec=5.0)
        else:
            return                                   # older than what we answered: stale
        if self.answer is None:
            return                                   # the library failed this tick: nothing to send
        msg = serialized.command(*self.answer, stamp)     # convert.command_msg, serialized
        if self.mode == "realtime":
            self.pub_cmd.publish(msg)
        else:
            self.outbox.publish(self.pub_cmd, msg)

    def _publish_diagnostics(self):
        values = {"law": self.values["law"], "period": self.values["period"], "ticks": self.ticks,
                  "repeated_stamps": self.repeats, "discon failures": self.discon_failures,
                  f"dropped {topics.ACTUATOR_CMD.name}": self.outbox.dropped.get(topics.ACTUATOR_CMD.name, 0),
                  **({"constant wind ticks": self.wind.constant_ticks} if self.needs_wind else {}),
                  **self.rejections.values()}
        self.pub_diag.publish(convert.diagnostic_array("fowt controller", "controller", 0, "ok", values,
                                                       self.get_clock().now().to_msg()))

    def finish(self) -> int:
        """Before exit: every matched reader acknowledged the commands; 1 if some were dropped."""
        self.outbox.drain((self.pub_cmd,))
        lost = self.outbox.report()
        if lost:
            self.get_logger().error(f"stopped after {self.ticks} ticks; {lost}")
        return 1 if self.outbox.dropped else 0


    def destroy_node(self):
        getattr(self.law, "close", lambda: None)()     # a library's final call
        super().destroy_node()


def main(argv=None) -> int:
    usage = help_text("fowt_control", "controller", CONTROLLER_PARAMETERS)
    return run(ControllerNode, "controller", argv, usage)


if __name__ == "__main__":
    sys.exit(main())
