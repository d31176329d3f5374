"""Section 6 of the paper (Figs. 9-14, Table 3) on the default parameters.

Two kinds of expectation, kept apart:
- PAPER: the numbers section 6.2 prints, each held with the paper's own tolerance, the
  rounding of the digits it prints (0.27 means 0.265 to 0.275). One of them does not hold at
  that precision and is marked so (an xfail that must keep failing), with how far it is off.
- REGRESSION: this code's own outputs, to the digits the "here" column of
  docs/guides/control-analysis.md prints; they
  catch a change, they are not the paper's.
Every figure command writes a PNG whose axes carry units.
"""

import json

import numpy as np
import pytest

from fowt_control.analysis import (
    compare_runs,
    frequency_analysis,
    load_run,
    pitch_loop_analysis,
    root_locus,
    table3,
)
from fowt_control.commands.analyze import main as analyze
from fowt_control.laws import PitchPD
from fowt_sim.core.params import default_params_path, load_params
from fowt_sim.core.scenario import Scenario, ScenarioConfig
from fowt_sim.core.simulate import simulate

SSN6_PEAK = 2 * np.pi / 10.0   # rad/s, JONSWAP peak of Tp = 10 s


def as_printed(value: float, printed: str) -> bool:
    """`value` is the printed number to its last digit: within half a unit of that digit."""
    decimals = len(printed.partition(".")[2])
    return abs(value - float(printed)) <= 0.5 * 10.0 ** -decimals + 1e-12


def test_as_printed_is_the_rounding_of_the_last_digit():
    assert as_printed(0.2693, "0.27") and as_printed(0.445, "0.45") and as_printed(0.4284, "0.4")
    assert not as_printed(0.2751, "0.27") and not as_printed(0.437, "0.43")


@pytest.fixture(scope="module")
def params():
    return load_params()


@pytest.fixture(scope="module")
def freq(params):
    return frequency_analysis(params)


@pytest.fixture(scope="module")
def pitch(params):
    return pitch_loop_analysis(params).to_dict()


def axis_labels(fig):
    return [lab for ax in fig.axes for lab in (ax.get_xlabel(), ax.get_ylabel()) if lab]


def assert_units(fig):
    labels = axis_labels(fig)
    assert labels, "figure has no axis labels"
    for lab in labels:
        assert "[" in lab and lab.rstrip().endswith("]"), f"axis label without unit: {lab!r}"


# -- the paper's numbers, at the paper's precision --------------------------------------------
def test_pd_closed_loop_is_the_papers(pitch):
    # "the achievable closed-loop system has a damping ratio of 0.27 and a natural frequency
    # of 0.45 rad/s"
    assert as_printed(pitch["closed_loop"]["damping_ratio"], "0.27")
    assert as_printed(pitch["closed_loop"]["natural_frequency_rad_s"], "0.45")
    # "moving it farther from the peak wave excitation frequency"
    assert pitch["gain_peak_closed"]["frequency_rad_s"] < pitch["gain_peak_open"]["frequency_rad_s"] \
        < SSN6_PEAK


def test_p_loop_at_the_table3_gain_damps_about_0_4(params):
    # "constrained by the maximum gain from Table 3, provide a damping ratio of approximately 0.4"
    p = root_locus(params, "pitch", "blade-pitch", "p")
    assert p.max_gain == pytest.approx(8 / 5)
    assert as_printed(p.closed_mode["damping_ratio"], "0.4")


@pytest.mark.xfail(strict=True, reason="the paper's 0.43 (its own time-domain run, Fig. 13) is "
                   "not this model's at two digits: 0.437 in the frequency domain, 0.435-0.444 "
                   "over seeds and winds in the time domain (test_std_ratio_near_the_papers)")
def test_std_ratio_is_the_papers_at_its_precision(pitch):
    # "the standard deviation is used as a performance index, yielding a reduction factor of 0.43"
    assert as_printed(pitch["std_ratio"], "0.43")


def test_std_ratio_near_the_papers(pitch):
    """The deviation the xfail above records, bounded: within 0.01 of 0.43 (0.007 here)."""
    assert abs(pitch["std_ratio"] - 0.43) < 0.01


def test_blade_pitch_rarely_saturates_against_waves(pitch):
    # "The corresponding control signal remains within the specified +/-8 deg limit,
    # saturating only rarely": the Gaussian estimate of |beta - beta_nom| > 8 deg.
    assert pitch["blade_pitch_saturation_fraction_gaussian"] < 0.01


