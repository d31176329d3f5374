"""One checked pass over an MCAP file: its messages in file order, and what was wrong with it.

A file that is not MCAP at all is refused (`McapFileError`, naming the file). Anything else
is read up to its first problem, and `FileReport` says what that was and what was recovered
before it: a file cut short by a killed writer (no footer), a chunk whose CRC does not match
or that does not decompress (its byte offset; nothing after it is read, so no wrong value is
returned), a data section CRC that does not match. A chunk's messages are returned only after
the whole chunk was decompressed and CRC-checked.

The record framing (opcode, length, offset) is done here and not by mcap's `StreamReader`,
because that reader reports no byte offsets, takes a record cut short by the end of the file
as padding, and skips unknown opcodes silently (a damaged opcode would drop a whole chunk
unnoticed). The record bodies, chunk decompression and chunk CRC checks are mcap's
(`Record.read`, `breakup_chunk(validate_crc=True)`).
"""

from __future__ import annotations

import math
import struct
import zlib
from collections.abc import Iterator
from dataclasses import dataclass
from io import BytesIO
from pathlib import Path
from typing import NamedTuple

from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, DataEnd, Footer, Header, Message, Schema
from mcap.stream_reader import CRCValidationError, breakup_chunk, get_chunk_data_stream
from mcap.writer import MCAP0_MAGIC

from fowt_msgs_py.checks import InputError, user_file

from ..core.yaml_file import read_yaml

try:
    from zstandard import ZstdError
except ImportError:                       # mcap then refuses zstd chunks with a McapError
    ZstdError = McapError

# what damaged bytes make mcap's parsers and the decompressors raise (lz4: RuntimeError)
DAMAGE = (McapError, ValueError, struct.error, RuntimeError, ZstdError)
RECORD_HEAD = struct.Struct("<BQ")        # opcode, record length
PARSED = {Opcode.HEADER: Header, Opcode.SCHEMA: Schema, Opcode.CHANNEL: Channel,
          Opcode.CHUNK: Chunk, Opcode.DATA_END: DataEnd, Opcode.FOOTER: Footer}
KNOWN_OPCODES = frozenset(int(o) for o in Opcode)
PRIVATE_OPCODES = 0x80                    # 0x80-0xFF: user records, skipped as the spec says


class McapFileError(InputError):
    """The file is not an MCAP file at all: refused, nothing read."""


class RawMessage(NamedTuple):
    topic: str
    type: str
    data: bytes
    log_time_ns: int
    publish_time_ns: int
    sequence: int
    channel: Channel
    schema: Schema | None


@dataclass
class FileReport:
    """What one pass over a file found: `complete` (footer read, every CRC right) or `problem`."""

    path: Path
    complete: bool = False
    problem: str = ""
    messages: int = 0
    first_ns: int | None = None
    last_ns: int | None = None

    def add(self, log_time_ns: int) -> None:
        self.messages += 1
        self.first_ns = log_time_ns if self.first_ns is None else min(self.first_ns, log_time_ns)
        self.last_ns = log_time_ns if self.last_ns is None else max(self.last_ns, log_time_ns)

    @property
    def span_s(self) -> float:
        """Seconds of log time between the first and the last recovered message."""
        return 0.0 if self.first_ns is None else (self.last_ns - self.first_ns) * 1e-9

    def line(self) -> str:
        """One line: the problem and what was recovered before it."""
        what = self.problem or "complete"
        return f"{self.path}: {what}; recovered {self.messages:,} messages, 0-{self.span_s:.1f} s"


def bag_files(path) -> list[Path]:
    """The MCAP files of a recording: the file itself, or a split directory's files in order."""
    path = Path(path)
    if path.is_file():
        return [path]
    if path.is_dir():
        meta = path / "metadata.yaml"
        if meta.is_file():
            info = read_yaml(meta, "recording's metadata", McapFileError) or {}
            rel = (info.get("rosbag2_bagfile_information") or {}).get("relative_file_paths") or []
            files = [path / r for r in rel if (path / r).is_file()]
            if files:
                return files
        files = sorted(path.glob("*.mcap"), key=_split_index)
        if files:
            return files
        raise McapFileError(f"{path}: no .mcap files in the directory")
    raise McapFileError(f"{path}: no such recording")


def _split_index(p: Path):
    stem = p.stem
    tail = stem.rsplit("_", 1)[-1]
    return (int(tail) if tail.isdigit() else math.inf, stem)


def scan_messages(path, report: FileReport) -> Iterator[RawMessage]:
    """The messages of one file in file order; `report` is filled in as the pass goes."""
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    for offset, rec in _records(Path(path), report):
        if isinstance(rec, Schema):
            schemas[rec.id] = rec
        elif isinstance(rec, Channel):
            channels[rec.id] = rec
        elif isinstance(rec, Message):
            ch = channels.get(rec.channel_id)
            if ch is None:
                report.problem = f"message on undeclared channel {rec.channel_id} at byte {offset}"
                return
            report.add(rec.log_time)
            schema = schemas.get(ch.schema_id)
            yield RawMessage(ch.topic, schema.name if schema else "", rec.data, rec.log_time,
                             rec.publish_time, rec.sequence, ch, schema)


