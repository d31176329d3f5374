"""Disturbance generators checked against published values and independent properties of what
they generate (a spectrum's moments, a realization's variance, a record's slope), not against
their own formulas typed again."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.signal import welch
from support import REFERENCE_OUT

from fowt_msgs_py.checks import InputError
from fowt_sim.core.disturbances import (
    SEA_STATES,
    ChirpSegments,
    CsvSeries,
    HubWind,
    IrregularWaves,
    RegularWaves,
    SeriesError,
    blade_pitch_chirp,
    from_arrays,
    generator_torque_chirp,
    iec_peak_shape,
    iec_turbulence_sigma,
    jonswap_spectrum,
    kaimal_spectrum,
    sea_state,
)
from fowt_sim.core.params import load_params
from fowt_sim.core.scenario import Scenario, ScenarioConfig

REFERENCE = REFERENCE_OUT


def moment(n=0, hs=5.0, tp=10.0, gamma=3.3):
    """n-th spectral moment of the JONSWAP spectrum, int w^n S(w) dw, by adaptive quadrature."""
    wp = 2 * math.pi / tp
    return quad(lambda w: w**n * jonswap_spectrum(w, hs, tp, gamma), 0.05 * wp, 40 * wp, points=[wp],
                limit=400)[0]


def m0(hs=5.0, tp=10.0, gamma=3.3):
    return moment(0, hs, tp, gamma)


def direct_sum(waves, t):
    """eta(t) = sum a_k cos(w_k t + phi_k) from the realization's components."""
    t = np.asarray(t, dtype=float)
    return np.cos(np.multiply.outer(t, waves.omega) + waves.phases) @ waves.amplitudes


def direct_rate(waves, t):
    t = np.asarray(t, dtype=float)
    return -np.sin(np.multiply.outer(t, waves.omega) + waves.phases) @ (waves.amplitudes * waves.omega)


# -- JONSWAP -------------------------------------------------------------------------
@pytest.mark.parametrize("gamma", [1.0, 2.0, 3.3, 5.0])
def test_jonswap_zeroth_moment_is_hs_squared_over_16(gamma):
    """The normalising factor 1 - 0.287 ln(gamma) keeps m0 = Hs^2/16 within 0.3% for gamma in
    1..5 (docs/design/disturbances.md; the factor is an approximation: 1.8% off at gamma 7)."""
    for hs, tp in ((5.0, 10.0), (2.0, 7.0)):
        assert m0(hs, tp, gamma) == pytest.approx(hs**2 / 16, rel=3e-3)


def test_jonswap_peak_at_two_pi_over_tp():
    w = np.linspace(0.2, 2.0, 180001)
    for tp in (6.0, 10.0, 14.0):
        peak = w[np.argmax(jonswap_spectrum(w, 5.0, tp, 3.3))]
        assert peak == pytest.approx(2 * math.pi / tp, rel=1e-3)


def mean_periods(gamma, tp=10.0) -> tuple[float, float]:
    """(T1, Tz) / Tp of the spectrum: T1 = 2 pi m0 / m1, Tz = 2 pi sqrt(m0 / m2)."""
    m = [moment(n, 5.0, tp, gamma) for n in range(3)]
    return 2 * math.pi * m[0] / m[1] / tp, 2 * math.pi * math.sqrt(m[0] / m[2]) / tp


def test_pierson_moskowitz_mean_periods_by_hand():
    """gamma = 1 is Pierson-Moskowitz, whose moments are Gamma functions: m_n is proportional to
    Gamma(1 - n/4) (1.25 wp^4)^(n/4 - 1), so T1/Tp = 1 / (1.25^(1/4) Gamma(3/4)) = 0.7718 and
    Tz/Tp = 1 / (1.25^(1/4) pi^(1/4)) = 0.7104 (the textbook 0.772 and 0.710)."""
    t1, tz = mean_periods(1.0)
    assert t1 == pytest.approx(1 / (1.25**0.25 * math.gamma(0.75)), rel=1e-3)
    assert tz == pytest.approx(1 / (1.25**0.25 * math.pi**0.25), rel=1e-3)


