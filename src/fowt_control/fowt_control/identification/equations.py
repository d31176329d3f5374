"""One equation of Eqs. (26)-(32) as a single-output system driven by measured signals.

Every equation reads (deviations from the prior file's operating point, paper units)

    q_ddot = D q_dot + K q + sum_j (b1_j u_j_dot + b0_j u_j) + c

where u_j is a *signal*: the effective wave of the DoF (Eq. 25, optionally delayed by the
wave lag and window), wind, blade pitch, generator torque, another DoF's position (a `vel:` term of
TERMS is the b1 of that position, a `pos:` term its b0), or the constant 1 (c: the offset of
the data's equilibrium from the prior operating point). Grouping the terms this way means
no measured signal is ever differentiated: a coupling on another DoF's velocity is a zero
at s = 0 of the transfer function from that DoF's position.

`simulate_equation` runs one equation exactly (ZOH at the data's step, the b1 terms realised
with the state s = q_dot - sum b1_j u_j as in fowt_sim.core.model), from the measured initial state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm
from scipy.signal import lfilter

from fowt_sim.core.effective_wave import projection_factors, shaped
from fowt_sim.core.params import ModelParams
from fowt_sim.core.schema import TERMS

from .data import Series

# Which DoFs the waves drive directly (dominant input): all but the rotor (Eq. 26 has the
# wave only as a small feedback term, zero in the default file).
WAVE_DRIVEN = ("surge", "sway", "heave", "roll", "pitch", "yaw")
INPUT_OP_KEY = {"wind": "wind_speed", "blade_pitch": "blade_pitch",
                "generator_torque": "generator_torque"}
INPUT_COLUMN = {"wind": "wind_speed", "blade_pitch": "blade_pitch",
                "generator_torque": "generator_torque"}


def column_of(dof: str) -> str:
    return "rotor_speed" if dof == "rotor" else dof


def op_value(params: ModelParams, dof: str) -> float:
    op = params.operating_point
    return op["rotor_speed"] if dof == "rotor" else op[dof]


@dataclass(frozen=True)
class Signal:
    """One signal of an equation and the coefficient names on its rate (b1) and value (b0)."""

    name: str                 # "wave", "wind", "blade_pitch", "generator_torque", a DoF, "const"
    b1: str | None = None
    b0: str | None = None

    @property
    def terms(self) -> tuple[str, ...]:
        return tuple(t for t in (self.b1, self.b0) if t)


def own_terms(dof: str) -> tuple[str, str]:
    """(name of the coefficient on q_dot, on q): D_phi, K_phi / L_w, D_w for the rotor."""
    return TERMS[dof][0].name, TERMS[dof][1].name


def equation_signals(dof: str) -> tuple[Signal, ...]:
    """The signals of Eq. (26)-(32) for `dof`, in TERMS order, without the own-DoF terms."""
    grouped: dict[str, dict[str, str]] = {}
    for term in TERMS[dof][2:]:
        kind, _, other = term.source.partition(":")
        if kind in ("vel", "pos"):
            name, order = other, 1 if kind == "vel" else 0
        else:
            name, order = term.source, term.order
        grouped.setdefault(name, {})["b1" if order == 1 else "b0"] = term.name
    return tuple(Signal(n, g.get("b1"), g.get("b0")) for n, g in grouped.items())


def signal_values(series: Series, dof: str, signal: str, params: ModelParams, heading: float,
                  wave_lag: float = 0.0, wave_window: float = 0.0) -> np.ndarray:
    """Deviation of a signal from the operating point over the whole record (paper units)."""
    if signal == "const":
        return np.ones(len(series))
    if signal == "wave":
        zeta = series["wave_elevation"] * projection_factors(heading)[dof]
        return shaped(zeta, wave_lag, wave_window, series.dt)
    if signal in INPUT_COLUMN:
        return series[INPUT_COLUMN[signal]] - params.operating_point[INPUT_OP_KEY[signal]]
    return series[column_of(signal)] - op_value(params, signal)


def output_values(series: Series, dof: str, params: ModelParams) -> tuple[np.ndarray, np.ndarray]:
    """(q, q_dot) of the DoF as deviations from the prior operating point."""
    col = column_of(dof)
    return series[col] - op_value(params, dof), series.rate(col)


@dataclass
class EquationModel:
    """Continuous coefficients of one equation (all its TERMS), the offset c and the wave's
    lag and window (s)."""

    dof: str
    coefficients: dict[str, float]
    const: float = 0.0
    wave_lag: float = 0.0
    wave_window: float = 0.0

    @property
    def D(self) -> float:
        return self.coefficients[own_terms(self.dof)[0]]

    @property
    def K(self) -> float:
        return self.coefficients[own_terms(self.dof)[1]]

    def b_vectors(self, signals) -> tuple[np.ndarray, np.ndarray]:
        b1 = np.array([self.coefficients[s.b1] if s.b1 else 0.0 for s in signals])
        b0 = np.array([self.coefficients[s.b0] if s.b0 else 0.0 for s in signals])
        return b1, b0

    def equilibrium(self) -> float:
        """q at rest with every other signal at its operating point: K q + c = 0."""
        return -self.const / self.K if self.K != 0 else 0.0


def discrete_pair(D: float, K: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(Phi, Psi) of the state [s, q] with A = [[D, K], [1, 0]]: Phi = e^{A dt}, Psi = int e^{A t}.

    Closed form for the 2x2 case (the OE loop calls this thousands of times):
    e^{A t} = e^{mu t} (cosh(d t) I + sinh(d t)/d (A - mu I)), mu = D/2, d^2 = mu^2 + K.
    """
    A = np.array([[D, K], [1.0, 0.0]])
    if abs(K) * dt * dt < 1e-12:
        aug = np.zeros((4, 4))
        aug[:2, :2], aug[:2, 2:] = A, np.eye(2)
        E = expm(aug * dt)
        return E[:2, :2], E[:2, 2:]
    mu = 0.5 * D
    d = np.sqrt(complex(mu * mu + K))
    x = d * dt
    c = np.cosh(x)
    s = dt * (np.sinh(x) / x if abs(x) > 1e-6 else 1.0 + x * x / 6.0)
    Phi = (np.exp(mu * dt) * (c * np.eye(2) + s * (A - mu * np.eye(2)))).real
    Psi = np.linalg.solve(A, Phi - np.eye(2))
    return Phi, Psi


