"""An OpenFAST input deck prepared for one run: copied into the run's folder and rewritten.

The deck (a folder holding one `.fst`, or a `.fst` whose folder's parent holds the files it
names with `../`, as OpenFAST's r-test cases do) becomes a tree of symbolic links in the run
folder; the files this run changes are real copies there:

- the `.fst`: TMax from the duration, text output (`OutFileFmt 1`) every `DT_Out`, so every
  run leaves OpenFAST's own `.out` (readable by `fowt identify`);
- ServoDyn: external pitch and torque (`PCMode`/`VSContrl` 4, the plant's commands) or a
  Bladed-style DISCON library loaded by ServoDyn itself (5);
- SeaState: the deck's sea as it is, JONSWAP with the scenario's Hs/Tp/gamma/heading/seed
  (`WaveMod 2`), or the project's own elevation series (`WaveMod 5`, a `.Elev` file on the
  `WaveDT` grid covering `WaveTMax`);
- InflowWind: the deck's wind, a steady speed (`WindType 1`) or the project's hub wind
  series (`WindType 2`, a uniform `.hh` file);
- the OutLists: the channels the plant reads, and the load channels, added where missing.

OpenFAST reads the sea and the wind once, at initialisation: no sample given during the
run reaches it. The input files are OpenFAST's "value  Name  - description" lines; the
editor changes the value of a named line and leaves every other byte as it was. Not NREL's
openfast-io 5.0.0: its reader fails on this deck (the AirfoilInfo v1.01 polars have no
BL_file line; `bench/openfast_io_check.py`).
"""

from __future__ import annotations

import hashlib
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fowt_msgs_py.checks import InputError

from ..realtime import not_a_multiple


class DeckError(InputError):
    """A deck that cannot be prepared; the message names the file and the line or key."""


# The channels the plant reads, by the module whose OutList must hold them; ElastoDyn's also
# the tower-base and blade-root moments a study's DELs take (fowt_control.analysis.loads).
CHANNELS = {
    "EDFile": ("PtfmSurge", "PtfmSway", "PtfmHeave", "PtfmRoll", "PtfmPitch", "PtfmYaw",
               "PtfmTVxi", "PtfmTVyi", "PtfmTVzi", "PtfmRVxi", "PtfmRVyi", "PtfmRVzi",
               "RotSpeed", "RotAccel", "GenSpeed", "BldPitch1", "Azimuth",
               "TwrBsMxt", "TwrBsMyt", "RootMxc1", "RootMyc1"),
    "ServoFile": ("GenTq", "GenPwr"),
    "InflowFile": ("Wind1VelX",),
    "SeaStFile": ("Wave1Elev",),
}
# The reference run's deck, shipped with the package (decks/itibarge/README.md).
DEFAULT_DECK = Path(__file__).resolve().parents[2] / "decks" / "itibarge"
EXTERNAL, DISCON = 4, 5       # ServoDyn's PCMode / VSContrl: Simulink/LabVIEW, Bladed DLL


@dataclass
class Sea:
    """What SeaState gets. kind: deck | jonswap | series. Units: m, s, deg."""

    kind: str = "deck"
    hs: float = 0.0
    tp: float = 0.0
    gamma: float = 3.3
    heading: float = 0.0
    seed: int = 0
    time: np.ndarray | None = None        # series: s, a uniform grid from 0
    elevation: np.ndarray | None = None   # series: m at the platform reference point


@dataclass
class Wind:
    """What InflowWind gets. kind: deck | steady | series. Units: m/s, s."""

    kind: str = "deck"
    speed: float = 0.0
    time: np.ndarray | None = None
    series: np.ndarray | None = None


@dataclass
class Control:
    """kind: external (the plant's commands) | discon (ServoDyn loads `library` itself)."""

    kind: str = "external"
    library: str = ""
    infile: str = ""
    dll_dt: float | None = None           # s; None: ServoDyn's default (the glue step)


@dataclass
class Prepared:
    fst: Path
    dt: float                             # the deck's glue step [s]
    gen_eff: float                        # ServoDyn's generator efficiency [-]
    heading: float                        # SeaState's wave heading WaveDir [deg]
    files: dict[str, Path] = field(default_factory=dict)
    fingerprint: str = ""                 # of the prepared files (`fingerprint`)


