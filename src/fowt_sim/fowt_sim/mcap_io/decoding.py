"""The one schema check and decoder cache of both readers (`reader`, `bulk`): a ros2msg/cdr
channel's decoder from mcap_ros2's public DecoderFactory, built once per schema text (a
schema id is only unique within one file, and the readers go over many)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from mcap_ros2.decoder import DecoderFactory

_CACHE: dict[tuple[str, bytes], Callable[[bytes], Any]] = {}


def is_ros2_cdr(schema, message_encoding: str = "cdr") -> bool:
    return schema is not None and schema.encoding == "ros2msg" and message_encoding == "cdr"


def decoder(schema) -> Callable[[bytes], Any]:
    """bytes -> message of a ros2msg schema (callers check `is_ros2_cdr` first)."""
    key = (schema.name, bytes(schema.data))
    found = _CACHE.get(key)
    if found is None:
        # (a factory of its own: a factory caches by schema id, which another file reuses)
        found = _CACHE[key] = DecoderFactory().decoder_for("cdr", schema)
    return found
