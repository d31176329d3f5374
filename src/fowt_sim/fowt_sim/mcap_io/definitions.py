"""rosbag2's `ros2msg` schema text, built from the installed `.msg` files (no ROS import).

Format (rosbag2 `LocalMessageDefinitionSource`, documented in rosbag2's
`docs/message_definition_encoding.md`): the top-level `.msg` file verbatim, then every
dependency once, depth first in sorted order of the type names as written in the
`.msg` files, each preceded by a newline, a line of 80 `=` and a line `MSG: pkg/Name`.
"""

from __future__ import annotations

import functools
import importlib
import os
import re
import sys
from pathlib import Path

from fowt_msgs_py.checks import InputError

SEPARATOR = "=" * 80
PRIMITIVE_TYPES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring"})
# The first token of a field line, with an optional array suffix (rosbag2's rule).
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_NAME = r"[a-zA-Z][a-zA-Z0-9_]*"
_TYPE = re.compile(rf"^({_NAME})/(?:({_NAME})/)?({_NAME})$")


class DefinitionNotFoundError(InputError, LookupError):
    """No `.msg` file for a type under any ament prefix, or no Python class for it."""


def split_type(type_name: str) -> tuple[str, str, str]:
    """'pkg/msg/Name' or 'pkg/Name' -> ('pkg', 'msg', 'Name')."""
    m = _TYPE.match(type_name)
    if not m:
        raise InputError(f"not a ROS interface type name: {type_name!r} (expected pkg/msg/Name)")
    return m.group(1), m.group(2) or "msg", m.group(3)


def ament_prefixes() -> list[str]:
    """$AMENT_PREFIX_PATH entries, then sys.prefix (where the PyPI ROS wheels put share/)."""
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    if sys.prefix not in prefixes:
        prefixes.append(sys.prefix)
    return prefixes


def find_msg_file(type_name: str, prefixes: list[str] | None = None) -> Path:
    pkg, ns, name = split_type(type_name)
    searched = []
    for prefix in prefixes if prefixes is not None else ament_prefixes():
        path = Path(prefix) / "share" / pkg / ns / f"{name}.msg"
        if path.is_file():
            return path
        searched.append(str(path))
    raise DefinitionNotFoundError(f"no .msg definition for {type_name}; looked in: "
                                  + ", ".join(searched))


def msg_dependencies(text: str, package: str) -> list[str]:
    """Non-primitive field types of a .msg text, as written ('pkg/Name'), sorted, unique."""
    deps = set()
    for m in _FIELD_TYPE.finditer(text):
        t = m.group(1)
        if t in PRIMITIVE_TYPES:
            continue
        deps.add(t if "/" in t else f"{package}/{t}")
    return sorted(deps)


@functools.cache
def _cached_definition(type_name: str, prefixes: tuple[str, ...]) -> str:
    seen: set[tuple[str, str, str]] = set()
    texts: dict[tuple[str, str, str], str] = {}

    def load(t: str) -> str:
        key = split_type(t)
        if key not in texts:
            texts[key] = find_msg_file(t, list(prefixes)).read_text(encoding="utf-8")
        return texts[key]

    def append(t: str, depth: int) -> str:
        if depth <= 0:
            raise RecursionError(f"definition of {type_name} nests too deeply")
        text = load(t)
        out = [text]
        for dep in msg_dependencies(text, split_type(t)[0]):
            key = split_type(dep)
            if key in seen:
                continue
            seen.add(key)
            out.append(f"\n{SEPARATOR}\nMSG: {dep}\n")
            out.append(append(dep, depth - 1))
        return "".join(out)

    return append(type_name, 50)


def message_definition(type_name: str, prefixes: list[str] | None = None) -> str:
    """rosbag2's complete `ros2msg` definition of `type_name` ('geometry_msgs/msg/PoseStamped')."""
    return _cached_definition(type_name, tuple(prefixes if prefixes is not None else ament_prefixes()))


def get_message_class(type_name: str) -> type:
    """The generated Python class of 'pkg/msg/Name' (needs the ROS Python packages)."""
    pkg, ns, name = split_type(type_name)
    try:
        return getattr(importlib.import_module(f"{pkg}.{ns}"), name)
    except (ImportError, AttributeError) as exc:
        raise DefinitionNotFoundError(f"cannot import message type {type_name}: {exc}") from exc
