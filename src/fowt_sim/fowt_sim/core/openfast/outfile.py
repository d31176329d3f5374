"""Read OpenFAST text output (`.out`) and map its channels to the model's signals.

The format (OpenFAST `OutFileFmt = 1`): a few free-text header lines, one row of channel
names (the first is `Time`), one row of units in parentheses, then whitespace-separated
numeric columns. The reader keeps every channel with its unit (`OutFile.channels`,
`OutFile.units`) and converts the ones the model needs to the paper's units
(`OutFile.signals()`): OpenFAST already writes m, deg, rpm and kN*m for these channels,
so the mapping checks the unit rather than trusting it.

ROS-free: numpy only. Not openfast-io 5.0.0's reader: the same values on our runs' .out
(`bench/openfast_io_check.py`), but it takes exactly 8 header lines (the reference run's
subset has 9) and its errors name no line or channel.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..io_tables import TableError, check_table, sample_step

# model signal -> (OpenFAST channel, unit the model expects, accepted OpenFAST spellings)
CHANNEL_MAP = {
    "surge": ("PtfmSurge", "m", ("m",)),
    "sway": ("PtfmSway", "m", ("m",)),
    "heave": ("PtfmHeave", "m", ("m",)),
    "roll": ("PtfmRoll", "deg", ("deg",)),
    "pitch": ("PtfmPitch", "deg", ("deg",)),
    "yaw": ("PtfmYaw", "deg", ("deg",)),
    "rotor_speed": ("RotSpeed", "rpm", ("rpm",)),
    "blade_pitch": ("BldPitch1", "deg", ("deg",)),
    "generator_torque": ("GenTq", "kN*m", ("kN-m", "kN*m", "kNm")),
    "wave_elevation": ("Wave1Elev", "m", ("m",)),
    "wind_speed": ("Wind1VelX", "m/s", ("m/s",)),
}
# Units OpenFAST may write in another scale than the paper's: factor to the model unit.
_SCALE = {("GenTq", "N-m"): 1e-3, ("RotSpeed", "rad/s"): 30.0 / np.pi,
          ("BldPitch1", "rad"): 180.0 / np.pi}


class OpenFastError(TableError):
    """An OpenFAST output file that cannot be read or lacks a channel; the message names it."""


@dataclass
class OutFile:
    """Every channel of an OpenFAST text output file, as written (OpenFAST units)."""

    path: str
    header: list[str]
    channels: dict[str, np.ndarray]
    units: dict[str, str]
    attrs: dict = field(default_factory=dict)

    @property
    def time(self) -> np.ndarray:
        return self.channels["Time"]

    @property
    def dt(self) -> float:
        return sample_step(self.time)

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.channels[name]
        except KeyError:
            raise OpenFastError(f"{self.path}: no channel {name!r} (has: {', '.join(self.channels)})") \
                from None

    def signals(self, required=tuple(CHANNEL_MAP)) -> dict[str, np.ndarray]:
        """Model signals (paper units) from the mapped channels; `time` in s.

        wave_elevation_rate is the time derivative of Wave1Elev (OpenFAST writes no rate
        channel); a required channel that is missing raises OpenFastError naming it.
        """
        out = {"time": self.time.copy()}
        missing = [CHANNEL_MAP[s][0] for s in required if CHANNEL_MAP[s][0] not in self.channels]
        if missing:
            raise OpenFastError(
                f"{self.path}: missing channel{'s' if len(missing) > 1 else ''} {', '.join(missing)} "
                f"(needed for {', '.join(s for s in required if CHANNEL_MAP[s][0] in missing)}); "
                f"the file has: {', '.join(self.channels)}")
        for signal in required:
            name, unit, spellings = CHANNEL_MAP[signal]
            raw_unit = self.units[name]
            if raw_unit in spellings:
                scale = 1.0
            elif (name, raw_unit) in _SCALE:
                scale = _SCALE[(name, raw_unit)]
            else:
                raise OpenFastError(
                    f"{self.path}: channel {name} in unit ({raw_unit}), expected ({spellings[0]})")
            out[signal] = self.channels[name] * scale
        if "wave_elevation" in out:
            # Central differences: second-order accurate on OpenFAST's uniform output grid.
            out["wave_elevation_rate"] = np.gradient(out["wave_elevation"], out["time"])
        return out


def read_out(path) -> OutFile:
    """Parse an OpenFAST text output file; a truncated or malformed file raises OpenFastError,
    a non-finite value or a time not increasing TableError (its base), naming channel and line."""
    path = Path(path)
    try:
        lines = path.read_text(errors="replace").splitlines()
    except OSError as exc:
        raise OpenFastError(f"{path}: cannot read ({exc.strerror})") from None
    names_row = next((i for i, ln in enumerate(lines[:200]) if ln.split()[:1] == ["Time"]), None)
    if names_row is None:
        raise OpenFastError(f"{path}: no channel-name row starting with 'Time' (not OpenFAST text output?)")
    names = lines[names_row].split()
    if names_row + 1 >= len(lines):
        raise OpenFastError(f"{path}: truncated after the channel-name row (no units row)")
    units = [u.strip("()") for u in lines[names_row + 1].split()]
    if len(units) != len(names):
        raise OpenFastError(
            f"{path}: units row has {len(units)} entries for {len(names)} channels (line {names_row + 2})")
    body = [(n, ln) for n, ln in enumerate(lines[names_row + 2:], start=names_row + 3) if ln.strip()]
    if not body:
        raise OpenFastError(f"{path}: truncated: no data rows after the units row")
    rows = []
    for k, (line, ln) in enumerate(body):
        fields = ln.split()
        if len(fields) != len(names):
            where = "last" if k == len(body) - 1 else f"data row {k + 1}"
            raise OpenFastError(
                f"{path}: truncated or malformed {where} (line {line}): "
                f"{len(fields)} values for {len(names)} channels")
        try:
            rows.append([float(v) for v in fields])
        except ValueError:
            raise OpenFastError(
                f"{path}: non-numeric value in line {line}: {ln.strip()[:60]!r}") from None
    data = np.asarray(rows)
    channels = {n: data[:, i] for i, n in enumerate(names)}
    check_table(path, channels, names, "Time", [line for line, _ in body])
    return OutFile(str(path), lines[:names_row], channels, dict(zip(names, units)))
