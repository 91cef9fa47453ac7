"""The scenario runner: roll a policy out on scenarios, score each episode, summarize.

Any object with SB3's ``predict(observation, state=None, episode_start=None, deterministic=True)
-> (action, state)`` can be evaluated (analytic, optimal and PPO policies alike). Every episode runs
through the registered env, ``gym.make("LorentzPendulum-v0", **env_kwargs)``, started with
``reset(seed=seed + i, options=scenario)`` (the seed only matters for observation noise), for the
env's ``max_episode_steps`` (400 by default) or until it terminates.

Backends, all giving identical episodes, bit for bit (the tests check it):

* ``"single"``: one env, one episode at a time, one observation per ``predict`` call (the reference);
* ``"batch"`` (default): up to ``batch_size`` single envs stepped in lockstep, one batched
  ``predict`` per step (the env code is the same, the policy call is amortized);
* ``"vector"``: the native vector env (``gym.make_vec``, its numpy physics backend), one batched
  ``predict`` per step.

Success (:func:`capture_step`): let ``d_k`` be the distance to the target after step ``k``
(``k = 0`` is the reset state), ``k = 0..T``. The *capture step* is the smallest ``c`` with
``d_j <= success_tolerance`` for every ``j`` in ``c..T``; there is none when ``d_T > tol``. An
episode is a success when it has a capture step and did not terminate (tumble). A state that comes
within the tolerance and leaves it again is not captured at that time: only the last entry into
the tolerance ball that lasts to the episode's end counts. ``capture_time_s`` is ``c * dt`` (the
env's ``info["time"]`` at step ``c``).
"""

from __future__ import annotations

import math
import sys
import time as _time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from agents.scenarios import Scenario

__all__ = [
    "BACKENDS",
    "EpisodeResult",
    "batch_matches_rows",
    "capture_step",
    "compute_optimal_times",
    "episode_from_trajectory",
    "evaluate",
    "make_policy",
    "observed_target",
    "results_document",
    "run_episodes",
    "summarize",
]

BACKENDS = ("single", "batch", "vector")
ENV_ID = "LorentzPendulum-v0"


@dataclass
class EpisodeResult:
    """One scored episode (units: s, rad, C/kg); ``trajectory`` only when asked for.

    ``trajectory`` holds arrays over steps ``k = 0..T`` (``k = 0`` the reset state): ``time`` (s),
    ``theta`` (rad), ``theta_dot`` (rad/s), ``alpha`` (applied; the entry at k is the alpha applied
    during step k, 0 at k = 0), ``distance``.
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


# -- scoring ------------------------------------------------------------------------------------
def capture_step(distances: Sequence[float] | np.ndarray, tolerance: float) -> int | None:
    """Index of the first step from which the distance stays ``<= tolerance`` to the end, or None.

    ``distances[k]`` is the distance after step ``k`` (``k = 0`` the reset state). NaN counts as
    outside the tolerance.
    """
    d = np.asarray(distances, dtype=np.float64).reshape(-1)
    if d.size == 0:
        raise ValueError("distances must hold at least one value (the reset state)")
    inside = d <= tolerance
    if not inside[-1]:
        return None
    outside = np.flatnonzero(~inside)
    return 0 if outside.size == 0 else int(outside[-1]) + 1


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
) -> EpisodeResult:
    """Score one episode from its per-step record.

    ``times`` (s) and ``distances`` run over ``k = 0..T`` (reset state first); ``alphas`` (applied
    charge ratio), ``q_over_m`` (C/kg) and ``rewards`` over the ``T`` steps. ``switches`` counts the
    steps whose applied alpha differs from the previous step's (the first step's alpha is not a
    switch); ``mean_abs_*`` are means over the ``T`` steps.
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
    c = capture_step(d, tolerance)
    success = c is not None and not terminated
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


