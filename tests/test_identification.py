"""Round trip: simulate the default model with the Fig. 4 excitation, identify, compare.

The reference values are the coefficients of the default file (the paper's Eqs. (33)-(35)
for roll, pitch, yaw; the derived NREL values for surge, sway, heave, rotor), i.e. the
physics that generated the data, not anything the identification computes.
"""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest
from support import Terminal

from fowt_control.commands.identify import identify_main
from fowt_control.identification import DataError, identify
from fowt_sim.core.params import load_params
from fowt_sim.core.scenario import Scenario, ScenarioConfig
from fowt_sim.core.simulate import CSV_COLUMNS, simulate

DT, N = 0.01, 120_000          # 1200 s at 100 Hz
# Dominant coefficients of every equation and the tolerance each is recovered within from
# these noise-free data. What is left is the method's own bias, deterministic: the rotor's
# fast generator-current pole (2 rad/s) at the 0.1 s identification step carries the
# largest ZOH-averaging error (measured 1.1-1.4% on all six), so 2%; every other DoF's
# worst is 0.8% (sway's stiffness, excited least), so 1%.
ROTOR_TOLERANCE, TOLERANCE = 0.02, 0.01
DOMINANT = {
    "surge": ("D_x", "K_x", "Fh_dx", "Fa_vx"),
    "sway": ("D_y", "K_y", "Fh_dy"),
    "heave": ("D_z", "K_z", "Fh_dz", "Fh_kz"),
    "roll": ("D_theta", "K_theta", "Th_dtheta"),
    "pitch": ("D_phi", "K_phi", "Fd_phi", "Fk_phi", "Ta_phi_v", "Ta_dphi", "Ta_kphi"),
    "yaw": ("D_psi", "K_psi", "Fd_psi", "Fk_psi", "G_psi_phidot", "C_psi_wdot"),
    "rotor": ("L_w", "D_w", "Ta_v", "Ta_w_phidot", "T_kbeta", "T_e"),
}
# With white measurement noise at 2% of each output's std (identified at 0.5 s): the
# coefficients below measured within 0.9% over three noise seeds, held within 2%.
NOISY_TOLERANCE = 0.02


@pytest.fixture(scope="module")
def default():
    return load_params()


@pytest.fixture(scope="module")
def run(default):
    cfg = ScenarioConfig(excitation="chirp", wind_steps=((300.0, 1.0), (700.0, -1.5), (1000.0, 0.5)),
                         seed=1)
    return simulate(default, Scenario(cfg, default).inputs(N, DT), apply_limits=False)


@pytest.fixture(scope="module")
def identified(run, default):
    return identify(run, (0, 600), (600, 1200), method="arx", prior=default)


def test_round_trip_coefficients(identified, default):
    for dof, names in DOMINANT.items():
        got = identified.equations["arx"][dof].model.coefficients
        tol = ROTOR_TOLERANCE if dof == "rotor" else TOLERANCE
        for name in names:
            true = default.coefficients[dof][name]
            assert got[name] == pytest.approx(true, rel=tol), f"{dof}.{name}: {got[name]} vs {true}"


def test_round_trip_fits_and_resimulation(identified, tmp_path):
    for dof, eq in identified.equations["arx"].items():
        assert eq.method == "arx"
        assert eq.fit_validate >= 90.0, (dof, eq.fit_validate)
    # The written file, loaded as the plant loads it, reproduces the validation window.
    path = tmp_path / "identified.yaml"
    identified.save(path)
    params = load_params(path)
    from fowt_control.validation import validate

    coupled = validate(params, identified.series, 600.0, 1200.0)
    for dof, eq in identified.equations["arx"].items():
        key = "rotor_speed" if dof == "rotor" else dof
        assert coupled.fits[key].fit >= 90.0, (dof, coupled.fits[key].fit)
        # same fit within a couple of points as each equation alone (or better: the coupled
        # model's own couplings are noise-free where the measured ones are differentiated)
        assert coupled.fits[key].fit >= eq.fit_validate - 2.0, (dof, coupled.fits[key].fit)
    assert params.validation["train_s"] == [0.0, 600.0]


def test_measurement_noise_degrades_gracefully(run, default):
    """White noise of 2% of each output's std on every measured DoF. Equation-error ARX is
    biased by noise on the output (the 2nd difference of y at a 0.1 s step is ~1% of y), so
    noisy data are identified at --dt-id 0.5 s: against the noisy record the validation fit
    drops by at most 5 points from its noise-free value (measured: 1-4), the coefficients stay
    within NOISY_TOLERANCE."""
    rng = np.random.default_rng(7)
    cols = run.columns()
    noisy = dict(cols)
    for name in CSV_COLUMNS[1:8]:
        noisy[name] = cols[name] + 0.02 * np.std(cols[name]) * rng.standard_normal(N)
    kwargs = dict(method="arx", prior=default, dofs=("heave", "roll", "pitch", "rotor"),
                  coupled=False, dt_id=0.5)
    clean = identify(cols, (0, 600), (600, 1200), **kwargs)
    res = identify(noisy, (0, 600), (600, 1200), **kwargs)
    for dof, eq in res.equations["arx"].items():
        drop = clean.equations["arx"][dof].fit_validate - eq.fit_validate
        assert drop <= 5.0, (dof, drop)
        assert eq.fit_validate >= 93.0, (dof, eq.fit_validate)
    for dof, name in (("pitch", "K_phi"), ("pitch", "Fd_phi"), ("roll", "K_theta"),
                      ("roll", "Th_dtheta"), ("heave", "K_z")):
        assert res.equations["arx"][dof].model.coefficients[name] == pytest.approx(
            default.coefficients[dof][name], rel=NOISY_TOLERANCE), name


