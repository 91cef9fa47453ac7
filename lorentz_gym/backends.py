"""The one vocabulary for an env's compute path, and its resolver.

Both envs take ``backend=``:

* ``"reference"``: :func:`lorentz_gym.task.transition` run by Python on floats (single env)
  or by numpy on arrays (vector env): the reference;
* ``"numba"``: the same function compiled (:mod:`lorentz_gym.fast`, the ``fast`` extra);
* ``"auto"``: ``"numba"`` where numba is installed, else ``"reference"``.

The single env's default is ``"reference"`` (the compiled step costs a one-time compile of
several seconds per process); the vector env's is ``"auto"``. The old spellings
``"python"`` (single env) and ``"numpy"`` (vector env) mean ``"reference"`` and still work
for one release, with a ``DeprecationWarning``.
"""

from __future__ import annotations

import importlib.util
import warnings
from typing import Any

__all__ = ["BACKENDS", "DEPRECATED_BACKENDS", "NUMBA_AVAILABLE", "resolve_backend"]

#: The values of ``backend=`` (both envs).
BACKENDS = ("reference", "numba", "auto")
#: Old spellings -> the current name (deprecated in 0.2, removed in 0.3).
DEPRECATED_BACKENDS = {"python": "reference", "numpy": "reference"}
#: True when numba is importable (the ``fast`` extra); numba itself is imported only to compile.
NUMBA_AVAILABLE = importlib.util.find_spec("numba") is not None


def resolve_backend(requested: Any, numba_available: bool | None = None) -> str:
    """The compute path used for ``backend=requested``: ``"reference"`` or ``"numba"``.

    ``ValueError`` for an unknown value, or for ``"numba"`` without numba installed.
    ``numba_available`` defaults to whether numba can be imported.
    """
    if numba_available is None:
        from lorentz_gym import fast

        numba_available = fast.AVAILABLE
    if isinstance(requested, str) and requested in DEPRECATED_BACKENDS:
        new = DEPRECATED_BACKENDS[requested]
        warnings.warn(
            f"backend={requested!r} is deprecated; use backend={new!r} (same behaviour)",
            DeprecationWarning,
            stacklevel=3,
        )
        requested = new
    if not isinstance(requested, str) or requested not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {requested!r}")
    if requested == "auto":
        return "numba" if numba_available else "reference"
    if requested == "numba" and not numba_available:
        raise ValueError("backend='numba' needs numba (pip install lorentz-gym[fast]); use 'reference' or 'auto'")
    return requested
