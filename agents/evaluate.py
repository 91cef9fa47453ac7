"""The scenario runner: roll a policy out on scenarios, score each episode, summarize, write the results.

:func:`evaluate` (``lorentz-gym evaluate``) rolls out with :mod:`agents.rollouts` (one lockstep loop;
``rollout="single" | "batch" | "vector"``, identical results), scores with :mod:`agents.scoring` (the
one success rule, :func:`capture_step`: captured and held to the episode's end, not tumbled), adds the
optimal times (the yardstick: the optimal policy's minimum time to target) and builds the results
document. The names of both modules are re-exported here.

Streaming: :func:`evaluate` with ``partial=PATH`` appends each episode to the JSON-lines file PATH
as it ends (after a header line with the run's settings), so an interrupted run loses only the
episodes in flight; run again with the same settings, it skips the episodes already there (with
other settings it refuses: ``ValueError``). For a learned policy the settings include the SHA-256 of its
files (its manifest's ``files``), so a retrained agent never resumes an older agent's episodes.
"""

from __future__ import annotations

import math
import sys
import time as _time
import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.policies import LEARNED_POLICY_NAMES, make_policy
from agents.rollouts import (
    BACKENDS,
    ENV_ID,
    ROLLOUTS,
    _make_env,
    batch_matches_rows,
    env_config,
    resolve_rollout,
    run_episodes,
)
from agents.scenarios import Scenario
from agents.scoring import EpisodeResult, capture_step, episode_from_trajectory, is_success, summarize

__all__ = [
    "BACKENDS",
    "ENV_ID",
    "MAX_DP_TARGETS_QUIET",
    "ROLLOUTS",
    "EpisodeResult",
    "batch_matches_rows",
    "capture_step",
    "compute_optimal_times",
    "episode_from_trajectory",
    "evaluate",
    "is_success",
    "make_policy",
    "observed_target",
    "resolve_rollout",
    "results_document",
    "run_episodes",
    "summarize",
]

#: above this many distinct targets, :func:`compute_optimal_times` warns (each is one DP solve,
#: ~3-6 s and ~0.8 MB of disk cache)
MAX_DP_TARGETS_QUIET = 64


# -- the yardstick --------------------------------------------------------------------------------
def observed_target(target: float, env_kwargs: Mapping[str, Any] | None = None, env_id: str = ENV_ID) -> float:
    """The target (rad, in [0, 2 pi)) as a policy decodes it from the env's float32 observation.

    Observations carry cos and sin of the target in float32, so a policy sees the scenario's target to
    ~1e-7 rad; the optimal policy solves its dynamic program for this value.
    """
    from lorentz_gym.task import decode_observation, observation_components

    cfg = env_config(env_kwargs, env_id)
    obs = np.asarray(observation_components(0.0, 0.0, float(target), cfg.R, cfg.omega0, cfg.max_rate), np.float32)
    return float(decode_observation(obs, cfg.omega0)[2])


def compute_optimal_times(
    scenarios: Sequence[Scenario],
    env_kwargs: Mapping[str, Any] | None = None,
    optimal_policy: Any = None,
    progress: bool = False,
    env_id: str = ENV_ID,
) -> list[float | None]:
    """The optimal policy's minimum time to target (s) from each scenario's start, None when infeasible.

    ``optimal_policy.min_time(theta, theta_dot, target)`` (built with ``make_policy("optimal", env)``
    for the env of ``env_kwargs`` when not given), with the start state exact and the target as the
    policy sees it in the observation (:func:`observed_target`, within ~1e-7 rad of the scenario's):
    the value function of the very problem the optimal policy solves and acts on in these episodes,
    so each target's dynamic program is solved once for both. Calls are grouped by target. For an env
    other than v0 (``env_id``) the dynamic program is v0's for its ``config`` (the planar model).
    """
    if optimal_policy is None:
        env = _make_env(dict(env_kwargs or {}), None, env_id)
        optimal_policy = make_policy("optimal", env)
    cfg = env_config(env_kwargs, env_id)
    seen = {s.target: observed_target(s.target, cfg.to_kwargs()) for s in scenarios}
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


def policy_files(policy: Any) -> dict[str, str] | None:
    """``{role: SHA-256}`` of a learned policy's files (its manifest's ``files``); None for any other policy."""
    manifest = getattr(policy, "manifest", None)
    files = manifest.get("files") if isinstance(manifest, Mapping) else None
    if not isinstance(files, Mapping) or not files:
        return None
    return {str(role): str(entry.get("sha256")) for role, entry in sorted(files.items()) if isinstance(entry, Mapping)}


def _settings(
    policy_name: str,
    scenarios: Sequence[Scenario],
    kwargs: Mapping[str, Any],
    seed: int,
    max_episode_steps: int | None,
    env_id: str = ENV_ID,
    files: Mapping[str, str] | None = None,
) -> dict[str, Any]:
    """What the episodes of a run depend on (the header of its stream; resuming needs it equal).

    ``files``: a learned policy's :func:`policy_files` (absent from the header for the analytic policies).
    """
    import hashlib
    import json

    import lorentz_gym
    from agents.scenarios import scenarios_to_json

    rows = json.dumps(scenarios_to_json(scenarios)["scenarios"], sort_keys=True, allow_nan=False)
    env = {} if env_id == ENV_ID else {"env_id": env_id}  # v0 streams keep their header
    return {
        **env,
        "format": 1,
        "policy": policy_name,
        "env_kwargs": dict(kwargs),
        "seed": int(seed),
        "max_episode_steps": max_episode_steps,
        "scenarios": len(scenarios),
        "scenarios_sha256": hashlib.sha256(rows.encode()).hexdigest(),
        "lorentz_gym_version": lorentz_gym.__version__,
        **({} if files is None else {"policy_files_sha256": dict(files)}),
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
    env_id: str = ENV_ID,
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
    ``env_id``: the registered env (default ``LorentzPendulum-v0``; e.g. ``LorentzDumbbell3D-v0``,
    whose optimal times are the planar DP's for its settings).
    """
    from agents.outputs import EpisodeStream

    rollout = resolve_rollout(rollout, backend)
    kwargs = dict(env_kwargs or {})
    cfg = env_config(kwargs, env_id)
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
        if isinstance(policy, str) and policy in LEARNED_POLICY_NAMES:
            obj = make_policy(policy, _make_env(kwargs, max_episode_steps, env_id))  # its files go into the header
        settings = _settings(policy_name, scenarios, kwargs, seed, max_episode_steps, env_id, policy_files(obj))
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
        if isinstance(obj, str) and (todo or optimal is True):
            obj = make_policy(policy, _make_env(kwargs, max_episode_steps, env_id))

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
                env_id=env_id,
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
        times = compute_optimal_times(scenarios, kwargs, opt_obj, progress=progress, env_id=env_id)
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
        "env_id": env_id,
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