def test_too_little_excitation(default):
    t = np.arange(20000) * DT
    flat = {"time": t, **{c: np.zeros_like(t) for c in CSV_COLUMNS[1:]}}
    flat.update(wind_speed=np.full_like(t, 14.0), blade_pitch=np.full_like(t, 8.0),
                generator_torque=np.full_like(t, 43.09), rotor_speed=np.full_like(t, 12.1))
    flat["pitch"] = 0.1 * np.sin(0.5 * t)        # moves, but nothing that drives it does
    with pytest.raises(DataError, match="too little excitation"):
        identify(flat, (0, 100), (100, 200), dofs=("pitch",), prior=default)


@pytest.mark.long
def test_cli_progress_per_equation_on_stderr_never_in_the_json(run, tmp_path, capsys, monkeypatch):
    csv = tmp_path / "run.csv"
    run.save(csv)
    args = [str(csv), "--train", "0:600", "--validate", "600:1200", "--out", str(tmp_path / "id.yaml"),
            "--dofs", "pitch,roll", "--json"]
    for quiet in ([], ["--quiet"]):
        shown = Terminal()
        monkeypatch.setattr(sys, "stderr", shown)
        assert identify_main(args + quiet) == 0
        assert json.loads(capsys.readouterr().out)["out"] == str(tmp_path / "id.yaml")
        # two equations, then the coupled validation: a bar of three steps, none when quiet
        bar = shown.getvalue()
        if quiet:
            assert bar == ""
        else:
            assert "fowt identify: 100%|" in bar and "3/3 steps" in bar and "pitch done" in bar, bar


def test_oe_reports_its_stages_and_evaluations_and_fits_the_same(run, default):
    """The OE progress only watches: the coefficients are identical with and without it."""
    calls = []
    kwargs = dict(method="oe", prior=default, dofs=("roll",), coupled=False, lag_max=0.5,
                  window_max=0.5)
    watched = identify(run, (0, 200), (200, 300), progress=lambda *a: calls.append(a), **kwargs)
    plain = identify(run, (0, 200), (200, 300), **kwargs)
    for m in ("arx", "oe"):
        assert watched.equations[m]["roll"].model.coefficients == \
            plain.equations[m]["roll"].model.coefficients
        assert watched.equations[m]["roll"].model.const == plain.equations[m]["roll"].model.const
    stages = [note for done, note in calls if done == 0]
    # the window grid 0, 0.5 s, the lag grid 0, 0.25, 0.5 s, the final fit, evaluations
    # counted up along the way
    for stage in ("roll OE window 0 s (1/2), 0 evaluations", "roll OE window 0.5 s (2/2)",
                  "roll OE lag 0 s (1/3)", "roll OE lag 0.5 s (3/3)", "roll OE final fit at lag"):
        assert any(note.startswith(stage) for note in stages), (stage, stages)
    counts = [int(note.split(", ")[-1].split()[0]) for note in stages]
    assert counts == sorted(counts) and counts[-1] >= 20, counts
    assert calls[-1] == (1, "roll done")


def test_oe_finds_the_wave_window_the_data_were_made_with(default):
    """Data from the default model with a 4 s heave window (the elevation's mean over the last
    4 s, as a hull long against short waves feels it): OE's grid picks that window, the
    point-wave equation (--no-lag) cannot follow the data as closely."""
    windowed = default.copy()
    windowed.wave_window["heave"] = 4.0
    cfg = ScenarioConfig(excitation="chirp", seed=2)
    data = simulate(windowed, Scenario(cfg, windowed).inputs(60_000, DT), apply_limits=False)
    kwargs = dict(method="oe", prior=default, dofs=("heave",), coupled=False, lag_max=1.0,
                  window_max=6.0)
    shaped = identify(data, (0, 300), (300, 600), **kwargs).equations["oe"]["heave"]
    point = identify(data, (0, 300), (300, 600), fit_lag=False, **kwargs).equations["oe"]["heave"]
    assert (shaped.model.wave_window, shaped.model.wave_lag) == (4.0, 0.0)
    assert shaped.fit_validate > 99.0 and point.fit_validate < shaped.fit_validate - 5.0
    assert shaped.model.coefficients["K_z"] == pytest.approx(default.coefficients["heave"]["K_z"],
                                                             rel=TOLERANCE)


def test_cli_oe_progress_on_stderr_never_in_the_json(run, tmp_path, capsys, monkeypatch):
    npz = tmp_path / "run.npz"            # faster to write and read than CSV
    run.save(npz)
    shown = Terminal()
    monkeypatch.setattr(sys, "stderr", shown)
    assert identify_main([str(npz), "--train", "0:200", "--validate", "200:300", "--dofs", "roll",
                          "--method", "oe", "--no-lag", "--out", str(tmp_path / "id.yaml"),
                          "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["out"] == str(tmp_path / "id.yaml")
    bar = shown.getvalue()
    assert "roll OE fit, 20 evaluations" in bar and "2/2 steps" in bar, bar


def test_cli_csv_round_trip_and_errors(run, tmp_path, capsys):
    csv = tmp_path / "run.csv"
    run.save(csv)
    out = tmp_path / "id.yaml"
    assert identify_main([str(csv), "--train", "0:600", "--validate", "600:1200", "--out", str(out),
                          "--dofs", "pitch,roll", "--json"]) == 0
    params = load_params(out)
    assert params.coefficients["pitch"]["K_phi"] == pytest.approx(-0.2678, rel=0.02)
    capsys.readouterr()
    assert identify_main([str(csv), "--train", "0:600", "--validate", "600:1500",
                          "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "outside the data" in err[0] and "Traceback" not in err[0]
    assert identify_main([str(tmp_path / "missing.out"), "--out", str(out)]) == 2
