"""Does NREL's openfast-io serve our OpenFAST files (issue 28 item 4)? Not a dependency of the
project: `pip install openfast-io==5.0.0` into the venv first, then this prints, for the
ITI barge deck and for OpenFAST's text output, whether openfast-io reads (and writes back)
what `core.openfast.deck` and `core.openfast.outfile` handle, and how its values compare.

Usage: openfast_io_check.py OUT_FILE [OUT_FILE ...]  (.out files of `fowt simulate --plant
openfast` runs, and e.g. ../shared/reference/openfast_itibarge/ITIBarge_chirp.out)
"""

from __future__ import annotations

import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from fowt_sim.core.openfast.deck import DEFAULT_DECK, find_fst
from fowt_sim.core.openfast.outfile import read_out


def first_line(exc: Exception) -> str:
    return f"{type(exc).__name__}: {str(exc).strip().splitlines()[0] if str(exc).strip() else ''}"


def deck_round_trip() -> str:
    """Read the bundled deck with openfast-io and write it back (what a per-run rewrite needs)."""
    from openfast_io.FAST_reader import InputReader_OpenFAST
    from openfast_io.FAST_writer import InputWriter_OpenFAST

    fst = find_fst(DEFAULT_DECK)[0]
    reader = InputReader_OpenFAST()
    reader.FAST_InputFile, reader.FAST_directory = fst.name, str(fst.parent)
    try:
        reader.execute()
    except Exception as exc:  # noqa: BLE001 - the finding is the failure
        return f"read fails: {first_line(exc)}"
    with tempfile.TemporaryDirectory() as folder:
        writer = InputWriter_OpenFAST()
        writer.fst_vt, writer.FAST_runDirectory, writer.FAST_namingOut = reader.fst_vt, folder, fst.stem
        try:
            writer.execute()
        except Exception as exc:  # noqa: BLE001
            return f"read, write fails: {first_line(exc)}"
        same = (Path(folder) / fst.name).read_text() == fst.read_text()
        shutil.rmtree(folder, ignore_errors=True)
    return f"read and written; the .fst {'byte for byte the same' if same else 'rewritten (differs)'}"


def out_file(path: str) -> str:
    from openfast_io.FAST_output_reader import FASTOutputFile

    start = time.perf_counter()
    try:
        frame = FASTOutputFile(path).toDataFrame()
    except Exception as exc:  # noqa: BLE001
        return f"read fails: {first_line(exc)}"
    theirs = time.perf_counter() - start
    start = time.perf_counter()
    ours = read_out(path)
    mine = time.perf_counter() - start
    names = [column.split("_[")[0] for column in frame.columns]
    diff = max(float(np.max(np.abs(frame.iloc[:, i].to_numpy() - ours.channels[n])))
               for i, n in enumerate(names) if n in ours.channels)
    return (f"{len(names)} channels, largest difference to read_out {diff:g}; "
            f"{theirs * 1e3:.0f} ms against read_out's {mine * 1e3:.0f} ms")


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    print("| file | openfast-io 5.0.0 |\n|---|---|")
    print(f"| the ITI barge deck ({find_fst(DEFAULT_DECK)[0].name}) | {deck_round_trip()} |")
    for path in argv:
        print(f"| {Path(path).name} | {out_file(path)} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
