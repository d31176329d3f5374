"""Eqs. (26)-(32) typed from the paper (section 5.3) and DESIGN section 2, as an independent
witness of the built model: nothing here reads fowt_sim.core.schema.TERMS, so a coefficient
wired to the wrong signal in the schema fails.

The acceleration each equation gives is read off the built (A, B, C, D) without knowing its
state: with y = C x + D u and C invertible, x = C^-1 (y - D u), so
    d/dt y = C A C^-1 y + (C B - C A C^-1 D) u + D u_dot,
which are the equations as functions of the true velocities and positions, the inputs and
their rates. With a parameter file of distinct values it shows which coefficient lands where.
"""

import numpy as np
import pytest
import yaml

from fowt_sim.core.model import build_model
from fowt_sim.core.params import default_params_path, load_params

# DESIGN section 2: xi = [x_dot, x, y_dot, y, z_dot, z, th_dot, th, ph_dot, ph, ps_dot, ps, w_dot, w].
XI = ("surge", "sway", "heave", "roll", "pitch", "yaw", "rotor")
# The model's inputs: every DoF's effective wave (Eq. 25), then v, beta, tau_gen.
INPUTS = tuple(f"wave_{dof}" for dof in XI) + ("wind", "blade_pitch", "generator_torque")

# Which signal each coefficient multiplies; "q'" is q's time rate (true velocity for a DoF),
# "wave" the equation's own effective wave.
EQUATIONS = {
    # Eq. (26), with the relative wind at the hub of section 4.4 (DESIGN: v - x_dot - 90 m ph_dot)
    "rotor": {"L_w": "rotor'", "D_w": "rotor", "Tfb_dzeta": "wave'", "Tfb_kzeta": "wave",
              "Ta_v": "wind", "Ta_w_xdot": "surge'", "Ta_w_phidot": "pitch'",
              "T_dbeta": "blade_pitch'", "T_kbeta": "blade_pitch", "T_e": "generator_torque"},
    # Eq. (27)
    "surge": {"D_x": "surge'", "K_x": "surge", "Fh_dx": "wave'", "Fh_kx": "wave", "Fa_dw": "rotor",
              "Fa_vx": "wind", "Fa_dx": "blade_pitch'", "Fa_kx": "blade_pitch"},
    # Eq. (28)
    "sway": {"D_y": "sway'", "K_y": "sway", "Fh_dy": "wave'", "Fh_ky": "wave"},
    # Eq. (29)
    "heave": {"D_z": "heave'", "K_z": "heave", "Fh_dz": "wave'", "Fh_kz": "wave"},
    # Eq. (30), with the generator-torque rate of Eq. (33)
    "roll": {"D_theta": "roll'", "K_theta": "roll", "Th_dtheta": "wave'", "Th_ktheta": "wave",
             "Th_theta_ydot": "sway'", "Ta_theta_v": "wind", "Ta_dtheta": "blade_pitch'",
             "Ta_ktheta": "blade_pitch", "Te_dtheta": "generator_torque'",
             "Te_ktheta": "generator_torque"},
    # Eq. (31): G_phi_psidot the gyroscopic yaw-rate term
    "pitch": {"D_phi": "pitch'", "K_phi": "pitch", "Fd_phi": "wave'", "Fk_phi": "wave",
              "Fh_phi_xdot": "surge'", "G_phi_psidot": "yaw'", "Ta_phi_w": "rotor", "Ta_phi_v": "wind",
              "Ta_dphi": "blade_pitch'", "Ta_kphi": "blade_pitch"},
    # Eq. (32), with the rotor acceleration of Eq. (35): G_psi_phidot the gyroscopic pitch rate
    "yaw": {"D_psi": "yaw'", "K_psi": "yaw", "Fd_psi": "wave'", "Fk_psi": "wave",
            "G_psi_phidot": "pitch'", "C_psi_wdot": "rotor'", "C_psi_w": "rotor"},
}
# Eq. (35) as printed, for the default file's yaw row (the gyroscopic and rotor couplings).
EQ35 = {"yaw'": -0.01222, "yaw": -0.02913, "wave'": -0.1316, "wave": 0.04354, "pitch'": 0.03978,
        "rotor'": 0.1542, "rotor": 0.00808}


