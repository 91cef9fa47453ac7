"""Success evaluation of a learned policy during and after training, on the batched vector env.

Episode ``i`` of an evaluation with seed ``S`` is the registered env reset with seed ``S + i``
(the default start and target distribution: the same start state and target as
``gym.make("LorentzPendulum-v0").reset(seed=S + i)``), run for the episode's 400 steps or until it
tumbles. All episodes step together in one native vector env (numpy backend), one batched
``predict`` per step. Success is the project's one rule, :func:`agents.evaluate.capture_step`:
captured and held to the episode's end, not tumbled; the capture time (s) is the env time at the
capture step.

Seeds: training envs are seeded ``seed + k`` (k < n_envs, small numbers), model selection uses
:data:`PERIODIC_EVAL_SEED` + i, the final held-out evaluation :data:`FINAL_EVAL_SEED` + i and the
learning curves :data:`CURVE_EVAL_SEED` + i, so the three never share an episode.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

__all__ = [
    "CURVE_EVAL_SEED",
    "FINAL_EVAL_SEED",
    "PERIODIC_EVAL_SEED",
    "evaluate_policy_success",
    "summary",
]

#: first episode seed of the periodic (model-selection) evaluation
PERIODIC_EVAL_SEED = 1_000_000
#: first episode seed of the final held-out evaluation (never used in training or model selection)
FINAL_EVAL_SEED = 10_000_000
#: first episode seed of the learning-curve evaluations (benchmarks/learning.py)
CURVE_EVAL_SEED = 20_000_000
#: env kwargs that pick the implementation of the vector env, not the task
_VECTOR_ONLY = ("backend", "render_mode")


def evaluate_policy_success(
    predict: Callable[[np.ndarray], np.ndarray],
    env_kwargs: Mapping[str, Any] | None = None,
    n_episodes: int = 200,
    seed: int = FINAL_EVAL_SEED,
    batch: int = 256,
    env_id: str = "LorentzPendulum-v0",
) -> dict[str, Any]:
    """Roll out ``predict`` (batch of raw observations -> batch of actions) on ``n_episodes`` seeded episodes.

    ``env_id``: the registered env (``LorentzPendulumEccentric-v0`` also works: its vector env
    takes the same kwargs plus ``eccentricity``).

    Returns success_rate (captured and held, :func:`agents.evaluate.capture_step`),
    final_step_success_rate (the last step's ``info["is_success"]``), tumble_rate,
    median_capture_time_s (s, over successes; NaN if none), mean_return, n_episodes, seed, and
    the per-episode lists ``success``, ``capture_time_s`` (NaN where none), ``start`` (theta rad,
    theta_dot rad/s, target rad of each episode).
    """
    import gymnasium as gym

    import lorentz_gym  # noqa: F401  (registers the env)
    from agents.evaluate import capture_step

    if isinstance(n_episodes, bool) or int(n_episodes) < 1:
        raise ValueError(f"n_episodes must be an integer >= 1, got {n_episodes!r}")
    kwargs = {k: v for k, v in dict(env_kwargs or {}).items() if k not in _VECTOR_ONLY}
    held: list[bool] = []
    last_flag: list[bool] = []
    tumbled: list[bool] = []
    capture: list[float] = []
    returns: list[float] = []
    starts: list[tuple[float, float, float]] = []
    for first in range(0, int(n_episodes), batch):
        n = min(batch, int(n_episodes) - first)
        venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", backend="reference", **kwargs)
        tol = venv.unwrapped.config.success_tolerance
        dt = venv.unwrapped.config.dt
        obs, info = venv.reset(seed=[int(seed) + first + i for i in range(n)])
        starts += list(zip(info["theta"].tolist(), info["theta_dot"].tolist(), info["target"].tolist(), strict=True))
        dists = [info["distance"].copy()]
        alive = np.ones(n, dtype=bool)
        term = np.zeros(n, dtype=bool)
        flag = info["is_success"].copy()
        steps = np.zeros(n, dtype=np.int64)
        ret = np.zeros(n)
        while alive.any():
            actions = np.asarray(predict(obs))
            obs, r, terminated, truncated, info = venv.step(actions)
            ret += np.where(alive, r, 0.0)
            d = np.where(alive, info["distance"], np.nan)
            dists.append(d)
            flag = np.where(alive, info["is_success"], flag)
            steps += alive
            term |= alive & terminated
            alive &= ~(terminated | truncated)
        venv.close()
        table = np.stack(dists)  # (T+1, n); NaN after an episode ended
        for j in range(n):
            c = capture_step(table[: steps[j] + 1, j], tol)
            ok = c is not None and not term[j]
            held.append(bool(ok))
            last_flag.append(bool(flag[j]))
            tumbled.append(bool(term[j]))
            capture.append(float(c * dt) if ok else float("nan"))
            returns.append(float(ret[j]))
    caps = [c for c in capture if not math.isnan(c)]
    return {
        "n_episodes": int(n_episodes),
        "seed": int(seed),
        "success_rate": float(np.mean(held)),
        "final_step_success_rate": float(np.mean(last_flag)),
        "tumble_rate": float(np.mean(tumbled)),
        "median_capture_time_s": float(np.median(caps)) if caps else float("nan"),
        "mean_return": float(np.mean(returns)),
        "success": held,
        "capture_time_s": capture,
        "start": starts,
    }


def summary(ev: Mapping[str, Any]) -> dict[str, Any]:
    """An evaluation without its per-episode lists."""
    return {k: v for k, v in ev.items() if k not in ("success", "capture_time_s", "start")}
