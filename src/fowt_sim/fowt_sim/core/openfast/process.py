"""The child process that holds OpenFAST, seen from its parent: started with the library and
the run's .fst, one frame pair a plant step (`protocol`; the child is `child`), its end. A
fatal OpenFAST error, or the child's death, is an OpenFastError with OpenFAST's own message."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np

from ...child_process import popen
from . import protocol
from .outfile import OpenFastError


class OpenFastProcess:
    """The child holding OpenFAST, and its frames (`protocol`)."""

    def __init__(self, library: Path, fst: Path, gen_eff: float, log: Path, restart: str | None = None):
        self.log = log
        # The .fst by its name in its folder: OpenFAST's output root is then relative, and a
        # branch restarted in a folder of its own writes its .out there, not the trunk's.
        argv = [sys.executable, "-m", "fowt_sim.core.openfast.child", str(library), fst.name, repr(gen_eff),
                *([restart] if restart else [])]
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

    def checkpoint(self, root: str) -> float:
        """OpenFAST's checkpoint at ROOT.chkp; the wall seconds it took."""
        try:
            protocol.send(self.proc.stdin, protocol.CHECKPOINT, root.encode())
            self.proc.stdin.flush()
        except BrokenPipeError:
            raise OpenFastError(self._died("writing a checkpoint")) from None
        (busy,) = protocol.TIME_FORMAT.unpack(self._expect(protocol.CHECKPOINT, "writing a checkpoint"))
        return busy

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