class _Recorder:
    """Collects one episode's infos and rewards."""

    __slots__ = ("name", "time", "theta", "theta_dot", "alpha", "q_over_m", "distance", "reward", "done", "term")

    def __init__(self, name: str, info: Mapping[str, Any]) -> None:
        self.name = name
        self.time = [info["time"]]
        self.theta = [info["theta"]]
        self.theta_dot = [info["theta_dot"]]
        self.alpha = [0.0]
        self.q_over_m: list[float] = []
        self.distance = [info["distance"]]
        self.reward: list[float] = []
        self.done = False
        self.term = False

    def add(self, reward: float, terminated: bool, truncated: bool, info: Mapping[str, Any]) -> None:
        self.time.append(info["time"])
        self.theta.append(info["theta"])
        self.theta_dot.append(info["theta_dot"])
        self.alpha.append(info["alpha"])
        self.q_over_m.append(info["q_over_m"])
        self.distance.append(info["distance"])
        self.reward.append(float(reward))
        self.term = bool(terminated)
        self.done = bool(terminated or truncated)

    def result(self, tolerance: float, keep: bool) -> EpisodeResult:
        traj = None
        if keep:
            traj = {
                "time": np.asarray(self.time),
                "theta": np.asarray(self.theta),
                "theta_dot": np.asarray(self.theta_dot),
                "alpha": np.asarray(self.alpha),
                "distance": np.asarray(self.distance),
            }
        return episode_from_trajectory(
            self.name,
            self.time,
            self.distance,
            self.alpha[1:],
            self.q_over_m,
            self.reward,
            self.term,
            tolerance,
            trajectory=traj,
        )


# -- rollouts -----------------------------------------------------------------------------------
def _make_env(env_kwargs: Mapping[str, Any], max_episode_steps: int | None) -> Any:
    import gymnasium as gym

    import lorentz_gym  # noqa: F401  (registers the env)

    kw = dict(env_kwargs)
    if max_episode_steps is not None:
        kw["max_episode_steps"] = int(max_episode_steps)
    return gym.make(ENV_ID, **kw)


#: env kwargs that select an implementation, not the task (not part of EnvConfig)
_IMPLEMENTATION_KWARGS = ("backend", "render_mode")


def _config_kwargs(env_kwargs: Mapping[str, Any] | None) -> dict[str, Any]:
    return {k: v for k, v in dict(env_kwargs or {}).items() if k not in _IMPLEMENTATION_KWARGS}


def _single_action(action: Any) -> Any:
    """A single-env action from what ``predict`` returned for one observation."""
    a = np.asarray(action)
    if a.dtype.kind in "iub":
        return int(a.reshape(-1)[0])
    return a.reshape(1)


def _progress(total: int, enabled: bool, desc: str) -> Any:
    if not enabled:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=desc, unit="step", file=sys.stderr, dynamic_ncols=True, leave=False)


def _run_single(
    policy: Any, scenarios: Sequence[Scenario], env: Any, seed: int, bar: Any, horizon: int
) -> list[_Recorder]:
    recs = []
    for i, sc in enumerate(scenarios):
        obs, info = env.reset(seed=seed + i, options=sc.reset_options())
        rec = _Recorder(sc.name, info)
        state = None
        start = True
        n = 0
        while not rec.done:
            action, state = policy.predict(obs, state=state, episode_start=np.array([start]), deterministic=True)
            start = False
            obs, r, term, trunc, info = env.step(_single_action(action))
            rec.add(r, term, trunc, info)
            n += 1
        if bar is not None:
            bar.update(horizon)
        recs.append(rec)
    return recs


def batch_matches_rows(policy: Any, obs: np.ndarray) -> bool:
    """Whether ``policy.predict`` on the batch ``obs`` gives bit for bit its single-observation actions.

    True for the analytic policies (elementwise numpy); typically False for neural networks, whose
    batched matrix products round differently from one-row ones (1 ulp in float32).
    """
    n = len(obs)
    start = np.ones(n, dtype=bool)
    batch, _ = policy.predict(obs, state=None, episode_start=start, deterministic=True)
    batch = np.asarray(batch)
    for j in range(n):
        row, _ = policy.predict(obs[j], state=None, episode_start=start[j : j + 1], deterministic=True)
        if not np.array_equal(np.asarray(row).reshape(-1), batch[j].reshape(-1)):
            return False
    return True


class _Caller:
    """Calls ``predict`` for a lockstep batch: batched, or row by row (then each row keeps its own state)."""

    def __init__(self, policy: Any, n: int, batched: bool) -> None:
        self.policy, self.batched = policy, batched
        self.state: Any = None
        self.row_states: list[Any] = [None] * n

    def __call__(self, obs: np.ndarray, start: np.ndarray, active: Sequence[int]) -> dict[int, Any]:
        if self.batched:
            actions, self.state = self.policy.predict(obs, state=self.state, episode_start=start, deterministic=True)
            actions = np.asarray(actions)
            return {j: actions[j] for j in active}
        out = {}
        for j in active:
            a, self.row_states[j] = self.policy.predict(
                obs[j], state=self.row_states[j], episode_start=start[j : j + 1], deterministic=True
            )
            out[j] = a
        return out


