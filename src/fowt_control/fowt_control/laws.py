"""Control laws of section 6.2 (paper units: deg, deg/s, kN*m). No ROS here.

Sign convention: the model's (Eq. 34, OpenFAST's and REP 103's): positive pitch tilts the
tower top downwind, positive blade pitch feathers. The PD of Eq. (36) is
beta - beta_nom = -kd pitch_rate - kp (pitch - pitch_ref); its gains and their sign come from
the design on the parameter file it runs with (design.py). On the paper's coefficients
(Ta_dphi = +0.1906) that is kp = kd = 8/5 * 0.7 = 1.12, the paper's closed loop (damping 0.27,
0.45 rad/s); on the file identified from OpenFAST, whose blade-pitch step pitches the platform
back at once (docs/guides/control-analysis.md), the same gains with the other sign.
Every law has `measured` (the outputs it reads), `period` and `update(t, y)`, which
returns absolute (blade_pitch deg, generator_torque kN*m); it works on floats and,
for batches of runs, on numpy arrays alike. A law with `open_loop` True (Nominal,
Scheduled) ignores `y` and holds no state: its command at t can be computed ahead of t.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import numpy as np

from fowt_msgs_py.checks import InputError
from fowt_msgs_py.units import DEG_TO_RAD, KNM_TO_NM, RPM_TO_RAD_S
from fowt_sim.core.actuators import ActuatorLimits
from fowt_sim.core.linear_loop import LinearLaw
from fowt_sim.core.realtime import not_a_multiple
from fowt_sim.core.scenario import Scenario, ScenarioConfig

from .design import designed_gains, max_gain
from .discon import Discon, DisconError, Measurements

PAPER_GAIN = 8 / 5 * 0.7     # Eq. (36)


def _clip(value, low, high):
    if isinstance(value, float):
        return low if value < low else high if value > high else value
    return np.clip(value, low, high)


@dataclass
class Saturation:
    """Controller-side output range (absolute) and rate limit per second."""

    low: float
    high: float
    rate: float

    def __call__(self, value, previous, dt):
        if previous is not None and dt:
            value = _clip(value, previous - self.rate * dt, previous + self.rate * dt)
        return _clip(value, self.low, self.high)


@dataclass
class PitchPD:
    """Eq. (36) in the model's sign convention, with saturation and rate limit."""

    kp: float = PAPER_GAIN           # deg blade pitch per deg platform pitch
    kd: float = PAPER_GAIN           # deg blade pitch per deg/s platform pitch rate
    beta_nom: float = 8.0            # deg
    beta_range: float = 8.0          # deg, +/- around beta_nom
    beta_rate: float = 8.0           # deg/s
    tau_nom: float = 43.09           # kN*m, held
    pitch_ref: float = 0.0           # deg, platform pitch the loop regulates to
    period: float | None = None      # s
    measured: tuple = ("pitch_rate", "pitch")

    def __post_init__(self):
        self._sat = Saturation(self.beta_nom - self.beta_range, self.beta_nom + self.beta_range,
                               self.beta_rate)
        self.reset()

    def reset(self):
        self._last = None
        self._t_last = None

    def offset(self, rate, pitch):
        """The feedback term of Eq. (36): blade pitch beyond beta_nom (deg), unlimited."""
        return -self.kd * rate - self.kp * (pitch - self.pitch_ref)

    def update(self, t, y):
        rate, pitch = y
        beta = self.beta_nom + self.offset(rate, pitch)
        beta = self._sat(beta, self._last, None if self._t_last is None else t - self._t_last)
        self._last, self._t_last = beta, t
        return beta, self.tau_nom

    def linear(self) -> LinearLaw:
        return LinearLaw(K=np.array([[-self.kd, -self.kp], [0.0, 0.0]]), u0=(self.beta_nom, self.tau_nom),
                         y_ref=np.array([0.0, self.pitch_ref]), beta_range=(self._sat.low, self._sat.high),
                         beta_rate=self.beta_rate)


