"""Checked input values: each validator returns the value in its canonical type or raises a ValueError that
names the field and the offending value, before any work is done (the house rule for bad input).

The messages are part of the interface (tests match them): keep their wording."""
from __future__ import annotations

import math

import numpy as np


def _as_float(value) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def finite_positive(name: str, value) -> float:
    """``value`` as float; raise ``ValueError('<name> must be a finite positive number, got ...')`` otherwise."""
    v = _as_float(value)
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"{name} must be a finite positive number, got {value!r}")
    return v


def nonnegative(name: str, value) -> float:
    """``value`` as float; raise ``ValueError('<name> must be a finite number >= 0, got ...')`` otherwise."""
    v = _as_float(value)
    if not (math.isfinite(v) and v >= 0.0):
        raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    return v


def finite(name: str, value) -> float:
    """``value`` as a finite float; raise ``ValueError('<name> must be finite, got ...')`` otherwise."""
    v = _as_float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def is_integer(value) -> bool:
    """A Python or numpy integer, not a bool."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


def integer_at_least(name: str, value, minimum: int = 1) -> int:
    """``value`` as int; raise ``ValueError('<name> must be an integer >= <minimum>, got ...')`` otherwise."""
    if not is_integer(value) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def integer_in(name: str, value, lower: int, upper: int, why: str | None = None) -> int:
    """``value`` as int in lower..upper; raise ``ValueError('<name> must be an integer in lower..upper
    (why), got ...')`` otherwise."""
    if not is_integer(value) or not lower <= value <= upper:
        extra = f" ({why})" if why else ""
        raise ValueError(f"{name} must be an integer in {lower}..{upper}{extra}, got {value!r}")
    return int(value)


def count(name: str, value, upper: int, what: str = "the number of free coordinates") -> int:
    """A count in 1..upper (how many modes, frames, ...): ``integer_in(name, value, 1, upper, what)``."""
    return integer_in(name, value, 1, upper, what)


def finite_vector(name: str, value, n: int = 3) -> np.ndarray:
    """``value`` as a float array of ``n`` finite numbers, or ValueError naming ``name`` and the value."""
    try:
        v = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a sequence of {n} finite numbers, got {value!r}") from None
    if v.size != n or not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be a sequence of {n} finite numbers, got {value!r}")
    return v


def unit_vector(name: str, value) -> np.ndarray:
    """``value`` (3 finite numbers, not all zero) scaled to unit length, or ValueError naming ``name``."""
    v = finite_vector(name, value)
    n = float(np.linalg.norm(v))
    if n == 0.0:
        raise ValueError(f"{name} must be a nonzero vector, got {value!r}")
    return v / n