def _run_batch(
    policy: Any,
    scenarios: Sequence[Scenario],
    envs: list[Any],
    seed: int,
    bar: Any,
    horizon: int,
    offset: int,
    batch_predict: bool | None,
    stats: dict[str, Any],
) -> list[_Recorder]:
    b = len(scenarios)
    obs_list, recs = [], []
    for j, sc in enumerate(scenarios):
        o, info = envs[j].reset(seed=seed + offset + j, options=sc.reset_options())
        obs_list.append(o)
        recs.append(_Recorder(sc.name, info))
    obs = np.stack(obs_list)
    if batch_predict is None:
        batch_predict = batch_matches_rows(policy, obs)
    stats["batch_predict"] = bool(batch_predict) and stats.get("batch_predict", True)
    call = _Caller(policy, b, bool(batch_predict))
    start = np.ones(b, dtype=bool)
    while True:
        active = [j for j in range(b) if not recs[j].done]
        if not active:
            break
        actions = call(obs, start, active)
        start = np.zeros(b, dtype=bool)
        for j in active:
            o, r, term, trunc, info = envs[j].step(_single_action(actions[j]))
            obs[j] = o
            recs[j].add(r, term, trunc, info)
        if bar is not None:
            bar.update(len(active))
    if bar is not None:  # episodes that terminated early
        bar.update(sum(horizon - (len(rec.reward)) for rec in recs))
    return recs


def _run_vector(
    policy: Any,
    scenarios: Sequence[Scenario],
    venv: Any,
    seed: int,
    bar: Any,
    horizon: int,
    offset: int,
    batch_predict: bool | None,
    stats: dict[str, Any],
) -> list[_Recorder]:
    b = len(scenarios)
    options = {
        "theta": np.array([s.theta for s in scenarios]),
        "theta_dot": np.array([s.theta_dot for s in scenarios]),
        "target": np.array([s.target for s in scenarios]),
    }
    obs, infos = venv.reset(seed=[seed + offset + j for j in range(b)], options=options)
    recs = [_Recorder(sc.name, {k: _vec_info(infos, k, j) for k in _INFO_KEYS}) for j, sc in enumerate(scenarios)]
    obs = np.array(obs)
    if batch_predict is None:
        batch_predict = batch_matches_rows(policy, obs)
    stats["batch_predict"] = bool(batch_predict) and stats.get("batch_predict", True)
    call = _Caller(policy, b, bool(batch_predict))
    start = np.ones(b, dtype=bool)
    while not all(rec.done for rec in recs):
        active = [j for j in range(b) if not recs[j].done]
        acts = call(obs, start, active)
        start = np.zeros(b, dtype=bool)
        filler = acts[active[0]]  # finished envs get any valid action (their step is ignored)
        actions = np.stack([np.asarray(acts.get(j, filler)) for j in range(b)])
        new_obs, rewards, terms, truncs, infos = venv.step(actions)
        n_active = 0
        for j in range(b):
            if recs[j].done:  # NEXT_STEP autoreset: this step reset env j; ignore it
                continue
            n_active += 1
            info = {k: _vec_info(infos, k, j) for k in _INFO_KEYS}
            recs[j].add(float(rewards[j]), bool(terms[j]), bool(truncs[j]), info)
            obs[j] = new_obs[j]
        if bar is not None:
            bar.update(n_active)
    if bar is not None:
        bar.update(sum(horizon - len(rec.reward) for rec in recs))
    return recs


_INFO_KEYS = ("time", "theta", "theta_dot", "alpha", "q_over_m", "distance")


def _vec_info(infos: Mapping[str, Any], key: str, j: int) -> float:
    return float(np.asarray(infos[key])[j])


