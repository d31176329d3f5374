"""Section 6.2's design step (fowt_control.design) and the verification's measures
(analysis.verify), against hand calculations, the paper's numbers and physics."""

import math

import numpy as np
import pytest
import yaml

from fowt_control.analysis.verify import BANDS, band_energy, predict, predict_on_open_loop, run_metrics
from fowt_control.commands.verify import design_main
from fowt_control.design import design_pitch_pd, designed_gains, load_gains, save_gains
from fowt_control.laws import PAPER_GAIN, make_law
from fowt_msgs_py.checks import InputError
from fowt_sim.core.params import load_params
from fowt_sim.core.scenario import Scenario, ScenarioConfig
from fowt_sim.core.schema import TERMS

W = 0.7     # Eq. (36)'s weights


@pytest.fixture(scope="module")
def paper():
    return load_params()


def pitch_alone(params, **pitch):
    """The model with the pitch equation cut loose from every other DoF: a 2-state model
    phi'' = D phi' + K phi + Td beta' + Tk beta, whatever the rest does."""
    zero = {}
    for dof, terms in TERMS.items():
        for t in terms:
            couples_in = dof == "pitch" and t.source not in ("vel:pitch", "pos:pitch", "blade_pitch")
            couples_out = dof != "pitch" and t.source in ("vel:pitch", "pos:pitch")
            if couples_in or couples_out:
                zero[t.name] = 0.0
    return params.with_coefficients(**zero, **pitch)


def hand_pd(D, K, Td, Tk, kp, kd):
    """beta = -kd phi' - kp phi into the 2-state equation: (1 + Td kd) s^2 - (D - Td kp - Tk kd) s
    - (K - Tk kp) = 0; damping ratio and natural frequency."""
    a = 1 + Td * kd
    two_zeta_w, w2 = -(D - Td * kp - Tk * kd) / a, -(K - Tk * kp) / a
    wn = math.sqrt(w2)
    return two_zeta_w / (2 * wn), wn


def hand_mode(D, K, Td, Tk, g):
    """Eq. (36)'s loop, beta = -g (W phi' + W phi)."""
    return hand_pd(D, K, Td, Tk, g * W, g * W)


def test_the_design_on_a_two_state_model_is_the_hand_calculation(paper):
    coefs = {"D_phi": -0.1048, "K_phi": -0.2678, "Ta_dphi": 0.1906, "Ta_kphi": -0.0244}
    d = design_pitch_pd(pitch_alone(paper, **coefs))
    zeta, wn = hand_mode(*coefs.values(), g=1.6)
    assert (d.sign, d.gain) == (1, 1.6)                 # 0.2693 < 0.27: Table 3's gain, at most
    assert d.closed_mode["damping_ratio"] == pytest.approx(zeta, abs=1e-9)
    assert d.closed_mode["natural_frequency_rad_s"] == pytest.approx(wn, abs=1e-9)
    assert zeta == pytest.approx(0.2693, abs=1e-4) and d.target_met     # the paper's 0.27 (2 digits)


def test_a_stronger_blade_pitch_reaches_the_target_below_table3s_gain(paper):
    coefs = {"D_phi": -0.1048, "K_phi": -0.2678, "Ta_dphi": 0.6, "Ta_kphi": -0.0244}
    d = design_pitch_pd(pitch_alone(paper, **coefs))
    assert d.gain < 1.6 and d.sign == 1
    assert hand_mode(*coefs.values(), g=d.gain)[0] == pytest.approx(0.27, abs=1e-9)
    assert d.kp == d.kd == pytest.approx(W * d.gain)


def test_the_sign_follows_the_models_blade_pitch_coefficients(paper):
    """OpenFAST's identified pitch equation (Ta_dphi, Ta_kphi both < 0): feathering pitches the
    platform back (less thrust), so the damping loop is the other sign, beta - beta_nom = +K(...);
    with Eq. (36)'s equal weights that reaches 0.145 of the paper's 0.27, so the weights are freed
    on Table 3's rule |kp + j w_n kd| <= 1.6, where the most damping is (nearly) rate feedback:
    position feedback of that sign stiffens the mode (K - Tk kp) without damping it."""
    coefs = {"D_phi": -0.101, "K_phi": -0.2775, "Ta_dphi": -0.0121, "Ta_kphi": -0.0471}
    d = design_pitch_pd(pitch_alone(paper, **coefs))
    eq36, _ = hand_mode(*coefs.values(), g=-1.6)
    assert d.eq36_damping == pytest.approx(eq36, abs=1e-9) and eq36 == pytest.approx(0.1446, abs=1e-4)
    assert d.structure == "free" and d.sign == -1 and d.kd < 0
    zeta, wn = hand_pd(*coefs.values(), d.kp, d.kd)
    assert d.closed_mode["damping_ratio"] == pytest.approx(zeta, abs=1e-9)
    w_n = hand_pd(*coefs.values(), 0.0, 0.0)[1]
    assert abs(complex(d.kp, w_n * d.kd)) == pytest.approx(1.6, rel=1e-9)   # on the rule's limit
    circle = [hand_pd(*coefs.values(), 1.6 * math.cos(a), 1.6 * math.sin(a) / w_n)[0]
              for a in np.linspace(0, 2 * math.pi, 3600)]
    assert zeta == pytest.approx(max(circle), abs=2e-3)                       # the most damping on it
    assert abs(d.kp) < 0.2 * abs(w_n * d.kd)
    assert not d.target_met and zeta > eq36 > d.open_mode["damping_ratio"]
    assert d.other_sign_mode["damping_ratio"] < d.open_mode["damping_ratio"]


