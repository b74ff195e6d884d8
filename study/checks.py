"""Small validation helpers shared by every layer of ``study`` (a leaf: it imports nothing of the project).

Pure math used onboard lives in ``saa_core`` (``saa_core.conventions.wrap_pi``); these are the checks of values
read from files and tables, with the one-line messages the house rules ask for: the label names the file and
the field, the message what is allowed.
"""

from __future__ import annotations

import math
from typing import Any


def is_real(value: Any) -> bool:
    """An int or float that is not a bool (``True`` is an int in Python; a True radius is a bug, not 1.0)."""
    return isinstance(value, int | float) and not isinstance(value, bool)


def is_finite_real(value: Any) -> bool:
    return is_real(value) and math.isfinite(value)


def real_in(label: str, value: Any, low: float, high: float, *, error: type[Exception] = ValueError) -> float:
    """``value`` as a float if it is a finite number in ``[low, high]``; else ``error`` naming ``label``."""
    if not is_real(value):
        raise error(f"{label} must be a number, got {value!r}")
    if not (math.isfinite(value) and low <= value <= high):
        raise error(f"{label} = {value!r} is out of range; allowed {low:g} .. {high:g}")
    return float(value)


def integer_in(label: str, value: Any, low: int, high: int, *, error: type[Exception] = ValueError) -> int:
    """``value`` if it is an int (not a bool, not a float) in ``[low, high]``; else ``error`` naming ``label``."""
    if not (isinstance(value, int) and not isinstance(value, bool)):
        raise error(f"{label} must be an integer, got {value!r}")
    if not low <= value <= high:
        raise error(f"{label} = {value!r} is out of range; allowed {low:g} .. {high:g}")
    return value


def one_line(exc: BaseException) -> str:
    """An exception as one line: its message's first line (OS errors: the file and the error)."""
    if isinstance(exc, OSError) and exc.strerror:
        where = f"{exc.filename}: " if exc.filename else ""
        return f"{where}{exc.strerror}"
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__
