"""ROS parameters declared with descriptors and refused with a reason (the tables' `Spec`:
`runtime.spec`, ROS-free)."""

from __future__ import annotations

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.node import Node

from fowt_msgs_py.checks import InputError

from .spec import MODES, Spec

__all__ = ["MODES", "Spec", "declare_all", "descriptor", "help_text", "refuse"]

def descriptor(name: str, spec: Spec) -> ParameterDescriptor:
    """The descriptor `ros2 param describe` shows: description, read-only, range or choices."""
    d = ParameterDescriptor(name=name, description=spec.description, read_only=spec.read_only)
    if spec.choices:
        d.additional_constraints = "one of " + ", ".join(spec.choices)
    if spec.low is not None and isinstance(spec.default, float):
        d.floating_point_range = [FloatingPointRange(from_value=float(spec.low), to_value=float(spec.high))]
    elif spec.low is not None and isinstance(spec.default, int) and not isinstance(spec.default, bool):
        d.integer_range = [IntegerRange(from_value=int(spec.low), to_value=int(spec.high), step=1)]
    return d


def declare_all(node: Node, specs: dict[str, Spec]) -> dict:
    """Declare every parameter; refuse bad start values with InputError (one line)."""
    values = {}
    for name, spec in specs.items():
        try:
            value = node.declare_parameter(name, spec.default, descriptor(name, spec)).value
        except Exception as exc:   # rclpy raises several types here, each with a clear text
            raise InputError(f"{name}: {exc}") from None
        reason = spec.check(name, value)
        if reason:
            raise InputError(reason)
        values[name] = value
    return values


def refuse(specs: dict[str, Spec], params, extra=None) -> SetParametersResult:
    """The set-parameters verdict: per-spec checks, then the node's own cross-checks."""
    for p in params:
        spec = specs.get(p.name)
        if spec is None:
            continue
        if spec.read_only:
            return SetParametersResult(successful=False, reason=f"{p.name}: fixed at start")
        reason = spec.check(p.name, p.value)
        if reason:
            return SetParametersResult(successful=False, reason=reason)
    if extra is not None:
        reason = extra({p.name: p.value for p in params})
        if reason:
            return SetParametersResult(successful=False, reason=reason)
    return SetParametersResult(successful=True)


def help_text(package: str, executable: str, specs: dict) -> str:
    """`ros2 run PACKAGE EXECUTABLE --help`: how parameters are given, and each one's default,
    allowed values and meaning (the descriptors `ros2 param describe` shows, before a run)."""
    lines = [f"usage: ros2 run {package} {executable} [--ros-args (-p NAME:=VALUE | "
             "--params-file FILE.yaml) ...]", "",
             f"Parameters of node '{executable}' (read-only ones only at start; the others also "
             "with `ros2 param set` while it runs):"]
    for name, spec in specs.items():
        allowed = (f"one of {', '.join(spec.choices)}" if spec.choices else
                   f"{spec.low:g} to {spec.high:g}" if spec.low is not None else "")
        notes = "; ".join(x for x in (allowed, "read-only" if spec.read_only else "") if x)
        lines.append(f"  {name} (default {spec.default!r}{'; ' + notes if notes else ''})")
        lines.append(f"      {spec.description}")
    return "\n".join(lines)

