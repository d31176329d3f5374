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

import functools
import math
from pathlib import Path

import numpy as np

from ..actuators import ActuatorLimits, HeldActuators
from ..params import ModelParams
from ..realtime import TimingStats
from ..schema import STATE_NAMES
from . import checkpoint
from .checkpoint import Checkpoint
from .deck import DeckError, check_step, deck_dt, find_fst, prepare
from .library import find_library
from .options import OpenFastConfig
from .outfile import CHANNEL_MAP
from .process import OpenFastProcess

# state name -> (OpenFAST channel, factor to the paper's unit)
OUTPUTS = {
    **{dof: (CHANNEL_MAP[dof][0], 1.0) for dof in ("surge", "sway", "heave", "roll", "pitch", "yaw")},
    "surge_rate": ("PtfmTVxi", 1.0), "sway_rate": ("PtfmTVyi", 1.0), "heave_rate": ("PtfmTVzi", 1.0),
    "roll_rate": ("PtfmRVxi", 1.0), "pitch_rate": ("PtfmRVyi", 1.0), "yaw_rate": ("PtfmRVzi", 1.0),
    "rotor": ("RotSpeed", 1.0), "rotor_rate": ("RotAccel", 1.0 / 6.0),
}

@functools.lru_cache(maxsize=4)
def library_sha256(path: Path) -> str:
    """What a checkpoint names as the build that wrote it (28 MB: hashed once a process)."""
    return checkpoint.file_sha256(path)


class OpenFastPlant(HeldActuators):
    """Step OpenFAST in absolute paper units (m, deg, rpm, m/s, deg, kN*m), like Plant.

    `params` gives the operating point; its actuator limits (the paper's design ranges of the
    linear model, blade pitch 8 +/- 8 deg) are not applied unless `apply_limits`: OpenFAST
    models the turbine, whose controller limits its own commands (ROSCO pitches to 30 deg and
    more in a storm; ServoDyn, given the same library, clips nothing). `duration` [s] is the
    run's length (OpenFAST needs its TMax in advance). `restart`: a checkpoint (`checkpoint`,
    of the same deck, sea, wind and duration) the run branches from: it begins at its time."""

    own_disturbance = True      # the sea and the wind are OpenFAST's, not step()'s arguments

    def __init__(self, params: ModelParams, config: OpenFastConfig, dt: float, duration: float,
                 apply_limits: bool = False, restart: Checkpoint | None = None):
        if not (duration > 0 and math.isfinite(duration)):
            raise DeckError(f"duration: OpenFAST needs the run's length in advance (> 0 s), not {duration}")
        library = find_library(config.library)
        check_step("dt", dt, deck_dt(config.deck), find_fst(config.deck)[0])
        # absolute: OpenFAST's process runs in the deck's folder (the deck's relative names)
        run_dir = Path(config.run_dir).resolve()
        prepared = prepare(config.deck, run_dir, tmax=duration + dt, dt_out=dt, sea=config.sea,
                           wind=config.wind, control=config.control)
        self.params, self.op, self.dt, self.apply_limits = params, params.operating_point, dt, apply_limits
        self.limits = ActuatorLimits.from_params(params)
        self.glue_steps = int(round(dt / prepared.dt))
        self.fst, self.out_path = prepared.fst, prepared.fst.with_suffix(".out")
        self.heading = prepared.heading
        self.library, self.deck_fingerprint = library, prepared.fingerprint
        if restart is not None:
            self._branch(restart, dt)
        self.process = OpenFastProcess(library, prepared.fst, prepared.gen_eff, run_dir / "openfast.log",
                                       restart.root if restart else None)
        channels = self.process.info["channels"]
        self._rows = [channels.index(OUTPUTS[name][0]) for name in STATE_NAMES]
        self._scale = np.array([OUTPUTS[name][1] for name in STATE_NAMES])
        self._wave, self._wind = channels.index("Wave1Elev"), channels.index("Wind1VelX")
        self.step_ms = TimingStats()        # OpenFAST's own wall time per glue step [ms]
        self.step_count = 0
        self.reset_actuators(self.op["blade_pitch"], self.op["generator_torque"])
        self._row = self.process.first
        self._previous_wave = self._row[self._wave]
        if restart is not None:
            self.step_count, self._previous_wave = restart.step, restart.previous_wave
            self.beta, self.tau, self.beta_rate = restart.actuators

    def _branch(self, restart: Checkpoint, dt: float) -> None:
        """A branch's checks before OpenFAST starts, and its .out begun with the trunk's rows."""
        checkpoint.check(restart, library_sha256(self.library), self.deck_fingerprint)
        if abs(restart.step * dt - restart.time) > 1e-9 * max(1.0, restart.time):
            raise checkpoint.CheckpointError(f"{restart.root}.chkp: its time {restart.time:g} s is not a "
                                             f"whole number of plant steps of {dt:g} s")
        checkpoint.branch_out(restart, self.out_path)

    def checkpoint(self, root: str | Path) -> Checkpoint:
        """OpenFAST's checkpoint at ROOT.chkp now (at `time`), its record at ROOT.json; the
        branches restart from it (`restart=`). `checkpoint_s`: the wall time it took."""
        root = str(Path(root).resolve())
        self.checkpoint_s = self.process.checkpoint(root)
        info = self.process.info
        record = Checkpoint(root, self.time, self.step_count, self._row.tolist(), info["channels"],
                            info["dt"], info["dt_out"], info["tmax"], float(self._previous_wave),
                            [self.beta, self.tau, self.beta_rate], library_sha256(self.library),
                            self.deck_fingerprint, str(self.out_path))
        record.save()
        return record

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
