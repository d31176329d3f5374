"""OpenFAST text output reader (fowt_sim.core.openfast) and the common data loader."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from support import HAVE_REFERENCE, REFERENCE_DIR, needs_reference

from fowt_control.identification.data import DataError, load_series, parse_window
from fowt_sim.core.openfast import OpenFastError, read_out

REF_DIR = REFERENCE_DIR if HAVE_REFERENCE else None
needs_ref = needs_reference

CHANNELS = ["Time", "Wind1VelX", "PtfmSurge", "PtfmSway", "PtfmHeave", "PtfmRoll", "PtfmPitch",
            "PtfmYaw", "RotSpeed", "BldPitch1", "GenTq", "GenPwr", "Wave1Elev", "RtVAvgxh"]
UNITS = ["s", "m/s", "m", "m", "m", "deg", "deg", "deg", "rpm", "deg", "kN-m", "kW", "m", "m/s"]


def _write_out(path: Path, n=50, channels=CHANNELS, units=UNITS, cut_last=False):
    lines = ["", "Predictions were generated on 14-Dec-2026 using OpenFAST (test copy)", "",
             "Description from the FAST input file: test", "",
             "\t".join(f"{c:<10}" for c in channels), "\t".join(f"({u})" for u in units)]
    t = np.arange(n) * 0.05
    for tk in t:
        row = [tk] + [np.sin(0.3 * tk + i) + (12.1 if c == "RotSpeed" else 0.0)
                      for i, c in enumerate(channels[1:])]
        lines.append("  ".join(f"{v:14.7E}" for v in row))
    if cut_last:
        lines[-1] = lines[-1][: len(lines[-1]) // 2]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_small_file_every_channel_with_unit(tmp_path):
    out = read_out(_write_out(tmp_path / "ok.out"))
    assert list(out.channels) == CHANNELS
    assert out.units == dict(zip(CHANNELS, UNITS))
    assert len(out.time) == 50 and out.dt == pytest.approx(0.05)
    s = out.signals()
    assert s["generator_torque"] is not None and np.allclose(s["generator_torque"], out["GenTq"])
    assert np.allclose(s["rotor_speed"], out["RotSpeed"])


def test_missing_channel_is_named(tmp_path):
    keep = [i for i, c in enumerate(CHANNELS) if c != "RotSpeed"]
    path = _write_out(tmp_path / "norot.out", channels=[CHANNELS[i] for i in keep],
                      units=[UNITS[i] for i in keep])
    with pytest.raises(OpenFastError, match="RotSpeed"):
        read_out(path).signals()
    with pytest.raises(DataError, match="RotSpeed"):
        load_series(path)


def test_truncated_file_is_refused(tmp_path):
    with pytest.raises(OpenFastError, match="truncated"):
        read_out(_write_out(tmp_path / "cut.out", cut_last=True))
    head = tmp_path / "head.out"
    head.write_text("\n".join(_write_out(tmp_path / "x.out").read_text().splitlines()[:7]) + "\n")
    with pytest.raises(OpenFastError, match="no data rows"):
        read_out(head)
    names_only = tmp_path / "names.out"
    names_only.write_text("header\n" + "  ".join(CHANNELS) + "\n")
    with pytest.raises(OpenFastError, match="units row"):
        read_out(names_only)


def test_wrong_unit_is_refused(tmp_path):
    units = list(UNITS)
    units[CHANNELS.index("PtfmPitch")] = "furlong"
    with pytest.raises(OpenFastError, match="PtfmPitch"):
        read_out(_write_out(tmp_path / "unit.out", units=units)).signals()


def test_window_outside_data(tmp_path):
    series = load_series(_write_out(tmp_path / "w.out", n=400))
    with pytest.raises(DataError, match="outside the data"):
        series.check_window(parse_window("0:600"), "--train")
    with pytest.raises(DataError, match="START:END"):
        parse_window("600")


@needs_ref
def test_reference_run_channels_and_statistics():
    out = read_out(REF_DIR / "ITIBarge_chirp.out")
    assert list(out.channels) == CHANNELS
    assert out.units == dict(zip(CHANNELS, UNITS))
    assert out.time[0] == 0.0 and out.time[-1] == pytest.approx(1200.0) and out.dt == pytest.approx(0.05)
    s = out.signals()
    keep = s["time"] > 200
    # README statistics for t > 200 s (mean / std), written by the run's author.
    readme = {"surge": (23.73, 1.72), "sway": (-0.41, 1.76), "heave": (-0.13, 1.27),
              "roll": (0.16, 3.74), "pitch": (1.23, 2.25), "yaw": (-1.37, 4.12),
              "rotor_speed": (12.96, 0.89), "wave_elevation": (0.00, 1.39)}
    for name, (mean, std) in readme.items():
        assert np.mean(s[name][keep]) == pytest.approx(mean, abs=0.01), name
        assert np.std(s[name][keep]) == pytest.approx(std, abs=0.01), name
    assert 4 * np.std(s["wave_elevation"]) == pytest.approx(5.37, abs=0.01)
    assert np.all(s["wind_speed"] == 14.0)          # steady wind
    assert np.std(s["blade_pitch"]) > 0.5 and np.std(s["generator_torque"]) > 1.0   # chirps