# -- this code's own numbers (the docs' "here" column): regressions, not the paper's ---------
REGRESSION = {
    "open-loop pitch damping": 0.101, "open-loop pitch natural frequency": 0.517,
    "PD closed-loop damping": 0.269, "PD closed-loop natural frequency": 0.445,
    "P loop damping at the Table 3 gain": 0.428,
    "SSN 6 pitch std ratio (frequency domain)": 0.437, "propagated energy ratio": 0.475,
    "roll resonance / SSN 6 peak": 0.84, "pitch resonance / SSN 6 peak": 0.82,
    "yaw resonance / SSN 6 peak": 0.27, "pitch-to-yaw gyroscopic peak 1": 0.171,
    "pitch-to-yaw gyroscopic peak 2": 0.510, "roll loop pole shift, blade pitch": 0.017,
    "roll loop pole shift, generator torque": 0.013,
}


def test_regression_values_of_this_code(params, freq, pitch):
    """This code's outputs to the digits they are quoted with (half a unit of the last digit)."""
    d = freq.to_dict()
    peak = d["spectral_peak_rad_s"]
    got = {
        "open-loop pitch damping": pitch["open_loop"]["damping_ratio"],
        "open-loop pitch natural frequency": pitch["open_loop"]["natural_frequency_rad_s"],
        "PD closed-loop damping": pitch["closed_loop"]["damping_ratio"],
        "PD closed-loop natural frequency": pitch["closed_loop"]["natural_frequency_rad_s"],
        "P loop damping at the Table 3 gain":
            root_locus(params, "pitch", "blade-pitch", "p").closed_mode["damping_ratio"],
        "SSN 6 pitch std ratio (frequency domain)": pitch["std_ratio"],
        "propagated energy ratio": pitch["energy_ratio"],
        **{f"{dof} resonance / SSN 6 peak": d["resonances"][dof]["resonance_rad_s"] / peak
           for dof in ("roll", "pitch", "yaw")},
        **dict(zip(("pitch-to-yaw gyroscopic peak 1", "pitch-to-yaw gyroscopic peak 2"),
                   sorted(d["gyroscopic_pitch_to_yaw"]["peaks_rad_s"])[:2], strict=True)),
        "roll loop pole shift, blade pitch":
            root_locus(params, "roll", "blade-pitch", "p").pole_shift_relative,
        "roll loop pole shift, generator torque":
            root_locus(params, "roll", "generator-torque", "p").pole_shift_relative,
    }
    off = {k: (got[k], v) for k, v in REGRESSION.items() if not as_printed(got[k], f"{v:g}")}
    assert off == {}, off


def test_resonances_against_ssn6_peak(freq):
    # Fig. 9: roll and pitch resonate at the wave peak, yaw far below.
    d = freq.to_dict()
    assert d["spectral_peak_rad_s"] == pytest.approx(SSN6_PEAK, rel=0.01)
    for dof in ("roll", "pitch"):
        assert abs(d["resonances"][dof]["resonance_rad_s"] / SSN6_PEAK - 1) < 0.25
    assert d["resonances"]["yaw"]["resonance_rad_s"] < SSN6_PEAK / 3
    # Every DoF has a natural frequency and a damping ratio; pitch's by hand from Eq. (34):
    # wn = sqrt(K_phi), zeta = D_phi / (2 wn) with the paper's -0.2678 and -0.1048.
    assert set(d["modes"]) == {"surge", "sway", "heave", "roll", "pitch", "yaw", "rotor"}
    assert d["modes"]["pitch"]["natural_frequency_rad_s"] == pytest.approx(np.sqrt(0.2678), rel=1e-6)
    assert d["modes"]["pitch"]["damping_ratio"] == pytest.approx(0.1048 / (2 * np.sqrt(0.2678)), rel=1e-6)


def test_gyroscopic_peaks_at_yaw_and_pitch(freq):
    # "exhibits two minor peaks at the natural frequencies of yaw and pitch"
    peaks = freq.to_dict()["gyroscopic_pitch_to_yaw"]["peaks_rad_s"]
    w_yaw = freq.modes["yaw"]["natural_frequency_rad_s"]
    w_pitch = freq.modes["pitch"]["natural_frequency_rad_s"]
    assert any(abs(p / w_yaw - 1) < 0.05 for p in peaks)
    assert any(abs(p / w_pitch - 1) < 0.05 for p in peaks)
    # A secondary influence: below the direct wave -> pitch gain over the wave band.
    band = (freq.omega > 0.4) & (freq.omega < 1.5)
    assert np.all(freq.gyro_gain[band] < freq.gains["pitch"][band])


