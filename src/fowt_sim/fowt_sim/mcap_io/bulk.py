"""One pass over a recording into arrays: the topics asked for, every message decoded in bulk.

`read_tables(path, topics)` frames each chunk's messages by the chunk's message indexes
(checked against the chunk's CRC-checked bytes: opcode, channel, log time and that the
messages tile the chunk; a chunk that fails that, or carries schemas and channels, is framed
record by record) and decodes them with `cdr` (a numpy view per topic and layout). The
checks, and what a damaged or cut-short file gives, are `scan`'s: read up to the first bad
chunk, one warning saying what was recovered; a file that is not MCAP is refused. Messages
`cdr` does not decode (not CDR little endian) are decoded one by one by mcap_ros2.
"""

from __future__ import annotations

import logging
import struct
from dataclasses import dataclass, field
from io import BytesIO

import numpy as np
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Message, Schema

from . import cdr, decoding
from .scan import DAMAGE, ChunkRecords, FileReport, IndexRecord, McapFileError, bag_files, scan_chunks

log = logging.getLogger("fowt_sim.mcap_io.reader")       # the reader's warnings, one logger
RECORD = struct.Struct("<BQ")
MESSAGE_HEAD = 22                 # channel id u16, sequence u32, log time u64, publish time u64
U8 = np.dtype(np.uint8)


@dataclass
class Table:
    """The messages of one topic in log-time order (file after file): `log_time_ns`, and the
    decoded messages as `cdr.Group`s whose `rows` index that order."""

    topic: str
    type: str
    log_time_ns: np.ndarray
    groups: list = field(default_factory=list)

    def __len__(self) -> int:
        return int(self.log_time_ns.size)

    def column(self, name: str, dtype=float) -> np.ndarray:
        """A scalar field of every message (e.g. `pose.position.x`)."""
        out = np.empty(len(self), dtype=dtype)
        for g in self.groups:
            out[g.rows] = g.fields[name]
        return out

    def stamp_ns(self) -> np.ndarray:
        """header.stamp (or clock) of every message [ns]."""
        prefix = "clock" if self.type == "rosgraph_msgs/msg/Clock" else "header.stamp"
        return (self.column(f"{prefix}.sec", np.int64) * 1_000_000_000
                + self.column(f"{prefix}.nanosec", np.int64))


def _walk(data: bytes, channels: dict, schemas: dict) -> list[tuple[int, int, int, int]]:
    """(channel id, record offset, record length, log time) of every message of a chunk,
    record by record; schemas and channels in it are filed."""
    out, pos, end = [], 0, len(data)
    while pos < end:
        opcode, length = RECORD.unpack_from(data, pos)
        body = pos + RECORD.size
        if body + length > end:
            raise McapFileError(f"a record at byte {pos} of a chunk runs past its end")
        if opcode == Opcode.MESSAGE:
            channel, _, log_time = struct.unpack_from("<HIQ", data, body)
            out.append((channel, pos, length, log_time))
        elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
            rec = (Schema if opcode == Opcode.SCHEMA else Channel).read(
                ReadDataStream(BytesIO(data[body:body + length])))
            (schemas if opcode == Opcode.SCHEMA else channels)[rec.id] = rec
        pos = body + length
    return out