def refuse_non_mcap(path) -> None:
    """Raise McapFileError unless the file starts with the MCAP magic (a cheap first check)."""
    with user_file(path, "read"), open(path, "rb") as fh:
        _check_magic(fh, Path(path))


def _check_magic(fh, path: Path) -> None:
    head = fh.read(len(MCAP0_MAGIC))
    if head != MCAP0_MAGIC:
        why = "empty" if not head else "too short" if len(head) < len(MCAP0_MAGIC) else "bad magic"
        raise McapFileError(f"{path}: not an MCAP file ({why})")


def _open_checked(path: Path):
    """The open file after its magic, its size, and whether it ends with the closing magic."""
    with user_file(path, "read"):
        size, n = path.stat().st_size, len(MCAP0_MAGIC)
        fh = open(path, "rb")
    try:
        _check_magic(fh, path)
    except McapFileError:
        fh.close()
        raise
    closed = False
    if size >= 2 * n:
        fh.seek(size - n)
        closed = fh.read(n) == MCAP0_MAGIC
        fh.seek(n)
    return fh, size, closed


class ChunkRecords(NamedTuple):
    """A chunk's records as bytes, decompressed and CRC-checked (`scan_chunks`)."""

    data: bytes


class IndexRecord(NamedTuple):
    """The body of a message index record (`scan_chunks`): not CRC-checked by itself."""

    body: bytes


def _chunk_bytes(chunk: Chunk) -> tuple[ChunkRecords]:
    stream, length = get_chunk_data_stream(chunk, validate_crc=True)
    return (ChunkRecords(stream.read(length)),)


def scan_chunks(path, report: FileReport) -> Iterator[tuple[int, object]]:
    """(offset, record) of one file's data section with each chunk as one `ChunkRecords` and
    the message indexes as `IndexRecord`: the same checks as `scan_messages`, for a reader
    that frames the chunk's messages itself (mcap_io.bulk). The caller counts the messages
    into `report`."""
    yield from _records(Path(path), report, _chunk_bytes, indexes=True)


def _records(path: Path, report: FileReport, open_chunk=None, indexes: bool = False
             ) -> Iterator[tuple[int, object]]:
    """(offset, record) of the data section, chunks opened (by mcap's breakup_chunk, or
    `open_chunk`); stops at the first problem."""
    open_chunk = open_chunk or (lambda rec: breakup_chunk(rec, validate_crc=True))
    fh, size, closed = _open_checked(path)
    with fh:
        crc, offset, data_end = zlib.crc32(MCAP0_MAGIC), len(MCAP0_MAGIC), False
        while True:
            head = fh.read(RECORD_HEAD.size)
            if len(head) < RECORD_HEAD.size:
                report.problem = f"no footer (truncated at byte {offset})"
                return
            opcode, length = RECORD_HEAD.unpack(head)
            if offset + RECORD_HEAD.size + length > size:
                report.problem = (f"record at byte {offset} runs past the end of the file (damaged)"
                                  if closed else f"no footer (truncated at byte {offset})")
                return
            body = fh.read(length)
            try:
                index = indexes and opcode == Opcode.MESSAGE_INDEX
                rec = IndexRecord(body) if index else _parse(opcode, body)
                inner = open_chunk(rec) if isinstance(rec, Chunk) else None
            except CRCValidationError:
                report.problem = f"chunk at byte {offset}: CRC mismatch (read stopped there)"
                return
            except DAMAGE as exc:
                report.problem = f"{_name(opcode)} at byte {offset} is damaged ({exc}; read stopped there)"
                return
            if isinstance(rec, DataEnd):
                data_end = True
                if rec.data_section_crc not in (0, crc):
                    report.problem = f"data section CRC mismatch (data end at byte {offset})"
                    return
            elif isinstance(rec, Footer):
                report.complete = closed
                if not closed:
                    report.problem = f"no closing magic after the footer at byte {offset}"
                return
            elif rec is not None and not data_end:     # the summary repeats schemas, channels
                for r in inner if inner is not None else (rec,):
                    yield offset, r
            crc = zlib.crc32(body, zlib.crc32(head, crc))
            offset += RECORD_HEAD.size + length


def _parse(opcode: int, body: bytes):
    """The record (None for indexes, statistics, metadata, attachments: reading needs none)."""
    stream = ReadDataStream(BytesIO(body))
    if opcode == Opcode.MESSAGE:
        return Message.read(stream, len(body))
    if opcode in PARSED:
        return PARSED[opcode].read(stream)
    if opcode in KNOWN_OPCODES or opcode >= PRIVATE_OPCODES:
        return None
    raise McapError(f"unknown record opcode 0x{opcode:02x}")


def _name(opcode: int) -> str:
    try:
        return Opcode(opcode).name.lower().replace("_", " ")
    except ValueError:
        return "record"
