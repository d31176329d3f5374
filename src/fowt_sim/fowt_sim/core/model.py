"""State-space assembly of Eqs. (26)-(32) and its exact discretization.

State: for every DoF (schema.DOFS order) a velocity-level state and its position,
    s_q = q_dot - sum_j b1_j * u_j ,   q
so an input-derivative term b1*u_dot needs no differentiated signal. The true
velocity q_dot = s_q + sum_j b1_j u_j is an output (C = I, D = the b1 terms), and
couplings that read another DoF's velocity use that true velocity.

Inputs (deviations from the operating point, paper units): the effective wave of
every DoF (Eq. 25, projected and delayed outside the model, see effective_wave),
wind, blade pitch, generator torque.
Outputs: xi = [surge_rate, surge, sway_rate, sway, ..., rotor_rate, rotor].
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from scipy.linalg import expm

from fowt_msgs_py.checks import check_number

from .effective_wave import projection_factors, wave_transfer
from .schema import DOFS, STATE_NAMES, TERMS, pos_index, vel_index

if TYPE_CHECKING:       # (params.py loads a file into ModelParams and checks it on the model)
    from .params import ModelParams

WAVE_CHANNELS = tuple(f"wave_{dof}" for dof in DOFS)
INPUT_CHANNELS = WAVE_CHANNELS + ("wind", "blade_pitch", "generator_torque")
N_STATES = 2 * len(DOFS)
N_INPUTS = len(INPUT_CHANNELS)


def input_index(name: str) -> int:
    return INPUT_CHANNELS.index(name)


def output_index(name: str) -> int:
    return STATE_NAMES.index(name)


def output_offsets(params: ModelParams) -> np.ndarray:
    """Absolute value of every output at the operating point (positions only; rates are 0)."""
    op = params.operating_point
    offsets = np.zeros(N_STATES)
    for dof in DOFS[:-1]:
        offsets[pos_index(dof)] = op[dof]
    offsets[pos_index("rotor")] = op["rotor_speed"]
    return offsets


def gyro_sense_factor(gyro: dict) -> float:
    """Ratio of the angular momentum in the chosen generator sense to the identified one (Eq. 7)."""
    if gyro["mode"] == "off":
        return 0.0
    rot, gen = gyro["rotor_inertia"], gyro["gearbox_ratio"] * gyro["generator_inertia"]
    sign = -1.0 if gyro["generator_counter_rotating"] else 1.0
    sign_id = -1.0 if gyro["identified_counter_rotating"] else 1.0
    return (rot + sign * gen) / (rot + sign_id * gen)


@dataclass
class GyroTerm:
    """A gyroscopic coupling q_ddot += coef * (w / w0) * rate, added outside the LTI part."""

    target: str
    source: str
    coef: float


@dataclass
class LinearModel:
    """The model of a parameter file (build_model): matrices, the file, and the absolute outputs
    at its operating point (`offsets`). Build it once per parameter set and hand it on:
    simulate, Plant and the analyses take it in place of the ModelParams."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    params: ModelParams
    input_names: tuple = INPUT_CHANNELS
    output_names: tuple = STATE_NAMES
    gyro_nonlinear: list[GyroTerm] = field(default_factory=list)
    offsets: np.ndarray | None = None

    def __post_init__(self):
        if self.offsets is None:
            self.offsets = output_offsets(self.params)

    @property
    def is_linear(self) -> bool:
        return not self.gyro_nonlinear

    def poles(self) -> np.ndarray:
        return np.linalg.eigvals(self.A)

    def _participation(self):
        """Eigenvalues and, per mode, each DoF's participation factor (unit-free, sums to 1)."""
        vals, vecs = np.linalg.eig(self.A)
        part = np.abs(vecs * np.linalg.inv(vecs).T)          # p_ij = |v_ij w_ji|
        part = part[0::2] + part[1::2]                       # velocity + position state of a DoF
        return vals, part / part.sum(axis=0)

    def dominant_dof(self, pole: complex) -> str:
        vals, part = self._participation()
        return DOFS[int(np.argmax(part[:, np.argmin(abs(vals - pole))]))]

    def modes(self) -> list[dict]:
        """Natural frequency (rad/s) and damping ratio of every pole, with its DoF."""
        out = []
        vals, part = self._participation()
        for j, val in enumerate(vals):
            if val.imag < -1e-12:
                continue
            wn = abs(val)
            out.append({
                "dof": DOFS[int(np.argmax(part[:, j]))], "pole": complex(val),
                "natural_frequency": float(wn),
                "damping_ratio": float(-val.real / wn) if wn > 0 else 1.0,
                "participation": {d: float(part[i, j]) for i, d in enumerate(DOFS) if part[i, j] > 0.01},
            })
        return sorted(out, key=lambda m: DOFS.index(m["dof"]))

    def frequency_response(self, w, output: str, input: str, heading_deg: float | None = None):
        """Complex gain from an input channel, or "wave" (raw elevation, Eq. 25 projection,
        wave lag and window included), to an output, at angular frequencies w (rad/s)."""
        w = np.atleast_1d(np.asarray(w, dtype=float))
        s = 1j * w
        gains = self._gains(s, output_index(output))
        if input != "wave":
            return gains[:, input_index(input)]
        heading = self.params.operating_point["wave_heading"] if heading_deg is None else heading_deg
        factors = projection_factors(heading)
        total = np.zeros(len(w), dtype=complex)
        for dof in DOFS:
            shape = wave_transfer(s, self.params.wave_lag[dof], self.params.wave_window[dof])
            total += factors[dof] * shape * gains[:, input_index(f"wave_{dof}")]
        return total

    def _gains(self, s: np.ndarray, row: int) -> np.ndarray:
        """(len(s), inputs) gains of one output: modal form when well conditioned, else solves."""
        vals, vecs = np.linalg.eig(self.A)
        if np.linalg.cond(vecs) < 1e8:
            left = self.C[row] @ vecs
            right = np.linalg.solve(vecs, self.B)
            return ((left / (s[:, None] - vals)) @ right) + self.D[row]
        resolvent = s[:, None, None] * np.eye(N_STATES) - self.A
        rhs = np.broadcast_to(self.C[row][:, None], (len(s), N_STATES, 1))
        left = np.linalg.solve(np.swapaxes(resolvent, 1, 2), rhs)[..., 0]
        return left @ self.B + self.D[row]

    def with_feedback(self, F: np.ndarray) -> LinearModel:
        """Closed loop with u = u_ext + F y (F: inputs x outputs); inputs stay u_ext."""
        M = np.linalg.inv(np.eye(N_INPUTS) - F @ self.D)
        A = self.A + self.B @ M @ F @ self.C
        B = self.B @ M
        C = self.C + self.D @ M @ F @ self.C
        D = self.D @ M
        return LinearModel(A, B, C, D, self.params, gyro_nonlinear=list(self.gyro_nonlinear),
                           offsets=self.offsets)

    def discretize(self, dt: float) -> DiscreteModel:
        """Exact zero-order-hold discretization (matrix exponential of the augmented system)."""
        check_number("dt", dt, 0, low_open=True, unit="s")
        n, m = self.B.shape
        accel = accel_matrix()
        aug = np.zeros((n + m + len(DOFS), n + m + len(DOFS)))
        aug[:n, :n] = self.A
        aug[:n, n:n + m] = self.B
        aug[:n, n + m:] = accel
        E = expm(aug * dt)
        return DiscreteModel(E[:n, :n], E[:n, n:n + m], self.C.copy(), self.D.copy(), dt, self,
                             E[:n, n + m:])