@pytest.mark.parametrize("gamma", [1.0, 2.0, 3.3, 5.0, 7.0])
def test_jonswap_mean_periods_are_dnvs(gamma):
    """The peak shape (gamma, and the widths 0.07 below and 0.09 above the peak) seen through
    the spectrum's mean periods against DNV-RP-C205 3.5.5.5's fits (within 0.3%; swapping the
    two widths moves them by 0.4-0.6%):
    Tz/Tp = 0.6673 + 0.05037 g - 0.006230 g^2 + 0.0003341 g^3,
    T1/Tp = 0.7303 + 0.04936 g - 0.006556 g^2 + 0.0003610 g^3."""
    t1, tz = mean_periods(gamma)
    g = gamma
    assert tz == pytest.approx(0.6673 + 0.05037 * g - 0.006230 * g**2 + 0.0003341 * g**3, rel=3e-3)
    assert t1 == pytest.approx(0.7303 + 0.04936 * g - 0.006556 * g**2 + 0.0003610 * g**3, rel=3e-3)


def test_jonswap_zero_at_zero_frequency_and_scales_with_hs_squared():
    assert jonswap_spectrum(0.0, 5.0, 10.0) == 0.0
    w = np.array([0.4, 0.6, 1.0])
    np.testing.assert_allclose(jonswap_spectrum(w, 2.0, 10.0), jonswap_spectrum(w, 1.0, 10.0) * 4, rtol=1e-12)


def test_iec_peak_shape_rule():
    """IEC 61400-3: 5 up to Tp/sqrt(Hs) = 3.6, 1 from 5 on, exp(5.75 - 1.15 Tp/sqrt(Hs)) between,
    which joins both ends (e^1.61 = 5.003, e^0 = 1) and falls monotonically."""
    assert iec_peak_shape(4.0, 3.0 * 2) == 5.0  # Tp/sqrt(Hs) = 3
    assert iec_peak_shape(4.0, 3.6 * 2) == 5.0
    assert iec_peak_shape(4.0, 5.0 * 2) == 1.0
    assert iec_peak_shape(4.0, 12.0) == 1.0
    assert iec_peak_shape(4.0, 3.6001 * 2) == pytest.approx(5.0, rel=1e-3)
    assert iec_peak_shape(4.0, 4.9999 * 2) == pytest.approx(1.0, rel=1e-3)
    between = [iec_peak_shape(4.0, 2 * r) for r in np.linspace(3.61, 4.99, 50)]
    assert np.all(np.diff(between) < 0)
    # By hand for SSN 6 (Hs 5 m, Tp 10 s): Tp/sqrt(Hs) = 4.472, exp(5.75 - 5.143) = 1.835.
    assert IrregularWaves(5.0, 10.0, gamma="iec").gamma == pytest.approx(1.835, abs=1e-3)


# -- sea states ------------------------------------------------------------------------
def test_sea_state_six_is_the_papers():
    s = sea_state(6)
    assert (s.name, s.hs_range, s.hs, s.tp, s.gamma) == ("very rough", (4.0, 6.0), 5.0, 10.0, 3.3)
    w = s.waves(heading_deg=30, seed=2)
    assert (w.hs, w.tp, w.gamma, w.heading_deg) == (5.0, 10.0, 3.3, 30.0)


def test_sea_state_presets_are_consistent():
    assert sorted(SEA_STATES) == list(range(10))
    for n, s in SEA_STATES.items():
        low, high = s.hs_range
        assert low <= s.hs <= high and s.tp > 0 and s.number == n
    hs = [SEA_STATES[n].hs for n in range(10)]
    tp = [SEA_STATES[n].tp for n in range(10)]
    assert hs == sorted(hs) and tp == sorted(tp)


@pytest.mark.parametrize("bad", [-1, 10, 6.0, "6", None, True])
def test_sea_state_bad_number(bad):
    with pytest.raises(ValueError, match=r"sea_state: .*, need an integer in \[0, 9\]"):
        sea_state(bad)


# -- irregular waves -----------------------------------------------------------------------
def test_same_seed_identical_different_seed_differs():
    a = IrregularWaves(5.0, 10.0, seed=4).sample(0.1, 6000)[0]
    b = IrregularWaves(5.0, 10.0, seed=4).sample(0.1, 6000)[0]
    c = IrregularWaves(5.0, 10.0, seed=5).sample(0.1, 6000)[0]
    np.testing.assert_array_equal(a, b)
    assert abs(np.corrcoef(a, c)[0, 1]) < 0.1
    # Same spectrum: the amplitudes are the same, only the phases differ.
    np.testing.assert_array_equal(IrregularWaves(5, 10, seed=4).amplitudes,
                                  IrregularWaves(5, 10, seed=5).amplitudes)


