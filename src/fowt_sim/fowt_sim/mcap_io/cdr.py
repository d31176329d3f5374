"""Bulk decoding of the few message types a FOWT run records, from their CDR bytes into arrays.

Written by hand because decoding message by message (mcap_ros2's dynamic decoder) builds a
Python object per message and field: 40,000 messages/s here, the cost of reading a run.
These types have a fixed layout once their strings and sequence lengths are known (a topic's
frame id and joint names do not change), so the messages of one topic that have the same
length and the same structure bytes (string lengths and contents, sequence counts; the
CDR encapsulation header) are one `numpy` view: each field at one offset in every row.

Plain CDR (XCDR1) little endian, as Fast DDS writes ROS 2 messages: alignment to a field's
size counted from the byte after the 4-byte encapsulation header. Anything else (another
type, big endian, XCDR2) is not decoded here: `decode` says so and the reader decodes those
messages one by one with mcap_ros2 instead (mcap_io.bulk).
"""

from __future__ import annotations

import struct
from typing import NamedTuple

import numpy as np

ENCAPSULATION = b"\x00\x01"          # CDR_LE (the two option bytes after it are not read)
HEADER = (("header.stamp.sec", "i4"), ("header.stamp.nanosec", "u4"), ("header.frame_id", "string"))
VECTOR = ("x", "y", "z")
LAYOUTS = {
    "geometry_msgs/msg/PoseStamped": HEADER + tuple(
        (f"pose.{part}.{c}", "f8") for part, cs in (("position", VECTOR), ("orientation", "xyzw"))
        for c in cs),
    "geometry_msgs/msg/TwistStamped": HEADER + tuple(
        (f"twist.{part}.{c}", "f8") for part in ("linear", "angular") for c in VECTOR),
    "geometry_msgs/msg/Vector3Stamped": HEADER + tuple((f"vector.{c}", "f8") for c in VECTOR),
    "sensor_msgs/msg/JointState": HEADER + (("name", "string[]"), ("position", "f8[]"),
                                            ("velocity", "f8[]"), ("effort", "f8[]")),
    "rosgraph_msgs/msg/Clock": (("clock.sec", "i4"), ("clock.nanosec", "u4")),
}
KINDS = {t: dict(fields) for t, fields in LAYOUTS.items()}
SIZES = {"i4": 4, "u4": 4, "f8": 8}
U32 = struct.Struct("<I")


class CdrError(ValueError):
    """The bytes are not a message of the type (cut short, a count past the end)."""


class Layout(NamedTuple):
    """Where one message's fields are: numeric (name, offset, numpy type, count), strings
    (name -> text or tuple of texts), and the byte ranges every message of the group must
    share (structure)."""

    numeric: list
    strings: dict
    structure: list


def _align(pos: int, size: int) -> int:
    """CDR alignment, counted from the end of the encapsulation header (byte 4)."""
    return 4 + (pos - 4 + size - 1) // size * size


def _count(buf: bytes, pos: int, structure: list) -> tuple[int, int]:
    pos = _align(pos, 4)
    if pos + 4 > len(buf):
        raise CdrError(f"a length at byte {pos} runs past the end ({len(buf)} bytes)")
    structure.append((pos, pos + 4))
    return U32.unpack_from(buf, pos)[0], pos + 4


def _string(buf: bytes, pos: int, structure: list) -> tuple[str, int]:
    n, pos = _count(buf, pos, structure)
    if n < 1 or pos + n > len(buf):
        raise CdrError(f"a string of {n} bytes at byte {pos} does not fit ({len(buf)} bytes)")
    structure.append((pos, pos + n))
    return buf[pos:pos + n - 1].decode("utf-8", errors="replace"), pos + n


def layout(type_name: str, buf: bytes) -> Layout:
    """The layout of one serialized message (its CDR bytes, header included)."""
    numeric, strings, structure, pos = [], {}, [(0, 2)], 4
    for name, kind in LAYOUTS[type_name]:
        if kind in SIZES:
            pos = _align(pos, SIZES[kind])
            numeric.append((name, pos, "<" + kind, 1))
            pos += SIZES[kind]
        elif kind == "string":
            strings[name], pos = _string(buf, pos, structure)
        elif kind == "string[]":
            n, pos = _count(buf, pos, structure)
            texts = []
            for _ in range(n):
                text, pos = _string(buf, pos, structure)
                texts.append(text)
            strings[name] = tuple(texts)
        else:                                                   # f8[]
            n, pos = _count(buf, pos, structure)
            pos = _align(pos, 8) if n else pos
            numeric.append((name, pos, "<f8", n))
            pos += 8 * n
        if pos > len(buf):
            raise CdrError(f"field {name} ends at byte {pos}, past the end ({len(buf)} bytes)")
    return Layout(numeric, strings, structure)


