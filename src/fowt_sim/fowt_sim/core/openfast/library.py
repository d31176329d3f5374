"""ctypes binding of OpenFAST's glue library (`libopenfastlib.so`, v5.0.0's C interface).

Only the child process of `core.openfast.plant` loads it (`core.openfast.child`): the glue
keeps one turbine in Fortran module globals, and a fatal error on some paths calls Fortran
`EXIT`, which ends the process that loaded the library. pyOpenFAST is not on PyPI, and the
interface is eight calls, so the binding is written here.

Sequence (FAST_Library.h): FAST_AllocateTurbines, FAST_Sizes (reads the deck), FAST_Start
(outputs at t = 0), FAST_Update per glue step (the inputs act over the step to the next),
FAST_End with StopTheProgram false (true calls EXIT), FAST_DeallocateTurbines;
FAST_CreateCheckpoint and FAST_Restart (in a new process, in place of FAST_Sizes/FAST_Start)
for the branches of `checkpoint`. Strings are
fixed-size char buffers; an error status at or above the deck's abort level is fatal.
"""

from __future__ import annotations

import ctypes
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fowt_msgs_py.checks import InputError

VERSION = "5.0.0"
# The cache key of tools/build_openfast.sh: version, build type, precision, the flag that
# lets ServoDyn take external pitch and torque (PCMode/VSContrl 4; OpenFAST issue 3143).
BUILD_KEY = f"{VERSION}-release-double-labview"
ENV_LIBRARY = "FOWT_OPENFAST_LIB"

MSG_LEN = 1025              # INTERFACE_STRING_LENGTH
CHANNEL_LEN = 20            # CHANNEL_LENGTH
MAX_OUTPUTS = 4000          # MAXIMUM_OUTPUTS
N_INPUTS = 51               # NumFixedInputs
ERR_WARN, ERR_FATAL = 2, 4
# indices of InputAry (FAST_SetExternalInputs)
IN_GEN_TORQUE, IN_ELEC_POWER, IN_PITCH = 0, 1, slice(4, 7)


class LibraryMissing(InputError):
    """No OpenFAST library where one was looked for; the message says how to build it."""


class FastError(RuntimeError):
    """OpenFAST reported an error at or above its abort level; the message is OpenFAST's."""


def cache_dir() -> Path:
    """Where `make openfast` keeps the build, shared by every clone on the machine."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "fowt" / "openfast" / BUILD_KEY


def find_library(path: str | None = None) -> Path:
    """The library: `path`, else $FOWT_OPENFAST_LIB, else the `make openfast` cache."""
    candidate = Path(path or os.environ.get(ENV_LIBRARY) or cache_dir() / "lib" / "libopenfastlib.so")
    if not candidate.is_file():
        raise LibraryMissing(f"no OpenFAST library at {candidate}: build it once with `make openfast` "
                             f"(OpenFAST {VERSION}, cached for every clone), or set {ENV_LIBRARY}")
    return candidate


def one_line(raw: bytes) -> str:
    """OpenFAST's message (NUL-terminated, lines joined by newlines) as one line."""
    text = raw.split(b"\0", 1)[0].decode(errors="replace")
    return " / ".join(part.strip() for part in text.splitlines() if part.strip())


@dataclass
class Sizes:
    abort_level: int
    dt: float               # glue step [s]
    dt_out: float
    tmax: float
    channels: list[str]     # "Time" first, then the OutLists in output order