@dataclass
class RollLoop:
    """Proportional (optionally PD) roll feedback through blade pitch or generator torque."""

    actuator: str = "blade_pitch"    # or "generator_torque"
    kp: float = 0.8                  # actuator unit per deg roll (Table 3 maximum for blade pitch)
    kd: float = 0.0                  # actuator unit per deg/s roll rate
    beta_nom: float = 8.0
    tau_nom: float = 43.09
    margin: float = 8.0              # actuator margin around nominal (deg or kN*m)
    rate: float = 8.0                # actuator rate limit per second
    period: float | None = None
    measured: tuple = ("roll_rate", "roll")

    def __post_init__(self):
        if self.actuator not in ("blade_pitch", "generator_torque"):
            raise InputError(f"actuator: {self.actuator!r} is not blade_pitch or generator_torque")
        nominal = self.beta_nom if self.actuator == "blade_pitch" else self.tau_nom
        self._nominal = nominal
        self._sat = Saturation(nominal - self.margin, nominal + self.margin, self.rate)
        self.reset()

    def reset(self):
        self._last = None
        self._t_last = None

    def update(self, t, y):
        rate, roll = y
        value = self._nominal - self.kd * rate - self.kp * roll
        dt = None if self._t_last is None else t - self._t_last
        value = self._sat(value, self._last, dt)
        self._last, self._t_last = value, t
        if self.actuator == "blade_pitch":
            return value, self.tau_nom
        return self.beta_nom, value

    def linear(self) -> LinearLaw:
        row = [-self.kd, -self.kp]
        pitch = self.actuator == "blade_pitch"
        K = np.array([row, [0.0, 0.0]] if pitch else [[0.0, 0.0], row])
        span = (self._sat.low, self._sat.high)
        return LinearLaw(K=K, u0=(self.beta_nom, self.tau_nom), y_ref=np.zeros(2),
                         beta_range=span if pitch else (-np.inf, np.inf),
                         tau_range=(-np.inf, np.inf) if pitch else span,
                         beta_rate=self.rate if pitch else np.inf,
                         tau_rate=np.inf if pitch else self.rate)


@dataclass
class Nominal:
    """No feedback: nominal blade pitch and generator torque."""

    beta_nom: float = 8.0
    tau_nom: float = 43.09
    period: float | None = None
    measured: tuple = ("pitch",)
    open_loop: ClassVar[bool] = True

    def reset(self):
        pass

    def update(self, t, y):
        return self.beta_nom, self.tau_nom

    def linear(self) -> LinearLaw:
        return LinearLaw(K=np.zeros((2, 1)), u0=(self.beta_nom, self.tau_nom), y_ref=np.zeros(1))


@dataclass
class Scheduled:
    """Open-loop command signals as a function of time, e.g. the chirps of Fig. 4:
    `commands(t) -> (blade_pitch deg, generator_torque kN*m)`."""

    commands: object
    period: float | None = None
    measured: tuple = ("pitch",)
    open_loop: ClassVar[bool] = True

    def reset(self):
        pass

    def update(self, t, y):
        beta, tau = self.commands(t)
        return float(beta), float(tau)


class Rosco:
    """A Bladed-style controller library (default: ROSCO with the NREL-5MW input) as a law,
    optionally with the pitch PD of Eq. (36) added on its collective pitch (`pd`).

    It reads platform pitch rate and pitch and rotor speed; hub wind comes from `wind(t)`
    (m/s; default: the operating point's). The library reads what the turbine applied: the
    previous command after the plant's `limits` (those of the parameter file), which the law
    applies to its own copy. The nacelle's pitch acceleration is the change of pitch rate
    over the last control period. After `reset()` the next update loads a fresh copy of the
    library (a controller starts only once per loaded file); building the law initializes one
    copy on the operating point first, so a library or input it refuses fails there, with the
    library's message. `close()` makes the library's final call.
    """

    measured = ("pitch_rate", "pitch", "rotor")

    def __init__(self, period: float, limits: ActuatorLimits | None, settings: dict, library=None,
                 infile=None, pd: PitchPD | None = None, wind=None, say=None):
        if not period or period <= 0:
            raise InputError("law rosco: needs a control period > 0 s")
        self.period, self.limits, self.pd, self.wind, self.say = period, limits, pd, wind, say
        self.library, self.infile = library, infile
        n = settings
        self._initial = (n["beta_nom"], n["tau_nom"])
        self._wind_nom, self._gearbox = n["wind_nom"], n["gearbox"]
        self._discon, self._applied, self._last_rate = None, self._initial, None
        self.say = lambda text: None        # (the check of the library and its input is no run)
        try:
            self.update(0.0, (0.0, n["pitch_ref"], n["rotor_nom"]))
        finally:
            self.reset()
            self.say = say

    def reset(self):
        """The next update starts a fresh controller (a new copy of the library)."""
        self.close()
        self._applied = self._initial
        self._last_rate = None

    def close(self):
        if self._discon is not None:
            self._discon.close()
            self._discon = None

    def update(self, t, y):
        rate, pitch, rotor = y
        if not isinstance(rotor, float):
            raise DisconError("law rosco: one run at a time (a library holds one controller state)")
        if not all(math.isfinite(v) for v in y):
            # (a NaN would stay in the library's filters for the rest of the run)
            raise DisconError(f"law rosco at t={t:g} s: measurement missing or not finite "
                              f"(pitch rate, pitch, rotor speed = {rate}, {pitch}, {rotor})")
        accel = 0.0 if self._last_rate is None else (rate - self._last_rate) / self.period
        self._last_rate = rate
        omega = rotor * RPM_TO_RAD_S
        beta, tau = self._applied
        m = Measurements(t, omega * self._gearbox, omega, beta * DEG_TO_RAD, tau * KNM_TO_NM,
                         self._wind_nom if self.wind is None else float(self.wind(t)), pitch * DEG_TO_RAD,
                         rate * DEG_TO_RAD, accel * DEG_TO_RAD)
        if self._discon is None:
            self._discon = Discon(self.library, self.infile, self.period, self.say)
        pitch_cmd, torque_cmd = self._discon.step(m)
        beta, tau = pitch_cmd / DEG_TO_RAD, torque_cmd / KNM_TO_NM
        if self.pd is not None:
            beta += self.pd.offset(rate, pitch)
        if self.limits is not None:
            self._applied = self.limits.apply(beta, tau, *self._applied, self.period)[:2]
        else:
            self._applied = (beta, tau)
        return beta, tau


