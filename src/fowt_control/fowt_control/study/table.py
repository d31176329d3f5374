"""The result tables: part files per finished chunk, the runs table, the summary.

Each finished chunk is written as its own Parquet part (temporary name, then an atomic
rename), so a study that stops keeps every chunk it finished; `combine` folds the parts
into runs.parquet (sorted by run_id) and writes summary.parquet (mean and spread over
seeds per condition).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from fowt_msgs_py.checks import InputError

from .run import INPUT_COLUMNS, stat_columns
from .spec import fingerprint

_TYPES = {"run_id": pa.int64(), "plant": pa.string(), "model": pa.string(), "sea_state": pa.int64(),
          "hs": pa.float64(),
          "tp": pa.float64(), "gamma": pa.float64(), "heading": pa.float64(), "wind": pa.float64(),
          "turbulence": pa.string(), "controller": pa.string(), "law": pa.string(),
          "gains": pa.string(), "seed": pa.int64()}


def schema(study: dict) -> pa.Schema:
    stats = [pa.field(c, pa.int64() if c.endswith("_limit_hits") else pa.float64())
             for c in stat_columns(study)]
    return pa.schema([pa.field(c, _TYPES[c]) for c in INPUT_COLUMNS] + stats
                     + [pa.field("step_loop", pa.bool_()), pa.field("branched_at", pa.float64()),
                        pa.field("error", pa.string()),
                        pa.field("wall_s", pa.float64())])


class ResultFolder:
    """An output folder tied to one study by its fingerprint (study.json)."""

    def __init__(self, out: Path, study: dict):
        self.out, self.study, self.schema = Path(out), study, schema(study)
        self.parts = self.out / "parts"
        self.runs_path, self.summary_path = self.out / "runs.parquet", self.out / "summary.parquet"

    def open(self) -> None:
        """Create the folder, or check that it holds this study's results (resume)."""
        marker = self.out / "study.json"
        key = fingerprint(self.study)
        if marker.exists():
            held = json.loads(marker.read_text()).get("fingerprint")
            if held != key:
                raise InputError(f"--out {self.out}: holds the results of another study "
                                 f"(fingerprint {held}, this one {key}); choose another folder")
        self.parts.mkdir(parents=True, exist_ok=True)
        _atomic_text(marker, json.dumps({"fingerprint": key, "study": self.study}, indent=1))

    def _tables(self) -> list[pa.Table]:
        files = ([self.runs_path] if self.runs_path.exists() else []) + sorted(self.parts.glob("*.parquet"))
        return [pq.read_table(f, schema=self.schema) for f in files]

    def recordings(self) -> Path:
        """recordings/ (keep: recordings), absolute: workers in other folders write there."""
        path = (self.out / "recordings").resolve()
        path.mkdir(parents=True, exist_ok=True)
        return path

    def done_ids(self) -> set[int]:
        return {i for t in self._tables() for i in t.column("run_id").to_pylist()}

    def write_part(self, rows: list[dict]) -> None:
        first = min(r["run_id"] for r in rows)
        part = self.parts / f"part-{first:09d}.parquet"
        _atomic_table(pa.Table.from_pylist(rows, schema=self.schema), part)

    def combine(self) -> pa.Table:
        """runs.parquet from everything finished, then the summary; the parts go once folded in."""
        tables = self._tables()
        table = pa.concat_tables(tables) if tables else self.schema.empty_table()
        # A stop between the write of runs.parquet and the removal of the parts leaves a run
        # twice: keep one (both are the same run), sorted by run_id.
        _, first = np.unique(table.column("run_id").to_numpy(), return_index=True)
        table = table.take(first)
        _atomic_table(table, self.runs_path)
        _atomic_table(summarize(table, self.study), self.summary_path)
        for part in self.parts.glob("*.parquet"):
            part.unlink()
        return table


def summarize(table: pa.Table, study: dict) -> pa.Table:
    """Per condition (every input but the seed): runs, failed runs, mean and std over seeds."""
    keys = [c for c in INPUT_COLUMNS if c not in ("run_id", "seed")]
    stats = stat_columns(study)
    failed = pc.cast(pc.is_valid(table.column("error")), pa.int64())
    table = table.append_column("failed", failed)
    aggs = [("seed", "count"), ("failed", "sum")]
    aggs += [(c, f) for c in stats for f in ("mean", "stddev")]
    out = table.group_by(keys, use_threads=False).aggregate(aggs)
    out = out.rename_columns([_summary_name(n) for n in out.column_names])
    return out.sort_by([(k, "ascending") for k in ("model", "controller", "sea_state", "hs", "heading",
                                                    "wind", "turbulence")])


def _summary_name(name: str) -> str:
    fixed = {"seed_count": "runs", "failed_sum": "failed_runs"}
    if name in fixed:
        return fixed[name]
    for suffix, new in (("_stddev", "_std_over_seeds"), ("_mean", "_mean_over_seeds")):
        if name.endswith(suffix) and name not in INPUT_COLUMNS:
            return name[: -len(suffix)] + new
    return name


def _atomic_table(table: pa.Table, path: Path) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, path)


def _atomic_text(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


__all__ = ["ResultFolder", "summarize", "schema"]