class FastLibrary:
    """One turbine of a loaded glue library (the process's only one)."""

    def __init__(self, path: str | Path):
        self.lib = ctypes.CDLL(str(path))
        self._turbine = ctypes.c_int(0)
        self._err = ctypes.c_int(0)
        self._msg = ctypes.create_string_buffer(MSG_LEN)
        self._inputs = np.zeros(N_INPUTS)
        self._outputs = None
        self.sizes: Sizes | None = None
        self.warnings: list[str] = []

    def _check(self, what: str) -> None:
        status = self._err.value
        message = one_line(self._msg.raw)
        limit = self.sizes.abort_level if self.sizes else ERR_FATAL
        if status >= limit:
            raise FastError(f"{what}: {message}" if message else f"{what}: error status {status}")
        if status >= ERR_WARN and message:
            self.warnings.append(message)

    def open(self, fst: str | Path) -> Sizes:
        """Allocate one turbine and read the deck (FAST_Sizes)."""
        n = ctypes.c_int(1)
        self.lib.FAST_AllocateTurbines(ctypes.byref(n), ctypes.byref(self._err), self._msg)
        self._check("FAST_AllocateTurbines")
        name = ctypes.create_string_buffer(str(fst).encode(), MSG_LEN)
        abort, n_outs = ctypes.c_int(0), ctypes.c_int(0)
        dt, dt_out, tmax = ctypes.c_double(0), ctypes.c_double(0), ctypes.c_double(0)
        names = ctypes.create_string_buffer(CHANNEL_LEN * MAX_OUTPUTS + 1)
        self.lib.FAST_Sizes(ctypes.byref(self._turbine), name, ctypes.byref(abort), ctypes.byref(n_outs),
                            ctypes.byref(dt), ctypes.byref(dt_out), ctypes.byref(tmax),
                            ctypes.byref(self._err), self._msg, names, None, None)
        self._check("FAST_Sizes")
        raw = names.raw[:CHANNEL_LEN * n_outs.value].decode(errors="replace")
        channels = [raw[i:i + CHANNEL_LEN].strip() for i in range(0, len(raw), CHANNEL_LEN)]
        self.sizes = Sizes(abort.value, dt.value, dt_out.value, tmax.value, channels)
        self._outputs = np.zeros(n_outs.value)
        return self.sizes

    def checkpoint(self, root: str) -> None:
        """FAST_CreateCheckpoint: the turbine's whole state into ROOT.chkp."""
        name = ctypes.create_string_buffer(str(root).encode(), MSG_LEN)
        self.lib.FAST_CreateCheckpoint(ctypes.byref(self._turbine), name, ctypes.byref(self._err), self._msg)
        self._check("FAST_CreateCheckpoint")

    def restart(self, root: str, sizes: Sizes, row: np.ndarray) -> int:
        """Allocate one turbine restored from ROOT.chkp (FAST_Restart), its outputs `row` (the
        checkpoint's record: FAST_Restart gives no outputs and no channel names); returns the
        glue steps done."""
        n = ctypes.c_int(1)
        self.lib.FAST_AllocateTurbines(ctypes.byref(n), ctypes.byref(self._err), self._msg)
        self._check("FAST_AllocateTurbines")
        # FAST_Restart, unlike FAST_Sizes, skips NWTC_Init, whose SetConstants sets pi, D2R and
        # the IEEE NaN in module variables: left at zero, the first step after a restart fails
        # to converge (measured). Module procedures are exported under gfortran's names.
        getattr(self.lib, "__nwtc_num_MOD_setconstants")()
        name = ctypes.create_string_buffer(str(root).encode(), MSG_LEN)
        abort, n_outs, dt, steps = ctypes.c_int(0), ctypes.c_int(0), ctypes.c_double(0), ctypes.c_int(0)
        self.lib.FAST_Restart(ctypes.byref(self._turbine), name, ctypes.byref(abort), ctypes.byref(n_outs),
                              ctypes.byref(dt), ctypes.byref(steps), ctypes.byref(self._err), self._msg)
        self._check("FAST_Restart")
        if n_outs.value != len(sizes.channels) or dt.value != sizes.dt:
            raise FastError(f"FAST_Restart: {root}.chkp has {n_outs.value} outputs at DT {dt.value:g} s, "
                            f"its record {len(sizes.channels)} at {sizes.dt:g} s")
        self.sizes = Sizes(abort.value, dt.value, sizes.dt_out, sizes.tmax, sizes.channels)
        self._outputs = np.array(row, dtype=float)
        return steps.value

    def _call(self, fn, *extra) -> np.ndarray:
        n_in, n_out = ctypes.c_int(N_INPUTS), ctypes.c_int(len(self._outputs))
        fn(ctypes.byref(self._turbine), ctypes.byref(n_in), ctypes.byref(n_out),
           self._inputs.ctypes.data_as(ctypes.POINTER(ctypes.c_double)),
           self._outputs.ctypes.data_as(ctypes.POINTER(ctypes.c_double)),
           *extra, ctypes.byref(self._err), self._msg)
        return self._outputs

    def start(self) -> np.ndarray:
        """Outputs at t = 0 (FAST_Start); "Time" is index 0."""
        out = self._call(self.lib.FAST_Start)
        self._check("FAST_Start")
        return out

    def update(self, generator_torque: float, electrical_power: float, blade_pitch: float) -> np.ndarray:
        """One glue step with these inputs held over it [N*m, W, rad collective]; the outputs
        at its end. Past TMax OpenFAST steps no more: that is an error here."""
        self._inputs[IN_GEN_TORQUE] = generator_torque
        self._inputs[IN_ELEC_POWER] = electrical_power
        self._inputs[IN_PITCH] = blade_pitch
        end_early = ctypes.c_bool(False)
        t_before = self._outputs[0]
        out = self._call(self.lib.FAST_Update, ctypes.byref(end_early))
        self._check("FAST_Update")
        if out[0] <= t_before:
            raise FastError(f"FAST_Update: no step past t = {t_before:g} s "
                            f"({one_line(self._msg.raw) or 'TMax reached'})")
        return out

    def close(self) -> None:
        """FAST_End (the output files completed; StopTheProgram false: no EXIT) and free."""
        stop = ctypes.c_bool(False)
        self.lib.FAST_End(ctypes.byref(self._turbine), ctypes.byref(stop))
        self.lib.FAST_DeallocateTurbines(ctypes.byref(self._err), self._msg)
