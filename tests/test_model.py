"""The assembled state-space model against the paper's equations and public NREL physics."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fowt_sim.core.model import INPUT_CHANNELS, build_model, gyro_sense_factor
from fowt_sim.core.params import load_params
from fowt_sim.core.plant import Plant

W = np.array([0.03, 0.1, 0.3, 0.52, 0.8, 1.5, 3.0])   # rad/s
S = 1j * W
G30 = math.radians(30.0)


@pytest.fixture(scope="module")
def params():
    return load_params()


@pytest.fixture(scope="module")
def model(params):
    return build_model(params)


def test_wave_to_pitch_is_eq_34_with_heading_projection(model):
    expected = math.cos(G30) * (0.4314 * S - 0.0662) / (S**2 + 0.1048 * S + 0.2678)
    assert np.max(abs(model.frequency_response(W, "pitch", "wave") - expected)) < 1e-9


def test_wave_to_roll_is_eq_33_with_heading_projection(model):
    expected = math.sin(G30) * (-0.5280 * S + 0.01895) / (S**2 + 0.0182 * S + 0.2819)
    assert np.max(abs(model.frequency_response(W, "roll", "wave") - expected)) < 1e-9


def test_blade_pitch_to_pitch_is_eq_34(model):
    expected = (0.1906 * S - 0.0244) / (S**2 + 0.1048 * S + 0.2678)
    assert np.max(abs(model.frequency_response(W, "pitch", "blade_pitch") - expected)) < 1e-9


def test_heading_changes_the_projection(model):
    for heading, factor in ((0.0, 1.0), (60.0, 0.5), (90.0, 0.0)):
        expected = factor * (0.4314 * S - 0.0662) / (S**2 + 0.1048 * S + 0.2678)
        got = model.frequency_response(W, "pitch", "wave", heading_deg=heading)
        assert np.max(abs(got - expected)) < 1e-9


def test_natural_frequencies_follow_nrel_physics(model):
    modes = {m["dof"]: m for m in model.modes() if abs(m["pole"].imag) > 0}
    hz = {dof: m["natural_frequency"] / (2 * math.pi) for dof, m in modes.items()}
    assert hz["sway"] == pytest.approx(math.sqrt(15920 / 6.98e6) / (2 * math.pi), rel=0.03)
    assert hz["heave"] == pytest.approx(math.sqrt(1.51e7 / 2.32e7) / (2 * math.pi), rel=0.03)
    assert modes["pitch"]["natural_frequency"] == pytest.approx(0.52, abs=0.005)
    assert modes["pitch"]["damping_ratio"] == pytest.approx(0.10, abs=0.005)
    rotor = sorted(abs(m["pole"].real) for m in model.modes() if m["dof"] == "rotor")
    assert rotor[1] == pytest.approx(2.0, rel=0.01)                       # generator current
    assert rotor[0] == pytest.approx(4.56e6 / 4.378e7, rel=0.05)          # dQ/dOmega / I
    assert max(p.real for p in model.poles()) < 0


def test_static_gains(model):
    w0 = np.array([1e-7])
    assert model.frequency_response(w0, "heave", "wave", heading_deg=0)[0].real == pytest.approx(1.0, 1e-4)
    rpm_per_ms = 1.01e6 / 4.56e6 * 60 / (2 * math.pi)                     # dQ/dV over dQ/dOmega
    assert model.frequency_response(w0, "rotor", "wind")[0].real == pytest.approx(rpm_per_ms, rel=0.01)
    rpm_per_knm = 97 * 1e3 / 4.56e6 * 60 / (2 * math.pi)                  # gearbox 97, HSS torque
    assert model.frequency_response(w0, "rotor", "generator_torque")[0].real == pytest.approx(
        -rpm_per_knm, rel=0.01)


def test_exact_discretization_matches_an_adaptive_ode_solution(model):
    dt, n = 0.05, 200
    disc = model.discretize(dt)
    rng = np.random.default_rng(3)
    U = rng.normal(size=(n, len(INPUT_CHANNELS)))
    x = np.zeros(14)
    xd = np.zeros(14)
    for k in range(n):
        sol = solve_ivp(lambda t, s, u=U[k]: model.A @ s + model.B @ u, (0, dt), x,
                        method="DOP853", rtol=1e-12, atol=1e-12)
        x = sol.y[:, -1]
        xd = disc.Ad @ xd + disc.Bd @ U[k]
    assert np.max(abs(x - xd)) < 1e-8 * max(1.0, np.max(abs(x)))


def test_derivative_input_is_realized_without_differentiating(model):
    """A blade-pitch step makes the pitch rate jump by Ta_dphi, the position stays continuous."""
    disc = model.discretize(0.01)
    u = np.zeros(len(INPUT_CHANNELS))
    u[INPUT_CHANNELS.index("blade_pitch")] = 1.0
    y_after = disc.C @ np.zeros(14) + disc.D @ u
    assert y_after[8] == pytest.approx(0.1906)       # pitch_rate jumps by b1
    assert y_after[9] == 0.0                          # pitch itself does not


def test_gyroscopic_off_removes_pitch_yaw_coupling(params):
    gyro = dict(params.gyroscopic, mode="off")
    p = params.copy()
    p.gyroscopic = gyro
    p = p.with_coefficients(C_psi_wdot=0.0, C_psi_w=0.0)
    off = build_model(p)
    assert np.max(abs(off.frequency_response(W, "yaw", "blade_pitch"))) < 1e-12
    assert np.max(abs(build_model(params.with_coefficients(C_psi_wdot=0.0, C_psi_w=0.0))
                      .frequency_response(W, "yaw", "blade_pitch"))) > 1e-3


def test_counter_rotating_generator_rescales_by_angular_momentum(params):
    i_rot = 115_926 + 3 * 11_776_047          # hub + blades about the shaft, kg m^2 (TP-500-38060)
    n_i_gen = 97 * 534.116                    # gearbox ratio x HSS generator inertia
    p = params.copy()
    p.gyroscopic = dict(params.gyroscopic, generator_counter_rotating=True)
    assert gyro_sense_factor(p.gyroscopic) == pytest.approx((i_rot - n_i_gen) / (i_rot + n_i_gen), 1e-4)
    a_same = build_model(params).A
    a_counter = build_model(p).A
    assert a_counter[10, 8] == pytest.approx(0.03978 * (i_rot - n_i_gen) / (i_rot + n_i_gen), 1e-4)
    assert a_same[10, 8] == pytest.approx(0.03978)


def test_rotor_speed_scaled_gyroscopic_torque(params):
    """Eq. (8): at 10% over nominal rotor speed the gyroscopic yaw torque is 10% larger."""
    p = params.copy()
    p.gyroscopic = dict(params.gyroscopic, mode="rotor_speed_scaled")
    lin, nonlin = Plant(params, 1e-4), Plant(p, 1e-4)
    x0 = np.zeros(14)
    x0[8] = 2.0          # pitch rate 2 deg/s
    x0[13] = 1.21        # rotor 10% above 12.1 rpm
    for plant in (lin, nonlin):
        plant.reset(x0)
        plant.step(0.0, 30.0, 14.0, 8.0, 43.09)
    extra = (nonlin.outputs()[10] - lin.outputs()[10]) / 1e-4
    assert extra == pytest.approx(0.03978 * 0.1 * 2.0, rel=1e-2)
