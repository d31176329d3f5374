"""A rosbag2-compatible MCAP writer on top of the `mcap` package (no ROS import).

What it writes, as rosbag2's MCAP storage plugin does: header profile `ros2`; one schema
per type (encoding `ros2msg`, rosbag2's complete definition text); one channel per topic
(message encoding `cdr`, metadata `offered_qos_profiles` = rosbag2's QoS YAML and
`topic_type_hash` = RIHS01 string); messages with `log_time` = receive time and
`publish_time` = send time; a `rosbag2` metadata record whose `serialized_metadata` is the
bag's metadata YAML; chunk index, message indexes and a Statistics record (written by
`mcap.writer.Writer.finish`). CDR payloads are written untouched.

Chunks are small and closed at least every `flush_interval` seconds (checked on every
`write`, and by `tick` when nothing arrives), each followed by a flush to the OS, so a
killed writer loses at most its last `flush_interval` (see `mcap_io.repair`).

Splitting (`max_bag_size` bytes / `max_bag_duration` seconds, either > 0): the output is a
directory `<dir>` holding `metadata.yaml` and `<dir>_0.mcap`, `<dir>_1.mcap`, ... (rosbag2's
naming), every file complete with its own schemas, channels and summary.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from mcap.writer import CompressionType
from mcap.writer import Writer as _McapWriter

from fowt_msgs_py.checks import InputError, check_number, user_file

from .definitions import message_definition

ROS_DISTRO = "jazzy"
METADATA_VERSION = 9          # rosbag2 (Jazzy) metadata version: QoS policies as strings
LIBRARY = "fowt_sim.mcap_io"
INFINITE = {"sec": 9223372036, "nsec": 854775807}   # RMW_DURATION_INFINITE as rosbag2 writes it


def qos_dict(reliability: str = "reliable", durability: str = "volatile", history: str = "keep_last",
             depth: int = 10, deadline=None, lifespan=None, liveliness: str = "automatic",
             liveliness_lease_duration=None, avoid_ros_namespace_conventions: bool = False) -> dict:
    """One QoS profile in rosbag2's serialized form (policies as rmw short strings)."""
    return {
        "history": history, "depth": int(depth), "reliability": reliability,
        "durability": durability, "deadline": dict(deadline or INFINITE),
        "lifespan": dict(lifespan or INFINITE), "liveliness": liveliness,
        "liveliness_lease_duration": dict(liveliness_lease_duration or INFINITE),
        "avoid_ros_namespace_conventions": bool(avoid_ros_namespace_conventions)}


def qos_to_yaml(profiles: Iterable[Mapping]) -> str:
    """rosbag2's `offered_qos_profiles` text: a YAML sequence of profiles (empty string if none)."""
    profiles = [dict(p) for p in profiles]
    if not profiles:
        return ""
    return yaml.safe_dump(profiles, sort_keys=False, default_flow_style=False)


def qos_from_yaml(text: str) -> list[dict]:
    if not text:
        return []
    data = yaml.safe_load(text)
    return list(data) if isinstance(data, list) else []


@dataclass
class TopicInfo:
    name: str
    type: str
    offered_qos_profiles: str = ""
    type_description_hash: str = ""
    serialization_format: str = "cdr"
    message_count: int = 0


@dataclass
class _FileInfo:
    path: Path
    start_ns: int | None = None
    end_ns: int | None = None
    message_count: int = 0
    topic_counts: dict = field(default_factory=dict)


def _compression(name: str | None) -> CompressionType:
    if not name or name.lower() == "none":
        return CompressionType.NONE
    if name.lower() == "zstd":
        return CompressionType.ZSTD
    if name.lower() == "lz4":
        return CompressionType.LZ4
    raise InputError(f"unknown compression {name!r} (none, zstd, lz4)")


def _default_compression() -> str:
    try:
        import zstandard  # noqa: F401
        return "zstd"
    except ImportError:
        return "none"


