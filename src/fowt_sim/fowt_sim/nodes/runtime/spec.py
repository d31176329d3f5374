"""A node parameter's entry in its node's table (`Spec`: default, description, range or
choices, read-only) and its check. ROS-free, so that `fowt launch` and the launch file read
the same tables the nodes declare (`parameters.declare_all`) without importing rclpy."""

from __future__ import annotations

import math

from fowt_msgs_py.checks import verdict

MODES = ("realtime", "fast", "lockstep")


class Spec:
    """A ROS parameter: default, description, numeric range or choices, read-only."""

    def __init__(self, default, description, low=None, high=None, choices=None, read_only=False):
        self.default, self.description = default, description
        self.low, self.high, self.choices, self.read_only = low, high, choices, read_only

    def check(self, name: str, value) -> str | None:
        """Why `value` is refused, or None (rclpy checks the range too; this adds choices and NaN)."""
        if self.choices and value not in self.choices:
            return f"{name}: {value!r} is not one of {', '.join(self.choices)}"
        if isinstance(value, float) or (self.low is not None and isinstance(value, int)):
            low, high = (-math.inf, math.inf) if self.low is None else (self.low, self.high)
            why = verdict(value, low, high, integer=not isinstance(self.default, float))
            return f"{name}: {why}" if why else None
        return None
