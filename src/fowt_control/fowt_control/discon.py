"""A Bladed-style controller library (ROSCO's libdiscon.so or any other) through ctypes. No ROS.

The library exports `DISCON(avrSWAP, aviFAIL, accINFILE, avcOUTNAME, avcMSG)`: avrSWAP a
float32 array both ways, aviFAIL an int (< 0: the call failed, avcMSG says why). The records
are filled as OpenFAST's ServoDyn fills them (Bladed manual, Appendix A; 1-based numbers
below), in SI units and radians; ROSCO's extended interface reads the platform motions from
record 1001 on.

Such a library keeps its controller in static variables: one controller per loaded file
(ROSCO refuses a second initialization: "This ROSCO dynamic library has already been
loaded"). Every Discon therefore loads its own copy of the file from a temporary directory,
so several controllers run side by side in one process, each as if alone.
"""

from __future__ import annotations

import _ctypes
import ctypes
import functools
import importlib.util
import math
import os
import platform
import re
import shutil
import sys
import tempfile
import weakref
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

from fowt_msgs_py.checks import InputError

SWAP_SIZE = 3000            # as ServoDyn's extended array: room for records 1001-1018
MESSAGE_SIZE = 1024
# Records ServoDyn sends (1-based).
STATUS, TIME, DT, PITCH_1 = 1, 2, 3, 4
PITCH_ACTUATOR = 10         # 0: position actuator (the only kind ROSCO accepts)
DEMANDED_PITCH = 11         # the previous pitch command
SHAFT_POWER, ELECTRICAL_POWER = 14, 15
GENERATOR_SPEED, ROTOR_SPEED = 20, 21
GENERATOR_TORQUE = 23       # measured, high-speed shaft
HUB_WIND = 27
PITCH_CONTROL = 28          # 0: collective
PITCH_2, PITCH_3 = 33, 34
GENERATOR_CONTACTOR = 35
MESSAGE_LENGTH, INFILE_LENGTH, OUTNAME_LENGTH = 49, 50, 51
N_BLADES = 61
PLATFORM_RECORD = 66        # where the platform motions start (1001)
NACELLE_NODDING_ACCELERATION = 83
SWAP_EXTENT = 129
PLATFORM = 1001             # displacements x y z rx ry rz, then velocities, then accelerations
PLATFORM_PITCH, PLATFORM_PITCH_RATE, PLATFORM_PITCH_ACCELERATION = PLATFORM + 4, PLATFORM + 10, PLATFORM + 16
# Records the library sets.
PITCH_COMMAND = 45          # collective blade pitch [rad]
TORQUE_COMMAND = 47         # generator torque [N*m]

WHEEL = "rosco==2.10.6"
DATA = Path(__file__).parent / "rosco"
DEFAULT_INFILE = DATA / "DISCON.IN"


class DisconError(InputError):
    """The library cannot run (not found, not loadable, refused its input, bad command)."""


@dataclass
class Measurements:
    """What the library reads, SI units and radians."""

    time: float                    # s
    generator_speed: float         # rad/s
    rotor_speed: float             # rad/s
    blade_pitch: float             # rad, applied
    generator_torque: float        # N*m, applied (high-speed shaft)
    hub_wind: float                # m/s
    platform_pitch: float          # rad
    platform_pitch_rate: float     # rad/s
    platform_pitch_acceleration: float  # rad/s^2 (also the nacelle nodding acceleration)


def default_library() -> Path:
    """The rosco wheel's libdiscon.so (DisconError where the wheel cannot be installed or isn't)."""
    if sys.platform != "linux" or platform.machine() != "x86_64" or sys.version_info < (3, 11):
        raise DisconError(f"discon_library: the {WHEEL} wheel exists for Linux x86_64 and Python >= 3.11 "
                          f"only (here {sys.platform} {platform.machine()}, Python "
                          f"{sys.version_info.major}.{sys.version_info.minor}); give a library of your own")
    spec = importlib.util.find_spec("rosco")
    if spec is None or not spec.submodule_search_locations:
        raise DisconError(f"discon_library: rosco is not installed (pip install --no-deps {WHEEL})")
    return Path(list(spec.submodule_search_locations)[0]) / "lib" / "libdiscon.so"