def test_the_bundled_file_keeps_the_papers_gains(paper):
    law = make_law("pd", paper, None)
    assert (law.kp, law.kd) == (PAPER_GAIN, PAPER_GAIN)
    assert design_pitch_pd(paper).closed_mode["damping_ratio"] == pytest.approx(0.27, abs=0.005)


def test_the_openfast_file_gets_the_sign_that_damps_it():
    law = make_law("pd", load_params("nrel5mw_itibarge_openfast.yaml"), None)
    assert law.kd < -1.12 and abs(law.kp) < abs(law.kd)


def test_no_blade_pitch_effect_is_refused_in_one_line(paper, tmp_path, capsys):
    blind = paper.with_coefficients(Ta_dphi=0.0, Ta_kphi=0.0, Ta_w_phidot=0.0, T_kbeta=0.0,
                                    Fa_dx=0.0, Fa_kx=0.0, Ta_dtheta=0.0, Ta_ktheta=0.0)
    with pytest.raises(InputError, match="no pitch PD within the blade-pitch range"):
        design_pitch_pd(blind)
    path = tmp_path / "blind.yaml"
    path.write_text(yaml.safe_dump(blind.to_dict()))
    assert design_main([str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no pitch PD" in err[0]


def test_a_design_sea_out_of_range_is_one_line(capsys):
    assert design_main(["--hs", "31", "--tp", "10"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["fowt design: error: --hs: 31, need a finite number in [0, 30] m"]


def test_gains_file_round_trip_and_bad_files(paper, tmp_path):
    design = design_pitch_pd(load_params("nrel5mw_itibarge_openfast.yaml"))
    path = save_gains(design, tmp_path / "g.yaml")
    assert load_gains(path) == (design.kp, design.kd)
    (tmp_path / "bad.yaml").write_text("kp: 1.0\n")
    with pytest.raises(InputError, match="bad.yaml: no field kd"):
        load_gains(tmp_path / "bad.yaml")
    (tmp_path / "big.yaml").write_text("kp: 1000.0\nkd: 1.0\n")
    with pytest.raises(InputError, match=r"big.yaml: kp: 1000, need a finite number in \[-100, 100\]"):
        load_gains(tmp_path / "big.yaml")


def test_band_energy_of_a_pure_gain_is_that_gain_in_every_band():
    """pitch = a * wave: |H| = a at every frequency, so S_wave |H| integrates to a times the
    wave's own band integral, and a closed/open pair with gains 1.5 and 3 gives 0.5 everywhere."""
    dt = 0.05
    t = np.arange(0, 600, dt)
    inputs = Scenario(ScenarioConfig(duration=600.0, seed=3), load_params()).inputs(t.size, dt)
    wave = inputs.wave_elevation
    open_, closed = band_energy(t, 3.0 * wave, wave), band_energy(t, 1.5 * wave, wave)
    for band in BANDS:
        assert closed[band] == pytest.approx(0.5 * open_[band], rel=1e-9)
    assert open_["all (0.3-2 rad/s)"] > 0


def test_run_metrics_by_hand():
    t = np.arange(0, 100, 0.05)
    pitch = 2.0 * np.sin(2 * np.pi * t / 10)      # ten whole periods: std amplitude / sqrt 2
    m = run_metrics(t, pitch, np.full(t.size, 12.1), np.full(t.size, 8.0), np.full(t.size, 43.09),
                    np.sin(0.5 * t), gearbox=97.0, t_from=0.0)
    assert m["pitch_std"] == pytest.approx(2.0 / math.sqrt(2), rel=1e-3)
    assert m["pitch_max_abs"] == pytest.approx(2.0, rel=1e-4)
    # P = tau * omega_gen = 43.09 kN*m * 12.1 rpm * 2 pi / 60 * 97 = 5.296 MW
    assert m["power_mean"] == pytest.approx(43.09 * 12.1 * 2 * math.pi / 60 * 97 / 1e3, rel=1e-12)
    assert m["power_mean"] == pytest.approx(5.296, abs=1e-3)
    with pytest.raises(InputError, match="t_from 200 s: leaves 0 samples"):
        run_metrics(t, pitch, pitch, pitch, pitch, pitch, 97.0, 200.0)


def test_the_bundled_models_prediction_is_the_papers_ratio(paper):
    """The prediction path on the paper's model: its PD gives the paper's pitch std ratio (0.43)
    on an SSN 6 sea, and the opposite sign makes pitch worse."""
    from fowt_control.identification.data import from_columns

    dt, n = 0.05, 24000
    inputs = Scenario(ScenarioConfig(duration=n * dt, seed=1), paper).inputs(n, dt)
    t = inputs.time
    series = from_columns({"time": t, "wave_elevation": inputs.wave_elevation,
                           "wind_speed": inputs.wind_speed, **{c: np.zeros(n) for c in (
                               "surge", "sway", "heave", "roll", "pitch", "yaw", "rotor_speed",
                               "blade_pitch", "generator_torque")}})
    laws = {"open loop": None, "pd": make_law("pd", paper, None),
            "opposite": make_law("pd", paper, None, kp=-PAPER_GAIN, kd=-PAPER_GAIN)}
    out = predict(paper, series, laws, t_from=100.0, heading=30.0)
    assert out["pd"]["pitch_std_ratio"] == pytest.approx(0.43, abs=0.02)
    assert out["opposite"]["pitch_std_ratio"] > 1.0


def test_the_open_loop_form_is_the_closed_loop_of_a_linear_plant():
    """Superposition: on a linear plant the closed loop is the open-loop pitch plus the response
    to the law's own blade pitch, so predict_on_open_loop, fed the open-loop run of the
    identified model, gives that model's own closed-loop run: the same pitch std and blade
    pitch to rounding, with a law strong enough to hit its range limits (the limit acts on what
    the law sees, which is the same in both)."""
    from fowt_control.identification.data import load_series
    from fowt_sim.core.simulate import simulate

    ident = load_params("nrel5mw_itibarge_openfast.yaml")
    dt, n = 0.05, 8000
    inputs = Scenario(ScenarioConfig(duration=n * dt, seed=3), ident).inputs(n, dt)
    open_run = load_series(simulate(ident, inputs))
    strong = make_law("pd", ident, None, kp=3.0, kd=-12.0)
    closed = simulate(ident, inputs, controller=strong)
    assert closed["blade_pitch"].max() == pytest.approx(16.0)      # the range limit acts
    laws = {"open loop": None, "strong": make_law("pd", ident, None, kp=3.0, kd=-12.0)}
    out = predict_on_open_loop(ident, open_run, laws, t_from=100.0, heading=30.0)
    keep = closed.time >= 100.0
    ratio = np.std(closed["pitch"][keep]) / np.std(open_run["pitch"][keep])
    assert out["strong"]["pitch_std_ratio"] == pytest.approx(ratio, rel=1e-6)
    assert out["strong"]["blade_pitch_max"] == pytest.approx(16.0)
    assert out["open loop"]["pitch_std"] == pytest.approx(np.std(open_run["pitch"][keep]), rel=1e-9)


def test_more_pitch_damping_in_the_model_predicts_less_pitch_for_a_loop_near_its_edge():
    """coefficient_sensitivity: the paper's-sign PD leaves the identified model no pitch
    damping (-0.029 without the range limits, which bound it), so the model with D_phi x1.2
    (more damping) predicts a smaller pitch std ratio for it than with x0.8, and the spread is
    wider than the designed PD's (damping 0.27)."""
    from fowt_control.analysis.verify import coefficient_sensitivity
    from fowt_control.identification.data import load_series
    from fowt_sim.core.simulate import simulate

    ident = load_params("nrel5mw_itibarge_openfast.yaml")
    dt, n = 0.05, 8000
    inputs = Scenario(ScenarioConfig(duration=n * dt, seed=3), ident).inputs(n, dt)
    open_run = load_series(simulate(ident, inputs))
    kp, kd = designed_gains(ident)
    gains = {"paper": {"kp": PAPER_GAIN, "kd": PAPER_GAIN}, "designed": {"kp": kp, "kd": kd}}
    runs = {"open loop": open_run, "paper": open_run, "designed": open_run}
    out = coefficient_sensitivity(ident, open_run, runs, gains, t_from=100.0, heading=30.0)["D_phi"]
    assert out["1.2"]["paper"] < out["0.8"]["paper"]
    spread = {r: abs(out["0.8"][r] - out["1.2"][r]) for r in ("paper", "designed")}
    assert spread["paper"] > 3 * spread["designed"], spread
