"""Section 6.2: the control laws on the model, Table 3, saturation and rate limits. (The paper's
numbers of the pitch loop are held once, in test_analysis.py.)"""

import math

import numpy as np
import pytest

from fowt_control.analysis.locus import feedback_for
from fowt_control.frequency import closed_loop, dof_mode, energy_index, law_feedback, spectral_std
from fowt_control.laws import PAPER_GAIN, TABLE3, PitchPD, RollLoop, Saturation, make_law, max_gain
from fowt_sim.core.model import build_model, input_index, output_index
from fowt_sim.core.params import load_params


@pytest.fixture(scope="module")
def params():
    return load_params()


def test_closed_loop_poles_by_hand(params):
    """Eq. (34) closed by hand: (1 + K b1) s^2 + (-D + K b1 - K b0) s + (-K_phi - K b0) = 0."""
    K, b1, b0 = PAPER_GAIN, 0.1906, -0.0244
    poles = np.roots([1 + K * b1, 0.1048 + K * b1 + K * b0, 0.2678 + K * b0])
    model = closed_loop(build_model(params), PitchPD())
    got = dof_mode(model, "pitch")["pole"]
    assert min(abs(poles - got)) < 1e-9


def test_printed_plus_sign_would_destabilize_in_the_models_convention(params):
    """Eq. (36) as printed (+) is the paper's own sign convention; in Eq. (34)'s it diverges."""
    wrong = closed_loop(build_model(params), PitchPD(kp=-PAPER_GAIN, kd=-PAPER_GAIN))
    assert max(p.real for p in wrong.poles()) > 0


def test_table3_gains():
    assert TABLE3 == pytest.approx({"roll_to_blade_pitch": 0.8, "roll_to_generator_torque": 1.5,
                                    "pitch_to_blade_pitch": 1.6})
    assert PAPER_GAIN == pytest.approx(0.7 * max_gain(8, 5))
    with pytest.raises(ValueError, match="desired_range: 0, need a finite number > 0"):
        max_gain(8, 0)


def test_pd_saturates_and_rate_limits():
    law = PitchPD()
    beta, _ = law.update(0.0, (0.0, -20.0))      # huge negative pitch -> beta wants +22 deg
    assert beta == pytest.approx(16.0)
    beta2, _ = law.update(0.01, (0.0, 20.0))      # then the opposite: limited to 8 deg/s
    assert beta2 == pytest.approx(16.0 - 0.08)
    law.reset()
    assert law.update(0.0, (0.5, 0.5))[0] == pytest.approx(8.0 - 1.12)


def test_laws_work_on_batches():
    law = PitchPD()
    beta, tau = law.update(0.0, (np.array([0.0, 1.0, -50.0]), np.array([0.0, 1.0, 0.0])))
    assert np.allclose(beta, [8.0, 8.0 - 2.24, 16.0])
    assert tau == 43.09


def test_saturation_range_and_rate():
    sat = Saturation(0.0, 16.0, 8.0)
    assert sat(20.0, None, None) == 16.0
    assert sat(20.0, 10.0, 0.1) == pytest.approx(10.8)
    assert sat(-5.0, 0.5, 1.0) == 0.0


def test_roll_loop_rejects_unknown_actuator():
    with pytest.raises(ValueError, match="actuator"):
        RollLoop("rudder")


def test_energy_index_uses_the_gain_not_its_square():
    """By hand: S = 2 on [0, 1] rad/s through |H| = |3 + 4j| = 5 carries 2 * 5 = 10 (Fig. 12's
    integral of S |H|), while the variance integral of S |H|^2 is 2 * 25 = 50."""
    omega = np.linspace(0.0, 1.0, 11)
    S, H = np.full(11, 2.0), np.full(11, 3 + 4j)
    assert energy_index(S, H, omega) == pytest.approx(10.0, rel=1e-12)
    assert spectral_std(S, H, omega) == pytest.approx(math.sqrt(50.0), rel=1e-12)
    # A gain rising as omega on [0, 2] under S = 1: the energy is the triangle's area, 2.
    ramp = np.linspace(0.0, 2.0, 201)
    assert energy_index(np.ones(201), ramp * 1j, ramp) == pytest.approx(2.0, rel=1e-12)


def test_law_factory_sets_fields_and_refuses_in_one_line(params):
    pd = make_law("pd", params, 0.05, kp=2.0)
    assert (pd.kp, pd.kd, pd.period) == (2.0, PAPER_GAIN, 0.05)
    assert pd.beta_nom == params.operating_point["blade_pitch"]
    assert make_law("roll-torque", params, None).kp == 1.5          # Table 3
    assert make_law("off", params, None) is None
    with pytest.raises(ValueError, match=r"^law: 'pid' is not one of off, nominal, pd, "):
        make_law("pid", params, None)
    with pytest.raises(ValueError, match=r"^law off: has no kp to set$"):
        make_law("off", params, None, kp=1.0)


def test_one_feedback_builder_for_laws_and_loci():
    """The PD's feedback (from its linear()) is the root locus's pd loop at gain 1.6,
    weights 0.7/0.7, entry by entry."""
    F = law_feedback(PitchPD(kp=1.12, kd=1.12))
    bp = input_index("blade_pitch")
    assert F[bp, output_index("pitch")] == -1.12 and F[bp, output_index("pitch_rate")] == -1.12
    assert np.count_nonzero(F) == 2
    np.testing.assert_allclose(feedback_for("blade_pitch", {"pitch_rate": 0.7, "pitch": 0.7}, 1.6), F,
                               rtol=1e-15, atol=0)
    roll = law_feedback(RollLoop("generator_torque", kp=1.5, kd=0.2))
    tq = input_index("generator_torque")
    assert (roll[tq, output_index("roll")], roll[tq, output_index("roll_rate")]) == (-1.5, -0.2)
    assert np.count_nonzero(roll) == 2