def run_episodes(
    policy: Any,
    scenarios: Sequence[Scenario],
    env_kwargs: Mapping[str, Any] | None = None,
    *,
    backend: str = "batch",
    batch_size: int = 128,
    max_episode_steps: int | None = None,
    seed: int = 0,
    progress: bool = False,
    keep_trajectories: bool | Callable[[Scenario], bool] = False,
    batch_predict: bool | None = None,
    stats: dict[str, Any] | None = None,
    vector_backend: str = "numpy",
) -> list[EpisodeResult]:
    """Roll ``policy`` out on every scenario; the results are in the scenarios' order.

    Args:
        policy: an object with SB3's ``predict``; it is called with ``deterministic=True``, with the
            returned ``state`` fed back and ``episode_start`` True on each episode's first step.
        scenarios: the starts and targets.
        env_kwargs: keyword arguments of ``LorentzPendulum-v0`` (the same for every episode).
        backend: "single", "batch" or "vector" (see the module docstring; identical results).
        batch_size: envs stepped together ("batch" and "vector").
        max_episode_steps: episode length in steps (default: the registration's 400).
        seed: episode ``i`` resets with ``seed + i`` (matters only with ``obs_noise``).
        progress: show a progress bar (stderr).
        keep_trajectories: True, or a predicate on the scenario, to keep per-step arrays.
        batch_predict: "batch"/"vector" backends: call ``predict`` once per step on the whole batch
            (True), once per env (False), or (None, default) batched only when that gives bit for bit
            the single-observation actions (:func:`batch_matches_rows` on the first observations), so
            that every backend reproduces the single-env rollouts exactly.
        stats: if given, filled with ``{"batch_predict": bool}`` (what was used).
        vector_backend: the vector env's physics backend ("vector" backend only). "numpy" (default)
            reproduces the single env bit for bit; "numba" is faster and agrees to ~1e-15 per step
            (measured on the standard suite with energy-switching: final distances within 1e-6,
            identical successes and capture times).
    """
    stats = {} if stats is None else stats
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if isinstance(batch_size, bool) or not isinstance(batch_size, int) or batch_size < 1:
        raise ValueError(f"batch_size must be an integer >= 1, got {batch_size!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    kwargs = dict(env_kwargs or {})
    env = _make_env(kwargs, max_episode_steps)
    horizon = int(env.spec.max_episode_steps)
    tol = env.unwrapped.config.success_tolerance
    bar = _progress(horizon * len(scenarios), progress, f"{backend} rollouts")
    try:
        if backend == "single":
            recs = _run_single(policy, scenarios, env, int(seed), bar, horizon)
        elif backend == "batch":
            n = min(batch_size, len(scenarios))
            envs = [env] + [_make_env(kwargs, max_episode_steps) for _ in range(n - 1)]
            recs = []
            for k in range(0, len(scenarios), n):
                chunk = scenarios[k : k + n]
                recs += _run_batch(policy, chunk, envs[: len(chunk)], int(seed), bar, horizon, k, batch_predict, stats)
            for e in envs[1:]:
                e.close()
        else:
            import gymnasium as gym

            n = min(batch_size, len(scenarios))
            recs = []
            for k in range(0, len(scenarios), n):
                chunk = scenarios[k : k + n]
                vkw = {"backend": vector_backend, **kwargs}  # an explicit env kwarg "backend" wins
                venv = gym.make_vec(ENV_ID, num_envs=len(chunk), max_episode_steps=horizon, **vkw)
                try:
                    recs += _run_vector(policy, chunk, venv, int(seed), bar, horizon, k, batch_predict, stats)
                finally:
                    venv.close()
    finally:
        env.close()
        if bar is not None:
            bar.close()
    out = []
    for sc, rec in zip(scenarios, recs, strict=True):
        keep = keep_trajectories(sc) if callable(keep_trajectories) else bool(keep_trajectories)
        out.append(rec.result(tol, keep))
    return out


def make_policy(name: str, env: Any) -> Any:
    """``agents.make_policy(name, env)`` (imported lazily: the policies pull in SB3 only for "ppo")."""
    import agents

    factory = getattr(agents, "make_policy", None)
    if factory is None:
        from agents.policies import make_policy as factory
    return factory(name, env)


# -- the yardstick --------------------------------------------------------------------------------
def observed_target(target: float, env_kwargs: Mapping[str, Any] | None = None) -> float:
    """The target (rad, in [0, 2 pi)) as a policy decodes it from the env's float32 observation.

    Observations carry cos and sin of the target in float32, so a policy sees the scenario's target to
    ~1e-7 rad; the optimal policy solves its dynamic program for this value.
    """
    from lorentz_gym.config import EnvConfig
    from lorentz_gym.task import decode_observation, observation_components

    cfg = EnvConfig.from_kwargs(**_config_kwargs(env_kwargs))
    obs = np.asarray(observation_components(0.0, 0.0, float(target), cfg.R, cfg.omega0, cfg.max_rate), np.float32)
    return float(decode_observation(obs, cfg.omega0)[2])


def compute_optimal_times(
    scenarios: Sequence[Scenario],
    env_kwargs: Mapping[str, Any] | None = None,
    optimal_policy: Any = None,
    progress: bool = False,
) -> list[float | None]:
    """The optimal policy's minimum time to target (s) from each scenario's start, None when infeasible.

    ``optimal_policy.min_time(theta, theta_dot, target)`` (built with ``make_policy("optimal", env)``
    for the env of ``env_kwargs`` when not given), with the start state exact and the target as the
    policy sees it in the observation (:func:`observed_target`, within ~1e-7 rad of the scenario's):
    the value function of the very problem the optimal policy solves and acts on in these episodes,
    so each target's dynamic program is solved once for both. Calls are grouped by target.
    """
    if optimal_policy is None:
        env = _make_env(dict(env_kwargs or {}), None)
        optimal_policy = make_policy("optimal", env)
    seen = {s.target: observed_target(s.target, env_kwargs) for s in scenarios}
    order = sorted(range(len(scenarios)), key=lambda i: (seen[scenarios[i].target], i))
    out: list[float | None] = [None] * len(scenarios)
    it: Any = order
    if progress:
        from tqdm.auto import tqdm

        it = tqdm(order, desc="optimal times", unit="scenario", file=sys.stderr, leave=False)
    for i in it:
        s = scenarios[i]
        t = optimal_policy.min_time(s.theta, s.theta_dot, seen[s.target])
        out[i] = None if t is None or not math.isfinite(float(t)) else float(t)
    return out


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


def results_document(
    policy_name: str,
    action_type: str,
    env_kwargs: Mapping[str, Any],
    episodes: Sequence[EpisodeResult],
    orbital_period_s: float,
    wall_time_s: float,
    extra: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The results JSON: ``{"policy", "action_type", "env_kwargs", "summary", "episodes", ...extra}``."""
    doc: dict[str, Any] = {
        "policy": policy_name,
        "action_type": action_type,
        "env_kwargs": dict(env_kwargs),
        "summary": summarize(episodes, orbital_period_s, wall_time_s),
        "episodes": [e.to_json() for e in episodes],
    }
    if extra:
        doc.update(extra)
    return doc


def evaluate(
    policy: Any,
    scenarios: Sequence[Scenario],
    env_kwargs: Mapping[str, Any] | None = None,
    *,
    policy_name: str | None = None,
    optimal: bool | Sequence[float | None] = True,
    backend: str = "batch",
    max_episode_steps: int | None = None,
    seed: int = 0,
    progress: bool = False,
    keep_trajectories: bool | Callable[[Scenario], bool] = False,
) -> tuple[dict[str, Any], list[EpisodeResult]]:
    """Evaluate a policy on scenarios: returns (results JSON document, episodes).

    ``policy`` is a name for :func:`agents.policies.make_policy` or an object with ``predict``.
    ``optimal``: True to compute the optimal times (the optimal policy's value function), False to
    leave them null, or a precomputed list (one per scenario, e.g. shared across policies).
    ``env_kwargs`` must include the action type if it is not the default ("continuous").
    """
    from lorentz_gym.config import EnvConfig

    kwargs = dict(env_kwargs or {})
    cfg = EnvConfig.from_kwargs(**_config_kwargs(kwargs))
    t0 = _time.perf_counter()
    stats: dict[str, Any] = {}
    obj = policy
    if isinstance(policy, str):
        policy_name = policy_name or policy
        obj = make_policy(policy, _make_env(kwargs, max_episode_steps))
    if policy_name is None:
        policy_name = type(policy).__name__
    episodes = run_episodes(
        obj,
        scenarios,
        kwargs,
        backend=backend,
        max_episode_steps=max_episode_steps,
        seed=seed,
        progress=progress,
        keep_trajectories=keep_trajectories,
        stats=stats,
    )
    t_roll = _time.perf_counter() - t0
    if optimal is True:
        opt_obj = obj if policy_name == "optimal" and hasattr(obj, "min_time") else None
        times = compute_optimal_times(scenarios, kwargs, opt_obj, progress=progress)
    elif optimal is False or optimal is None:
        times = [None] * len(scenarios)
    else:
        times = list(optimal)
        if len(times) != len(scenarios):
            raise ValueError(f"optimal must hold one time per scenario ({len(scenarios)}), got {len(times)}")
    for e, t in zip(episodes, times, strict=True):
        e.optimal_time_s = t
    wall = _time.perf_counter() - t0
    extra = {
        "rollout_wall_time_s": t_roll,
        "backend": backend,
        "batch_predict": stats.get("batch_predict"),
        "seed": seed,
        "max_episode_steps": max_episode_steps,
    }
    doc = results_document(policy_name, cfg.action_type, kwargs, episodes, cfg.params.orbital_period, wall, extra)
    return doc, episodes
