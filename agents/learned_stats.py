"""Aggregate scores over seeds with rliable: IQM and mean with 95% stratified-bootstrap intervals.

Scores are one value per run (seed) and task; here a "task" is one algorithm x action type, so
each aggregate is over that pair's seeds. ``rliable`` (Agarwal et al. 2021) does the bootstrap;
install it with the ``learning`` extra.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

__all__ = ["aggregate_over_seeds"]


def aggregate_over_seeds(
    scores: Mapping[str, Sequence[float] | np.ndarray], reps: int = 50_000, seed: int = 0
) -> dict[str, dict[str, Any]]:
    """Per name: ``iqm``, ``mean`` and their 95% stratified-bootstrap intervals over the runs.

    ``scores[name]`` is one score per run (shape ``(runs,)``) or ``(runs, tasks)``. Returns
    ``{name: {"n_runs", "iqm", "iqm_ci": [lo, hi], "mean", "mean_ci": [lo, hi], "scores"}}``.
    Raises ``ValueError`` for an empty or non-finite score list.
    """
    from rliable import library as rly
    from rliable import metrics

    arrays: dict[str, np.ndarray] = {}
    for name, values in scores.items():
        a = np.asarray(values, dtype=np.float64)
        a = a.reshape(-1, 1) if a.ndim == 1 else a
        if a.size == 0 or not np.all(np.isfinite(a)):
            raise ValueError(f"scores[{name!r}] must be a non-empty array of finite numbers, got {values!r}")
        arrays[name] = a

    def both(x: np.ndarray) -> np.ndarray:
        return np.array([metrics.aggregate_iqm(x), metrics.aggregate_mean(x)])

    import warnings

    # rliable's StratifiedBootstrap draws its resamples from the global NumPy RNG (np.random.choice in
    # update_indices), not from the random_state it is given: seed the global state for the call and
    # restore it afterwards, so an interval depends only on the scores, reps and seed (and, with several
    # names in one call, on the names before it: benchmarks/learning.py calls once per name).
    saved = np.random.get_state()
    np.random.seed(seed)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FutureWarning)  # arch's RandomState deprecation, inside rliable
            points, intervals = rly.get_interval_estimates(
                arrays, both, reps=int(reps), random_state=np.random.RandomState(seed)
            )
    finally:
        np.random.set_state(saved)
    out: dict[str, dict[str, Any]] = {}
    for name, a in arrays.items():
        p, ci = points[name], intervals[name]
        out[name] = {
            "n_runs": int(a.shape[0]),
            "iqm": float(p[0]),
            "iqm_ci": [float(ci[0, 0]), float(ci[1, 0])],
            "mean": float(p[1]),
            "mean_ci": [float(ci[0, 1]), float(ci[1, 1])],
            "scores": a.reshape(-1).tolist() if a.shape[1] == 1 else a.tolist(),
        }
    return out