def _by_index(data: bytes, indexes: list[bytes]):
    """(channel, offset, length, log time) of the chunk's messages from its message indexes,
    or None unless each entry is a message record and they tile the chunk (nothing else in
    it); the channel and log time of each are checked where it is read (_File.blocks)."""
    if not indexes:
        return None
    channels, entries = [], []
    for body in indexes:
        (channel,), n = struct.unpack_from("<H", body), struct.unpack_from("<I", body, 2)[0]
        if n % 16 or 6 + n > len(body):
            return None
        channels.append((channel, n // 16))
        entries.append(np.frombuffer(body, "<u8", count=n // 8, offset=6))
    table = np.concatenate(entries).astype(np.int64).reshape(-1, 2)
    table = np.column_stack([np.repeat([c for c, _ in channels], [n for _, n in channels]), table])
    table = table[np.argsort(table[:, 2], kind="stable")]
    offset = table[:, 2]
    if offset.size == 0 or offset[0] != 0:
        return None
    length = np.diff(offset, append=len(data)) - RECORD.size
    if (length < MESSAGE_HEAD).any():
        return None
    head = rows_at(np.frombuffer(data, U8), offset, RECORD.size)
    if not ((head[:, 0] == Opcode.MESSAGE).all() and (head[:, 1:].view("<u8")[:, 0] == length).all()):
        return None             # other records between the messages (a channel declared late)
    return table[:, 0], offset, length, table[:, 1]


def rows_at(raw: np.ndarray, offsets: np.ndarray, size: int) -> np.ndarray:
    """(n, size) uint8: the `size` bytes at each offset of `raw`, one copy per row (a view of
    raw as overlapping size-byte items, indexed; a 2-D strided view copies byte by byte)."""
    items = np.ndarray((len(raw) - size + 1,), dtype=np.dtype((np.void, size)), buffer=raw, strides=(1,))
    return items[offsets].view(U8).reshape(len(offsets), size)


class _File:
    """What one file's pass collected: its chunks' bytes and where their messages are."""

    def __init__(self, path, topics: set[str], use_index: bool = True):
        self.path, self.topics, self.use_index = path, topics, use_index
        self.channels, self.schemas = {}, {}
        self.datas, self.framed, self.size = [], [], 0
        self.report = FileReport(path)

    def chunk(self, data: bytes, indexes: list[bytes]) -> None:
        framed = _by_index(data, indexes) if self.use_index else None
        if framed is None:                      # no index, or not the chunk's: record by record
            walked = np.array(_walk(data, self.channels, self.schemas), dtype=np.int64).reshape(-1, 4)
            framed = walked[:, 0], walked[:, 1], walked[:, 2], walked[:, 3]
        channel, offset, length, log_time = framed
        self.report.messages += len(log_time)
        if len(log_time):
            lo, hi = int(log_time.min()), int(log_time.max())
            self.report.first_ns = lo if self.report.first_ns is None else min(self.report.first_ns, lo)
            self.report.last_ns = hi if self.report.last_ns is None else max(self.report.last_ns, hi)
        self.framed.append((channel, offset + self.size, length, log_time))
        self.datas.append(data)
        self.size += len(data)

    def message(self, rec: Message) -> None:
        """A message outside any chunk (an unchunked file): framed like a chunk of one."""
        self.report.add(rec.log_time)
        record = RECORD.pack(Opcode.MESSAGE, MESSAGE_HEAD + len(rec.data)) + struct.pack(
            "<HIQQ", rec.channel_id, rec.sequence, rec.log_time, rec.publish_time) + rec.data
        self.framed.append(tuple(np.array([v], np.int64) for v in (
            rec.channel_id, self.size, len(record) - RECORD.size, rec.log_time)))
        self.datas.append(record)
        self.size += len(record)

    def blocks(self):
        """{(topic, payload length): (log times, (n, length) payloads)} of the wanted topics,
        one gather per topic and length; None if a record's bytes are not the message its
        index gave (opcode, length, channel, log time)."""
        if not self.framed:
            return {}
        raw = np.frombuffer(b"".join(self.datas), U8)
        channel, offset, length, log_time = (np.concatenate(c) for c in zip(*self.framed))
        out = {}
        for ch in np.unique(channel):
            topic = self._topic(int(ch))
            if topic not in self.topics:
                continue
            mine = channel == ch
            for size in np.unique(length[mine]):
                same = mine & (length == size)
                records = rows_at(raw, offset[same], RECORD.size + int(size))
                head = records[:, :RECORD.size + MESSAGE_HEAD]
                if not ((head[:, 0] == Opcode.MESSAGE).all()
                        and (head[:, 1:9].view("<u8")[:, 0] == size).all()
                        and (head[:, 9:11].view("<u2")[:, 0] == ch).all()
                        and (head[:, 15:23].view("<u8")[:, 0] == log_time[same]).all()):
                    return None
                out[(topic, int(size) - MESSAGE_HEAD)] = (log_time[same],
                                                          records[:, RECORD.size + MESSAGE_HEAD:])
        return out

    def _topic(self, channel: int) -> str:
        ch = self.channels.get(channel)
        if ch is None:
            raise McapFileError(f"{self.path}: message on undeclared channel {channel}")
        return ch.topic

    def type_of(self, topic: str) -> str:
        for ch in self.channels.values():
            if ch.topic == topic:
                schema = self.schemas.get(ch.schema_id)
                return schema.name if schema else ""
        return ""


def _scan(path, topics: set[str], use_index: bool = True):
    """(the file's pass, its blocks); message indexes that disagree with their chunk: the
    file is framed again record by record."""
    f = _File(path, topics, use_index)
    pending: list = []                         # a chunk and the indexes after it
    for _, rec in scan_chunks(path, f.report):
        if isinstance(rec, IndexRecord):
            if pending:
                pending[1].append(rec.body)
            continue
        if pending:
            f.chunk(*pending)
            pending = []
        if isinstance(rec, ChunkRecords):
            pending = [rec.data, []]
        elif isinstance(rec, Schema):
            f.schemas[rec.id] = rec
        elif isinstance(rec, Channel):
            f.channels[rec.id] = rec
        elif isinstance(rec, Message):
            f.message(rec)
    if pending:
        f.chunk(*pending)
    blocks = f.blocks()
    if blocks is None:
        return _scan(path, topics, use_index=False)
    if not f.report.complete:
        log.warning(f.report.line())
    return f, blocks


def _one_by_one(path, topic: str, type_name: str, schema, block: np.ndarray, log_ns) -> list:
    """cdr.Groups of one message each, decoded by mcap_ros2 (what cdr does not decode)."""
    if not decoding.is_ros2_cdr(schema):
        raise McapFileError(f"{path}: topic {topic}: not a ros2msg/cdr channel")
    decode = decoding.decoder(schema)
    groups = []
    for i, row in enumerate(block):
        try:
            msg = decode(row.tobytes())
        except (*DAMAGE, IndexError) as exc:
            raise McapFileError(f"{path}: {topic} message at log time {int(log_ns[i])} ns does not "
                                f"decode as {type_name} ({exc})") from None
        groups.append(message_group(msg, type_name, np.array([i])))
    return groups


def message_group(msg, type_name: str, rows: np.ndarray) -> cdr.Group:
    """A decoded message object (mcap_ros2, rclpy) as the cdr.Group of one row: the fields of
    cdr.LAYOUTS by attribute."""
    strings, fields = {}, {}
    for name, kind in cdr.LAYOUTS[type_name]:
        value = msg
        for part in name.split("."):
            value = getattr(value, part)
        if kind == "string":
            strings[name] = str(value)
        elif kind == "string[]":
            strings[name] = tuple(str(v) for v in value)
        elif kind == "f8[]":
            fields[name] = np.array([list(value)], dtype=float).reshape(1, -1)
        else:
            fields[name] = np.array([value], dtype=np.dtype("<" + kind))
    return cdr.Group(rows, strings, fields)


def _decode(path, f: _File, topic: str, size: int, log_ns, block, type_name: str) -> tuple:
    """(log times, groups) of one topic's payloads of one length."""
    block = np.ascontiguousarray(block)
    schema = next((f.schemas.get(c.schema_id) for c in f.channels.values() if c.topic == topic), None)
    if type_name not in cdr.LAYOUTS:
        raise McapFileError(f"{path}: topic {topic} has type {type_name or 'unknown'}, not one the run "
                            f"reader decodes ({', '.join(cdr.LAYOUTS)})")
    try:
        groups, other = cdr.decode(type_name, block)
    except cdr.CdrError as exc:
        raise McapFileError(f"{path}: {topic} message of {size} bytes does not decode as {type_name} "
                            f"({exc})") from None
    if len(other):
        for g in _one_by_one(path, topic, type_name, schema, block[other], log_ns[other]):
            groups.append(g._replace(rows=other[g.rows]))
    return log_ns, groups


def read_tables(path, topics) -> dict[str, Table]:
    """The messages of `topics` in a recording (a file or split directory; bag_files), one
    checked pass per file; a topic without messages is left out."""
    wanted = set(topics)
    pieces: dict[str, list] = {}           # topic -> [(log times, groups, type)] in file order
    for i, path_i in enumerate(bag_files(path)):
        f, blocks = _scan(path_i, wanted)
        for (topic, size), (log_ns, block) in sorted(blocks.items()):
            type_name = f.type_of(topic)
            pieces.setdefault(topic, []).append(
                (*_decode(path_i, f, topic, size, log_ns, block, type_name), type_name, i))
    return {topic: _merge(topic, parts) for topic, parts in pieces.items()}


def _merge(topic: str, parts: list) -> Table:
    """One topic's blocks as one Table: file after file, each in log-time order (iter_raw's)."""
    logs = np.concatenate([p[0] for p in parts])
    files = np.concatenate([np.full(len(p[0]), p[3]) for p in parts])
    order = np.lexsort((logs, files))
    position = np.empty_like(order)
    position[order] = np.arange(len(order))        # where each collected row goes
    groups, base = [], 0
    for log_ns, part_groups, _, _ in parts:
        for g in part_groups:
            groups.append(g._replace(rows=position[base + g.rows]))
        base += len(log_ns)
    return Table(topic, parts[0][2], logs[order], groups)