def hub_wind(wind_speed, dt: float):
    """`wind(t)` for a law from a run's wind series on the step grid (m/s; the last sample on)."""
    wind = np.asarray(wind_speed, dtype=float)
    return lambda t: wind[min(int(round(t / dt)), len(wind) - 1)]


def nominal_settings(params) -> dict:
    """A parameter file's operating point and actuator limits as the laws' keyword values."""
    op, act = params.operating_point, params.actuators
    return {"beta_nom": op["blade_pitch"], "tau_nom": op["generator_torque"], "pitch_ref": op["pitch"],
            "beta_range": act["blade_pitch_range"], "beta_rate": act["blade_pitch_rate"],
            "torque_range": act["generator_torque_range"], "torque_rate": act["generator_torque_rate"],
            "wind_nom": op["wind_speed"], "rotor_nom": op["rotor_speed"],
            "gearbox": params.gyroscopic["gearbox_ratio"]}


class _Request(NamedTuple):
    """What make_law was given, for the builders below."""
    params: object
    settings: dict          # nominal_settings(params)
    period: float | None
    dt: float | None
    discon: tuple
    wind: object
    say: object             # where a DISCON library's console output goes (None: stderr)
    fields: dict


def _pitch_pd(r: _Request) -> PitchPD:
    n = r.settings
    kp, kd = designed_gains(r.params)       # Eq. (36) designed on this file (design.py)
    return PitchPD(kp=kp, kd=kd, beta_nom=n["beta_nom"], beta_range=n["beta_range"], beta_rate=n["beta_rate"],
                   tau_nom=n["tau_nom"], pitch_ref=n["pitch_ref"], period=r.period)


def _roll(actuator: str):
    range_key, rate_key, gain = {"blade_pitch": ("beta_range", "beta_rate", "roll_to_blade_pitch"),
                                 "generator_torque": ("torque_range", "torque_rate",
                                                      "roll_to_generator_torque")}[actuator]

    def build(r: _Request) -> RollLoop:
        n = r.settings
        return RollLoop(actuator, kp=TABLE3[gain], beta_nom=n["beta_nom"], tau_nom=n["tau_nom"],
                        margin=n[range_key], rate=n[rate_key], period=r.period)
    return build


def _rosco(with_pd: bool):
    def build(r: _Request) -> Rosco:
        # (the library is told its communication interval: it must be the one it gets)
        reason = r.period and r.dt and not_a_multiple("--control-period", r.period, r.dt, "--dt")
        if reason:
            raise InputError(reason)
        name = "rosco+pd" if with_pd else "rosco"
        pd = _replaced(_pitch_pd(r) if with_pd else None, name, r.fields)
        return Rosco(r.period or r.dt, ActuatorLimits.from_params(r.params), r.settings, *r.discon,
                     pd=pd, wind=r.wind, say=r.say)
    return build