class InputFile:
    """One OpenFAST input file's lines, edited by key."""

    def __init__(self, path: Path):
        self.path = path
        try:
            self.lines = path.read_text(errors="replace").splitlines()
        except OSError as exc:
            raise DeckError(f"{path}: cannot read ({exc.strerror})") from None

    def _index(self, name: str) -> int:
        for i, line in enumerate(self.lines):
            tokens = line.split()
            if len(tokens) > 1 and tokens[1].lower() == name.lower():
                return i
        raise DeckError(f"{self.path}: no line for {name}")

    def get(self, name: str) -> str:
        return self.lines[self._index(name)].split()[0].strip('"')

    def number(self, name: str) -> float:
        value = self.get(name)
        try:
            return float(value)
        except ValueError:
            raise DeckError(f"{self.path}: {name} is {value!r}, not a number") from None

    def set(self, name: str, value) -> None:
        i = self._index(name)
        first = re.match(r"\s*\S+", self.lines[i]).group(0)
        text = f'"{value}"' if isinstance(value, str) else (repr(float(value)) if isinstance(value, float)
                                                            else str(value))
        self.lines[i] = f"{text:>12}" + self.lines[i][len(first):]

    def add_outputs(self, channels) -> None:
        """Channels missing from the OutList (the last one in the file: an `OutList` line, or
        SeaState's `OUTPUT CHANNELS` header) go before its END."""
        start = max((i for i, ln in enumerate(self.lines)
                     if "outlist" in ln.lower().split()[:2]
                     or (ln.startswith("-") and "OUTPUT CHANNELS" in ln.upper())), default=None)
        if start is None:
            raise DeckError(f"{self.path}: no OutList section")
        end = next((i for i in range(start + 1, len(self.lines)) if self.lines[i][:3].upper() == "END"), None)
        if end is None:
            raise DeckError(f"{self.path}: the OutList has no END line")
        present = {name.lower() for line in self.lines[start + 1:end]
                   for name in re.findall(r'"([^"]*)"', line) for name in re.split(r"[\s,]+", name) if name}
        missing = [c for c in channels if c.lower() not in present]
        self.lines[end:end] = [f'"{c}"' for c in missing]

    def save(self, path: Path) -> None:
        if path.is_symlink():
            path.unlink()
        path.write_text("\n".join(self.lines) + "\n")


def find_fst(deck: str | Path) -> tuple[Path, Path]:
    """(the .fst, the folder to copy): a folder with exactly one .fst below it, or a .fst."""
    deck = Path(deck).expanduser()
    if deck.is_file() and deck.suffix == ".fst":
        return deck.resolve(), deck.resolve().parent.parent
    if not deck.is_dir():
        raise DeckError(f"{deck}: no such OpenFAST deck (a folder with one .fst, or a .fst file)")
    found = sorted(deck.rglob("*.fst"))
    if len(found) != 1:
        names = ", ".join(str(p.relative_to(deck)) for p in found) or "none"
        raise DeckError(f"{deck}: needs exactly one .fst below it (found {names}); name the .fst itself")
    return found[0].resolve(), deck.resolve()


def check_step(name: str, value: float, dt: float, fst: Path) -> None:
    """A step of the run must be a whole multiple of the deck's DT."""
    reason = not_a_multiple(name, value, dt, "the deck's DT")
    if reason:
        raise DeckError(f"{reason} ({fst})")


def deck_dt(deck: str | Path) -> float:
    """The deck's glue step DT [s] (the plant's step must be a multiple of it)."""
    fst, _ = find_fst(deck)
    return InputFile(fst).number("DT")


def _shadow(source: Path, target: Path) -> None:
    """target mirrors source as symbolic links (cheap for any deck size; OpenFAST follows them)."""
    for root, _, files in os.walk(source):
        rel = Path(root).relative_to(source)
        (target / rel).mkdir(parents=True, exist_ok=True)
        for name in files:
            link = target / rel / name
            if not link.exists():
                link.symlink_to(Path(root) / name)


def prepare(deck: str | Path, run_dir: str | Path, *, tmax: float, dt_out: float,
            sea: Sea | None = None, wind: Wind | None = None, control: Control | None = None) -> Prepared:
    """Copy `deck` into `run_dir` (made if missing) and rewrite it for this run (None: the
    deck's sea, the deck's wind, external control)."""
    sea, wind, control = sea or Sea(), wind or Wind(), control or Control()
    fst_src, root = find_fst(deck)
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    _shadow(root, run_dir)
    fst = run_dir / fst_src.relative_to(root)
    main = InputFile(fst_src)
    dt = main.number("DT")
    check_step("DT_Out", dt_out, dt, fst_src)
    main.set("TMax", float(tmax))
    main.set("DT_Out", float(dt_out))
    main.set("OutFileFmt", 1)
    main.set("SttsTime", float(max(tmax, 1.0)))    # one status line, not one per 50 s
    main.save(fst)
    files = {key: fst.parent / main.get(key) for key in CHANNELS}
    for key, path in files.items():
        if not path.exists():
            raise DeckError(f"{fst_src}: {key} names {main.get(key)}, which does not exist")
    gen_eff = _servo(files["ServoFile"], control)
    _sea(files["SeaStFile"], sea, tmax)
    _wind(files["InflowFile"], wind)
    for key, channels in CHANNELS.items():
        edited = InputFile(files[key])      # a copy rewritten above, or still the deck's link
        edited.add_outputs(channels)
        edited.save(files[key])
    return Prepared(fst, dt, gen_eff, InputFile(files["SeaStFile"]).number("WaveDir"), files,
                    fingerprint(run_dir))


