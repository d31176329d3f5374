"""The frames between an OpenFAST plant and its child process: one kind byte, a 4-byte
little-endian length, the payload. Hand-written because it is ten lines and runs at every
glue step (multiprocessing would fork the parent's ROS state; pickling costs more)."""

from __future__ import annotations

import struct

READY, STEP, OUTPUTS, WARNING, FATAL, END, DONE = b"R", b"S", b"O", b"W", b"F", b"E", b"D"
CHECKPOINT = b"C"          # parent: the checkpoint root to write; child: written (wall seconds)
STEP_FORMAT = struct.Struct("<Idd")        # glue steps, generator torque [N*m], pitch [rad]
TIME_FORMAT = struct.Struct("<d")          # wall seconds the glue steps took
_HEADER = struct.Struct("<cI")


def send(stream, kind: bytes, payload: bytes) -> None:
    stream.write(_HEADER.pack(kind, len(payload)) + payload)


def _read(stream, n: int) -> bytes | None:
    chunks, left = [], n
    while left:
        chunk = stream.read(left)
        if not chunk:
            return None
        chunks.append(chunk)
        left -= len(chunk)
    return b"".join(chunks)


def receive(stream) -> tuple[bytes | None, bytes]:
    """(kind, payload); (None, b"") when the other side has gone."""
    header = _read(stream, _HEADER.size)
    if header is None:
        return None, b""
    kind, size = _HEADER.unpack(header)
    payload = _read(stream, size) if size else b""
    return (kind, payload) if payload is not None else (None, b"")