@pytest.mark.parametrize("actuator,gain", [("blade-pitch", 8 / 10), ("generator-torque", 15 / 10)])
def test_roll_loop_barely_moves(params, actuator, gain):
    # Table 3 gains; Fig. 10: closed-loop poles "virtually overlapping" the open-loop ones
    # (this code's shifts are REGRESSION's; overlapping: the pole moves by under 5% of itself).
    r = root_locus(params, "roll", actuator, "p")
    assert r.max_gain == pytest.approx(gain)
    assert r.pole_shift_relative < 0.05
    # The python-control locus at that gain agrees with the exactly closed full model.
    assert r.to_dict()["locus_vs_state_space_max_error"] < 1e-8


def test_pitch_loops_table3(params):
    p = root_locus(params, "pitch", "blade-pitch", "p")
    pd = root_locus(params, "pitch", "blade-pitch", "pd")
    assert p.max_gain == pytest.approx(8 / 5) and pd.max_gain == pytest.approx(8 / 5)
    # The root locus closes the loop of Eq. (36): kp = kd = 8/5 * 0.7, and finds the pole
    # the pitch-loop analysis finds.
    assert pd.to_dict()["kp"] == pytest.approx(1.12) and pd.to_dict()["kd"] == pytest.approx(1.12)
    closed = pitch_loop_analysis(params).to_dict()["closed_loop"]
    assert pd.closed_mode["damping_ratio"] == pytest.approx(closed["damping_ratio"], rel=1e-9)
    assert pd.closed_mode["natural_frequency_rad_s"] == pytest.approx(closed["natural_frequency_rad_s"],
                                                                      rel=1e-9)
    # Positive feedback (the other sign) would be the destabilizing one for pitch.
    assert pd.pole_shift_relative > 0.1 and pd.closed_mode["pole"][0] < pd.open_mode["pole"][0]


@pytest.fixture(scope="module")
def narrow_file(tmp_path_factory):
    """The default file with blade pitch +/-4 deg and generator torque +/-6 kN*m."""
    text = default_params_path().read_text()
    for old, new in (("blade_pitch_range: 8.0", "blade_pitch_range: 4.0"),
                     ("generator_torque_range: 15.0", "generator_torque_range: 6.0")):
        assert text.count(old) == 1
        text = text.replace(old, new)
    path = tmp_path_factory.mktemp("narrow") / "narrow.yaml"
    path.write_text(text)
    return path


def test_table3_from_the_actuator_block(narrow_file):
    params = load_params(narrow_file)
    # By hand: margin / desired range = 4/10, 6/10, 4/5 with the paper's ranges (10, 10, 5 deg) ...
    gains = {r["loop"]: r["max_gain"] for r in table3(params)}
    assert gains == pytest.approx({"roll to blade pitch": 0.4, "roll to generator torque": 0.6,
                                   "pitch to blade pitch": 0.8})
    # ... and 4/2, 6/2, 4/8 with desired ranges of 2 deg roll and 8 deg pitch.
    gains = {r["loop"]: r["max_gain"] for r in table3(params, roll_range=2.0, pitch_range=8.0)}
    assert gains == pytest.approx({"roll to blade pitch": 2.0, "roll to generator torque": 3.0,
                                   "pitch to blade pitch": 0.5})
    # The root locus closes the loop at that gain: PD kp = kd = 0.7 * 0.8.
    pd = root_locus(params, "pitch", "blade-pitch", "pd").to_dict()
    assert pd["max_gain"] == pytest.approx(0.8) and pd["kp"] == pytest.approx(0.56)
    assert pd["actuator_margin"] == 4.0


def test_table3_commands_read_the_file(narrow_file, capsys):
    assert analyze(["root-locus", "--params", str(narrow_file)]) == 0
    assert "max gain 0.8 deg/deg = 4 / 5" in capsys.readouterr().out
    assert analyze(["root-locus", "--params", str(narrow_file), "--dof", "roll", "--actuator",
                    "generator-torque", "--law", "p", "--roll-range", "3"]) == 0
    assert "max gain 2 kN*m/deg = 6 / 3" in capsys.readouterr().out
    rows = run_cli(["table3", "--params", str(narrow_file), "--pitch-range", "2", "--json"],
                   capsys)["table3"]
    assert [r["max_gain"] for r in rows] == pytest.approx([0.4, 0.6, 2.0])
    assert [r["actuator_margin"] for r in rows] == [4.0, 6.0, 4.0]


@pytest.fixture(scope="module")
def runs(params, tmp_path_factory):
    """Open and PD runs on one SSN 6 + 14 m/s disturbance, written as `fowt simulate --out` does."""
    d = tmp_path_factory.mktemp("runs")
    dt, n = 0.05, 24000
    inputs = Scenario(ScenarioConfig(seed=3, duration=1200.0), params).inputs(n, dt)
    op, act = params.operating_point, params.actuators
    pd = PitchPD(beta_nom=op["blade_pitch"], beta_range=act["blade_pitch_range"],
                 beta_rate=act["blade_pitch_rate"], tau_nom=op["generator_torque"])
    simulate(params, inputs).save(d / "open.csv")
    simulate(params, inputs, controller=pd).save(d / "closed.npz")
    return d / "open.csv", d / "closed.npz"


