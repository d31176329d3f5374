"""ROS parameters declared with descriptors and refused with a reason."""

from __future__ import annotations

import math

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.node import Node

from fowt_msgs_py.checks import InputError, verdict

MODES = ("realtime", "fast", "lockstep")


class Spec:
    """A ROS parameter: default, description, numeric range or choices, read-only."""

    def __init__(self, default, description, low=None, high=None, choices=None, read_only=False):
        self.default, self.description = default, description
        self.low, self.high, self.choices, self.read_only = low, high, choices, read_only

    def descriptor(self, name: str) -> ParameterDescriptor:
        d = ParameterDescriptor(name=name, description=self.description, read_only=self.read_only)
        if self.choices:
            d.additional_constraints = "one of " + ", ".join(self.choices)
        if self.low is not None and isinstance(self.default, float):
            d.floating_point_range = [FloatingPointRange(from_value=float(self.low),
                                                         to_value=float(self.high))]
        elif self.low is not None and isinstance(self.default, int) and not isinstance(self.default, bool):
            d.integer_range = [IntegerRange(from_value=int(self.low), to_value=int(self.high), step=1)]
        return d

    def check(self, name: str, value) -> str | None:
        """Why `value` is refused, or None (rclpy checks the range too; this adds choices and NaN)."""
        if self.choices and value not in self.choices:
            return f"{name}: {value!r} is not one of {', '.join(self.choices)}"
        if isinstance(value, float) or (self.low is not None and isinstance(value, int)):
            low, high = (-math.inf, math.inf) if self.low is None else (self.low, self.high)
            why = verdict(value, low, high, integer=not isinstance(self.default, float))
            return f"{name}: {why}" if why else None
        return None


def declare_all(node: Node, specs: dict[str, Spec]) -> dict:
    """Declare every parameter; refuse bad start values with InputError (one line)."""
    values = {}
    for name, spec in specs.items():
        try:
            value = node.declare_parameter(name, spec.default, spec.descriptor(name)).value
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