class McapWriter:
    """Writes serialized (CDR) ROS 2 messages into a rosbag2-compatible MCAP file or split bag.

    `add_topic` before the first `write` of a topic; `close` (or the context manager) writes
    the summary. Thread-safe: `write` may be called from any thread.
    """

    def __init__(self, path, *, max_bag_size: int = 0, max_bag_duration: float = 0.0,
                 chunk_size: int = 256 * 1024, flush_interval: float = 0.5,
                 compression: str | None = None, overwrite: bool = False,
                 custom_data: Mapping[str, str] | None = None):
        check_number("max_bag_size", max_bag_size, 0, integer=True)
        check_number("max_bag_duration", max_bag_duration, 0, unit="s")
        if 0 < max_bag_size < 1024:
            raise InputError("max_bag_size must be at least 1024 bytes (rosbag2's MCAP minimum)")
        self.split = max_bag_size > 0 or max_bag_duration > 0
        self.max_bag_size = int(max_bag_size)
        self.max_bag_duration_ns = int(max_bag_duration * 1e9)
        self.chunk_size = int(chunk_size)
        self.flush_interval = float(flush_interval)
        self.compression = _default_compression() if compression is None else compression
        self._ctype = _compression(self.compression)
        self.custom_data = dict(custom_data or {})
        path = Path(path)
        if self.split:
            self.directory = path.with_suffix("") if path.suffix == ".mcap" else path
            if self.directory.exists() and any(self.directory.iterdir()) and not overwrite:
                raise InputError(f"output directory {self.directory} exists and is not empty")
            with user_file(self.directory, "create the directory"):
                self.directory.mkdir(parents=True, exist_ok=True)
        else:
            self.directory = None
            if path.exists() and not overwrite:
                raise InputError(f"output file {path} exists")
            with user_file(path.parent, "create the directory"):
                path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path if not self.split else self.directory
        self.topics: dict[str, TopicInfo] = {}
        self.files: list[_FileInfo] = []
        self._lock = threading.RLock()
        self._closed = False
        self._seq: dict[str, int] = {}
        self._definitions: dict[str, str] = {}
        with user_file(self._file_path(0)):
            self._open_file()

    # ------------------------------------------------------------------ file handling
    def _file_path(self, index: int) -> Path:
        if not self.split:
            return self.path
        return self.directory / f"{self.directory.name}_{index}.mcap"

    def _open_file(self) -> None:
        info = _FileInfo(self._file_path(len(self.files)))
        self._stream = open(info.path, "wb")
        # chunks are closed here (size or age), not by mcap; data CRC: the reader checks it
        self._mcap = _McapWriter(self._stream, chunk_size=1 << 62, compression=self._ctype,
                                 enable_data_crcs=True)
        self._mcap.start(profile="ros2", library=LIBRARY)
        self._schema_ids: dict[str, int] = {}
        self._channel_ids: dict[str, int] = {}
        self._pending = 0
        self._last_flush = time.monotonic()
        self.files.append(info)
        for topic in self.topics.values():
            self._register(topic)
        self._stream.flush()          # a writer killed before its first chunk leaves an MCAP file

    def _register(self, topic: TopicInfo) -> None:
        sid = self._schema_ids.get(topic.type)
        if sid is None:
            sid = self._mcap.register_schema(
                name=topic.type, encoding="ros2msg",
                data=self._definitions[topic.type].encode("utf-8"))
            self._schema_ids[topic.type] = sid
        self._channel_ids[topic.name] = self._mcap.register_channel(
            topic=topic.name, message_encoding=topic.serialization_format, schema_id=sid,
            metadata={"offered_qos_profiles": topic.offered_qos_profiles,
                      "topic_type_hash": topic.type_description_hash})

    def _close_file(self) -> None:
        self._mcap.add_metadata("rosbag2", {"serialized_metadata": self.serialized_metadata()})
        self._mcap.finish()
        self._stream.flush()
        self._stream.close()

    # ------------------------------------------------------------------ public API
    def add_topic(self, name: str, type_name: str, *, offered_qos_profiles: str | Iterable = "",
                  type_hash: str = "", definition: str | None = None,
                  serialization_format: str = "cdr") -> None:
        """Declare a topic (idempotent). `offered_qos_profiles`: YAML text or a list of qos_dict."""
        if not isinstance(offered_qos_profiles, str):
            offered_qos_profiles = qos_to_yaml(offered_qos_profiles)
        with self._lock:
            if name in self.topics:
                return
            if type_name not in self._definitions:
                self._definitions[type_name] = (definition if definition is not None
                                                else message_definition(type_name))
            topic = TopicInfo(name, type_name, offered_qos_profiles, type_hash, serialization_format)
            self.topics[name] = topic
            self._seq[name] = 0
            self._register(topic)

    def write(self, topic: str, data: bytes, log_time_ns: int, publish_time_ns: int | None = None,
              sequence: int | None = None) -> None:
        """Append one serialized message (payload written untouched)."""
        with self._lock:
            if self._closed:
                raise ValueError("writer is closed")
            info = self.topics.get(topic)
            if info is None:
                raise KeyError(f"topic {topic!r} was not added")
            cur = self.files[-1]
            if self.split and cur.message_count and self._should_split(cur, log_time_ns, len(data)):
                self._close_file()
                self._open_file()
                cur = self.files[-1]
            self._seq[topic] += 1
            self._mcap.add_message(
                channel_id=self._channel_ids[topic], log_time=int(log_time_ns),
                publish_time=int(log_time_ns if publish_time_ns is None else publish_time_ns),
                sequence=int(self._seq[topic] if sequence is None else sequence) & 0xFFFFFFFF,
                data=data)
            info.message_count += 1
            cur.message_count += 1
            cur.topic_counts[topic] = cur.topic_counts.get(topic, 0) + 1
            cur.start_ns = log_time_ns if cur.start_ns is None else min(cur.start_ns, log_time_ns)
            cur.end_ns = log_time_ns if cur.end_ns is None else max(cur.end_ns, log_time_ns)
            self._pending += len(data) + 40
            if (self._pending >= self.chunk_size
                    or time.monotonic() - self._last_flush >= self.flush_interval):
                self._flush_locked()

    def _should_split(self, cur: _FileInfo, log_time_ns: int, size: int) -> bool:
        if self.max_bag_size and self._stream.tell() + self._pending + size >= self.max_bag_size:
            return True
        return bool(self.max_bag_duration_ns and cur.start_ns is not None
                    and log_time_ns - cur.start_ns >= self.max_bag_duration_ns)

    def _flush_locked(self) -> None:
        self._mcap.flush()            # closes the chunk in progress and flushes the stream
        self._pending = 0
        self._last_flush = time.monotonic()

    def flush(self) -> None:
        """Close the chunk in progress and hand everything to the OS."""
        with self._lock:
            if not self._closed:
                self._flush_locked()

    def tick(self) -> None:
        """Flush if the chunk in progress is older than `flush_interval` (call periodically)."""
        with self._lock:
            if (not self._closed and self._pending
                    and time.monotonic() - self._last_flush >= self.flush_interval):
                self._flush_locked()

    @property
    def message_count(self) -> int:
        return sum(f.message_count for f in self.files)

    def bag_metadata(self) -> dict:
        """rosbag2's BagMetadata (the content of metadata.yaml under `rosbag2_bagfile_information`)."""
        starts = [f.start_ns for f in self.files if f.start_ns is not None]
        ends = [f.end_ns for f in self.files if f.end_ns is not None]
        start = min(starts) if starts else 0
        duration = (max(ends) - start) if ends else 0
        base = self.directory if self.split else self.path.parent
        return {
            "version": METADATA_VERSION,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": int(duration)},
            "starting_time": {"nanoseconds_since_epoch": int(start)},
            "message_count": self.message_count,
            "topics_with_message_count": [
                {"topic_metadata": {
                    "name": t.name, "type": t.type, "serialization_format": t.serialization_format,
                    "offered_qos_profiles": t.offered_qos_profiles,
                    "type_description_hash": t.type_description_hash},
                 "message_count": t.message_count} for t in self.topics.values()],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [str(f.path.relative_to(base)) for f in self.files],
            "files": [{
                "path": str(f.path.relative_to(base)),
                "starting_time": {"nanoseconds_since_epoch": int(f.start_ns or 0)},
                "duration": {"nanoseconds": int((f.end_ns or 0) - (f.start_ns or 0))},
                "message_count": f.message_count} for f in self.files],
            "custom_data": dict(self.custom_data),
            "ros_distro": ROS_DISTRO,
        }

    def serialized_metadata(self) -> str:
        return yaml.safe_dump(self.bag_metadata(), sort_keys=False, default_flow_style=False)

    def close(self) -> None:
        """Write the summary (and metadata.yaml of a split bag). Idempotent."""
        with self._lock:
            if self._closed:
                return
            self._close_file()
            self._closed = True
            if self.split:
                text = yaml.safe_dump({"rosbag2_bagfile_information": self.bag_metadata()},
                                      sort_keys=False, default_flow_style=False)
                tmp = self.directory / "metadata.yaml.tmp"
                tmp.write_text(text, encoding="utf-8")
                tmp.replace(self.directory / "metadata.yaml")

    @property
    def closed(self) -> bool:
        return self._closed

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