def test_components_carry_the_spectrum():
    """On the grid w_k = k 2 pi / T the components' variance, sum a_k^2 / 2, is the spectrum's
    m0 = Hs^2/16 (within the 0.3% of the normalisation and 0.1% of the grid); the largest
    component sits at the peak."""
    w = IrregularWaves(5.0, 10.0, duration=3600.0)
    np.testing.assert_allclose(np.diff(w.omega), 2 * math.pi / 3600.0, rtol=1e-9)
    assert np.sum(w.amplitudes**2) / 2 == pytest.approx(5.0**2 / 16, rel=4e-3)
    assert w.omega[np.argmax(w.amplitudes)] == pytest.approx(2 * math.pi / 10.0, rel=2e-3)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_variance_of_a_3600_s_realization(seed):
    eta, _ = IrregularWaves(5.0, 10.0, seed=seed, duration=3600.0).sample(0.1, 36000)
    assert eta.var() == pytest.approx(m0(), rel=0.10)


def test_variance_over_part_of_the_period_and_random_amplitudes():
    # 3600 s out of a 7200 s realization: a genuine statistical estimate, not an identity.
    eta, _ = IrregularWaves(5.0, 10.0, duration=7200.0).sample_many(range(8), 0.25, 14400)
    for v in eta.var(axis=1):
        assert v == pytest.approx(m0(), rel=0.10)
    rayleigh = IrregularWaves(5.0, 10.0, random_amplitudes=True).sample_many(range(8), 0.25, 14400)[0]
    assert rayleigh.var(axis=1).mean() == pytest.approx(m0(), rel=0.10)
    assert np.ptp(rayleigh.var(axis=1)) > 0.01  # the amplitudes do vary with the seed


def test_psd_of_realizations_matches_the_spectrum_near_the_peak():
    eta, _ = IrregularWaves(5.0, 10.0).sample_many(range(8), 0.25, 14400)
    f, p = welch(eta, fs=4.0, nperseg=1024)
    omega, psd = 2 * math.pi * f, p.mean(axis=0) / (2 * math.pi)  # per Hz -> per rad/s
    near = (omega > 0.5) & (omega < 0.8)
    np.testing.assert_allclose(psd[near], jonswap_spectrum(omega[near], 5.0, 10.0), rtol=0.2)
    four_std = 4 * eta.std()
    assert four_std == pytest.approx(5.0, rel=0.05)


