"""Argument checks shared by the trainer, the tuner and the benchmark scripts (before any work)."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np


def require_integers(items: Iterable[tuple[str, Any]], low: int = 1, none_ok: bool = True) -> None:
    """``ValueError`` ``"<name> must be an integer >= <low>, got <value>"`` for the first ``(name, value)``
    whose value is not an integer (``bool`` is not one) of at least ``low``; ``None`` passes where
    ``none_ok`` (a setting left to its default)."""
    for name, value in items:
        if value is None and none_ok:
            continue
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
            raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
