"""Co-design sweep: exact at the paper's gains, consistent with the full closed loop, fast."""

import json

import numpy as np
import pytest

from fowt_control.analysis import parse_grid, sweep
from fowt_control.analysis.pitch import pitch_loop
from fowt_control.commands.analyze import main as analyze
from fowt_control.frequency import closed_loop, dof_mode
from fowt_control.laws import PAPER_GAIN, PitchPD
from fowt_sim.core.model import build_model
from fowt_sim.core.params import load_params


@pytest.fixture(scope="module")
def params():
    return load_params()


def test_paper_entry_matches_pitch_loop(params):
    # The default grid (0..2.24 in 21 steps) holds kp = kd = 1.12; a coefficient sweep holding the
    # file's value too. The entry must be pitch-loop's energy index to 1e-9.
    ref = pitch_loop(params)
    for coefs in ({}, {"K_phi": [-0.3, params.coefficient("K_phi")]}):
        res = sweep(params, coefficients=coefs)
        i = res.paper_index
        assert i is not None
        d = res.record(i)
        assert d["kp"] == pytest.approx(PAPER_GAIN) and d["kd"] == pytest.approx(PAPER_GAIN)
        assert abs(d["energy_pitch"] - ref.energy_closed) < 1e-9
        assert abs(d["energy_open"] - ref.energy_open) < 1e-9
        assert abs(d["pitch_std_deg"] - ref.std_closed) < 1e-9
        assert d["pitch_damping"] == pytest.approx(ref.closed_loop["damping_ratio"], rel=1e-9)


def test_designs_match_the_full_closed_loop(params):
    # Off-grid designs and a changed stiffness against pitch_loop on a rebuilt model.
    kp, kd = np.array([0.3, 1.9]), np.array([0.5, 2.1])
    res = sweep(params, kp, kd, {"K_phi": [-0.35]})
    p2 = params.with_coefficients(K_phi=-0.35)
    for i in range(res.n):
        d = res.record(i)
        law = PitchPD(kp=d["kp"], kd=d["kd"])
        ref = pitch_loop(p2, law=law)
        assert d["energy_pitch"] == pytest.approx(ref.energy_closed, rel=1e-9)
        assert d["pitch_std_ratio"] == pytest.approx(ref.std_ratio, rel=1e-9)
        mode = dof_mode(closed_loop(build_model(p2), law), "pitch")
        assert d["pitch_damping"] == pytest.approx(mode["damping_ratio"], rel=1e-9)


def test_physics_of_the_trade_off(params):
    res = sweep(params, np.linspace(0, 2, 11), np.linspace(0, 2, 11))
    d = res.designs
    # No control: no blade-pitch activity and the open-loop energy.
    i0 = int(np.flatnonzero((d["kp"] == 0) & (d["kd"] == 0))[0])
    assert d["beta_std_deg"][i0] == 0 and d["energy_ratio"][i0] == pytest.approx(1.0)
    # Pareto front: energy falls as blade-pitch use rises, all stable designs.
    pf = res.pareto
    assert len(pf) > 3 and np.all(np.diff(d["energy_pitch"][pf]) > 0)
    assert np.all(np.diff(d["beta_std_deg"][pf]) < 0) and d["stable"][pf].all()
    # Stiffer pitch restoring (more negative K_phi) raises the pitch natural frequency.
    stiff = sweep(params, [0.0], [0.0], {"K_phi": [-0.2678, -0.40]})
    assert stiff.designs["pitch_wn_rad_s"][1] == pytest.approx(np.sqrt(0.40), rel=1e-6)


def test_generator_sense_and_gyro_coupling_reach_yaw(params):
    res = sweep(params, [PAPER_GAIN], [PAPER_GAIN], {"G_psi_phidot": [0.0, 0.08]})
    d = res.designs
    # Eq. (35): the gyroscopic term only feeds yaw (G_phi_psidot = 0 in the default file).
    assert d["energy_pitch"][0] == pytest.approx(d["energy_pitch"][1], rel=1e-12)
    assert d["yaw_std_deg"][1] != pytest.approx(d["yaw_std_deg"][0], rel=1e-3)
    both = sweep(params, [0.0], [0.0], senses=(False, True))
    assert list(both.designs["generator_counter_rotating"]) == [0.0, 1.0]


def test_grid_parsing():
    assert np.allclose(parse_grid("0:0.08:5"), [0, 0.02, 0.04, 0.06, 0.08])
    assert np.allclose(parse_grid("1,2.5"), [1, 2.5])
    with pytest.raises(ValueError):
        parse_grid("0:1")
    with pytest.raises(ValueError, match=r"grid '1,nan'\[1\]: nan, need a finite number$"):
        parse_grid("1,nan")


def test_ten_thousand_designs_in_one_call(params):
    """A 100 x 100 grid in one call, and its Pareto front is one: no stable design has both
    less energy and less blade-pitch use than a front design, and the front reaches down to
    no control (kp = kd = 0: no blade-pitch use). (Its speed is bench/bench_sweep.py's.)"""
    res = sweep(params, np.linspace(0, 3, 100), np.linspace(0, 3, 100))
    d = res.designs
    assert res.n == 10_000 and len(res.pareto) > 0
    energy, use, stable = d["energy_pitch"], d["beta_std_deg"], d["stable"]
    for i in res.pareto:
        better = stable & (energy <= energy[i]) & (use <= use[i]) & ((energy < energy[i]) | (use < use[i]))
        assert not better.any(), i
    assert min(use[res.pareto]) == 0.0


def test_sweep_command(tmp_path, capsys):
    out = tmp_path / "designs.csv"
    assert analyze(["sweep", "--kp", "0:2.24:5", "--kd", "0:2.24:5", "--coef", "G_psi_phidot=0:0.08:3",
                    "--json", "--plots", str(tmp_path), "--out", str(out)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["n_designs"] == 75 and data["ranking_energy"] and data["pareto"]
    assert (tmp_path / "sweep.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 0
    from fowt_control.analysis.sweep import SweepResult  # noqa: F401  (public data object)

    res = sweep(load_params(), [0, 1.12], [0, 1.12])
    fig = res.plot()
    labels = [lab for ax in fig.axes for lab in (ax.get_xlabel(), ax.get_ylabel()) if lab]
    assert labels and all("[" in lab for lab in labels)


def test_the_sweep_figure_plots_the_results_designs_and_front():
    """The figure's data are the sweep's: one point per stable design, the Pareto front's
    line through those designs, the paper's Eq. (36) star where its design is."""
    res = sweep(load_params(), [0, 0.56, 1.12], [0, 0.56, 1.12])
    d = res.designs
    ax = res.plot().axes[0]
    points = ax.collections[0].get_offsets()
    assert len(points) == int(np.sum(d["stable"])) > 0
    front = next(line for line in ax.lines if line.get_label() == "Pareto front")
    np.testing.assert_array_equal(front.get_xdata(), d["beta_std_deg"][res.pareto])
    np.testing.assert_array_equal(front.get_ydata(), d["energy_pitch"][res.pareto])
    star = next(line for line in ax.lines if line.get_label() == "paper, Eq. (36)")
    assert star.get_xdata()[0] == d["beta_std_deg"][res.paper_index]
