"""Argument checks shared by the generators: each error names the argument and the allowed range."""

from __future__ import annotations

import math
from numbers import Real


def check_real(name: str, value, low=-math.inf, high=math.inf, low_open=False, high_open=False) -> float:
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(float(value)):
        raise ValueError(f"{name} must be a finite number{_range_text(low, high, low_open, high_open)}, "
                         f"got {value!r}")
    value = float(value)
    too_low = value <= low if low_open else value < low
    too_high = value >= high if high_open else value > high
    if too_low or too_high:
        raise ValueError(f"{name} must be{_range_text(low, high, low_open, high_open)}, got {value:g}")
    return value


def check_positive(name: str, value) -> float:
    return check_real(name, value, 0.0, low_open=True)


def check_non_negative(name: str, value) -> float:
    return check_real(name, value, 0.0)


def _range_text(low, high, low_open, high_open) -> str:
    if low == -math.inf and high == math.inf:
        return ""
    if high == math.inf:
        return f" {'>' if low_open else '>='} {low:g}"
    if low == -math.inf:
        return f" {'<' if high_open else '<='} {high:g}"
    return f" in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
