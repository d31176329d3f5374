"""Read rosbag2 MCAP recordings (a file or a split directory) without ROS.

`iter_raw` yields the serialized messages, checked by `scan` (CRCs; a file cut short by a
killed recorder or damaged is read up to its last good chunk, with one warning saying what
was recovered; a non-MCAP file is refused); `read_messages` decodes them
with `mcap-ros2-support`; `read_run` turns a FOWT recording into time-aligned numpy arrays
in the model's (paper's) units, aligned on the plant's pose stamps (simulated time).
"""

from __future__ import annotations

import logging
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from mcap.exceptions import McapError

from fowt_msgs_py import topics as T
from fowt_msgs_py import units as U
from fowt_msgs_py.checks import InputError
from fowt_msgs_py.rotation import euler_from_quaternion, not_unit

from ..core.io_tables import sample_step
from ..core.schema import COLUMN_UNITS
from . import decoding
from .bulk import read_tables
from .scan import DAMAGE, FileReport, McapFileError, RawMessage, bag_files, scan_messages

__all__ = ["DecodedMessage", "FileReport", "McapFileError", "MissingTopicsError", "RawMessage",
           "Run", "bag_files", "check", "is_complete", "iter_raw", "read_messages", "read_run",
           "topic_counts"]
log = logging.getLogger(__name__)


class MissingTopicsError(InputError):
    """The recording lacks topics needed for the requested data."""


# ---------------------------------------------------------------------------- files
def _iter_file(path: Path, topics: set[str] | None, log_time_order: bool) -> Iterator[RawMessage]:
    report = FileReport(path)
    msgs = (m for m in scan_messages(path, report) if topics is None or m.topic in topics)
    if log_time_order:
        msgs = iter(sorted(msgs, key=lambda m: m.log_time_ns))
    yield from msgs
    if not report.complete:
        log.warning(report.line())


def iter_raw(path, topics: Iterable[str] | None = None, log_time_order: bool = True
             ) -> Iterator[RawMessage]:
    """Serialized messages of a file or split directory (file after file, each in log-time order).

    A file cut short or damaged is read up to its first problem, and one warning (logger
    `fowt_sim.mcap_io.reader`) says what was wrong and what was recovered; a file that is
    not MCAP raises `McapFileError`.
    """
    sel = set(topics) if topics is not None else None
    for f in bag_files(path):
        yield from _iter_file(f, sel, log_time_order)


def check(path) -> list[FileReport]:
    """One checked pass over every file of a recording (no warning: the reports say it)."""
    reports = []
    for f in bag_files(path):
        reports.append(FileReport(f))
        for _ in scan_messages(f, reports[-1]):
            pass
    return reports


def is_complete(path) -> bool:
    """True if every file of the recording was closed properly and all its CRCs match."""
    return all(r.complete for r in check(path))


def topic_counts(path) -> dict[str, int]:
    counts: dict[str, int] = {}
    for m in iter_raw(path, log_time_order=False):
        counts[m.topic] = counts.get(m.topic, 0) + 1
    return counts


def _decode(m: RawMessage):
    if not decoding.is_ros2_cdr(m.schema, m.channel.message_encoding):
        raise McapError(f"topic {m.topic}: not a ros2msg/cdr channel")
    return decoding.decoder(m.schema)(m.data)


class DecodedMessage(NamedTuple):
    topic: str
    type: str
    msg: Any
    log_time_ns: int
    publish_time_ns: int


def read_messages(path, topics: Iterable[str] | None = None) -> Iterator[DecodedMessage]:
    """Decoded messages (mcap-ros2-support dynamic types; attribute access like ROS messages)."""
    for m in iter_raw(path, topics):
        try:
            msg = _decode(m)
        except (*DAMAGE, IndexError) as exc:
            raise McapFileError(f"{path}: {m.topic} message at log time {m.log_time_ns} ns does "
                                f"not decode as {m.type or 'a ros2msg type'} ({exc})") from None
        yield DecodedMessage(m.topic, m.type, msg, m.log_time_ns, m.publish_time_ns)


# ---------------------------------------------------------------------------- FOWT runs
REQUIRED_TOPICS = (T.PLATFORM_POSE.name, T.ROTOR_JOINTS.name, T.WAVE.name, T.WIND.name)
OPTIONAL_TOPICS = (T.PLATFORM_TWIST.name, T.ACTUATOR_CMD.name)