def _load(library: Path, workdir: str):
    """The library's DISCON from a private copy of the file (its own static variables)."""
    if not library.is_file():
        raise DisconError(f"discon_library {library}: no such file")
    # The copy finds its dependencies (e.g. the wheel's libgfortran through an $ORIGIN rpath)
    # because the original is loaded first; it is never called.
    copy = Path(workdir) / library.name
    try:
        ctypes.CDLL(str(library.absolute()))     # a name without a slash, dlopen looks up elsewhere
        shutil.copyfile(library, copy)
        handle = ctypes.CDLL(str(copy))
    except OSError as exc:
        raise DisconError(f"discon_library {library}: cannot load it ({str(exc).splitlines()[0]})") from None
    entry = getattr(handle, "DISCON", None)
    if entry is None:
        raise DisconError(f"discon_library {library}: exports no DISCON function (not a Bladed-style "
                          "controller library)")
    # A Fortran library buffers its console writes (a libgfortran loaded by scipy before us
    # ignores GFORTRAN_UNBUFFERED_PRECONNECTED): flushed inside the redirection of each call.
    flush = getattr(handle, "_gfortran_flush_i4", None)
    if flush is not None:
        flush.argtypes, flush.restype = [ctypes.c_void_p], None
    entry.restype = None
    entry.argtypes = [ctypes.POINTER(ctypes.c_float), ctypes.POINTER(ctypes.c_int),
                      ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p]
    return handle, entry, flush


class _Console:
    """fd 1 sent elsewhere during a library call (the library writes to the process's stdout,
    which would break e.g. `fowt simulate --json`)."""

    def __init__(self, target_fd: int, flush):
        self.target, self.flush = target_fd, flush

    def __enter__(self):
        sys.stdout.flush()
        self.saved = os.dup(1)
        os.dup2(self.target, 1)

    def __exit__(self, *exc):
        if self.flush is not None:
            self.flush(None)
        os.dup2(self.saved, 1)
        os.close(self.saved)


class ConsoleLog:
    """What a library prints during its calls, one block a call: each kind of block (its
    numbers blanked) goes to `say` the first time in the process (for that `say`), later ones
    are counted, and `close()` says how often each kind came in this controller's run (ROSCO's
    wind-speed estimator repeats one 6-line warning every few seconds of a run far from its
    operating point; a comparison of controllers over seeds runs it again and again)."""

    NUMBER = re.compile(r"[-+]?\d[\d.]*(?:[eE][-+]?\d+)?")
    told: set = set()          # (say, kind) already said in this process

    def __init__(self, path: str, say):
        self.fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_TRUNC, 0o600)
        self.say, self.counts, self.first = say, Counter(), {}

    def collect(self) -> None:
        """The block written since the last collect()."""
        size = os.lseek(self.fd, 0, os.SEEK_END)
        if not size:
            return
        os.lseek(self.fd, 0, os.SEEK_SET)
        block = os.read(self.fd, size).decode(errors="replace").strip()
        os.ftruncate(self.fd, 0)
        os.lseek(self.fd, 0, os.SEEK_SET)
        if not block:
            return
        kind = self.NUMBER.sub("#", block)
        self.first.setdefault(kind, block)
        if (self.say, kind) not in self.told:
            self.told.add((self.say, kind))
            self.say(block)
        self.counts[kind] += 1

    def close(self) -> None:
        for kind, count in self.counts.items():
            line = next((ln for ln in self.first[kind].splitlines() if ln.strip("*= -")), "")
            self.say(f"said {count} time{'s' if count > 1 else ''} in this run: {line[:100]!r}")
        os.close(self.fd)


@functools.cache
def _to_stderr(library: str):
    """One `say` a library name (ConsoleLog tells each kind once per `say`)."""
    return lambda text: print(f"{library}: {text}", file=sys.stderr, flush=True)