def test_compare_time_domain(params, runs, pitch):
    """Fig. 13 from two written runs: the time-domain std ratio of 1100 s of waves (and a
    steady wind, which moves only the mean) is the frequency domain's within 0.01 (an
    independent computation: a spectral integral against a simulated record)."""
    c = compare_runs(load_run(runs[0]), load_run(runs[1]), (0.0, 16.0), t_from=100.0)
    d = c.to_dict()
    assert abs(d["std_ratio"] - pitch["std_ratio"]) < 0.01
    assert d["blade_pitch_saturated_fraction"] < 0.01        # "saturating only rarely"
    assert np.all((c.beta_closed >= -1e-9) & (c.beta_closed <= 16 + 1e-9))


def run_cli(argv, capsys):
    assert analyze(argv) == 0
    return json.loads(capsys.readouterr().out)


def saved_figures(monkeypatch) -> list:
    """The figures the command saves, caught at savefig: their data, not their file size."""
    import matplotlib.figure

    saved, original = [], matplotlib.figure.Figure.savefig

    def keep(fig, *args, **kwargs):
        saved.append(fig)
        return original(fig, *args, **kwargs)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", keep)
    return saved


def plotted_lines(fig):
    return [ln for ax in fig.axes for ln in ax.get_lines() if len(ln.get_xdata()) > 1]


def has_point(fig, x, y, tol) -> bool:
    return any(np.any(np.hypot(np.asarray(ln.get_xdata(), float) - x, np.asarray(ln.get_ydata(), float) - y)
                      < tol) for ax in fig.axes for ln in ax.get_lines())


@pytest.mark.parametrize("argv,png", [
    (["frequency"], "frequency.png"),
    (["root-locus", "--dof", "roll", "--actuator", "generator-torque", "--law", "p"],
     "root_locus_roll_generator-torque_p.png"),
    (["root-locus", "--dof", "pitch", "--law", "pd"], "root_locus_pitch_blade-pitch_pd.png"),
    (["pitch-loop"], "pitch_loop.png"),
])
def test_figure_commands(argv, png, tmp_path, capsys, monkeypatch):
    """Each command's figure shows its own numbers: the pitch resonance's peak gain, the
    closed-loop pole, the energy ratio as the ratio of the two plotted densities' integrals."""
    figures = saved_figures(monkeypatch)
    data = run_cli(argv + ["--json", "--plots", str(tmp_path)], capsys)
    path = tmp_path / png
    assert data["figures"] == [str(path)] and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    (fig,) = figures
    if argv[0] == "frequency":
        peak = data["resonances"]["pitch"]
        best = [ln for ln in plotted_lines(fig)
                if np.max(ln.get_ydata()) == pytest.approx(peak["peak_gain_deg_per_m"], rel=1e-6)]
        assert best, "no line peaks at the pitch resonance's gain"
        x, y = (np.asarray(v, float) for v in (best[0].get_xdata(), best[0].get_ydata()))
        assert x[np.argmax(y)] == pytest.approx(peak["resonance_rad_s"], rel=1e-6)
    elif argv[0] == "root-locus":
        assert has_point(fig, *data["closed_loop"]["pole"], tol=1e-6)
    else:
        bottom = fig.axes[1].get_lines()
        integral = [np.trapezoid(ln.get_ydata(), ln.get_xdata()) for ln in bottom[:2]]
        assert integral[1] / integral[0] == pytest.approx(data["energy_ratio"], rel=1e-3)


def test_compare_command(runs, tmp_path, capsys):
    data = run_cli(["compare", str(runs[0]), str(runs[1]), "--t-from", "100", "--json", "--plots",
                    str(tmp_path)], capsys)
    assert data["blade_pitch_limits_deg"] == [0.0, 16.0]
    assert (tmp_path / "compare.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_figures_carry_units(params, freq, runs):
    c = compare_runs(load_run(runs[0]), load_run(runs[1]), (0.0, 16.0))
    for res in (freq, root_locus(params, "pitch", "blade-pitch", "pd"), pitch_loop_analysis(params), c):
        assert_units(res.plot())


def test_bad_arguments_fail_in_one_line(capsys):
    assert analyze(["root-locus", "--dof", "surge"]) == 2
    assert analyze(["sweep", "--coef", "NOPE=0:1:3"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(e.startswith("fowt analyze: error:") for e in err)