RUN_OUTPUTS = (".out", ".outb", ".sum", ".ech", ".chkp", ".json", ".log")


def fingerprint(run_dir: Path) -> str:
    """sha256 of what OpenFAST reads in a prepared run folder: every file's path in it and its
    content (links followed), OpenFAST's and the plant's outputs left out. A checkpoint is
    valid for the runs whose folders give the same."""
    digest = hashlib.sha256()
    for path in sorted(p for p in Path(run_dir).rglob("*") if p.is_file() and p.suffix not in RUN_OUTPUTS):
        digest.update(str(path.relative_to(run_dir)).encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def _servo(path: Path, control: Control) -> float:
    servo = InputFile(path)
    mode = EXTERNAL if control.kind == "external" else DISCON
    servo.set("PCMode", mode)
    servo.set("VSContrl", mode)
    if control.kind == "discon":
        servo.set("DLL_FileName", str(control.library))
        servo.set("DLL_InFile", str(control.infile))
        servo.set("DLL_DT", float(control.dll_dt) if control.dll_dt else "default")
    servo.save(path)
    return servo.number("GenEff") / 100.0


def _sea(path: Path, sea: Sea, tmax: float) -> None:
    if sea.kind == "deck":
        return
    state = InputFile(path)
    state.set("WaveDir", float(sea.heading))
    if sea.kind == "jonswap":
        state.set("WaveMod", 2)
        for name, value in (("WaveHs", sea.hs), ("WaveTp", sea.tp), ("WavePkShp", sea.gamma)):
            state.set(name, float(value))
        state.set("WaveSeed(1)", int(sea.seed))
        state.set("WaveTMax", float(max(state.number("WaveTMax"), tmax + 10.0)))
    else:
        step = float(sea.time[1] - sea.time[0])
        state.set("WaveMod", 5)
        state.set("WaveDT", step)
        # The file holds one period of SeaState's FFT (its last line equals its first): with
        # WaveTMax = N * step, N = len - 1 a length SeaState keeps (`fft_length`), nothing is
        # padded, and the FFT gives the samples back but for their mean, which it drops.
        state.set("WaveTMax", float(sea.time[-1]))
        state.set("WvKinFile", "waves")
        elevation = periodic_series(np.asarray(sea.elevation, float), np.asarray(sea.time, float), tmax)
        rows = "\n".join(f"{t:.6f} {eta:.7e}" for t, eta in zip(sea.time, elevation))
        (path.parent / "waves.Elev").write_text(
            f"fowt: wave elevation at the platform reference point, heading {sea.heading:g} deg\n"
            f"Time Elevation\n(s) (m)\n{rows}\n")
    state.save(path)


def periodic_series(eta: np.ndarray, t: np.ndarray, tmax: float) -> np.ndarray:
    """`eta` as SeaState's FFT reproduces it until `tmax`: past it a half cosine fades it to
    zero (no jump where the period wraps round), a sine-squared bump there makes its mean 0
    (the FFT drops the mean), and the last sample repeats the first."""
    span = max(t[-1] - tmax, 1e-9)
    x = np.clip((t - tmax) / span, 0.0, 1.0)
    out = eta * 0.5 * (1.0 + np.cos(np.pi * x))
    bump = np.sin(np.pi * x) ** 2
    out -= bump * out[:-1].sum() / bump[:-1].sum()
    out[-1] = out[0]
    return out


def fft_length(n: int) -> int:
    """The smallest even length >= n SeaState's FFT takes: twice a number whose prime factors
    are all <= 23 (NWTC Library's PSF)."""
    half = max((n + 1) // 2, 1)
    while True:
        rest = half
        for prime in (2, 3, 5, 7, 11, 13, 17, 19, 23):
            while rest % prime == 0:
                rest //= prime
        if rest == 1:
            return 2 * half
        half += 1


def _wind(path: Path, wind: Wind) -> None:
    if wind.kind == "deck":
        return
    inflow = InputFile(path)
    if wind.kind == "steady":
        inflow.set("WindType", 1)
        inflow.set("HWindSpeed", float(wind.speed))
    else:
        inflow.set("WindType", 2)
        inflow.set("FileName_Uni", "hub_wind.hh")
        # columns: time, speed, direction, vertical speed, horizontal shear, power-law shear,
        # linear vertical shear, gust, upflow: only the speed varies
        rows = "\n".join(f"{t:.6f} {v:.7e} 0 0 0 0 0 0 0" for t, v in zip(wind.time, wind.series))
        (path.parent / "hub_wind.hh").write_text(f"! fowt: hub-height wind speed [m/s] by time [s]\n{rows}\n")
    inflow.save(path)


def series_grid(duration: float, step: float) -> np.ndarray:
    """A series' times from 0 past `duration` by a margin of 10 s, on `fft_length` steps (for
    SeaState: a step that is a binary fraction, such as 0.125 s, keeps N * step / step = N)."""
    n = fft_length(int(math.ceil((duration + 10.0) / step)))
    return np.arange(n + 1) * step