@dataclass
class Run:
    """Time-aligned signals of a run: `time` [s, simulated], `columns[name]` in paper units."""

    time: np.ndarray
    columns: dict[str, np.ndarray]
    units: dict[str, str] = field(default_factory=dict)
    source: str = ""

    @property
    def dt(self) -> float:
        return sample_step(self.time)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def __len__(self) -> int:
        return int(self.time.size)

    @property
    def names(self) -> list[str]:
        return list(self.columns)

    def window(self, t0: float, t1: float) -> Run:
        """Samples with t0 <= time < t1."""
        sel = (self.time >= t0) & (self.time < t1)
        return Run(self.time[sel], {k: v[sel] for k, v in self.columns.items()}, dict(self.units),
                   self.source)


def _stamps(table) -> np.ndarray:
    """header.stamp [s] of a Table's messages, as sec + nanosec * 1e-9 (one rounding, as ever)."""
    return table.column("header.stamp.sec") + table.column("header.stamp.nanosec") * 1e-9


def _lead_one(values: np.ndarray) -> np.ndarray:
    """values[k+1] at k; the last sample holds."""
    return np.concatenate([values[1:], values[-1:]]) if len(values) else values


def _angles(q: np.ndarray, index: list[int], log_ns: list[int], path) -> np.ndarray:
    """(roll, pitch, yaw) rad per pose row by rotation.euler_from_quaternion; NaN where the
    quaternion is not a unit one (rotation.not_unit: the nodes' rule). Such a pose is left out
    of the run (its row would carry made-up angles), with one warning naming the file, the
    topic, how many, and the first one's message index on the topic, log time and reason."""
    angles = np.full((len(q), 3), np.nan)
    bad = []
    for i, row in enumerate(q.tolist()):
        why = not_unit(*row)
        if why:
            bad.append((i, why))
        else:
            angles[i] = euler_from_quaternion(*row)
    if bad:
        i, why = bad[0]
        log.warning(f"{path}: {T.PLATFORM_POSE.name}: {len(bad)} pose(s) left out, quaternion not a "
                    f"rotation (first: message {index[i]}, log time {log_ns[i] / 1e9:.6f} s, {why})")
    return angles


def _joint(table, name: str, attr: str, default_index: int) -> np.ndarray:
    """`attr` (position, velocity, effort) of joint `name` in every message of a JointState
    Table: by name, by `default_index` in a message without names; NaN where it has none."""
    out = np.full(len(table), np.nan)
    for g in table.groups:
        names, values = g.strings["name"], g.fields[attr]
        i = names.index(name) if name in names else (default_index if not names else -1)
        if 0 <= i < values.shape[1]:
            out[g.rows] = values[:, i]
    return out