def column(dof: str, signal: str) -> int:
    """Column of a signal in [velocities | positions | inputs | input rates]."""
    rate = signal.endswith("'")
    name = signal.rstrip("'")
    if name in XI:
        return XI.index(name) + (0 if rate else len(XI))
    if name == "wave":
        name = f"wave_{dof}"
    return 2 * len(XI) + INPUTS.index(name) + (len(INPUTS) if rate else 0)


def equation_matrix(model) -> tuple[np.ndarray, np.ndarray]:
    """(7 accelerations, 7 position rates) x [velocities | positions | inputs | input rates]."""
    A, B, C, D = model.A, model.B, model.C, model.D
    c_inv = np.linalg.inv(C)
    dy = np.hstack([C @ A @ c_inv, C @ B - C @ A @ c_inv @ D, D])      # d/dt y in (y, u, u_dot)
    by_output = np.hstack([dy[:, 0:14:2], dy[:, 1:14:2], dy[:, 14:]])  # y as (velocities, positions)
    return by_output[0::2], by_output[1::2]


def expected_matrix(coefficients) -> np.ndarray:
    M = np.zeros((len(XI), 2 * len(XI) + 2 * len(INPUTS)))
    for row, dof in enumerate(XI):
        for name, signal in EQUATIONS[dof].items():
            M[row, column(dof, signal)] += coefficients[dof][name]
    return M


@pytest.fixture(scope="module")
def distinct(tmp_path_factory):
    """The bundled file with every coefficient a different number (stable: own damping and
    stiffness dominate, every other term small and of alternating sign)."""
    data = yaml.safe_load(default_params_path().read_text())
    n = 0
    for i, dof in enumerate(XI):
        for name in EQUATIONS[dof]:
            n += 1
            own = EQUATIONS[dof][name].rstrip("'") == dof
            rate = EQUATIONS[dof][name].endswith("'")
            data[dof][name] = -(0.4 + 0.01 * i if rate else 0.3 + 0.013 * i) if own else (-1) ** n * 0.001 * n
    path = tmp_path_factory.mktemp("distinct") / "distinct.yaml"
    path.write_text(yaml.safe_dump(data))
    return load_params(path)


def test_each_coefficient_multiplies_the_papers_signal(distinct):
    accel, kinematics = equation_matrix(build_model(distinct))
    expected = expected_matrix(distinct.coefficients)
    assert {dof: set(c) for dof, c in distinct.coefficients.items()} == {
        dof: set(terms) for dof, terms in EQUATIONS.items()}
    for row, dof in enumerate(XI):
        wrong = np.flatnonzero(abs(accel[row] - expected[row]) > 1e-12)
        assert wrong.size == 0, (dof, wrong, accel[row, wrong], expected[row, wrong])
    # Each position's rate is its true velocity and nothing else (no derivative leaks into q).
    assert np.max(abs(kinematics - np.eye(len(XI), kinematics.shape[1]))) < 1e-12


def test_every_equation_holds_in_the_frequency_domain(distinct):
    """(s^2 - own' s - own) Q = sum coef * signal, every input channel, from the responses."""
    model = build_model(distinct)
    w = np.array([0.03, 0.3, 0.52, 1.5])
    s = 1j * w
    for channel in INPUTS:
        response = {dof: model.frequency_response(w, dof, channel) for dof in XI}
        for dof in XI:
            lhs = s**2 * response[dof]
            rhs = np.zeros_like(s)
            for name, signal in EQUATIONS[dof].items():
                coef = distinct.coefficients[dof][name]
                rate = s if signal.endswith("'") else 1.0
                base = signal.rstrip("'")
                if base in XI:
                    rhs += coef * rate * response[base]
                elif (f"wave_{dof}" if base == "wave" else base) == channel:
                    rhs += coef * rate
            assert np.max(abs(lhs - rhs)) < 1e-9, (dof, channel)


def test_default_file_yaw_row_is_eq_35():
    accel, _ = equation_matrix(build_model(load_params()))
    row = accel[XI.index("yaw")]
    expected = np.zeros_like(row)
    for signal, value in EQ35.items():
        expected[column("yaw", signal)] = value
    assert np.max(abs(row - expected)) < 1e-12
