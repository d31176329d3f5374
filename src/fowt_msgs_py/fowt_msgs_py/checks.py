"""How every package judges what it is given: one error type for input a user can fix, and
one check of "a finite number in a range" with one message form,

    NAME: VALUE, need a finite number in [LOW, HIGH] UNIT

(`> LOW`, `>= LOW`, `< HIGH`, `<= HIGH` for a half-open range; "an integer" for integers).

In fowt_msgs_py, the lowest package, so that the message readers here, the model core and the
command lines of fowt_sim and fowt_control raise and catch the same type. No ROS here.
"""

from __future__ import annotations

import contextlib
import math
from numbers import Integral, Real


class InputError(ValueError):
    """Input a user can fix (a flag, a file, a key, a message field): its text is one line
    naming the input and what is allowed. A command line prints it and exits 2; any other
    exception is a bug and stays a traceback. Raised where the input is judged."""


def range_text(low: float = -math.inf, high: float = math.inf, low_open: bool = False,
               high_open: bool = False) -> str:
    """' in [0, 1)', ' > 0', ' <= 5' or '' (no bound)."""
    if low == -math.inf and high == math.inf:
        return ""
    if high == math.inf:
        return f" {'>' if low_open else '>='} {_bound(low)}"
    if low == -math.inf:
        return f" {'<' if high_open else '<='} {_bound(high)}"
    return f" in {'(' if low_open else '['}{_bound(low)}, {_bound(high)}{')' if high_open else ']'}"


def _bound(x: float) -> str:
    """A whole bound as an integer (1000000000, not 1e+09), any other in %g."""
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e16 else f"{x:g}"


def verdict(value, low: float = -math.inf, high: float = math.inf, *, low_open: bool = False,
            high_open: bool = False, integer: bool = False, unit: str = "") -> str | None:
    """Why `value` is refused ('VALUE, need ...'), or None when it is a finite number (an
    integer when `integer`) in the range."""
    kind = Integral if integer else Real
    number = not isinstance(value, bool) and isinstance(value, kind) and math.isfinite(value)
    if number and (low < value if low_open else low <= value) and (value < high if high_open
                                                                   else value <= high):
        return None
    shown = f"{value:g}" if number and isinstance(value, float) else repr(value)
    what = "an integer" if integer else "a finite number"
    return f"{shown}, need {what}{range_text(low, high, low_open, high_open)}{' ' + unit if unit else ''}"


def check_number(name: str, value, low: float = -math.inf, high: float = math.inf, *,
                 low_open: bool = False, high_open: bool = False, integer: bool = False,
                 unit: str = "", error: type[Exception] = InputError):
    """`value` (a float, or an int when `integer`) if it is a finite number in the range;
    else `error` with the one message form 'NAME: VALUE, need ...'."""
    why = verdict(value, low, high, low_open=low_open, high_open=high_open, integer=integer, unit=unit)
    if why:
        raise error(f"{name}: {why}")
    return int(value) if integer else float(value)


def check_numbers(name: str, values, low: float = -math.inf, high: float = math.inf, *,
                  low_open: bool = False, high_open: bool = False, unit: str = ""):
    """`values` (a numpy array: numpy is the caller's, this package has none) if every element
    is a finite number in the range; else InputError for the first one refused, in the one
    message form with its index: 'NAME[I]: VALUE, need ...'."""
    inside = ((values > low) if low_open else (values >= low)) & \
             ((values < high) if high_open else (values <= high)) & (abs(values) < math.inf)
    if not inside.all():
        i = int((~inside).argmax())
        check_number(f"{name}[{i}]", float(values.flat[i]), low, high, low_open=low_open,
                     high_open=high_open, unit=unit)
    return values


@contextlib.contextmanager
def user_file(path, action: str = "write"):
    """An OSError on a file the user named (`--out`, a recording, a summary) as InputError:
    'PATH: cannot ACTION (No such file or directory)'."""
    try:
        yield
    except OSError as exc:
        raise InputError(f"{path}: cannot {action} ({exc.strerror or exc})") from None
