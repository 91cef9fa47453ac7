"""Deprecated: the paper's mathematics moved to :mod:`lorentz_gym.paper` (this shim goes in the next release).

``lorentz_gym.analysis`` re-exports the names of :mod:`lorentz_gym.paper` (equilibria, Table 1,
section 5.4 numbers, the constants) and warns on import. The scipy simulation, the figures and
the report writer moved next to the ``reproduce`` command, to :mod:`agents.reproduction`
(``simulation``, ``figures``, ``report``); they are not importable from here, because the env
package never imports ``agents`` (imports run benchmarks -> agents -> lorentz_gym).
"""

from __future__ import annotations

import warnings
from typing import Any

from lorentz_gym.paper import *  # noqa: F403
from lorentz_gym.paper import __all__ as _paper_all

__all__ = list(_paper_all)

#: where each name that ``lorentz_gym.analysis`` had and ``lorentz_gym.paper`` has not went
MOVED: dict[str, str] = {
    "arc_time": "agents.reproduction.simulation",
    "simulate_manoeuvre": "agents.reproduction.simulation",
    "plot_phase_portrait": "agents.reproduction.figures",
    "plot_manoeuvre": "agents.reproduction.figures",
    "reproduce": "agents.reproduction.report",
    "render_report_md": "agents.reproduction.markdown",
}

warnings.warn(
    "lorentz_gym.analysis is deprecated and will be removed in the next release: import the paper's "
    "mathematics from lorentz_gym.paper; simulate_manoeuvre and arc_time moved to "
    "agents.reproduction.simulation, plot_phase_portrait and plot_manoeuvre to agents.reproduction.figures, "
    "reproduce and render_report_md to agents.reproduction.report and agents.reproduction.markdown",
    DeprecationWarning,
    stacklevel=2,
)


def __getattr__(name: str) -> Any:
    if name in MOVED:
        raise AttributeError(
            f"lorentz_gym.analysis.{name} moved to {MOVED[name]}: use `from {MOVED[name]} import {name}`"
        )
    raise AttributeError(f"module 'lorentz_gym.analysis' has no attribute {name!r}")