def simulate_equation(model: EquationModel, U: np.ndarray, signals, dt: float, q0: float,
                      qdot0: float) -> np.ndarray:
    """q over the samples of U (N, m: the signals' deviations), starting from (q0, qdot0).

    Zero-order hold at dt, as fowt_sim.core.simulate: the 2-state recursion x+ = Phi x + v runs
    in scipy.signal.lfilter, the initial state entering as the input one step before.
    """
    b1, b0 = model.b_vectors(signals)
    D, K = model.D, model.K
    Phi, Psi = discrete_pair(D, K, dt)
    Bs = np.vstack([D * b1 + b0, b1])                     # continuous input matrix on [s, q]
    V = U @ (Psi @ Bs).T + Psi @ np.array([model.const, 0.0])
    x0 = np.array([qdot0 - b1 @ U[0], q0])
    # lfilter output i is q at step i-1 when its input i-1 drives step i; the initial state
    # enters as the driver of step 0, so the output from index 1 on is q_0 ... q_{N-1}.
    Vx = np.vstack([x0, V])
    den = [1.0, -np.trace(Phi), np.linalg.det(Phi)]
    # q = [0 1] adj(zI - Phi) / det(zI - Phi) applied to each state component of the driver.
    y = lfilter([0.0, 0.0, Phi[1, 0]], den, Vx[:, 0]) + lfilter([0.0, 1.0, -Phi[0, 0]], den, Vx[:, 1])
    return y[1:]


def fit_percent(y: np.ndarray, y_hat: np.ndarray) -> float:
    """100 (1 - ||y - y_hat|| / ||y - mean(y)||): 100 is perfect, 0 is no better than the mean."""
    den = np.linalg.norm(y - np.mean(y))
    return float(100.0 * (1.0 - np.linalg.norm(y - y_hat) / den)) if den > 0 else float("nan")


def rmse(y: np.ndarray, y_hat: np.ndarray) -> float:
    return float(np.sqrt(np.mean((y - y_hat) ** 2)))