class Discon:
    """One controller of a Bladed-style library, called once per control period `dt`.

    The first step initializes it as ServoDyn does (a status-0 call: ROSCO reads `infile` then,
    its banner and warnings are discarded, its errors come back as DisconError with the
    library's message), then makes the step's own call (status 1) at the same time;
    what the library prints during the run goes to `say` (default: stderr), once per kind
    with a count at `close()` (ConsoleLog), never to the process's stdout."""

    def __init__(self, library: str | Path | None, infile: str | Path | None, dt: float, say=None):
        self.library = Path(library) if library else default_library()
        self.infile = Path(infile) if infile else DEFAULT_INFILE
        if not self.infile.is_file():
            raise DisconError(f"discon_infile {self.infile}: no such file")
        self._dir = tempfile.mkdtemp(prefix="fowt-discon-")
        self._finalizer = weakref.finalize(self, shutil.rmtree, self._dir, True)
        try:
            self._handle, self._entry, self._flush = _load(self.library, self._dir)
        except DisconError:
            self._finalizer()
            raise
        self._swap = (ctypes.c_float * SWAP_SIZE)()
        self._fail = ctypes.c_int(0)
        self._infile = str(self.infile.resolve()).encode() + b"\0"
        self._outname = os.path.join(self._dir, "discon").encode() + b"\0"
        self._message = ctypes.create_string_buffer(MESSAGE_SIZE + 1)
        s = self._swap
        s[DT - 1] = dt
        s[PITCH_ACTUATOR - 1] = 0.0
        s[PITCH_CONTROL - 1] = 0.0
        s[GENERATOR_CONTACTOR - 1] = 1.0
        s[MESSAGE_LENGTH - 1] = MESSAGE_SIZE + 1
        s[INFILE_LENGTH - 1] = len(self._infile)
        s[OUTNAME_LENGTH - 1] = len(self._outname)
        s[N_BLADES - 1] = 3
        s[PLATFORM_RECORD - 1] = PLATFORM
        s[SWAP_EXTENT - 1] = SWAP_SIZE
        self._status = 0
        self._devnull = os.open(os.devnull, os.O_WRONLY)
        self._finalizer_fd = weakref.finalize(self, os.close, self._devnull)
        self.console = ConsoleLog(os.path.join(self._dir, "console"), say or _to_stderr(self.library.name))

    def step(self, m: Measurements) -> tuple[float, float]:
        """(collective blade pitch rad, generator torque N*m) for the measurements at m.time."""
        s = self._swap
        s[STATUS - 1] = self._status
        s[TIME - 1] = m.time
        for record in (PITCH_1, PITCH_2, PITCH_3):
            s[record - 1] = m.blade_pitch
        s[GENERATOR_SPEED - 1], s[ROTOR_SPEED - 1] = m.generator_speed, m.rotor_speed
        s[GENERATOR_TORQUE - 1] = m.generator_torque
        s[SHAFT_POWER - 1] = s[ELECTRICAL_POWER - 1] = m.generator_torque * m.generator_speed
        s[HUB_WIND - 1] = m.hub_wind
        s[PLATFORM_PITCH - 1], s[PLATFORM_PITCH_RATE - 1] = m.platform_pitch, m.platform_pitch_rate
        s[PLATFORM_PITCH_ACCELERATION - 1] = m.platform_pitch_acceleration
        s[NACELLE_NODDING_ACCELERATION - 1] = m.platform_pitch_acceleration
        if self._status == 0:
            # ServoDyn's order: an initialising call (status 0, its output unused), then the
            # first step's own call (status 1) at the same time, whose command acts from t = 0
            self._call(self._devnull)
            self._status = s[STATUS - 1] = 1
        self._call(self.console.fd)
        self.console.collect()
        pitch, torque = s[PITCH_COMMAND - 1], s[TORQUE_COMMAND - 1]
        if not (math.isfinite(pitch) and math.isfinite(torque)):
            raise DisconError(f"{self.library.name} at t={m.time:g} s: non-finite command "
                              f"(blade pitch {pitch}, generator torque {torque})")
        s[DEMANDED_PITCH - 1] = pitch
        return pitch, torque

    def _call(self, console_fd: int) -> None:
        self._fail.value = 0
        with _Console(console_fd, self._flush):
            self._entry(self._swap, ctypes.byref(self._fail), self._infile, self._outname, self._message)
        if self._fail.value < 0:
            text = self._message.value.decode(errors="replace").strip() or "no message"
            where = f"discon_infile {self.infile}" if self._status == 0 else \
                f"{self.library.name} at t={self._swap[TIME - 1]:g} s"
            raise DisconError(f"{where}: the controller refused it ({text})")

    def close(self) -> None:
        """The final call (status -1) once the controller ran; the private copy is removed."""
        if self._status == 1:
            self._status = -1
            self._swap[STATUS - 1] = -1
            try:
                self._call(self._devnull)
            except DisconError:
                pass            # the run is over: nothing left to refuse
        if self._handle is not None:
            _ctypes.dlclose(self._handle._handle)
            self._handle = self._entry = self._flush = None
            self.console.close()
        self._finalizer()
        self._finalizer_fd()