@pytest.mark.parametrize(
    "dt, n, duration",
    [(0.01, 120000, 3600.0),  # FFT path, the 1200 s / 100 Hz case
     (0.0137, 20000, 3600.0),  # dt does not divide the period: chirp-z path
     (2.0, 3000, 3600.0),  # Nyquist below omega_max: aliased bins folded
     (0.5, 1000, 200.0)],  # longer than the period: repeats
)
def test_sample_equals_pointwise_evaluation(dt, n, duration):
    w = IrregularWaves(5.0, 10.0, seed=7, duration=duration)
    eta, rate = w.sample(dt, n)
    k = np.unique(np.r_[np.arange(0, n, max(1, n // 400)), n - 1])
    t = k * dt
    np.testing.assert_allclose(eta[k], direct_sum(w, t), rtol=0, atol=1e-9)
    np.testing.assert_allclose(rate[k], direct_rate(w, t), rtol=0, atol=1e-9)
    np.testing.assert_allclose(eta[k], w.elevation(t), rtol=0, atol=1e-9)
    np.testing.assert_allclose(rate[k], w.rate(t), rtol=0, atol=1e-9)
    for j in k[::50]:  # the per-step scalar call a ROS node makes
        assert abs(w.elevation(float(j * dt)) - eta[j]) < 1e-9
        assert abs(w.rate(float(j * dt)) - rate[j]) < 1e-9


def test_rate_is_the_derivative_of_elevation():
    w = IrregularWaves(5.0, 10.0, seed=1)
    t = np.linspace(0.0, 1200.0, 301)
    h = 1e-4
    numeric = (w.elevation(t + h) - w.elevation(t - h)) / (2 * h)
    np.testing.assert_allclose(w.rate(t), numeric, rtol=0, atol=1e-6)


def test_sample_many_rows_are_the_single_seed_realizations():
    w = IrregularWaves(5.0, 10.0)
    eta, rate = w.sample_many([3, 11, 42], 0.05, 2000)
    assert eta.shape == rate.shape == (3, 2000)
    for row, seed in enumerate([3, 11, 42]):
        single = IrregularWaves(5.0, 10.0, seed=seed).sample(0.05, 2000)
        np.testing.assert_allclose(eta[row], single[0], rtol=0, atol=1e-12)
        np.testing.assert_allclose(rate[row], single[1], rtol=0, atol=1e-12)


# -- regular waves -----------------------------------------------------------------------
def test_regular_waves():
    """Airy waves of height 2 m and period 8 s: crest to trough 2 m, an up-crossing every 8 s,
    the std of a sine of amplitude 1, and a rate that is the record's slope."""
    r = RegularWaves(2.0, 8.0, heading_deg=0.0, phase=0.3)
    eta, rate = r.sample(0.001, 80_001)
    t = np.arange(80_001) * 0.001
    assert eta.max() - eta.min() == pytest.approx(2.0, abs=1e-6)
    np.testing.assert_allclose(np.diff(upcrossings(t, eta)), 8.0, atol=1e-4)
    assert eta.std() == pytest.approx(1 / math.sqrt(2), rel=1e-3)
    np.testing.assert_allclose(rate[1:-1], (eta[2:] - eta[:-2]) / 0.002, atol=1e-5)
    np.testing.assert_array_equal(eta, r.elevation(t))      # the per-call value a node takes
    assert r.sample_many([0, 1], 0.1, 10)[0].shape == (2, 10)


# -- wind ---------------------------------------------------------------------------------
def test_iec_normal_turbulence_sigma_by_hand():
    """IEC 61400-1 NTM, sigma = Iref (0.75 V + 5.6 m/s) with Iref 0.16 / 0.14 / 0.12 for classes
    A / B / C: at 14 m/s 0.75 V + 5.6 = 16.1 m/s, so 2.576, 2.254 and 1.932 m/s."""
    for cls, sigma in (("A", 2.576), ("B", 2.254), ("C", 1.932), (0.1, 1.61)):
        assert iec_turbulence_sigma(14.0, cls) == pytest.approx(sigma, abs=5e-4)


def test_kaimal_variance_length_scale_and_inertial_range():
    """Three properties of the IEC Kaimal spectrum, none its formula: its integral is sigma^2;
    f S(f) peaks at f = V / (4 L), so the peak names L = 8.1 x 42 m = 340.2 m (IEC 61400-1 for
    hub heights above 60 m); well above the peak S falls as f^(-5/3) (Kolmogorov)."""
    total = quad(lambda f: kaimal_spectrum(f, 14.0, 2.0), 0, np.inf, limit=400)[0]
    assert total == pytest.approx(4.0, rel=1e-6)
    f = np.linspace(1e-4, 0.1, 200_001)
    peak = f[np.argmax(f * kaimal_spectrum(f, 14.0, 2.0))]
    assert 14.0 / (4 * peak) == pytest.approx(340.2, rel=1e-3)
    f1, f2 = 5.0, 10.0
    slope = math.log(kaimal_spectrum(f2, 14.0, 2.0) / kaimal_spectrum(f1, 14.0, 2.0)) / math.log(f2 / f1)
    assert slope == pytest.approx(-5 / 3, rel=2e-3)


@pytest.mark.parametrize("seed", [0, 5, 9])
def test_turbulence_sigma_within_10_percent_of_iec(seed):
    wind = HubWind(mean=14.0, turbulence="B", seed=seed, duration=3600.0)
    v = wind.sample(0.1, 36000)
    assert v.mean() == pytest.approx(14.0, abs=1e-9)  # whole period: the mean is exact
    assert v.std() == pytest.approx(2.25, rel=0.10)
    scaled = HubWind(mean=14.0, turbulence="B", seed=seed, scale_to_sigma=True).sample(0.1, 36000)
    assert scaled.std() == pytest.approx(iec_turbulence_sigma(14.0, "B"), rel=1e-9)


def test_turbulence_psd_follows_kaimal():
    v = HubWind(turbulence="B").sample_many(range(4), 0.5, 7200)
    f, p = welch(v - 14.0, fs=2.0, nperseg=1024)
    band = (f > 0.02) & (f < 0.5)
    expected = kaimal_spectrum(f[band], 14.0, iec_turbulence_sigma(14.0, "B"))
    np.testing.assert_allclose(p.mean(axis=0)[band], expected, rtol=0.35)


def test_wind_steps_at_the_right_time():
    wind = HubWind(mean=14.0, steps=((100.0, 1.0), (300.0, -2.0)))
    assert wind.speed(99.99) == 14.0
    assert wind.speed(100.0) == 15.0
    assert wind.speed(299.9) == 15.0
    assert wind.speed(300.0) == 13.0
    v = wind.sample(0.01, 40000)
    assert v[9999] == 14.0 and v[10000] == 15.0 and v[30000] == 13.0
    ramped = HubWind(mean=14.0, steps=((100.0, 1.0),), ramp_time=10.0)
    assert ramped.speed(105.0) == pytest.approx(14.5) and ramped.speed(110.0) == 15.0


def test_wind_sample_equals_speed_and_is_seeded():
    wind = HubWind(turbulence="B", steps=((50.0, 0.5),), seed=3)
    v = wind.sample(0.01, 20000)
    k = np.arange(0, 20000, 97)
    np.testing.assert_allclose(v[k], wind.speed(k * 0.01), rtol=0, atol=1e-9)
    assert abs(wind.speed(float(k[10] * 0.01)) - v[k[10]]) < 1e-9
    again = HubWind(turbulence="B", steps=((50.0, 0.5),), seed=3).sample(0.01, 20000)
    np.testing.assert_array_equal(v, again)
    other = HubWind(turbulence="B", steps=((50.0, 0.5),), seed=4).sample(0.01, 20000)
    assert np.abs(v - other).max() > 0.5
    # Own random stream: waves and wind built with the same seed are not correlated.
    assert abs(np.corrcoef(v, IrregularWaves(5, 10, seed=3).sample(0.01, 20000)[0])[0, 1]) < 0.2


# -- chirp excitation ---------------------------------------------------------------------------
def upcrossings(t, x):
    i = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    return t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])


def test_linear_chirp_phase_amplitude_and_band():
    c = ChirpSegments(0.0, amplitudes=(1.0,), f_start=0.01, f_end=0.25, segment_duration=1200.0,
                      ramp_time=20.0)
    t = np.arange(0, 1200.0, 0.01)
    x = c.value(t)
    assert np.abs(x).max() <= 1.0 and np.abs(x).max() > 0.999
    # Up-crossings where the phase f0 t + (f1 - f0) t^2 / (2 T) is a whole number of cycles.
    up = upcrossings(t, x)[1:]
    phase = 0.01 * up + 0.24 * up**2 / 2400.0
    np.testing.assert_allclose(phase, np.round(phase), atol=2e-3)
    freq = 1.0 / np.diff(up)
    assert freq.min() >= 0.01 and freq.max() <= 0.25


def test_log_chirp_and_segments_of_different_amplitude():
    c = ChirpSegments(5.0, amplitudes=(1.0, 0.5, 0.25), f_start=0.02, f_end=0.2, segment_duration=300.0,
                      sweep="log", start_time=10.0, ramp_time=5.0)
    t = np.arange(0, 940.0, 0.01)
    x = c.value(t) - 5.0
    assert np.all(x[t < 10.0] == 0.0) and np.all(x[t > 910.0] == 0.0)
    for k, amplitude in enumerate((1.0, 0.5, 0.25)):
        seg = (t >= 10 + 300 * k) & (t < 10 + 300 * (k + 1))
        assert amplitude * 0.99 < np.abs(x[seg]).max() <= amplitude
        up = upcrossings(t[seg], x[seg])
        mid = 0.5 * (up[1:] + up[:-1]) - 10 - 300 * k
        np.testing.assert_allclose(1 / np.diff(up), 0.02 * 10 ** (mid / 300.0), rtol=0.02)
    assert np.abs(np.diff(x)).max() < 2 * math.pi * 0.2 * 1.0 * 0.01 * 1.01  # no jumps anywhere


def test_chirp_smooth_start_and_seeded_variation():
    c = blade_pitch_chirp()
    assert c.value(60.0) == 8.0 and abs(c.value(61.0) - 8.0) < 0.06
    a = blade_pitch_chirp(amplitudes=(1.0, 1.0, 1.0), segment_duration=400.0, seed=1)
    b = blade_pitch_chirp(amplitudes=(1.0, 1.0, 1.0), segment_duration=400.0, seed=1)
    assert a.amplitudes == b.amplitudes and a.bands == b.bands
    assert all(0.25 <= amp <= 1.0 for amp in a.amplitudes)
    t = np.arange(0, 1300, 0.05)
    np.testing.assert_array_equal(a.sample(0.05, t.size), b.value(t))
    assert np.abs(a.sample(0.05, t.size) - 8.0).max() <= 1.0


def test_scenario_chirp_amplitude_scales_the_blade_pitch_only():
    """The segments' amplitudes are U(0.25, 1) x chirp_pitch_amplitude: 3 deg gives three times
    the 1 deg deviations (same seed), the torque's unchanged; a 2400 s run is eight 300 s
    segments, so its last seconds are still excited."""
    params = load_params(None)

    def commands(amplitude, duration=1200.0):
        config = ScenarioConfig(excitation="chirp", wave="none", seed=3, duration=duration,
                                chirp_pitch_amplitude=amplitude)
        inputs = Scenario(config, params).inputs(int(duration / 0.05), 0.05)
        return inputs.blade_pitch - params.operating_point["blade_pitch"], inputs.generator_torque

    (beta1, tau1), (beta3, tau3) = commands(1.0), commands(3.0)
    np.testing.assert_allclose(beta3, 3.0 * beta1, atol=1e-12)
    np.testing.assert_array_equal(tau3, tau1)
    assert 0.75 < np.abs(beta3).max() <= 3.0
    beta_long, _ = commands(1.0, 2400.0)
    assert np.abs(beta_long[-400:]).max() > 0.05          # the eighth segment, 2105-2405 s
    with pytest.raises(InputError, match="chirp_pitch_amplitude"):
        ScenarioConfig(excitation="chirp", chirp_pitch_amplitude=6.0).validate()


@pytest.mark.skipif(not REFERENCE.exists(), reason="OpenFAST reference run not available")
def test_chirp_factories_reproduce_the_openfast_reference():
    data = np.loadtxt(REFERENCE, skiprows=9, usecols=(0, 9, 10))
    t = data[:, 0]
    # within 1e-4 of each chirp's amplitude (1 deg, 2 kN*m; measured 7e-5 deg and 1.5e-4 kN*m)
    assert np.abs(blade_pitch_chirp().value(t) - data[:, 1]).max() < 1e-4 * 1.0
    assert np.abs(generator_torque_chirp().value(t) - data[:, 2]).max() < 1e-4 * 2.0


# -- files ------------------------------------------------------------------------------------
def write(path, text):
    path.write_text(text)
    return path


def test_csv_round_trip(tmp_path):
    t = np.arange(0, 10.0, 0.5)
    v = np.sin(t)
    body = "# replay of a recorded wind\ntime [s],wind_speed [m/s],other\n"
    body += "".join(f"{a!r},{b!r},0\n" for a, b in zip(t.tolist(), v.tolist(), strict=True))
    s = CsvSeries(write(tmp_path / "wind.csv", body), "wind_speed")
    np.testing.assert_array_equal(s.value(t), v)
    assert s.value(0.25) == pytest.approx(0.5 * (v[0] + v[1]), rel=1e-12)
    np.testing.assert_array_equal(s.sample(0.5, t.size), v)
    assert s.value(100.0) == v[-1]  # held after the end
    a = from_arrays(t, v, name="wind")
    np.testing.assert_array_equal(a.value(t), s.value(t))
    with pytest.raises(SeriesError, match="outside"):
        from_arrays(t, v, outside="error").value(10.0)


@pytest.mark.parametrize(
    "text, match",
    [("time,wave\n0,1\n1,2\n", r"bad\.csv.*no column 'wind'"),
     ("time,wind\n0,1\n2,2\n1,3\n", r"bad\.csv: column 'time', line 4: 1 follows 2.*strictly increasing"),
     ("time,wind\n0,1\n1,2\n1,3\n", r"bad\.csv.*strictly increasing"),
     ("time,wind\n0,1\n1,nan\n", r"bad\.csv: column 'wind', line 3: nan is not finite"),
     ("time,wind\n0,1\n1,inf\n", r"bad\.csv.*not finite"),
     ("time,wind\n0,1\n1,fast\n", r"bad\.csv: column 'wind', line 3: 'fast' is not a number"),
     ("time,wind\n0,1\n1\n", r"bad\.csv: line 3: 1 values for the 2 columns"),
     ("", r"bad\.csv.*empty"),
     ("time,wind\n", r"bad\.csv.*no data")],
)
def test_csv_bad_files(tmp_path, text, match):
    with pytest.raises(SeriesError, match=match):
        CsvSeries(write(tmp_path / "bad.csv", text), "wind")


def test_csv_missing_file_and_bad_arrays(tmp_path):
    with pytest.raises(SeriesError, match="nope.csv: cannot read"):
        CsvSeries(tmp_path / "nope.csv", "wind")
    with pytest.raises(SeriesError, match="column 'values', data row 2: nan is not finite"):
        from_arrays([0, 1, 2], [0, np.nan, 1])
    with pytest.raises(SeriesError, match="strictly increasing"):
        from_arrays([0, 1, 1], [0, 1, 2])


# -- argument validation ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    "build, match",
    [(lambda: IrregularWaves(-1.0, 10.0), r"hs: -1, need a finite number >= 0"),
     (lambda: IrregularWaves(5.0, 0.0), r"tp: 0, need a finite number > 0"),
     (lambda: IrregularWaves(5.0, 10.0, gamma=9.0), r"gamma: 9, need a finite number in \[1, 7\]"),
     (lambda: IrregularWaves(5.0, 10.0, gamma="peaky"), r"gamma must be"),
     (lambda: IrregularWaves(5.0, 10.0, seed=-3), r"seed: -3, need an integer >= 0"),
     (lambda: IrregularWaves(5.0, 10.0, seed=1.5), r"seed: 1.5, need an integer >= 0"),
     (lambda: IrregularWaves(5.0, 10.0, duration=0.1), r"duration: 0.1, need a finite number in \[1, "),
     (lambda: IrregularWaves(5.0, 10.0, omega_max=float("nan")), r"omega_max: nan, need a finite number"),
     (lambda: IrregularWaves(5.0, 10.0).sample(0.0, 10), r"dt: 0, need a finite number > 0"),
     (lambda: IrregularWaves(5.0, 10.0).sample(0.1, -1), r"n: -1, need an integer >= 0"),
     (lambda: IrregularWaves(5.0, 10.0).sample_many([], 0.1, 10), r"seeds must hold"),
     (lambda: RegularWaves(1.0, -8.0), r"period: -8, need a finite number > 0"),
     (lambda: jonswap_spectrum([0.5, -1.0], 5, 10), r"omega\[1\]: -1, need a finite number >= 0 rad/s"),
     (lambda: jonswap_spectrum([[0.5, np.nan]], 5, 10), r"omega\[1\]: nan, need a finite number >= 0"),
     (lambda: kaimal_spectrum([np.inf], 10, 1), r"f\[0\]: inf, need a finite number >= 0 Hz"),
     (lambda: HubWind(mean=-1.0), r"mean: -1, need a finite number in \[0, 100\]"),
     (lambda: HubWind(turbulence="D"), r"turbulence must be None, \"A\", \"B\", \"C\""),
     (lambda: HubWind(turbulence=1.5), r"turbulence: 1.5, need a finite number in \(0, 1\)"),
     (lambda: HubWind(steps=((10.0,),)), r"steps\[0\] must be a \(time s, delta m/s\) pair"),
     (lambda: HubWind(steps=((-1.0, 1.0),)), r"steps\[0\] time: -1, need a finite number >= 0"),
     (lambda: HubWind(ramp_time=-1.0), r"ramp_time: -1, need a finite number >= 0"),
     (lambda: ChirpSegments(8.0, amplitudes=()), r"amplitudes must hold"),
     (lambda: ChirpSegments(8.0, amplitudes=(1.0, -1.0)), r"amplitudes\[1\]: -1, need a finite number >= 0"),
     (lambda: ChirpSegments(8.0, f_start=0.0), r"f_start: 0, need a finite number in \(0, "),
     (lambda: ChirpSegments(8.0, f_start=0.1, f_end=0.1), r"f_end must differ"),
     (lambda: ChirpSegments(8.0, sweep="quadratic"), r"sweep must be one of"),
     (lambda: ChirpSegments(8.0, segment_duration=30.0, ramp_time=20.0),
      r"ramp_time: 20, need a finite number in \[0, 15\]"),
     (lambda: CsvSeries.from_arrays([0, 1], [1, 2], outside="wrap"), r"outside must be one of")],
)
def test_bad_arguments_name_the_argument_and_range(build, match):
    with pytest.raises(ValueError, match=match):
        build()

