"""An OpenFAST deck prepared per run (fowt_sim.core.openfast.deck): no OpenFAST library needed."""

from __future__ import annotations

import hashlib
import shutil

import numpy as np
import pytest

from fowt_sim.core.openfast import deck
from fowt_sim.core.openfast.deck import DEFAULT_DECK, Control, DeckError, InputFile, Sea, Wind, prepare


def _digest(root):
    return {p.relative_to(root): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


def test_the_bundled_deck_is_the_reference_runs_deck():
    """The deck shipped with the package is the one that wrote ITIBarge_chirp.out."""
    import support
    if not (support.REFERENCE_DIR / "deck").is_dir():
        pytest.skip(f"reference deck not found at {support.REFERENCE_DIR / 'deck'}")
    shipped = {k: v for k, v in _digest(DEFAULT_DECK).items() if k.name != "README.md"}
    assert shipped == _digest(support.REFERENCE_DIR / "deck")


def test_a_run_folder_rewrites_only_what_the_run_changes(tmp_path):
    before = _digest(DEFAULT_DECK)
    run = prepare(DEFAULT_DECK, tmp_path, tmax=30.0125, dt_out=0.05)
    assert _digest(DEFAULT_DECK) == before                   # the deck itself untouched
    assert run.fst == tmp_path / "chirp" / "ITIBarge_dll.fst" and not run.fst.is_symlink()
    assert run.dt == 0.0125 and run.gen_eff == pytest.approx(0.944) and run.heading == 30.0
    fst = InputFile(run.fst)
    assert (fst.number("TMax"), fst.number("DT_Out"), fst.number("OutFileFmt")) == (30.0125, 0.05, 1)
    servo = InputFile(tmp_path / "chirp" / "ITIBarge_ServoDyn.dat")
    assert servo.number("PCMode") == 4 and servo.number("VSContrl") == 4     # external commands
    elasto = (tmp_path / "chirp" / "ITIBarge_ElastoDyn.dat").read_text()
    for channel in ("PtfmTVxi", "PtfmRVzi", "RotAccel", "Azimuth", '"PtfmSurge"'):
        assert channel in elasto
    assert elasto.count('"PtfmSurge"') == 1                  # present already: not added twice
    # what the run does not change stays a link to the deck
    assert (tmp_path / "5MW_Baseline" / "HydroData" / "barge.1").is_symlink()
    assert (tmp_path / "chirp" / "ITIBarge_HydroDyn.dat").is_symlink()


def test_the_projects_sea_as_an_elevation_series(tmp_path):
    t = deck.series_grid(60.0, 0.125)
    assert t[-1] >= 70.0 and deck.fft_length(len(t) - 1) == len(t) - 1     # SeaState keeps it
    eta = np.sin(2 * np.pi * t / 7.0) + 0.3
    run = prepare(DEFAULT_DECK, tmp_path, tmax=60.0125, dt_out=0.0125,
                  sea=Sea("series", heading=-15.0, time=t, elevation=eta))
    state = InputFile(tmp_path / "chirp" / "SeaState.dat")
    assert (state.number("WaveMod"), state.number("WaveDT"), state.number("WaveDir")) == (5, 0.125, -15.0)
    assert state.get("WvKinFile") == "waves" and run.heading == -15.0
    rows = np.loadtxt(tmp_path / "chirp" / "waves.Elev", skiprows=3)
    # one period of SeaState's FFT: WaveTMax its length, its last line its first, its mean 0 (the
    # FFT drops the mean); the run's own span as given
    assert rows[-1, 0] == state.number("WaveTMax") == t[-1]
    assert rows[-1, 1] == rows[0, 1] and abs(rows[:-1, 1].mean()) < 1e-7
    run_span = t <= 60.0125
    assert np.allclose(rows[run_span, 1], eta[run_span], atol=1e-6)


def test_fft_lengths_are_seastates():
    """SeaState makes NStepWave even, twice a product of primes up to 23 (PSF in NWTC_Num.f90):
    58 = 2 * 29 -> 2 * 30; 62 = 2 * 31 -> 2 * 32; 9681 -> half 4841 = 47 * 103, 4842 = 2 * 3^2 * 269,
    4843 = 29 * 167, 4844 = 2^2 * 7 * 173, 4845 = 3 * 5 * 17 * 19."""
    assert [deck.fft_length(n) for n in (1, 7, 58, 60, 62, 9681)] == [2, 8, 60, 60, 64, 9690]


def test_jonswap_and_wind(tmp_path):
    prepare(DEFAULT_DECK, tmp_path / "a", tmax=20.0, dt_out=0.05,
            sea=Sea("jonswap", hs=3.0, tp=8.0, gamma=2.0, heading=10.0, seed=7),
            wind=Wind("steady", speed=11.5))
    state = InputFile(tmp_path / "a" / "chirp" / "SeaState.dat")
    assert [state.number(k) for k in ("WaveMod", "WaveHs", "WaveTp", "WavePkShp", "WaveDir",
                                      "WaveSeed(1)")] == [2, 3.0, 8.0, 2.0, 10.0, 7]
    inflow = InputFile(tmp_path / "a" / "chirp" / "IfW_steady14.dat")
    assert (inflow.number("WindType"), inflow.number("HWindSpeed")) == (1, 11.5)
    t = np.arange(0, 40, 0.05)
    prepare(DEFAULT_DECK, tmp_path / "b", tmax=20.0, dt_out=0.05,
            wind=Wind("series", time=t, series=14 + np.sin(t)))
    inflow = InputFile(tmp_path / "b" / "chirp" / "IfW_steady14.dat")
    assert inflow.number("WindType") == 2 and inflow.get("FileName_Uni") == "hub_wind.hh"
    hh = np.loadtxt(tmp_path / "b" / "chirp" / "hub_wind.hh", comments="!")
    assert hh.shape == (len(t), 9) and np.allclose(hh[:, 1], 14 + np.sin(t), atol=1e-6)


def test_servodyn_loads_a_discon_library(tmp_path):
    prepare(DEFAULT_DECK, tmp_path, tmax=20.0, dt_out=0.05,
            control=Control("discon", "/x/libdiscon.so", "/x/DISCON.IN", 0.0125))
    servo = InputFile(tmp_path / "chirp" / "ITIBarge_ServoDyn.dat")
    assert (servo.number("PCMode"), servo.number("VSContrl")) == (5, 5)
    assert (servo.get("DLL_FileName"), servo.get("DLL_InFile"), servo.number("DLL_DT")) == \
        ("/x/libdiscon.so", "/x/DISCON.IN", 0.0125)


def test_bad_decks_are_named(tmp_path):
    with pytest.raises(DeckError, match="DT_Out: 0.01 s is not a multiple of the deck's DT"):
        prepare(DEFAULT_DECK, tmp_path / "a", tmax=20.0, dt_out=0.01)
    with pytest.raises(DeckError, match="no such OpenFAST deck"):
        prepare(tmp_path / "nowhere", tmp_path / "b", tmax=20.0, dt_out=0.05)
    two = tmp_path / "two"
    shutil.copytree(DEFAULT_DECK, two, symlinks=True)
    shutil.copy(two / "chirp" / "ITIBarge_dll.fst", two / "chirp" / "other.fst")
    with pytest.raises(DeckError, match=r"exactly one \.fst.*ITIBarge_dll\.fst, chirp/other\.fst"):
        prepare(two, tmp_path / "c", tmax=20.0, dt_out=0.05)
    (two / "chirp" / "other.fst").unlink()
    (two / "chirp" / "SeaState.dat").unlink()
    with pytest.raises(DeckError, match="SeaStFile names SeaState.dat, which does not exist"):
        prepare(two, tmp_path / "d", tmax=20.0, dt_out=0.05)
