"""Scoring an episode: the success rule ("captured and held"), the per-episode metrics, the summary.

Success (:func:`capture_step`, :func:`is_success`): let ``d_k`` be the distance to the target after
step ``k`` (``k = 0`` is the reset state), ``k = 0..T``. The *capture step* is the smallest ``c`` with
``d_j <= success_tolerance`` for every ``j`` in ``c..T``; there is none when ``d_T > tol``. An
episode is a success when it has a capture step and did not terminate (tumble). A state that comes
within the tolerance and leaves it again is not captured at that time: only the last entry into
the tolerance ball that lasts to the episode's end counts. ``capture_time_s`` is ``c * dt`` (the
env's ``info["time"]`` at step ``c``). An env with extra success conditions (``LorentzDumbbell3D-v0``:
the out-of-plane bound) reports them per step as ``info["in_bounds"]``; the rollouts pass those flags
as ``in_bounds``, and a step counts as inside only where ``d_k <= tol`` and ``in_bounds[k]``.

:func:`capture_step` is the project's only implementation of this rule: ``lorentz-gym evaluate``
(:mod:`agents.evaluate`), :mod:`agents.policies.measure` and the training evaluation use it (all
re-exported by :mod:`agents.evaluate`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["EpisodeResult", "capture_step", "episode_from_trajectory", "first_entry_step", "is_success", "summarize"]


@dataclass
class EpisodeResult:
    """One scored episode (units: s, rad, C/kg); ``trajectory`` only when asked for.

    ``trajectory`` holds arrays over steps ``k = 0..T`` (``k = 0`` the reset state): ``time`` (s),
    ``theta`` (rad), ``theta_dot`` (rad/s), ``alpha`` (applied; the entry at k is the alpha applied
    during step k, 0 at k = 0), ``distance``, ``reward`` (the env's reward of step k, 0 at k = 0).
    """

    name: str
    success: bool
    capture_time_s: float | None
    optimal_time_s: float | None
    final_distance: float
    mean_abs_alpha: float
    mean_abs_q_over_m: float
    switches: int
    return_: float
    terminated: bool
    steps: int
    trajectory: dict[str, np.ndarray] | None = field(default=None, repr=False)

    def to_json(self) -> dict[str, Any]:
        """The episode's entry in the results JSON."""
        return {
            "name": self.name,
            "success": bool(self.success),
            "capture_time_s": None if self.capture_time_s is None else float(self.capture_time_s),
            "optimal_time_s": None if self.optimal_time_s is None else float(self.optimal_time_s),
            "final_distance": float(self.final_distance),
            "mean_abs_alpha": float(self.mean_abs_alpha),
            "mean_abs_q_over_m": float(self.mean_abs_q_over_m),
            "switches": int(self.switches),
            "return": float(self.return_),
            "terminated": bool(self.terminated),
            "steps": int(self.steps),
        }

    @classmethod
    def from_json(cls, entry: Mapping[str, Any]) -> EpisodeResult:
        """The inverse of :meth:`to_json` (no trajectory); ``ValueError`` on a malformed entry."""
        try:
            return cls(
                name=str(entry["name"]),
                success=bool(entry["success"]),
                capture_time_s=None if entry["capture_time_s"] is None else float(entry["capture_time_s"]),
                optimal_time_s=None if entry["optimal_time_s"] is None else float(entry["optimal_time_s"]),
                final_distance=float(entry["final_distance"]),
                mean_abs_alpha=float(entry["mean_abs_alpha"]),
                mean_abs_q_over_m=float(entry["mean_abs_q_over_m"]),
                switches=int(entry["switches"]),
                return_=float(entry["return"]),
                terminated=bool(entry["terminated"]),
                steps=int(entry["steps"]),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"malformed episode entry {entry!r}: {exc!r}") from exc


# -- the rule ------------------------------------------------------------------------------------
def capture_step(
    distances: Sequence[float] | np.ndarray, tolerance: float, in_bounds: Sequence[bool] | np.ndarray | None = None
) -> int | None:
    """Index of the first step from which the distance stays ``<= tolerance`` to the end, or None.

    ``distances[k]`` is the distance after step ``k`` (``k = 0`` the reset state). NaN counts as
    outside the tolerance. ``in_bounds`` (one flag per entry of ``distances``, default all True):
    the env's extra success conditions at each step (``info["in_bounds"]``); a step with False
    counts as outside.
    """
    d = np.asarray(distances, dtype=np.float64).reshape(-1)
    if d.size == 0:
        raise ValueError("distances must hold at least one value (the reset state)")
    inside = d <= tolerance
    if in_bounds is not None:
        ok = np.asarray(in_bounds, dtype=bool).reshape(-1)
        if ok.size != d.size:
            raise ValueError(f"in_bounds must hold one flag per distance ({d.size}), got {ok.size}")
        inside &= ok
    if not inside[-1]:
        return None
    outside = np.flatnonzero(~inside)
    return 0 if outside.size == 0 else int(outside[-1]) + 1


def first_entry_step(distances: Sequence[float] | np.ndarray, tolerance: float) -> int | None:
    """Index of the first step with the distance ``<= tolerance`` (NaN outside), or None: where an
    episode first reaches the tolerance ball, held or not. With :func:`capture_step` it splits a
    capture time into the approach (to the first entry) and the settling (first entry to capture)."""
    d = np.asarray(distances, dtype=np.float64).reshape(-1)
    inside = np.flatnonzero(d <= tolerance)
    return int(inside[0]) if inside.size else None


def is_success(
    distances: Sequence[float] | np.ndarray,
    terminated: bool,
    tolerance: float,
    in_bounds: Sequence[bool] | np.ndarray | None = None,
) -> bool:
    """The success rule: captured and held (:func:`capture_step` is not None) and not terminated (tumbled)."""
    c = capture_step(distances, tolerance) if in_bounds is None else capture_step(distances, tolerance, in_bounds)
    return c is not None and not bool(terminated)


def episode_from_trajectory(
    name: str,
    times: Sequence[float],
    distances: Sequence[float],
    alphas: Sequence[float],
    q_over_m: Sequence[float],
    rewards: Sequence[float],
    terminated: bool,
    tolerance: float,
    optimal_time_s: float | None = None,
    trajectory: dict[str, np.ndarray] | None = None,
    in_bounds: Sequence[bool] | None = None,
) -> EpisodeResult:
    """Score one episode from its per-step record.

    ``times`` (s) and ``distances`` run over ``k = 0..T`` (reset state first); ``alphas`` (applied
    charge ratio), ``q_over_m`` (C/kg) and ``rewards`` over the ``T`` steps. ``switches`` counts the
    steps whose applied alpha differs from the previous step's (the first step's alpha is not a
    switch); ``mean_abs_*`` are means over the ``T`` steps. ``in_bounds`` (over ``k = 0..T``, default
    all True): the env's extra success conditions per step (see :func:`capture_step`).
    """
    t = np.asarray(times, dtype=np.float64)
    d = np.asarray(distances, dtype=np.float64)
    a = np.asarray(alphas, dtype=np.float64)
    q = np.asarray(q_over_m, dtype=np.float64)
    r = np.asarray(rewards, dtype=np.float64)
    steps = a.size
    if steps < 1 or not (t.size == d.size == steps + 1) or q.size != steps or r.size != steps:
        raise ValueError(
            f"episode {name!r}: need times/distances of length T+1 and alphas/q_over_m/rewards of length T >= 1, "
            f"got {t.size}, {d.size}, {a.size}, {q.size}, {r.size}"
        )
    if in_bounds is not None and all(in_bounds):
        in_bounds = None  # nothing to add to the distance rule
    c = capture_step(d, tolerance) if in_bounds is None else capture_step(d, tolerance, in_bounds)
    success = is_success(d, terminated, tolerance, in_bounds)
    return EpisodeResult(
        name=name,
        success=bool(success),
        capture_time_s=None if c is None else float(t[c]),
        optimal_time_s=optimal_time_s,
        final_distance=float(d[-1]),
        mean_abs_alpha=float(np.mean(np.abs(a))),
        mean_abs_q_over_m=float(np.mean(np.abs(q))),
        switches=int(np.count_nonzero(a[1:] != a[:-1])),
        return_=float(np.sum(r)),
        terminated=bool(terminated),
        steps=int(steps),
        trajectory=trajectory,
    )


# -- summary ----------------------------------------------------------------------------------------
def _stat(values: Sequence[float], q: float) -> float | None:
    return float(np.percentile(np.asarray(values, dtype=np.float64), q)) if len(values) else None


def summarize(episodes: Sequence[EpisodeResult], orbital_period_s: float, wall_time_s: float) -> dict[str, Any]:
    """The results' summary.

    Capture-time statistics are over the successful episodes; the capture/optimal ratio over the
    successful episodes with a (positive) optimal time; ``success_rate_feasible`` over the episodes
    whose optimal time exists (None when no optimal times were computed). ``orbital_period_s`` (s)
    converts seconds to orbits.
    """
    n = len(episodes)
    wins = [e for e in episodes if e.success]
    times = [e.capture_time_s for e in wins if e.capture_time_s is not None]
    ratios = [
        e.capture_time_s / e.optimal_time_s
        for e in wins
        if e.capture_time_s is not None and e.optimal_time_s is not None and e.optimal_time_s > 0
    ]
    feasible = [e for e in episodes if e.optimal_time_s is not None]

    def orbits(x: float | None) -> float | None:
        return None if x is None else x / orbital_period_s

    med, p90 = _stat(times, 50), _stat(times, 90)
    return {
        "success_rate": len(wins) / n if n else None,
        "successes": len(wins),
        "median_capture_time_s": med,
        "p90_capture_time_s": p90,
        "median_capture_time_orbits": orbits(med),
        "p90_capture_time_orbits": orbits(p90),
        "median_capture_over_optimal": _stat(ratios, 50),
        "p90_capture_over_optimal": _stat(ratios, 90),
        "ratio_episodes": len(ratios),
        "mean_abs_alpha": float(np.mean([e.mean_abs_alpha for e in episodes])) if n else None,
        "mean_abs_q_over_m": float(np.mean([e.mean_abs_q_over_m for e in episodes])) if n else None,
        "median_switches": _stat([e.switches for e in episodes], 50),
        "feasible_episodes": len(feasible),
        "success_rate_feasible": (sum(e.success for e in feasible) / len(feasible)) if feasible else None,
        "episodes": n,
        "wall_time_s": float(wall_time_s),
    }
