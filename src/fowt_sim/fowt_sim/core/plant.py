"""The plant's per-step API: one exact ZOH step of the model per call.

Timing convention (the same in the batch simulator and over ROS): at step k the plant
shows outputs y_k = C x_k + D v_{k-1} (the true velocities at t_k, reached with the
inputs held over the previous interval; v_{-1} = 0), then takes the disturbance and
command for [t_k, t_k+1) and steps to x_{k+1}.
"""

from __future__ import annotations

import numpy as np

from .actuators import ActuatorLimits, HeldActuators
from .effective_wave import WaveDelayLine, projection_matrix
from .model import N_INPUTS, N_STATES, LinearModel, input_index, model_of
from .params import ModelParams
from .schema import DOFS, STATE_NAMES, pos_index, vel_index

I_WIND, I_BETA, I_TAU = input_index("wind"), input_index("blade_pitch"), input_index("generator_torque")
N_WAVE = len(DOFS)


class Plant(HeldActuators):
    """Step the coupled model in absolute paper units (m, deg, rpm, m/s, deg, kN*m)."""

    def __init__(self, params: ModelParams | LinearModel, dt: float = 0.01, apply_limits: bool = True):
        """`params`: a parameter set or its model (model.model_of)."""
        self.model = model_of(params)
        self.params = params = self.model.params
        self.discrete = self.model.discretize(dt)
        self.dt = dt
        self.apply_limits = apply_limits
        self.limits = ActuatorLimits.from_params(params)
        op = params.operating_point
        self.op = op
        self._offsets = self.model.offsets
        self._wind0, self._beta0, self._tau0 = op["wind_speed"], op["blade_pitch"], op["generator_torque"]
        # [x; v] lives in one buffer: after a step it holds x_{k+1} and v_k, exactly what
        # y_{k+1} = C x_{k+1} + D v_k needs, so a step is one matmul and no copies. With no
        # wave lag or window and one heading the seven effective waves are multiples of the raw
        # elevation, so v shrinks to (elevation, wind, blade pitch, torque): the "compact"
        # layout. A heading change switches to the full layout for good (exact either way).
        self._gyro = [(vel_index(g.target), vel_index(g.source), g.coef / op["rotor_speed"])
                      for g in self.model.gyro_nonlinear]
        self._w_index = pos_index("rotor")
        self._x_next = np.zeros(N_STATES)
        self.reset()

    def _layout(self, compact: bool, heading: float) -> None:
        d = self.discrete
        B, D = d.Bd, d.D
        if compact:
            factors = projection_matrix(heading)
            B = np.column_stack([B[:, :N_WAVE] @ factors, B[:, N_WAVE:]])
            D = np.column_stack([D[:, :N_WAVE] @ factors, D[:, N_WAVE:]])
        self._compact, self._heading = compact, heading
        self._step_matrix = np.hstack([d.Ad, B])
        self._output_matrix = np.hstack([d.C, D])

    def reset(self, x0: np.ndarray | None = None) -> None:
        self._delay = WaveDelayLine(self.params.wave_lag, self.dt, self.params.wave_window)
        self._layout(not self._delay.active, self.op["wave_heading"])
        self._xv = np.zeros(N_STATES + (4 if self._compact else N_INPUTS))
        if x0 is not None:
            self._xv[:N_STATES] = x0
        self.step_count = 0
        self.reset_actuators(self.op["blade_pitch"], self.op["generator_torque"])

    @property
    def x(self) -> np.ndarray:
        return self._xv[:N_STATES]

    @property
    def time(self) -> float:
        return self.step_count * self.dt

    def outputs_deviation(self) -> np.ndarray:
        """y_k in deviations (STATE_NAMES order)."""
        return self._output_matrix @ self._xv

    def outputs(self) -> np.ndarray:
        """y_k in absolute paper units (STATE_NAMES order)."""
        return self._output_matrix @ self._xv + self._offsets

    def output(self, name: str) -> float:
        return float(self.outputs()[STATE_NAMES.index(name)])

    def step(self, wave_elevation: float, wave_heading: float, wind_speed: float,
             blade_pitch: float, generator_torque: float) -> int:
        """Advance one dt with the inputs held; returns the actuator-limit flag word."""
        blade_pitch, generator_torque = self.hold(blade_pitch, generator_torque, self.dt)
        if self._gyro:
            accel = self._gyro_accel()
        # (a heading that went through radians differs in the last bits: not a change)
        if self._compact and abs(wave_heading - self._heading) > 1e-9:
            self._expand(wave_heading)
        xv = self._xv
        commands = (wind_speed - self._wind0, blade_pitch - self._beta0, generator_torque - self._tau0)
        if self._compact:
            xv[N_STATES:] = (wave_elevation, *commands)
        else:
            xv[N_STATES:N_STATES + N_WAVE] = self._delay.push(wave_elevation, wave_heading)
            xv[N_STATES + N_WAVE:] = commands
        np.dot(self._step_matrix, xv, out=self._x_next)
        xv[:N_STATES] = self._x_next
        if self._gyro:
            xv[:N_STATES] += self.discrete.Bd_accel @ accel
        self.step_count += 1
        return self.last_flags

    def _expand(self, heading: float) -> None:
        """Leave the compact layout: the last input, re-expressed as effective waves."""
        old = self._xv
        self._xv = np.zeros(N_STATES + N_INPUTS)
        self._xv[:N_STATES] = old[:N_STATES]
        self._xv[N_STATES:N_STATES + N_WAVE] = projection_matrix(self._heading) * old[N_STATES]
        self._xv[N_STATES + N_WAVE:] = old[N_STATES + 1:]
        self._delay.push(old[N_STATES], self._heading)
        self._layout(False, heading)

    def _gyro_accel(self) -> np.ndarray:
        # rotor_speed_scaled: the part of G * (w0 + w)/w0 * rate beyond the linear G * rate,
        # held over the step (explicit in w and rate).
        y = self.outputs_deviation()
        accel = np.zeros(N_WAVE)
        for target, source, coef_per_w0 in self._gyro:
            accel[target // 2] += coef_per_w0 * y[self._w_index] * y[source]
        return accel
