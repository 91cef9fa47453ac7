"""The scenario runner: roll a policy out on scenarios, score each episode, summarize.

Any object with SB3's ``predict(observation, state=None, episode_start=None, deterministic=True)
-> (action, state)`` can be evaluated (analytic, optimal and PPO policies alike). Every episode runs
through the registered env, ``gym.make("LorentzPendulum-v0", **env_kwargs)``, started with
``reset(seed=seed + i, options=scenario)`` (the seed only matters for observation noise), for the
env's ``max_episode_steps`` (400 by default) or until it terminates.

Rollout modes (``rollout=``; ``backend=`` is its deprecated spelling), all giving identical
episodes, bit for bit (the tests check it), and all driven by one lockstep loop:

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
env's ``info["time"]`` at step ``c``). :func:`capture_step` is the project's only implementation of
this rule: :mod:`agents.policies.measure` and the training evaluation call it too.

Streaming: :func:`evaluate` with ``partial=PATH`` appends each episode to the JSON-lines file PATH
as it ends (after a header line with the run's settings), so an interrupted run loses only the
episodes in flight; run again with the same settings, it skips the episodes already there (with
other settings it refuses: ``ValueError``).
"""

from __future__ import annotations

import math
import sys
import time as _time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from agents.policies import make_policy
from agents.scenarios import Scenario

__all__ = [
    "BACKENDS",
    "MAX_DP_TARGETS_QUIET",
    "ROLLOUTS",
    "EpisodeResult",
    "batch_matches_rows",
    "capture_step",
    "compute_optimal_times",
    "episode_from_trajectory",
    "evaluate",
    "is_success",
    "observed_target",
    "resolve_rollout",
    "results_document",
    "run_episodes",
    "summarize",
]

ROLLOUTS = ("single", "batch", "vector")
#: deprecated name of :data:`ROLLOUTS`
BACKENDS = ROLLOUTS
ENV_ID = "LorentzPendulum-v0"
#: above this many distinct targets, :func:`compute_optimal_times` warns (each is one DP solve,
#: ~3-6 s and ~0.8 MB of disk cache)
MAX_DP_TARGETS_QUIET = 64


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


def is_success(distances: Sequence[float] | np.ndarray, terminated: bool, tolerance: float) -> bool:
    """The success rule: captured and held (:func:`capture_step` is not None) and not terminated (tumbled)."""
    return capture_step(distances, tolerance) is not None and not bool(terminated)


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
    success = is_success(d, terminated, tolerance)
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


def resolve_rollout(rollout: str | None, backend: str | None = None, default: str = "batch") -> str:
    """The rollout mode from ``rollout=`` and the deprecated ``backend=`` spelling (``DeprecationWarning``).

    ``ValueError`` for an unknown mode or for both given with different values.
    """
    if backend is not None:
        warnings.warn(
            "the evaluator's backend= is deprecated (backend names the env's compute path); use rollout=",
            DeprecationWarning,
            stacklevel=3,
        )
        if rollout is not None and rollout != backend:
            raise ValueError(f"rollout={rollout!r} contradicts the deprecated backend={backend!r}; give rollout only")
        rollout = backend
    rollout = default if rollout is None else rollout
    if not isinstance(rollout, str) or rollout not in ROLLOUTS:
        raise ValueError(f"rollout (formerly backend) must be one of {ROLLOUTS}, got {rollout!r}")
    return rollout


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


_INFO_KEYS = ("time", "theta", "theta_dot", "alpha", "q_over_m", "distance")

#: what a stepper returns for env j after a step: (observation, reward, terminated, truncated, info)
_Transition = tuple[Any, float, bool, bool, Mapping[str, Any]]


class _SingleEnvs:
    """Lockstep over independent single envs ("single": one env; "batch": up to ``batch_size``)."""

    def __init__(self, envs: Sequence[Any]) -> None:
        self.envs = envs

    def reset(self, scenarios: Sequence[Scenario], seeds: Sequence[int]) -> tuple[np.ndarray, list[Mapping[str, Any]]]:
        obs, infos = [], []
        for env, sc, seed in zip(self.envs, scenarios, seeds, strict=False):
            o, info = env.reset(seed=int(seed), options=sc.reset_options())
            obs.append(o)
            infos.append(info)
        return np.stack(obs), infos

    def step(self, actions: Mapping[int, Any], active: Sequence[int]) -> dict[int, _Transition]:
        out = {}
        for j in active:
            o, r, term, trunc, info = self.envs[j].step(_single_action(actions[j]))
            out[j] = (o, float(r), bool(term), bool(trunc), info)
        return out


