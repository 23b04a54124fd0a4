"""The checks every input boundary shares: numbers (stations, runs, ride limits, sweeps) and input paths."""

from __future__ import annotations

import math
import numbers
from pathlib import Path

import numpy as np

from .errors import ParameterError

__all__ = ["is_number", "is_finite_number", "checked_number", "is_file"]


def is_number(value) -> bool:
    """A real number of any numeric type (int, float, NumPy scalars), not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def is_finite_number(value) -> bool:
    """A real number that is finite as a float (an integer beyond the float range is not)."""
    try:
        return is_number(value) and math.isfinite(float(value))
    except OverflowError:
        return False


def checked_number(name, value, unit, low=0.0, *, strict=True, upper=math.inf) -> float:
    """``value`` as a float if it is a finite number above ``low`` (at least, with ``strict=False``) and at most
    ``upper``; a one-line :class:`ParameterError` carrying the key and value otherwise."""
    ok = is_finite_number(value) and (value > low if strict else value >= low) and value <= upper
    if not ok:
        rel = ">" if strict else ">="
        allowed = f"a finite number {rel} {low:g}" if upper == math.inf else f"a number {rel} {low:g} and <= {upper:g}"
        raise ParameterError(f"{name} = {value!r}: must be {allowed} [{unit}]", key=name, value=value)
    return float(value)


def is_file(path) -> bool:
    """Whether ``path`` names an existing file; False (not an error) for a name too long for the filesystem or one
    with a NUL byte, so that the caller's one-line error about a missing file covers those too."""
    try:
        return Path(path).is_file()
    except (OSError, ValueError):
        return False
