"""The plant node: the core's `Plant` stepped on ROS 2 topics.

The node wires parameters, publishers, subscriptions and the step loop; its parts are in
`nodes/plant/`: `inputs` (the subscriptions, what a message may carry), `supervision` (the
inputs by stamp, the senders' presence, the watchdog), `stepping` (the step grid, the pacing
per mode), `outputs` (the messages of step k), `diagnostics` (the counts, /diagnostics, the
closing line and exit status).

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

import sys

from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node

from fowt_msgs_py import convert, topics
from fowt_msgs_py.checks import InputError

from ..core.openfast import OpenFastError
from ..core.params import load_params
from .plant import backend, diagnostics, stepping
from .plant.inputs import Inputs
from .plant.outputs import Outputs
from .plant.supervision import InputSupervisor
from .plant.table import PLANT_PARAMETERS
from .runtime.parameters import declare_all, help_text, refuse
from .runtime.process import StopFlag, run
from .runtime.rejections import Rejections

NS = convert.NS

class PlantNode(Node):
    drives = True       # run() is the step loop

    def __init__(self, stop: StopFlag, **node_options):
        super().__init__("plant", **node_options)
        self.stop = stop
        p = declare_all(self, PLANT_PARAMETERS)
        reason = stepping.grid_error(p, p)
        if reason:
            raise InputError(reason)
        self.model_params = load_params(p["params_file"])     # ParameterError: one line, exit 2
        self.mode, self.dt = p["mode"], p["dt"]
        self.dt_ns = int(round(self.dt * NS))
        self.spins_itself = self.mode == "lockstep"   # it blocks on every exchange anyway
        self.executor_here = None
        self.plant = backend.build_plant(self, p, self.model_params)
        self.own_disturbance = getattr(self.plant, "own_disturbance", False)
        self.failure = ""                 # why the plant cannot step on (OpenFAST ended), if so
        self.grid = stepping.StepGrid(self.dt, p["duration"], p["control_period"], p["publish_period"],
                                      p["disturbance_period"], p["markers_period"])
        self.pacing = stepping.pacing_for(self.mode, self.dt, p["real_time_factor"], stop)
        self.wait_subs, self.wait_recorder = p["wait_for_subscribers"], p["wait_for_recorder"]
        self.wait_topics, self.allow_fallback = p["wait_for_topics"], p["allow_fallback"]
        self.t0_ns = 0                    # the stamp of step 0, set when the step loop starts
        gearbox = float(self.model_params.gyroscopic["gearbox_ratio"])
        self.outputs = Outputs(self, self.mode, self.plant, gearbox, bool(self.grid.markers_every), stop,
                               disturbance=self.own_disturbance)
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS.name,
                                              topics.qos_profile(topics.DIAGNOSTICS))
        self.supervision = self._supervision(p["command_timeout"])
        self.report = diagnostics.Report(self.mode, self.plant, self.pacing, self.supervision)
        self.diag_every = diagnostics.Every(p["diagnostics_period"])
        self.progress_every = diagnostics.Every(p["progress_period"])
        self.rejections = Rejections(self)
        self.inputs = Inputs(self, self.mode, self.supervision, self.rejections, self.report.round_trip,
                             self._current_stamp_ns, disturbance=not self.own_disturbance)
        self.rejections.guard_sim_clock()
        self.add_on_set_parameters_callback(self._on_set)
        self.get_logger().info(
            f"{self.mode} mode, dt {self.dt:g} s, control period {self.grid.control_period:g} s, "
            f"parameters {self.model_params.source or p['params_file']}")

    def _supervision(self, timeout: float) -> InputSupervisor:
        op = self.model_params.operating_point
        return InputSupervisor(
            self.mode, (op["blade_pitch"], op["generator_torque"]), timeout,
            default_wave=(0.0, 0.0, op["wave_heading"]), default_wind=op["wind_speed"],
            logger=self.get_logger(), stop=self.stop, republish=self.outputs.republish,
            matched=lambda name: self.inputs.matched(name),
            publishers=self.count_publishers, executor=lambda: self.executor_here)

    def _on_set(self, params) -> SetParametersResult:
        fixed = {"dt": self.dt, "publish_period": self.grid.publish_period}
        result = refuse(PLANT_PARAMETERS, params, lambda new: stepping.grid_error(new, fixed))
        if result.successful:
            for prm in params:
                if prm.name == "real_time_factor":
                    self.pacing.set_factor(prm.value)
                elif prm.name == "duration":
                    self.grid.set_duration(prm.value)
                elif prm.name == "control_period":
                    self.grid.set_control_period(prm.value)
                elif prm.name == "command_timeout":
                    self.supervision.commands.timeout = prm.value
                elif prm.name == "apply_limits":
                    self.plant.apply_limits = prm.value
                elif prm.name == "diagnostics_period":
                    self.diag_every.period = prm.value
                elif prm.name == "progress_period":
                    self.progress_every.period = prm.value
        return result

    # -- the step loop (main thread)
    def run(self) -> int:
        self._start()
        while not self.stop:
            k = self.plant.step_count
            if self.grid.done(k):
                break
            self.pacing.before(k)
            if not self._step(k):       # stopped while waiting
                break
            if self.diag_every.due():
                self._publish_diagnostics()
            if self.progress_every.due():
                self.get_logger().info(f"progress: {self.plant.time:.3f} s simulated of "
                                       f"{self.grid.duration:g} s, real-time factor {self.report.rtf():.2f}")
        return self._finish()

    def _start(self) -> None:
        """The readers asked for, then the stamp of step 0."""
        if self.wait_subs:
            stepping.wait_for_subscribers(self.outputs.pose, self.wait_subs, self.stop)
        if self.wait_recorder:
            stepping.wait_for_recorder(self, self.wait_recorder, self.wait_topics, self.stop)
        self.t0_ns = self.supervision.t0_ns = self.pacing.start(self.grid.control_period)
        self.report.start()
        self.diag_every.restart()
        self.progress_every.restart()

    def _stamp_ns(self, k: int) -> int:
        return self.t0_ns + k * self.dt_ns

    def _current_stamp_ns(self) -> int:
        """The stamp of the step the plant is at."""
        return self._stamp_ns(self.plant.step_count)

    def _step(self, k: int) -> bool:
        """Step k: outputs out, the command in, the disturbance, Plant.step; False if stopped
        while waiting for the command."""
        stamp_ns, tick, published = self._stamp_ns(k), self.grid.tick(k), self.grid.publishes(k)
        y = self.plant.outputs().tolist()
        # What the controller reads goes out first and its answer is awaited (a plant with a
        # sea of its own also sends the wave and the wind: ROSCO reads the hub wind); /clock
        # follows (nothing waits for it: the disturbance node runs ahead).
        if published:
            if tick:
                self.report.round_trip.sent(stamp_ns)
            self.outputs.measured(y, stamp_ns)
        if self.own_disturbance and self.grid.new_disturbance(k):
            self._held_disturbance = self.outputs.publish_disturbance(self.plant.disturbance(), stamp_ns)
        command = self.supervision.command(stamp_ns, tick)
        if command is None:
            return False
        if published:
            self.outputs.publish_clock(stamp_ns)
        if self.grid.markers(k):        # after the command: off the round trip
            self.outputs.publish_markers(y, stamp_ns)
        self.outputs.advance_azimuth(y, self.dt)
        if not self.own_disturbance and self.grid.new_disturbance(k):
            self._held_disturbance = self.supervision.disturbance(stamp_ns)
        wave, wind = self._held_disturbance
        try:
            flags = self.plant.step(wave[0], wave[2], wind, *command)
        except OpenFastError as exc:     # its process ended: the run cannot go on
            self.failure = str(exc)
            self.get_logger().error(self.failure)
            return False
        self.report.counters.count(flags, self.supervision.on_fallback)
        return True

    def _finish(self) -> int:
        """The last diagnostics, every reader served, the closing line; 1 if a guarantee asked
        for is broken (diagnostics.closing_line)."""
        self._publish_diagnostics()
        self.outputs.drain(self.pub_diag)
        outbox = self.outputs.outbox
        line, broken = self.report.closing(self.grid.done(self.plant.step_count), outbox.report(),
                                           bool(outbox.dropped), self.allow_fallback,
                                           recording=bool(self.wait_recorder), failure=self.failure)
        if broken:
            self.get_logger().error(line)
        else:
            self.get_logger().info(line)
        return 1 if broken else 0

    def _publish_diagnostics(self) -> None:
        # (realtime writers keep the last samples: no waiting)
        dropped = self.outputs.dropped() if self.mode != "realtime" else {}
        values, level, message = self.report.values(dropped, self.rejections.values(), self.failure)
        stamp = convert.stamp_from_ns(self._current_stamp_ns())
        self.pub_diag.publish(convert.diagnostic_array("fowt plant", "plant", level, message, values, stamp))


    def destroy_node(self) -> None:
        getattr(self.plant, "close", lambda: None)()     # OpenFAST completes its output files
        super().destroy_node()


def main(argv=None) -> int:
    usage = help_text("fowt_sim", "plant", PLANT_PARAMETERS) + "\n\nWith backend:=openfast also:\n" + \
        help_text("fowt_sim", "plant", backend.OPENFAST_PARAMETERS).split("\n", 3)[3]
    return run(PlantNode, "plant", argv, usage)


if __name__ == "__main__":
    sys.exit(main())
