"""OpenFAST as a plant: the same step interface and outputs as `core.plant.Plant`.

`OpenFastPlant` prepares the run's deck (`deck.prepare`), starts the child process that
holds the library (`child`; one turbine per process, and a fatal OpenFAST error ends that
process, never this one) and exchanges one frame pair per plant step: the command held over
[t_k, t_k+1) out, the outputs at t_k+1 back. A plant step of `dt` is dt / DT glue steps of
the deck, with the same command (the deck's DT must divide dt).

Outputs, as `Plant.outputs()` gives them (STATE_NAMES order, the paper's units): the
platform displacements and their rates (ElastoDyn's PtfmTVxi..zi [m/s] and the platform's
angular velocity PtfmRVxi..zi [deg/s] in the inertial frame: equal to the Euler-angle
rates at small angles), rotor speed [rpm] and its rate (RotAccel, deg/s^2 / 6 = rpm/s).
The sea and the wind are OpenFAST's own, read at initialisation: `disturbance()` gives them
as OpenFAST reports them at t_k (Wave1Elev, its rate by the backward difference over the
step, Wind1VelX); the wave and wind arguments of `step()` are not used.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...child_process import popen
from ..actuators import ActuatorLimits, HeldActuators
from ..params import ModelParams
from ..realtime import TimingStats
from ..schema import STATE_NAMES
from . import protocol
from .deck import (
    DEFAULT_DECK,
    Control,
    DeckError,
    Sea,
    Wind,
    check_step,
    deck_dt,
    find_fst,
    prepare,
    series_grid,
)
from .library import find_library
from .outfile import CHANNEL_MAP, OpenFastError

# state name -> (OpenFAST channel, factor to the paper's unit)
OUTPUTS = {
    **{dof: (CHANNEL_MAP[dof][0], 1.0) for dof in ("surge", "sway", "heave", "roll", "pitch", "yaw")},
    "surge_rate": ("PtfmTVxi", 1.0), "sway_rate": ("PtfmTVyi", 1.0), "heave_rate": ("PtfmTVzi", 1.0),
    "roll_rate": ("PtfmRVxi", 1.0), "pitch_rate": ("PtfmRVyi", 1.0), "yaw_rate": ("PtfmRVzi", 1.0),
    "rotor": ("RotSpeed", 1.0), "rotor_rate": ("RotAccel", 1.0 / 6.0),
}
SEA_STEP = 0.125            # s: the elevation series' WaveDT (SeaState recommends 0.1-1; a
                            # binary fraction keeps its FFT length exact: deck.series_grid)
WIND_STEP = 0.05            # s: the hub-wind series' step (InflowWind interpolates linearly)
SEAS = ("series", "jonswap", "deck")
WINDS = ("scenario", "deck")


@dataclass
class OpenFastConfig:
    """Where and how a run of OpenFAST is made (the deck as in `deck.prepare`)."""

    deck: str
    run_dir: str
    library: str | None = None
    sea: Sea = field(default_factory=Sea)
    wind: Wind = field(default_factory=Wind)
    control: Control = field(default_factory=Control)


def add_plant_arguments(parser: argparse.ArgumentParser) -> None:
    """--plant and the OpenFAST options, the same for `fowt simulate`, `fowt launch`, `fowt experiment`."""
    g = parser.add_argument_group("OpenFAST as the plant")
    g.add_argument("--plant", choices=("linear", "openfast"), default="linear",
                   help="linear: the paper's model (default); openfast: OpenFAST itself (build it once "
                        "with `make openfast`), with its own sea and wind")
    g.add_argument("--deck", default=None, metavar="DIR",
                   help="OpenFAST deck: a folder holding one .fst, or a .fst (default: the bundled "
                        "ITI barge deck of the reference run)")
    g.add_argument("--openfast-sea", choices=SEAS, default="series",
                   help="series: the scenario's wave elevation (WaveMod 5, default); jonswap: its "
                        "Hs/Tp/gamma/heading/seed to SeaState (WaveMod 2); deck: the deck's sea")
    g.add_argument("--openfast-wind", choices=WINDS, default="scenario",
                   help="scenario: the run's wind (default); deck: the deck's")
    g.add_argument("--openfast-run-dir", default=None, metavar="DIR",
                   help="folder for the run's deck and OpenFAST's own output (.out, .sum, log; "
                        "default: openfast-<date>-<pid> here)")


def default_run_dir() -> Path:
    return Path.cwd() / f"openfast-{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}"


def resolve_plant_arguments(args, linear_dt: float = 0.01) -> None:
    """Fill in what --plant openfast leaves open: the deck (its .fst, absolute), `dt` (the
    deck's DT unless given, and then a multiple of it) and the run folder (absolute). A bad
    deck or step raises DeckError naming the flag, a missing library LibraryMissing (which
    names `make openfast`): before anything starts."""
    if args.plant != "openfast":
        args.dt = linear_dt if args.dt is None else args.dt
        return
    find_library()
    try:
        args.deck = str(find_fst(args.deck or DEFAULT_DECK)[0])
        step = deck_dt(args.deck)
    except DeckError as exc:
        raise DeckError(f"--deck: {exc}") from None
    args.dt = step if args.dt is None else args.dt
    check_step("--dt", args.dt, step, Path(args.deck))
    args.openfast_run_dir = str(Path(args.openfast_run_dir or default_run_dir()).resolve())


def config_from_args(args, scenario, duration: float, control: Control | None = None) -> OpenFastConfig:
    """The OpenFastConfig of resolved --plant openfast arguments and the run's scenario."""
    sea, wind = sea_and_wind(scenario, duration, args.openfast_sea, args.openfast_wind)
    return OpenFastConfig(args.deck, args.openfast_run_dir, None, sea, wind, control or Control())


def sea_and_wind(scenario, duration: float, sea: str = "series", wind: str = "scenario") -> tuple[Sea, Wind]:
    """What OpenFAST gets of a `core.scenario.Scenario`. sea: series (the scenario's own
    elevation, as the disturbance node would publish it: WaveMod 5), jonswap (its Hs, Tp,
    gamma, heading and seed to SeaState's own synthesis: WaveMod 2) or deck (the deck's sea);
    wind: scenario (steady, or the hub wind series when it has steps, turbulence or a file)
    or deck."""
    config = scenario.config
    if sea == "series":
        t = series_grid(duration, SEA_STEP)
        elevation = np.array([scenario.wave(ti)[0] for ti in t])
        sea_in = Sea("series", heading=config.heading, time=t, elevation=elevation)
    elif sea == "jonswap":
        hs, tp, gamma = scenario.sea()
        sea_in = Sea("jonswap", hs, tp, gamma, config.heading, config.seed)
    else:
        sea_in = Sea("deck")
    if wind == "deck":
        wind_in = Wind("deck")
    elif config.wind_steps or config.turbulence or config.wind_file:
        t = series_grid(duration, WIND_STEP)
        wind_in = Wind("series", time=t, series=np.array([scenario.wind(ti) for ti in t]))
    else:
        wind_in = Wind("steady", speed=config.wind)
    return sea_in, wind_in


class OpenFastProcess:
    """The child holding OpenFAST, and its frames (`protocol`)."""

    def __init__(self, library: Path, fst: Path, gen_eff: float, log: Path):
        self.log = log
        argv = [sys.executable, "-m", "fowt_sim.core.openfast.child", str(library), str(fst), repr(gen_eff)]
        with open(log, "wb") as stream:
            pipes = dict(stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=stream, cwd=fst.parent)
            if threading.current_thread() is threading.main_thread():
                self.proc = popen(argv, death_signal=signal.SIGKILL, **pipes)
            else:
                # A pool's worker thread (Dask): the kernel's death signal would follow that
                # thread, not the process. The child ends anyway when this process does: it
                # reads its next frame from the pipe, and an end of file ends it.
                self.proc = subprocess.Popen(argv, start_new_session=True, **pipes)
        self.warnings: list[str] = []
        header = self._expect(protocol.READY, "starting")
        text, _, row = header.partition(b"}")
        self.info = json.loads(text + b"}")
        self.first = np.frombuffer(row, dtype=float).copy()

    def _expect(self, kind: bytes, doing: str) -> bytes:
        while True:
            got, payload = protocol.receive(self.proc.stdout)
            if got == protocol.WARNING:
                self.warnings.append(payload.decode(errors="replace"))
                continue
            if got == kind:
                return payload
            if got == protocol.FATAL:
                self.proc.wait()
                raise OpenFastError(f"OpenFAST: {payload.decode(errors='replace')} (log: {self.log})")
            raise OpenFastError(self._died(doing))

    def _died(self, doing: str) -> str:
        status = self.proc.wait()
        lines = [ln.strip() for ln in self.log.read_text(errors="replace").splitlines() if ln.strip()]
        said = next((ln for ln in reversed(lines) if "error" in ln.lower()), lines[-1] if lines else "")
        return (f"OpenFAST ended while {doing} (exit status {status})"
                + (f": {said}" if said else "") + f" (log: {self.log})")

    def step(self, n_steps: int, torque_nm: float, pitch_rad: float) -> tuple[float, np.ndarray]:
        """(wall seconds the glue steps took, outputs after them)."""
        try:
            frame = protocol.STEP_FORMAT.pack(n_steps, torque_nm, pitch_rad)
            protocol.send(self.proc.stdin, protocol.STEP, frame)
            self.proc.stdin.flush()
        except BrokenPipeError:
            raise OpenFastError(self._died("stepping")) from None
        payload = self._expect(protocol.OUTPUTS, "stepping")
        (busy,) = protocol.TIME_FORMAT.unpack_from(payload)
        return busy, np.frombuffer(payload, dtype=float, offset=protocol.TIME_FORMAT.size)

    def close(self, timeout: float = 60.0) -> None:
        """END (OpenFAST completes its output files), then the process is gone."""
        if self.proc.poll() is None:
            try:
                protocol.send(self.proc.stdin, protocol.END, b"")
                self.proc.stdin.close()
                self._expect(protocol.DONE, "closing")
            except (BrokenPipeError, OpenFastError):
                pass
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.proc.stdout.close()


class OpenFastPlant(HeldActuators):
    """Step OpenFAST in absolute paper units (m, deg, rpm, m/s, deg, kN*m), like Plant.

    `params` gives the operating point and the actuator limits (applied as Plant does);
    `duration` [s] is the run's length (OpenFAST needs its TMax in advance)."""

    own_disturbance = True      # the sea and the wind are OpenFAST's, not step()'s arguments

    def __init__(self, params: ModelParams, config: OpenFastConfig, dt: float, duration: float,
                 apply_limits: bool = True):
        if not (duration > 0 and math.isfinite(duration)):
            raise DeckError(f"duration: OpenFAST needs the run's length in advance (> 0 s), not {duration}")
        library = find_library(config.library)
        check_step("dt", dt, deck_dt(config.deck), find_fst(config.deck)[0])
        run_dir = Path(config.run_dir)
        prepared = prepare(config.deck, run_dir, tmax=duration + dt, dt_out=dt, sea=config.sea,
                           wind=config.wind, control=config.control)
        self.params, self.op, self.dt, self.apply_limits = params, params.operating_point, dt, apply_limits
        self.limits = ActuatorLimits.from_params(params)
        self.glue_steps = int(round(dt / prepared.dt))
        self.fst, self.out_path = prepared.fst, prepared.fst.with_suffix(".out")
        self.heading = prepared.heading
        self.process = OpenFastProcess(library, prepared.fst, prepared.gen_eff, run_dir / "openfast.log")
        channels = self.process.info["channels"]
        self._rows = [channels.index(OUTPUTS[name][0]) for name in STATE_NAMES]
        self._scale = np.array([OUTPUTS[name][1] for name in STATE_NAMES])
        self._wave, self._wind = channels.index("Wave1Elev"), channels.index("Wind1VelX")
        self.step_ms = TimingStats()        # OpenFAST's own wall time per glue step [ms]
        self.step_count = 0
        self.reset_actuators(self.op["blade_pitch"], self.op["generator_torque"])
        self._row = self.process.first
        self._previous_wave = self._row[self._wave]

    @property
    def time(self) -> float:
        return self.step_count * self.dt

    @property
    def openfast_time(self) -> float:
        """OpenFAST's own clock [s] (equal to `time` at every plant step)."""
        return float(self._row[0])

    def outputs(self) -> np.ndarray:
        """y_k in absolute paper units (STATE_NAMES order)."""
        return self._row[self._rows] * self._scale

    def output(self, name: str) -> float:
        return float(self.outputs()[STATE_NAMES.index(name)])

    def channel(self, name: str) -> float:
        """Any channel of the deck's OutLists at t_k, in OpenFAST's unit."""
        return float(self._row[self.process.info["channels"].index(name)])

    def disturbance(self) -> tuple[float, float, float, float]:
        """(wave elevation m, its rate m/s, heading deg, hub wind m/s) at t_k, as OpenFAST has them."""
        eta = float(self._row[self._wave])
        rate = (eta - self._previous_wave) / self.dt if self.step_count else 0.0
        return eta, rate, self.heading, float(self._row[self._wind])

    def step(self, wave_elevation: float, wave_heading: float, wind_speed: float,
             blade_pitch: float, generator_torque: float) -> int:
        """Advance one dt with the command held (the disturbance arguments are not used:
        OpenFAST has its own sea and wind); returns the actuator-limit flag word."""
        blade_pitch, generator_torque = self.hold(blade_pitch, generator_torque, self.dt)
        self._previous_wave = self._row[self._wave]
        busy, self._row = self.process.step(self.glue_steps, generator_torque * 1e3,   # kN*m -> N*m
                                            math.radians(blade_pitch))
        self.step_ms.add(busy * 1e3 / self.glue_steps)
        self.step_count += 1
        return self.last_flags

    def diagnostics(self) -> dict:
        """OpenFAST's own wall time per glue step [ms] (the /diagnostics entries)."""
        s = self.step_ms.summary()
        return {"openfast_step_p50_ms": s["p50"], "openfast_step_p99_ms": s["p99"],
                "openfast_step_max_ms": s["max"], "openfast_glue_steps": self.step_ms.count * self.glue_steps}

    def close(self) -> None:
        self.process.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
