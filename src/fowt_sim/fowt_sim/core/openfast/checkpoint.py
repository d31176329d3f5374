"""A checkpoint of an OpenFAST run, and the branches restarted from it.

OpenFAST writes the whole turbine's state to `ROOT.chkp` (FAST_CreateCheckpoint, 81 MB for
the ITI barge at SSN 5: SeaState's wave kinematics are most of it); FAST_Restart reads it in
a new process, which then steps on bit for bit as the unbranched run would (measured:
`tests/test_openfast_checkpoint.py`). What the plant needs beside it, and OpenFAST does not
keep, is in `ROOT.json` (this module): the outputs at the branch time, the actuators held
over the last step, the channel list, and what the checkpoint is valid for, the library
that wrote it and the prepared deck, so a branch of another deck or build is refused.

A checkpoint cannot carry the controller: a DISCON library's memory lives in the library,
a Python law in its own process. A branch's controller starts at the branch time
(`core.simulate.run_plant(start=...)`); the caller decides whether it continues a law's
state or switches a new one on there.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass
from pathlib import Path

from fowt_msgs_py.checks import InputError


class CheckpointError(InputError):
    """A checkpoint that cannot be used here; the message names it and the reason."""


@dataclass
class Checkpoint:
    root: str                   # ROOT.chkp (OpenFAST's), ROOT.json (this record)
    time: float                 # s: the branch time
    step: int                   # plant steps done at `time`
    row: list                   # OpenFAST's outputs at `time`, channel order
    channels: list
    dt: float                   # s: the deck's glue step
    dt_out: float
    tmax: float
    previous_wave: float        # m: Wave1Elev one plant step earlier (its rate)
    actuators: list             # beta deg, tau kN*m, beta rate deg/s held over the last step
    library: str                # sha256 of the library that wrote it
    deck: str                   # fingerprint of the prepared deck (deck.fingerprint)
    out: str                    # the trunk's .out, whose rows up to `time` a branch's starts with

    @property
    def record(self) -> Path:
        return Path(self.root + ".json")

    def save(self) -> None:
        # JSON writes a float as its repr, which reads back to the same double
        self.record.write_text(json.dumps(asdict(self)))


def file_sha256(path: str | Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def load(root: str | Path) -> Checkpoint:
    """The checkpoint at ROOT (ROOT.chkp and ROOT.json), or CheckpointError naming the file."""
    root = str(Path(root).resolve())
    record = Path(root + ".json")
    if not Path(root + ".chkp").is_file():
        raise CheckpointError(f"{root}.chkp: no OpenFAST checkpoint there")
    try:
        return Checkpoint(**json.loads(record.read_text()))
    except OSError as exc:
        raise CheckpointError(f"{record}: cannot read the checkpoint's record ({exc.strerror})") from None
    except (ValueError, TypeError) as exc:
        raise CheckpointError(f"{record}: not a checkpoint record of this version ({exc})") from None


def check(checkpoint: Checkpoint, library: str, deck: str) -> None:
    """Refuse a checkpoint of another OpenFAST build or another prepared deck."""
    if checkpoint.library != library:
        raise CheckpointError(f"{checkpoint.root}.chkp: written by another OpenFAST library "
                              f"(sha256 {checkpoint.library[:12]}, this one {library[:12]}); restart "
                              "needs the build that wrote it")
    if checkpoint.deck != deck:
        raise CheckpointError(f"{checkpoint.root}.chkp: written for another deck, sea, wind or duration "
                              f"(deck fingerprint {checkpoint.deck[:12]}, this run's {deck[:12]})")


def branch_out(checkpoint: Checkpoint, target: Path) -> None:
    """The branch's .out as OpenFAST will append to it: the trunk's header and its rows up
    to the branch time (OpenFAST's restart appends the rows after it)."""
    try:
        lines = Path(checkpoint.out).read_text().splitlines(keepends=True)
    except OSError as exc:
        raise CheckpointError(f"{checkpoint.out}: the trunk's output file cannot be read "
                              f"({exc.strerror})") from None
    kept, reached = [], False
    for line in lines:
        time = _row_time(line)
        if time is not None and time > checkpoint.time + 0.5 * checkpoint.dt:
            break
        reached = reached or (time is not None and abs(time - checkpoint.time) < 0.5 * checkpoint.dt)
        kept.append(line)
    if not reached:
        raise CheckpointError(f"{checkpoint.out}: the trunk's output does not reach the branch time "
                              f"{checkpoint.time:g} s (is the trunk still running?)")
    target.write_text("".join(kept))


def _row_time(line: str) -> float | None:
    """The time of an output row; None for a header line."""
    first = line.split(maxsplit=1)[:1]
    try:
        return float(first[0]) if first else None
    except ValueError:
        return None
