"""The process that holds OpenFAST: `python -m fowt_sim.core.openfast.child LIB FST GEN_EFF
[ROOT]` (with ROOT: restarted from the checkpoint there, `checkpoint`, in place of reading FST).

It loads the library (one turbine per process: the glue's state is Fortran module globals,
and a fatal error may call Fortran EXIT, which ends this process, never its parent), then
serves the parent (`core.openfast.process.OpenFastProcess`) over its stdin and stdout, which
it first moves aside: OpenFAST's console output (Fortran unit 6) and Python's own then go
to the log file the parent opened as stderr.

Frames (`protocol`): the parent sends STEP (n glue steps with one generator torque [N*m]
and collective pitch [rad]), CHECKPOINT (write one at ROOT) or END; the child answers
OUTPUTS (the outputs after the last glue step and the wall time the glue steps took),
CHECKPOINT when written, WARNING lines, FATAL with OpenFAST's message, or DONE once
FAST_End has completed the output files. Stop signals are ignored:
the parent ends this process (closing the pipe, END, or its own death: PR_SET_PDEATHSIG).
"""

from __future__ import annotations

import json
import math
import os
import signal
import sys
import time

import numpy as np

from . import checkpoint, protocol
from .library import FastError, FastLibrary, Sizes

RPM_TO_RAD_S = math.pi / 30.0


def _serve(fast: FastLibrary, outputs, reader, writer, gen_eff: float) -> None:
    sizes = fast.sizes
    gen_speed = sizes.channels.index("GenSpeed")      # rpm, for the electrical power input
    protocol.send(writer, protocol.READY, json.dumps(
        {"dt": sizes.dt, "dt_out": sizes.dt_out, "tmax": sizes.tmax, "channels": sizes.channels}).encode()
        + outputs.tobytes())
    reported = 0
    while True:
        kind, payload = protocol.receive(reader)
        if kind in (None, protocol.END):
            return
        if kind == protocol.CHECKPOINT:
            start = time.perf_counter()
            fast.checkpoint(payload.decode())
            protocol.send(writer, protocol.CHECKPOINT, protocol.TIME_FORMAT.pack(time.perf_counter() - start))
            continue
        n_steps, torque, pitch = protocol.STEP_FORMAT.unpack(payload)
        start = time.perf_counter()
        for _ in range(n_steps):
            power = torque * outputs[gen_speed] * RPM_TO_RAD_S * gen_eff
            outputs = fast.update(torque, power, pitch)
        busy = time.perf_counter() - start
        for line in fast.warnings[reported:]:
            protocol.send(writer, protocol.WARNING, line.encode())
        reported = len(fast.warnings)
        protocol.send(writer, protocol.OUTPUTS, protocol.TIME_FORMAT.pack(busy) + outputs.tobytes())


def _begin(fast: FastLibrary, fst: str, restart: list) -> np.ndarray:
    """The outputs at the start: t = 0 of the deck, or the checkpoint's time."""
    if not restart:
        fast.open(fst)
        return fast.start()
    record = checkpoint.load(restart[0])
    fast.restart(record.root, Sizes(0, record.dt, record.dt_out, record.tmax, record.channels), record.row)
    return np.array(record.row)


def main(argv=None) -> int:
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
    library, fst, gen_eff, *restart = argv or sys.argv[1:]
    reader, writer = os.fdopen(os.dup(0), "rb", buffering=0), os.fdopen(os.dup(1), "wb", buffering=0)
    os.dup2(2, 0)
    os.dup2(2, 1)       # Fortran's unit 6 and print() into the log, not into the frames
    fast = FastLibrary(library)
    try:
        _serve(fast, _begin(fast, fst, restart), reader, writer, float(gen_eff))
    except (FastError, checkpoint.CheckpointError) as exc:
        print(f"fowt: {exc}", flush=True)
        protocol.send(writer, protocol.FATAL, str(exc).encode())
        return 1
    except BrokenPipeError:
        return 1
    fast.close()
    protocol.send(writer, protocol.DONE, b"")
    return 0


if __name__ == "__main__":
    sys.exit(main())