def _hold(src_t: np.ndarray, src_v: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Value at each t: exact stamp match or the latest earlier sample (NaN before the first)."""
    order = np.argsort(src_t, kind="stable")
    src_t, src_v = src_t[order], src_v[order]
    idx = np.searchsorted(src_t, t + 1e-9, side="right") - 1
    out = np.full(t.shape, np.nan)
    ok = idx >= 0
    out[ok] = src_v[idx[ok]]
    return out


def read_run(path, *, require: Iterable[str] = REQUIRED_TOPICS) -> Run:
    """A FOWT recording -> `Run` aligned on the platform pose stamps, in paper units.

    Columns: surge, sway, heave [m]; roll, pitch, yaw [deg]; rotor_speed [rpm]; blade_pitch
    [deg]; generator_torque [kN*m, HSS]; wave_elevation [m]; wave_elevation_rate [m/s];
    wave_heading [deg]; wind_speed [m/s]; and where recorded the DoF rates (m/s, deg/s) and
    the commanded blade_pitch_cmd [deg] / generator_torque_cmd [kN*m]. Disturbances and
    commands are taken at the pose stamps (exact match or previous-value hold). A pose whose
    quaternion is not a unit one (zero, not finite, squared norm off 1 by more than
    rotation.QUATERNION_TOLERANCE) is left out, with one warning.
    """
    series = _tables_of_run(path, require)
    poses = series[T.PLATFORM_POSE.name]
    t, first = np.unique(_stamps(poses), return_index=True)
    cols: dict[str, np.ndarray] = {}
    p = np.column_stack([poses.column(f"pose.{name}")[first] for name in (
        "position.x", "position.y", "position.z", "orientation.x", "orientation.y", "orientation.z",
        "orientation.w")]).reshape(-1, 7)
    angles = _angles(p[:, 3:], list(first), poses.log_time_ns[first].tolist(), path)
    ok = ~np.isnan(angles[:, 0])
    t, p, angles = t[ok], p[ok], U.rad_to_deg(angles[ok])
    cols["surge"], cols["sway"], cols["heave"] = p[:, 0], p[:, 1], p[:, 2]
    cols["roll"], cols["pitch"], cols["yaw"] = angles[:, 0], angles[:, 1], angles[:, 2]
    cols.update(_aligned_columns(series, t))
    return Run(t, cols, {k: COLUMN_UNITS[k] for k in cols}, str(path))


def _tables_of_run(path, require) -> dict:
    """The run's topics decoded in one pass (bulk.read_tables); a required topic without
    messages is refused naming what the file has."""
    wanted = set(REQUIRED_TOPICS) | set(OPTIONAL_TOPICS) | set(require)
    series = read_tables(path, wanted)
    missing = [t for t in require if t not in series]
    if missing:
        present = sorted(topic_counts(path))
        raise MissingTopicsError(
            f"{path}: recording lacks {', '.join(missing)} (needed for the model's signals); "
            f"it has: {', '.join(present) or 'no messages'}")
    return series


def _aligned(table, columns, t: np.ndarray) -> np.ndarray | None:
    """(len(t), k) of the (n,) `columns` of a Table at the stamps t (hold), None without messages."""
    if table is None:
        return None
    st = _stamps(table)
    return np.column_stack([_hold(st, np.asarray(c, dtype=float), t) for c in columns])


def _aligned_columns(series: dict[str, list], t: np.ndarray) -> dict[str, np.ndarray]:
    """The columns of every topic but the pose, at the pose stamps t, in paper units."""
    cols: dict[str, np.ndarray] = {}

    def aligned(topic, *fields):
        table = series.get(topic)
        return _aligned(table, [f(table) if callable(f) else table.column(f) for f in fields]
                        if table is not None else [], t)

    def joint(name, attr, index):
        return lambda table: _joint(table, name, attr, index)

    tw = aligned(T.PLATFORM_TWIST.name, *(f"twist.{part}.{c}" for part in ("linear", "angular")
                                          for c in "xyz"))
    if tw is not None:
        cols["surge_rate"], cols["sway_rate"], cols["heave_rate"] = tw[:, 0], tw[:, 1], tw[:, 2]
        cols["roll_rate"] = U.rad_to_deg(tw[:, 3])
        cols["pitch_rate"] = U.rad_to_deg(tw[:, 4])
        cols["yaw_rate"] = U.rad_to_deg(tw[:, 5])
    js = aligned(T.ROTOR_JOINTS.name, joint("rotor", "velocity", 0), joint("blade_pitch", "position", 1),
                 joint("generator", "effort", 2))
    if js is not None:
        cols["rotor_speed"] = U.rad_s_to_rpm(js[:, 0])
        # The joint state stamped t_k carries the actuators applied over [t_k-1, t_k) (the
        # plant publishes before it takes the step's command); a run's column k is the
        # input held over [t_k, t_k+1), as in the batch simulator: one sample earlier.
        cols["blade_pitch"] = _lead_one(U.rad_to_deg(js[:, 1]))
        cols["generator_torque"] = _lead_one(U.nm_to_knm(js[:, 2]))
    wave = aligned(T.WAVE.name, "vector.x", "vector.y", "vector.z")
    if wave is not None:
        cols["wave_elevation"], cols["wave_elevation_rate"] = wave[:, 0], wave[:, 1]
        cols["wave_heading"] = U.rad_to_deg(wave[:, 2])
    wind = aligned(T.WIND.name, "vector.x")
    if wind is not None:
        cols["wind_speed"] = wind[:, 0]
    cmd = aligned(T.ACTUATOR_CMD.name, joint("blade_pitch", "position", 0), joint("generator", "effort", 1))
    if cmd is not None:
        cols["blade_pitch_cmd"] = U.rad_to_deg(cmd[:, 0])
        cols["generator_torque_cmd"] = U.nm_to_knm(cmd[:, 1])
    return cols