def accel_matrix() -> np.ndarray:
    """Input matrix of an external acceleration on every DoF (used for the nonlinear gyro term)."""
    Bacc = np.zeros((N_STATES, len(DOFS)))
    for i, dof in enumerate(DOFS):
        Bacc[vel_index(dof), i] = 1.0
    return Bacc


@dataclass
class DiscreteModel:
    Ad: np.ndarray
    Bd: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: float
    continuous: LinearModel
    Bd_accel: np.ndarray


def _source_input(dof: str, term) -> int:
    if term.source == "wave":
        return input_index(f"wave_{dof}")
    return input_index(term.source)


def model_of(params_or_model) -> LinearModel:
    """The built model: a LinearModel as given, a ModelParams built by build_model."""
    return params_or_model if isinstance(params_or_model, LinearModel) else build_model(params_or_model)


def build_model(params: ModelParams) -> LinearModel:
    """Assemble (A, B, C, D) from the coefficients; see the module docstring for the state."""
    gyro = params.gyroscopic
    sense = gyro_sense_factor(gyro)
    A = np.zeros((N_STATES, N_STATES))
    B = np.zeros((N_STATES, N_INPUTS))
    B1 = np.zeros((len(DOFS), N_INPUTS))  # derivative-input coefficient, per DoF
    nonlinear = []

    for i, dof in enumerate(DOFS):
        for term in TERMS[dof]:
            if term.order == 1:
                B1[i, _source_input(dof, term)] += params.coefficients[dof][term.name]

    for i, dof in enumerate(DOFS):
        row = vel_index(dof)
        for term in TERMS[dof]:
            coef = params.coefficients[dof][term.name]
            if term.gyroscopic:
                coef *= sense
                if gyro["mode"] == "rotor_speed_scaled" and coef != 0.0:
                    nonlinear.append(GyroTerm(dof, term.source.split(":")[1], coef))
            if coef == 0.0 or term.order == 1:
                continue
            kind, _, other = term.source.partition(":")
            if kind == "vel":
                k = DOFS.index(other)
                A[row, vel_index(other)] += coef
                B[row] += coef * B1[k]
            elif kind == "pos":
                A[row, pos_index(other)] += coef
            else:
                B[row, _source_input(dof, term)] += coef
        A[pos_index(dof), vel_index(dof)] = 1.0
        B[pos_index(dof)] = B1[i]

    C = np.eye(N_STATES)
    D = np.zeros((N_STATES, N_INPUTS))
    for i, dof in enumerate(DOFS):
        D[vel_index(dof)] = B1[i]
    return LinearModel(A, B, C, D, params, gyro_nonlinear=nonlinear)
