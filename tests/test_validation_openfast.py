"""Fidelity against the real OpenFAST reference run (issue 6): identify and validate.

Train 200-700 s, validate 700-1200 s. The numbers compared against are the paper's Eqs.
(33)-(34) and the thresholds of the issue; skipped when the reference run is absent.
"""

from __future__ import annotations

import json

import pytest
from support import HAVE_REFERENCE, REFERENCE_DIR, needs_reference

from fowt_control.commands.validate import validate_main
from fowt_control.identification import identify
from fowt_control.validation import validate
from fowt_sim.core.params import load_params

REF_DIR = REFERENCE_DIR if HAVE_REFERENCE else None
pytestmark = needs_reference
PAPER_PITCH = {"D_phi": -0.1048, "K_phi": -0.2678, "Fd_phi": 0.4314}     # Eq. (34)
PAPER_ROLL = {"K_theta": -0.2819, "Th_dtheta": -0.5280}                 # Eq. (33)


@pytest.fixture(scope="module")
def ref():
    return REF_DIR / "ITIBarge_chirp.out"


@pytest.fixture(scope="module")
def res(ref):
    return identify(ref, (200, 700), (700, 1200), method="oe",
                    dofs=("heave", "roll", "pitch", "rotor"))


@pytest.fixture(scope="module")
def point(ref):
    """The paper's point wave (no window), the lag alone: Eq. (34)'s structure exactly."""
    return identify(ref, (200, 700), (700, 1200), method="oe", window_max=0.0,
                    dofs=("heave", "roll", "pitch"), coupled=False)


def test_oe_validation_fits(res, point):
    # The table of docs/guides/identification.md, to the one decimal it prints (the run and the
    # windows are fixed).
    oe = res.equations["oe"]
    fits = [oe[dof].fit_validate for dof in ("pitch", "roll", "heave", "rotor")]
    assert fits == pytest.approx([87.3, 87.6, 87.1, 47.2], abs=0.05)
    shapes = [(oe[dof].model.wave_window, oe[dof].model.wave_lag) for dof in ("pitch", "roll", "heave")]
    assert shapes == [(2.5, 0.0), (4.0, 0.0), (5.0, 0.0)]
    # The coupled model, re-simulated with the written parameters, holds the same fits (the
    # docs' "OE file, coupled" column: these equations are the shipped file's).
    coupled = res.coupled["final"].fits
    assert [coupled[dof].fit for dof in ("pitch", "roll", "heave")] == pytest.approx([87.4, 87.6, 87.1],
                                                                                     abs=0.05)
    # The point wave with the lag alone: the docs' "OE + wave lag" column.
    oe = point.equations["oe"]
    assert [oe[dof].fit_validate for dof in ("pitch", "roll", "heave")] == pytest.approx(
        [85.2, 85.5, 84.7], abs=0.05)
    assert (oe["pitch"].model.wave_lag, oe["roll"].model.wave_lag) == pytest.approx((0.75, 1.75))


def test_oe_recovers_the_papers_coefficients(point):
    pitch = point.equations["oe"]["pitch"].model.coefficients
    roll = point.equations["oe"]["roll"].model.coefficients
    for name, value in PAPER_PITCH.items():
        assert pitch[name] == pytest.approx(value, rel=0.10), name
    for name, value in PAPER_ROLL.items():
        assert roll[name] == pytest.approx(value, rel=0.10), name
    # The lag is a delay (the reported elevation leads the excitation), never a lead.
    assert all(point.equations["oe"][d].model.wave_lag >= 0 for d in point.chosen)


def test_arx_reported_and_oe_never_worse(res):
    arx, oe = res.equations["arx"], res.equations["oe"]
    # The paper's plain ARX lands where plain scripts did (pitch 68%, roll 60%, heave 73%);
    # docs/guides/identification.md prints this run's 67.3, 59.8, 73.1 and 32.0 (rotor).
    fits = [arx[dof].fit_validate for dof in ("pitch", "roll", "heave", "rotor")]
    assert fits == pytest.approx([67.3, 59.8, 73.1, 32.0], abs=0.05)
    for dof, chosen in res.chosen.items():
        assert chosen.fit_validate >= max(arx[dof].fit_validate, oe[dof].fit_validate) - 1e-9
    # Wind is steady in this run: its terms keep the prior's values and say so.
    assert "Ta_phi_v" in oe["pitch"].kept
    assert oe["pitch"].model.coefficients["Ta_phi_v"] == 0.0214
    table = res.coefficient_table()
    assert "ARX" in table and "OE" in table and "kept" in table


def test_paper_model_against_openfast(ref):
    """Eq. (34) as printed, driven by the run's inputs: pitch std within 1% of OpenFAST's
    (issue 6), fluctuation fit about 32%, about 70% with a 0.9 s wave delay."""
    paper = load_params("nrel5mw_itibarge.yaml")
    res = validate(paper, ref, 200.0)
    assert res.fits["pitch"].std_ratio == pytest.approx(1.0, abs=0.01)
    assert res.fits["pitch"].fit_fluctuation == pytest.approx(32.0, abs=3.0)
    lagged = paper.copy()
    lagged.wave_lag["pitch"] = 0.9
    assert validate(lagged, ref, 200.0).fits["pitch"].fit_fluctuation == pytest.approx(70.0, abs=3.0)
    # The derived heave overshoots: std 1.6-1.8x the wave's where OpenFAST shows 0.9x.
    assert res.fits["heave"].std_ratio > 1.5


def test_shipped_openfast_file_and_cli(ref, tmp_path, capsys):
    params = load_params("nrel5mw_itibarge_openfast.yaml")
    assert params.validation["train_s"] == [200.0, 1300.0]      # the live experiment's 2400 s
    assert (params.wave_window["pitch"], params.wave_window["heave"]) == (3.5, 5.0)
    plots = tmp_path / "plots"
    assert validate_main([str(ref), "--params", "nrel5mw_itibarge_openfast.yaml", "--from", "700",
                          "--plots", str(plots), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    # On the reference run, a sea the file was not identified from: the file's header and
    # docs/guides/identification.md print these, to one decimal.
    fits = [out["fits"][k]["fit_percent"] for k in ("pitch", "roll", "heave", "rotor_speed", "surge")]
    assert fits == pytest.approx([86.7, 84.9, 85.9, 20.6, 8.4], abs=0.05)
    assert sorted(p.name for p in plots.iterdir()) == [
        "validation_psd.png", "validation_rotational.png", "validation_rotor.png",
        "validation_translational.png"]
    assert validate_main([str(ref), "--params", "nrel5mw_itibarge.yaml", "--from", "1300"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "outside the data" in err[0]