class Group(NamedTuple):
    """Messages of one layout: `rows` (their indexes in the block given to `decode`), the
    strings they share, the numeric fields ((n,) arrays; (n, count) for sequences)."""

    rows: np.ndarray
    strings: dict
    fields: dict


def decode(type_name: str, block: np.ndarray) -> tuple[list[Group], np.ndarray]:
    """The messages of `block` ((n, L) uint8, one serialized message of length L a row) in
    groups of one layout, and the rows not decoded here (not CDR little endian)."""
    if type_name not in LAYOUTS:
        return [], np.arange(len(block))
    groups, todo, other = [], np.arange(len(block)), []
    while len(todo):
        first = block[todo[0]].tobytes()
        if first[:2] != ENCAPSULATION:
            same = (block[todo, :2] == block[todo[0], :2]).all(axis=1)
            other.append(todo[same])
            todo = todo[~same]
            continue
        lay = layout(type_name, first)
        cols = np.concatenate([np.arange(a, b) for a, b in lay.structure])
        same = (block[np.ix_(todo, cols)] == block[todo[0], cols]).all(axis=1)
        rows, todo = todo[same], todo[~same]
        mine = block if len(rows) == len(block) else block[rows]
        groups.append(Group(rows, lay.strings, _fields(type_name, lay, mine)))
    return groups, (np.concatenate(other) if other else np.zeros(0, dtype=np.int64))


def _fields(type_name: str, lay: Layout, block: np.ndarray) -> dict:
    """The numeric fields of rows of one layout: one structured view of the block (no copy)."""
    names = [n for n, _, _, _ in lay.numeric]
    formats = [(dtype, (count,)) if KINDS[type_name][n].endswith("[]") else dtype
               for n, _, dtype, count in lay.numeric]
    view = np.ascontiguousarray(block).view(np.dtype({
        "names": names, "formats": formats, "offsets": [off for _, off, _, _ in lay.numeric],
        "itemsize": block.shape[1]}))[:, 0]
    return {n: view[n] for n in names}


class Encoder:
    """Serialized messages of one type whose strings (frame id, joint names) and sequence
    lengths are fixed: the bytes are laid out once, each message only packs its numbers.

    A node publishes these bytes (rclpy's `publish(bytes)`): building a message object and
    rclpy converting it in C cost about 70 us a message here, packing 1 us and publishing the
    bytes 20 us. `pack(*numbers)`: every numeric field in the order of LAYOUTS, a sequence's
    elements in a row. Padding is zeros; a reader sees the message convert would build."""

    def __init__(self, type_name: str, strings: dict | None = None, lengths: dict | None = None):
        strings, lengths = strings or {}, lengths or {}
        data, segments, self.type = bytearray(ENCAPSULATION + b"\x00\x00"), [], type_name

        def pad(size: int) -> None:
            data.extend(bytes(_align(len(data), size) - len(data)))

        def text(value: str) -> None:
            pad(4)
            raw = value.encode() + b"\x00"
            data.extend(U32.pack(len(raw)) + raw)

        def numbers(code: str, count: int) -> None:
            if segments and segments[-1][0] + struct.calcsize("<" + segments[-1][1]) == len(data):
                segments[-1][1] += code * count           # right after the previous numbers
            else:
                segments.append([len(data), code * count])
            data.extend(bytes(SIZES[code_kind[code]] * count))

        code_kind = {"i": "i4", "I": "u4", "d": "f8"}
        for name, kind in LAYOUTS[type_name]:
            if kind in SIZES:
                pad(SIZES[kind])
                numbers({"i4": "i", "u4": "I", "f8": "d"}[kind], 1)
            elif kind == "string":
                text(strings.get(name, ""))
            elif kind == "string[]":
                pad(4)
                data.extend(U32.pack(len(strings.get(name, ()))))
                for value in strings.get(name, ()):
                    text(value)
            else:                                                   # f8[]
                n = lengths.get(name, 0)
                pad(4)
                data.extend(U32.pack(n))
                if n:
                    pad(8)
                    numbers("d", n)
        self.template = bytes(data)
        self.segments = [(off, struct.Struct("<" + codes), len(codes)) for off, codes in segments]
        self.count = sum(n for _, _, n in self.segments)

    def pack(self, *values) -> bytes:
        if len(values) != self.count:
            raise ValueError(f"{self.type}: {len(values)} numbers for the {self.count} fields")
        out, i = bytearray(self.template), 0
        for offset, fmt, n in self.segments:
            fmt.pack_into(out, offset, *values[i:i + n])
            i += n
        return bytes(out)
