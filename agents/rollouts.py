"""Rolling a policy out on scenarios: one lockstep loop for every rollout mode.

Any object with SB3's ``predict(observation, state=None, episode_start=None, deterministic=True)
-> (action, state)`` can be rolled out (analytic, optimal and PPO policies alike). Every episode runs
through the registered env, ``gym.make(env_id, **env_kwargs)`` (``env_id`` default ``"LorentzPendulum-v0"``;
``"LorentzDumbbell3D-v0"`` is the 3-D plant, whose per-step ``info["in_bounds"]`` joins the success rule), started with
``reset(seed=seed + i, options=scenario)`` (the seed only matters for observation noise), for the
env's ``max_episode_steps`` (400 by default) or until it terminates.

Rollout modes (``rollout=``; ``backend=`` is its deprecated spelling), all giving identical
episodes, bit for bit (the tests check it), and all driven by one loop (:func:`_lockstep`) over a
stepper (independent single envs, or the native vector env):

* ``"single"``: one env, one episode at a time, one observation per ``predict`` call (the reference);
* ``"batch"`` (default): up to ``batch_size`` single envs stepped in lockstep, one batched
  ``predict`` per step (the env code is the same, the policy call is amortized);
* ``"vector"``: the native vector env (``gym.make_vec``, its numpy physics backend), one batched
  ``predict`` per step.

Each finished episode is scored by :func:`agents.scoring.episode_from_trajectory`.
"""

from __future__ import annotations

import sys
import warnings
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from agents.scenarios import Scenario
from agents.scoring import EpisodeResult, episode_from_trajectory

__all__ = ["BACKENDS", "ENV_ID", "ROLLOUTS", "batch_matches_rows", "env_config", "resolve_rollout", "run_episodes"]

ROLLOUTS = ("single", "batch", "vector")
#: deprecated name of :data:`ROLLOUTS`
BACKENDS = ROLLOUTS
ENV_ID = "LorentzPendulum-v0"


class _Recorder:
    """Collects one episode's infos and rewards."""

    __slots__ = (
        "name",
        "time",
        "theta",
        "theta_dot",
        "alpha",
        "q_over_m",
        "distance",
        "reward",
        "done",
        "term",
        "in_bounds",
        "out_of_plane",
    )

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
        # the env's extra success conditions and out-of-plane angle (LorentzDumbbell3D-v0), when it reports them
        self.in_bounds = [bool(info.get("in_bounds", True))]
        self.out_of_plane = [info["out_of_plane"]] if "out_of_plane" in info else None

    def add(self, reward: float, terminated: bool, truncated: bool, info: Mapping[str, Any]) -> None:
        self.time.append(info["time"])
        self.theta.append(info["theta"])
        self.theta_dot.append(info["theta_dot"])
        self.alpha.append(info["alpha"])
        self.q_over_m.append(info["q_over_m"])
        self.distance.append(info["distance"])
        self.reward.append(float(reward))
        self.in_bounds.append(bool(info.get("in_bounds", True)))
        if self.out_of_plane is not None:
            self.out_of_plane.append(info["out_of_plane"])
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
                "reward": np.asarray([0.0, *self.reward]),
            }
            if self.out_of_plane is not None:
                traj["out_of_plane"] = np.asarray(self.out_of_plane)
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
            in_bounds=self.in_bounds,
        )


# -- rollouts -----------------------------------------------------------------------------------
def _make_env(env_kwargs: Mapping[str, Any], max_episode_steps: int | None, env_id: str = ENV_ID) -> Any:
    import gymnasium as gym

    import lorentz_gym  # noqa: F401  (registers the env)

    kw = dict(env_kwargs)
    if max_episode_steps is not None:
        kw["max_episode_steps"] = int(max_episode_steps)
    return gym.make(env_id, **kw)


def env_config(env_kwargs: Mapping[str, Any] | None = None, env_id: str = ENV_ID) -> Any:
    """The :class:`~lorentz_gym.config.EnvConfig` (v0's settings) of the env ``env_id`` built from ``env_kwargs``.

    For ``LorentzPendulum-v0`` it is ``EnvConfig.from_kwargs`` (no env is built); for other ids
    (e.g. ``LorentzDumbbell3D-v0``, whose extra kwargs are not v0's) the env's ``config``.
    """
    if env_id == ENV_ID:
        from lorentz_gym.config import EnvConfig

        return EnvConfig.from_kwargs(**_config_kwargs(env_kwargs))
    env = _make_env(dict(env_kwargs or {}), None, env_id)
    try:
        return env.unwrapped.config
    finally:
        env.close()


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
    vector_backend: str = "reference",
    seeds: Sequence[int] | None = None,
    on_episode: Callable[[int, EpisodeResult], None] | None = None,
    backend: str | None = None,
    env_id: str = ENV_ID,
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
        vector_backend: the vector env's compute path ("vector" only). "reference" (default)
            reproduces the single env bit for bit; "numba" is faster and agrees to ~1e-15 per step
            (measured on the standard suite with energy-switching: final distances within 1e-6,
            identical successes and capture times).
        seeds: the reset seed of each scenario (default ``seed + i``); overrides ``seed``.
        on_episode: called ``on_episode(i, result)`` as episode ``i`` (index into ``scenarios``) ends,
            so that results can be streamed (``optimal_time_s`` is not set yet).
        backend: deprecated spelling of ``rollout`` (``DeprecationWarning``).
        env_id: the registered env (default ``LorentzPendulum-v0``; any env with v0's spaces, reset
            options and info keys, e.g. ``LorentzDumbbell3D-v0``). "vector" needs a native vector env.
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
    env = _make_env(kwargs, max_episode_steps, env_id)
    if rollout == "vector" and env.spec.vector_entry_point is None:
        env.close()
        raise ValueError(f"rollout='vector' needs a native vector env; {env_id} has none (use 'batch' or 'single')")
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
                venv = gym.make_vec(env_id, num_envs=len(idx), max_episode_steps=horizon, **vkw)
                try:
                    sub, sub_seeds = [scenarios[i] for i in idx], [seeds[i] for i in idx]
                    stepper = _VectorEnv(venv)
                    _lockstep(policy, sub, sub_seeds, stepper, batch_predict, stats, bar, horizon, finished_in(idx))
                finally:
                    venv.close()
        else:
            envs += [_make_env(kwargs, max_episode_steps, env_id) for _ in range(n - 1)]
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