class _VectorEnv:
    """Lockstep over the native vector env (one ``step`` for the whole batch; finished envs get a filler action)."""

    def __init__(self, venv: Any) -> None:
        self.venv = venv

    def reset(self, scenarios: Sequence[Scenario], seeds: Sequence[int]) -> tuple[np.ndarray, list[Mapping[str, Any]]]:
        options = {
            "theta": np.array([s.theta for s in scenarios]),
            "theta_dot": np.array([s.theta_dot for s in scenarios]),
            "target": np.array([s.target for s in scenarios]),
        }
        obs, infos = self.venv.reset(seed=[int(s) for s in seeds], options=options)
        return np.array(obs), [self._info(infos, j) for j in range(len(scenarios))]

    @staticmethod
    def _info(infos: Mapping[str, Any], j: int) -> dict[str, float]:
        return {k: float(np.asarray(infos[k])[j]) for k in _INFO_KEYS}

    def step(self, actions: Mapping[int, Any], active: Sequence[int]) -> dict[int, _Transition]:
        filler = actions[active[0]]  # finished envs get any valid action (their step is ignored)
        n = self.venv.num_envs
        batch = np.stack([np.asarray(actions.get(j, filler)) for j in range(n)])
        obs, rewards, terms, truncs, infos = self.venv.step(batch)
        # NEXT_STEP autoreset: a finished env's step is its reset; only the active envs' steps count
        return {j: (obs[j], float(rewards[j]), bool(terms[j]), bool(truncs[j]), self._info(infos, j)) for j in active}


def _lockstep(
    policy: Any,
    scenarios: Sequence[Scenario],
    seeds: Sequence[int],
    stepper: _SingleEnvs | _VectorEnv,
    batch_predict: bool | None,
    stats: dict[str, Any] | None,
    bar: Any,
    horizon: int,
    finished: Callable[[int, _Recorder], None],
) -> None:
    """The one rollout loop: the envs of ``stepper`` in lockstep, one ``predict`` round per step.

    ``batch_predict`` False calls ``predict`` per env (each with its own state); None decides once on
    the first observations (:func:`batch_matches_rows`); ``stats`` (when not None) records the choice.
    ``finished(j, recorder)`` is called as each episode ends.
    """
    b = len(scenarios)
    obs, infos = stepper.reset(scenarios, seeds)
    recs = [_Recorder(sc.name, info) for sc, info in zip(scenarios, infos, strict=True)]
    if batch_predict is None:
        batch_predict = batch_matches_rows(policy, obs)
    if stats is not None:
        stats["batch_predict"] = bool(batch_predict) and stats.get("batch_predict", True)
    call = _Caller(policy, b, bool(batch_predict))
    start = np.ones(b, dtype=bool)
    while True:
        active = [j for j in range(b) if not recs[j].done]
        if not active:
            break
        actions = call(obs, start, active)
        start = np.zeros(b, dtype=bool)
        for j, (o, r, term, trunc, info) in stepper.step(actions, active).items():
            obs[j] = o
            recs[j].add(r, term, trunc, info)
            if recs[j].done:
                finished(j, recs[j])
        if bar is not None:
            bar.update(len(active))
    if bar is not None:  # episodes that terminated early
        bar.update(sum(horizon - len(rec.reward) for rec in recs))


