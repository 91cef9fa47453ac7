"""The one validator of user-supplied numbers: real, finite, and (optionally) in a range.

Every settings class and reset option of the package (``SatelliteParams``, ``RewardWeights``,
``EnvConfig``, the reset options of both envs, the paper's functions) checks its numbers here,
so every bad value gets the same kind of ``ValueError``: it names the parameter, the allowed
range and the value it got.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

__all__ = ["finite_real", "integer_in_range"]


def _range_text(low: float | None, high: float | None, low_open: bool, high_open: bool) -> str:
    lo = "(-inf" if low is None else ("(" if low_open else "[") + f"{low:g}"
    hi = "inf)" if high is None else f"{high:g}" + (")" if high_open else "]")
    return f"{lo}, {hi}"


def finite_real(
    name: str,
    value: Any,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
    unit: str = "",
) -> float:
    """``value`` as a Python float, or ``ValueError`` naming ``name`` and the allowed range.

    Accepts Python and numpy reals (and 0-d numpy arrays of them); rejects bools, strings,
    complex numbers, NaN and infinities, and values outside ``[low, high]`` (an open end with
    ``low_open`` / ``high_open``). ``unit`` is only used in the message.
    """
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    allowed = _range_text(low, high, low_open, high_open)
    suffix = f" {unit}" if unit else ""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a finite real number in {allowed}{suffix}, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"{name} must be a finite real number in {allowed}{suffix}, got {value!r}")
    if low is not None and (x < low or (low_open and x == low)):
        raise ValueError(f"{name} must be in {allowed}{suffix}, got {value!r}")
    if high is not None and (x > high or (high_open and x == high)):
        raise ValueError(f"{name} must be in {allowed}{suffix}, got {value!r}")
    return x


def integer_in_range(name: str, value: Any, low: int, high: int | None = None) -> int:
    """``value`` as a Python int in ``[low, high]``, or ``ValueError`` naming ``name`` and the range."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    allowed = f"[{low}, {'inf)' if high is None else str(high) + ']'}"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name} must be an integer in {allowed}, got {value!r}")
    i = int(value)
    if i < low or (high is not None and i > high):
        raise ValueError(f"{name} must be an integer in {allowed}, got {value!r}")
    return i
