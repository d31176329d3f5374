"""Actuator range and rate limits (paper units: deg, deg/s, kN*m, kN*m/s), shared by the
batch simulator and the plant node so both limit a command the same way."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .params import ModelParams

# Bits of ActuatorLimits.apply's flag word.
BETA_RANGE, BETA_RATE, TAU_RANGE, TAU_RATE = 1, 2, 4, 8


@dataclass(frozen=True)
class ActuatorLimits:
    beta_min: float
    beta_max: float
    beta_rate: float
    tau_min: float
    tau_max: float
    tau_rate: float

    @classmethod
    def from_params(cls, params: ModelParams) -> ActuatorLimits:
        op, act = params.operating_point, params.actuators
        return cls(
            op["blade_pitch"] - act["blade_pitch_range"], op["blade_pitch"] + act["blade_pitch_range"],
            act["blade_pitch_rate"],
            op["generator_torque"] - act["generator_torque_range"],
            op["generator_torque"] + act["generator_torque_range"],
            act["generator_torque_rate"])

    def apply(self, beta: float, tau: float, beta_prev: float, tau_prev: float, dt: float):
        """Limited (beta, tau) and a flag word of which limits acted (scalars only)."""
        flags = 0
        step = self.beta_rate * dt
        if beta > beta_prev + step:
            beta, flags = beta_prev + step, flags | BETA_RATE
        elif beta < beta_prev - step:
            beta, flags = beta_prev - step, flags | BETA_RATE
        if beta > self.beta_max:
            beta, flags = self.beta_max, flags | BETA_RANGE
        elif beta < self.beta_min:
            beta, flags = self.beta_min, flags | BETA_RANGE
        step = self.tau_rate * dt
        if tau > tau_prev + step:
            tau, flags = tau_prev + step, flags | TAU_RATE
        elif tau < tau_prev - step:
            tau, flags = tau_prev - step, flags | TAU_RATE
        if tau > self.tau_max:
            tau, flags = self.tau_max, flags | TAU_RANGE
        elif tau < self.tau_min:
            tau, flags = self.tau_min, flags | TAU_RANGE
        return beta, tau, flags

    def within_each(self, beta, tau, beta0, tau0, dt):
        """Per run (rows of (S, N) arrays; a (1, N) row broadcasts): would no limit act?"""
        beta, tau = np.atleast_2d(beta), np.atleast_2d(tau)
        eps = 1e-12
        return ((beta.min(-1) >= self.beta_min) & (beta.max(-1) <= self.beta_max)
                & (tau.min(-1) >= self.tau_min) & (tau.max(-1) <= self.tau_max)
                & (max_step(beta, beta0) <= self.beta_rate * dt + eps)
                & (max_step(tau, tau0) <= self.tau_rate * dt + eps))

    def within(self, beta, tau, beta0, tau0, dt) -> bool:
        return bool(np.all(self.within_each(beta, tau, beta0, tau0, dt)))

    def apply_array(self, beta, tau, beta_prev, tau_prev, dt):
        """Vectorized twin of apply() for a batch of runs (numpy arrays); no flags."""
        beta = np.clip(np.clip(beta, beta_prev - self.beta_rate * dt, beta_prev + self.beta_rate * dt),
                       self.beta_min, self.beta_max)
        tau = np.clip(np.clip(tau, tau_prev - self.tau_rate * dt, tau_prev + self.tau_rate * dt),
                      self.tau_min, self.tau_max)
        return beta, tau


class HeldActuators:
    """What a plant applies over a step: the command within the limits (`limits`, when
    `apply_limits`), held from t_k to t_k+1, and the flags of the limits that acted. Shared
    by the linear plant and the OpenFAST plant, so both limit a command the same way."""

    limits: ActuatorLimits
    apply_limits: bool

    def reset_actuators(self, beta: float, tau: float) -> None:
        self.beta, self.tau, self.beta_rate, self.last_flags = beta, tau, 0.0, 0

    def hold(self, blade_pitch: float, generator_torque: float, dt: float) -> tuple[float, float]:
        """The (blade pitch deg, torque kN*m) applied over the next step."""
        if self.apply_limits:
            blade_pitch, generator_torque, self.last_flags = self.limits.apply(
                blade_pitch, generator_torque, self.beta, self.tau, dt)
        self.beta_rate = (blade_pitch - self.beta) / dt     # deg/s over this step
        self.beta, self.tau = blade_pitch, generator_torque
        return blade_pitch, generator_torque


def max_step(series, first=None):
    """Largest |change| between neighbours along the last axis (from `first` into the first
    sample, when given). Signed extremes of one difference array: no abs() temporary."""
    series = np.asarray(series, dtype=float)
    step = np.zeros(series.shape[:-1])
    if series.shape[-1] > 1:
        d = np.diff(series, axis=-1)
        step = np.maximum(d.max(-1), -d.min(-1))
    if first is not None and series.shape[-1]:
        step = np.maximum(step, np.abs(series[..., 0] - first))
    return step