def run_episodes(
    policy: Any,
    scenarios: Sequence[Scenario],
    env_kwargs: Mapping[str, Any] | None = None,
    *,
    rollout: str | None = None,
    batch_size: int = 128,
    max_episode_steps: int | None = None,
    seed: int = 0,
    progress: bool = False,
    keep_trajectories: bool | Callable[[Scenario], bool] = False,
    batch_predict: bool | None = None,
    stats: dict[str, Any] | None = None,
    vector_backend: str = "numpy",
    seeds: Sequence[int] | None = None,
    on_episode: Callable[[int, EpisodeResult], None] | None = None,
    backend: str | None = None,
) -> list[EpisodeResult]:
    """Roll ``policy`` out on every scenario; the results are in the scenarios' order.

    Args:
        policy: an object with SB3's ``predict``; it is called with ``deterministic=True``, with the
            returned ``state`` fed back and ``episode_start`` True on each episode's first step.
        scenarios: the starts and targets.
        env_kwargs: keyword arguments of ``LorentzPendulum-v0`` (the same for every episode).
        rollout: "single", "batch" (default) or "vector" (see the module docstring; identical results).
        batch_size: envs stepped together ("batch" and "vector").
        max_episode_steps: episode length in steps (default: the registration's 400).
        seed: episode ``i`` resets with ``seed + i`` (matters only with ``obs_noise``).
        progress: show a progress bar (stderr).
        keep_trajectories: True, or a predicate on the scenario, to keep per-step arrays.
        batch_predict: "batch"/"vector": call ``predict`` once per step on the whole batch (True), once
            per env (False), or (None, default) batched only when that gives bit for bit the
            single-observation actions (:func:`batch_matches_rows` on the first observations), so
            that every rollout mode reproduces the single-env rollouts exactly. "single" calls
            ``predict`` per observation.
        stats: if given, filled with ``{"batch_predict": bool}`` (what was used; "batch"/"vector").
        vector_backend: the vector env's physics backend ("vector" only). "numpy" (default)
            reproduces the single env bit for bit; "numba" is faster and agrees to ~1e-15 per step
            (measured on the standard suite with energy-switching: final distances within 1e-6,
            identical successes and capture times).
        seeds: the reset seed of each scenario (default ``seed + i``); overrides ``seed``.
        on_episode: called ``on_episode(i, result)`` as episode ``i`` (index into ``scenarios``) ends,
            so that results can be streamed (``optimal_time_s`` is not set yet).
        backend: deprecated spelling of ``rollout`` (``DeprecationWarning``).
    """
    rollout = resolve_rollout(rollout, backend)
    if isinstance(batch_size, bool) or not isinstance(batch_size, int) or batch_size < 1:
        raise ValueError(f"batch_size must be an integer >= 1, got {batch_size!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    if seeds is None:
        seeds = [int(seed) + i for i in range(len(scenarios))]
    elif len(seeds) != len(scenarios):
        raise ValueError(f"seeds must hold one seed per scenario ({len(scenarios)}), got {len(seeds)}")
    kwargs = dict(env_kwargs or {})
    env = _make_env(kwargs, max_episode_steps)
    horizon = int(env.spec.max_episode_steps)
    tol = env.unwrapped.config.success_tolerance
    out: list[EpisodeResult | None] = [None] * len(scenarios)

    def keep(sc: Scenario) -> bool:
        return keep_trajectories(sc) if callable(keep_trajectories) else bool(keep_trajectories)

    def finished_in(idx: range) -> Callable[[int, _Recorder], None]:
        def done(j: int, rec: _Recorder) -> None:
            i = idx[j]
            out[i] = rec.result(tol, keep(scenarios[i]))
            if on_episode is not None:
                on_episode(i, out[i])

        return done

    n = 1 if rollout == "single" else min(batch_size, max(len(scenarios), 1))
    chunks = [range(k, min(k + n, len(scenarios))) for k in range(0, len(scenarios), n)]
    bar = _progress(horizon * len(scenarios), progress, f"{rollout} rollouts")
    envs = [env]
    try:
        if rollout == "vector":
            import gymnasium as gym

            vkw = {"backend": vector_backend, **kwargs}  # an explicit env kwarg "backend" wins
            for idx in chunks:
                venv = gym.make_vec(ENV_ID, num_envs=len(idx), max_episode_steps=horizon, **vkw)
                try:
                    sub, sub_seeds = [scenarios[i] for i in idx], [seeds[i] for i in idx]
                    stepper = _VectorEnv(venv)
                    _lockstep(policy, sub, sub_seeds, stepper, batch_predict, stats, bar, horizon, finished_in(idx))
                finally:
                    venv.close()
        else:
            envs += [_make_env(kwargs, max_episode_steps) for _ in range(n - 1)]
            single = rollout == "single"  # one env, predict per observation, no batch decision
            for idx in chunks:
                sub, sub_seeds = [scenarios[i] for i in idx], [seeds[i] for i in idx]
                stepper = _SingleEnvs(envs[: len(idx)])
                bp, st = (False, None) if single else (batch_predict, stats)
                _lockstep(policy, sub, sub_seeds, stepper, bp, st, bar, horizon, finished_in(idx))
    finally:
        for e in envs:
            e.close()
        if bar is not None:
            bar.close()
    return [e for e in out if e is not None]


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
    distinct = len(set(seen.values()))
    if distinct > MAX_DP_TARGETS_QUIET:
        warnings.warn(
            f"optimal times for {distinct} distinct targets: one dynamic program each (~3-6 s and ~0.8 MB of "
            f"disk cache per target, ~{distinct * 0.8:.0f} MB in all); pass optimal=False (--no-optimal) to skip them",
            RuntimeWarning,
            stacklevel=2,
        )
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


def _settings(
    policy_name: str,
    scenarios: Sequence[Scenario],
    kwargs: Mapping[str, Any],
    seed: int,
    max_episode_steps: int | None,
) -> dict[str, Any]:
    """What the episodes of a run depend on (the header of its stream; resuming needs it equal)."""
    import hashlib
    import json

    import lorentz_gym
    from agents.scenarios import scenarios_to_json

    rows = json.dumps(scenarios_to_json(scenarios)["scenarios"], sort_keys=True, allow_nan=False)
    return {
        "format": 1,
        "policy": policy_name,
        "env_kwargs": dict(kwargs),
        "seed": int(seed),
        "max_episode_steps": max_episode_steps,
        "scenarios": len(scenarios),
        "scenarios_sha256": hashlib.sha256(rows.encode()).hexdigest(),
        "lorentz_gym_version": lorentz_gym.__version__,
    }


def evaluate(
    policy: Any,
    scenarios: Sequence[Scenario],
    env_kwargs: Mapping[str, Any] | None = None,
    *,
    policy_name: str | None = None,
    optimal: bool | Sequence[float | None] = True,
    rollout: str | None = None,
    max_episode_steps: int | None = None,
    seed: int = 0,
    progress: bool = False,
    keep_trajectories: bool | Callable[[Scenario], bool] = False,
    partial: str | Path | None = None,
    backend: str | None = None,
) -> tuple[dict[str, Any], list[EpisodeResult]]:
    """Evaluate a policy on scenarios: returns (results JSON document, episodes).

    ``policy`` is a name for :func:`agents.policies.make_policy` or an object with ``predict``.
    ``optimal``: True to compute the optimal times (the optimal policy's value function), False to
    leave them null, or a precomputed list (one per scenario, e.g. shared across policies).
    ``env_kwargs`` must include the action type if it is not the default ("continuous").
    ``rollout``: "single", "batch" (default) or "vector" (identical results; ``backend`` is its
    deprecated spelling). ``partial``: a JSON-lines file that receives each episode as it ends and
    from which a rerun with the same settings resumes (:class:`agents.outputs.EpisodeStream`; its
    episodes carry no trajectories); the caller deletes it once the results are written.
    """
    from agents.outputs import EpisodeStream
    from lorentz_gym.config import EnvConfig

    rollout = resolve_rollout(rollout, backend)
    kwargs = dict(env_kwargs or {})
    cfg = EnvConfig.from_kwargs(**_config_kwargs(kwargs))
    t0 = _time.perf_counter()
    stats: dict[str, Any] = {}
    obj = policy
    if isinstance(policy, str):
        policy_name = policy_name or policy
    if policy_name is None:
        policy_name = type(policy).__name__
    stream = None
    done: dict[int, EpisodeResult] = {}
    if partial is not None:
        settings = _settings(policy_name, scenarios, kwargs, seed, max_episode_steps)
        stream = EpisodeStream(partial, settings, len(scenarios))
        for i, entry in stream.done.items():
            if keep_trajectories is True or (callable(keep_trajectories) and keep_trajectories(scenarios[i])):
                continue  # the stream holds no trajectories: run this episode again
            ep = EpisodeResult.from_json(entry)
            if ep.name != scenarios[i].name:
                stream.close()
                raise ValueError(f"{stream.path}: episode {i} is {ep.name!r}, expected {scenarios[i].name!r}")
            done[i] = ep
    try:
        todo = [i for i in range(len(scenarios)) if i not in done]
        if done and progress:
            print(f"resuming from {stream.path}: {len(done)} of {len(scenarios)} episodes done", file=sys.stderr)
        if isinstance(policy, str) and (todo or optimal is True):
            obj = make_policy(policy, _make_env(kwargs, max_episode_steps))

        def streamed(j: int, ep: EpisodeResult) -> None:
            if stream is not None:
                stream.append(todo[j], ep.to_json())

        fresh = (
            run_episodes(
                obj,
                [scenarios[i] for i in todo],
                kwargs,
                rollout=rollout,
                max_episode_steps=max_episode_steps,
                seeds=[int(seed) + i for i in todo],
                progress=progress,
                keep_trajectories=keep_trajectories,
                stats=stats,
                on_episode=streamed,
            )
            if todo
            else []
        )
    finally:
        if stream is not None:
            stream.close()
    done.update(zip(todo, fresh, strict=True))
    episodes = [done[i] for i in range(len(scenarios))]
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
        "rollout": rollout,
        "backend": rollout,  # deprecated key (same value as "rollout"), kept for one release
        "batch_predict": stats.get("batch_predict"),
        "seed": seed,
        "max_episode_steps": max_episode_steps,
    }
    if done and len(todo) < len(scenarios):
        extra["resumed_episodes"] = len(scenarios) - len(todo)
    doc = results_document(policy_name, cfg.action_type, kwargs, episodes, cfg.params.orbital_period, wall, extra)
    return doc, episodes