def _chirp(r: _Request) -> Scheduled:
    config = ScenarioConfig(**{"wave": "none", "excitation": "chirp", **r.fields})
    return Scheduled(Scenario(config, r.params).commands, period=r.period)


def _nominal(r: _Request) -> Nominal:
    return Nominal(r.settings["beta_nom"], r.settings["tau_nom"], period=r.period)


class _Entry(NamedTuple):
    build: object               # _Request -> the law (None: no law)
    help: str                   # what a user reads of it in every command's and node's help
    needs: frozenset = frozenset()
    own_fields: bool = False    # the builder uses `fields` itself (else they replace the law's)


# The one list of laws. An interface offers the laws whose needs beyond a parameter file it
# meets (laws_for): "period", a control period (a DISCON library is told its communication
# interval); "scenario", a run's seed and duration (the chirp commands).
_FACTORY = {
    "off": _Entry(lambda r: None, "nominal actuators, held by the plant"),
    "nominal": _Entry(_nominal, "commands the nominal actuators"),
    "pd": _Entry(_pitch_pd, "Eq. (36) pitch PD designed on the parameter file (the paper's gains "
                 "on the bundled one)"),
    "roll-pitch": _Entry(_roll("blade_pitch"), "Table 3 roll loop on blade pitch"),
    "roll-torque": _Entry(_roll("generator_torque"), "Table 3 roll loop on generator torque"),
    "rosco": _Entry(_rosco(False), "a Bladed-style DISCON library (ROSCO)", frozenset({"period"}), True),
    "rosco+pd": _Entry(_rosco(True), "ROSCO with Eq. (36) added", frozenset({"period"}), True),
    "chirp": _Entry(_chirp, "Fig. 4's chirp excitation, open loop", frozenset({"scenario"}), True),
}
LAWS = tuple(_FACTORY)
# The controller node's `law`: every law ("off" there commands the nominal actuators: a node
# answers every tick) and "roll", roll-pitch or roll-torque by the node's `actuator`.
NODE_LAWS = ("roll", *LAWS)
_NODE_HELP = {"roll": "roll-pitch or roll-torque by the actuator"}


def describe(names) -> str:
    """'name: help; ...' of these laws (of LAWS or NODE_LAWS), for a flag's or parameter's help."""
    return "; ".join(f"{n}: {_NODE_HELP[n] if n in _NODE_HELP else _FACTORY[n].help}" for n in names)


def laws_for(*given: str) -> tuple[str, ...]:
    """The laws whose needs are among `given` ("period", "scenario"), in LAWS order."""
    return tuple(name for name, entry in _FACTORY.items() if entry.needs <= set(given))


def make_law(name: str, params, period, dt=None, discon=(None, None), wind=None, say=None, **fields):
    """The law called `name` (one of LAWS) on a parameter file's operating point and actuator
    limits, its fields (gains, ranges) replaced by `fields`: for rosco+pd those of its PD, for
    chirp the scenario's `seed` and `duration`. "off" is None (the plant holds the nominal
    actuators), "nominal" a law that commands them. For the rosco laws `discon` = (library,
    input file), `wind(t)` the hub wind (m/s) and the period at least the step `dt` (which
    only they need), `say(text)` where the library's console output goes (default stderr, once
    per kind). For chirp also `excitation` (chirp: Fig. 4's; reference: the OpenFAST reference
    run's). InputError with the reason if the arguments don't fit."""
    if name not in _FACTORY:
        raise InputError(f"law: {name!r} is not one of {', '.join(LAWS)}")
    entry = _FACTORY[name]
    law = entry.build(_Request(params, nominal_settings(params), period, dt, discon, wind, say, fields))
    return law if entry.own_fields else _replaced(law, name, fields)


def _replaced(law, name: str, fields: dict):
    if not fields:
        return law
    if law is None:
        raise InputError(f"law {name}: has no {', '.join(fields)} to set")
    return dataclasses.replace(law, **fields)


TABLE3 = {
    "roll_to_blade_pitch": max_gain(8.0, 10.0),        # 0.8 deg/deg
    "roll_to_generator_torque": max_gain(15.0, 10.0),  # 1.5 kN*m/deg
    "pitch_to_blade_pitch": max_gain(8.0, 5.0),        # 1.6 deg/deg
}
