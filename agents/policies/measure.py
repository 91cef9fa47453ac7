"""Measure the reference policies: ``python -m agents.policies.measure [--episodes N] [--seed S] [--dp-targets K]``.

Prints JSON: for each action type the energy-switching (and paper-switching)
success rate over N seeded episodes (vector env, env i seeded S + i) of the
env's default start/target distribution (captured and held ``d <= success_tolerance`` from some step to
the end of the 400-step episode, no tumbling: :func:`agents.scoring.is_success`, the rule of
``lorentz-gym evaluate``), the median capture step
(first step of the final in-tolerance run) and first-entry step, the DP
solve time of K targets on the default grid (uncached; wall seconds on this
machine), optionally the DP policy's own success (``--optimal-episodes M``,
one solve per episode), and the bang-bang check of the continuous DP at the
paper's target 5pi/3 (360 x 240 grid).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from typing import Any

import gymnasium as gym
import numpy as np

import lorentz_gym  # noqa: F401  (registers the env)
from agents.policies import make_policy
from agents.policies.optimal import bang_bang_check, solve


def success_rate(
    name: str,
    action_type: str,
    episodes: int,
    seed: int,
    steps: int = 400,
    per_episode: bool = False,
    **policy_kwargs: Any,
) -> dict[str, Any]:
    """Run ``episodes`` envs of the vector env (``gym.make_vec``, seeded ``seed + i``) with batch predicts.

    Success and capture step are :func:`agents.scoring.is_success` / :func:`agents.scoring.capture_step`
    on each episode's distances ``d_0..d_T`` (the reset state first), the rule of ``lorentz-gym
    evaluate``. ``per_episode``: also return each episode's start (``theta`` rad, ``theta_dot`` rad/s,
    ``target`` rad), ``success`` and ``capture_step`` under ``"per_episode"``.
    """
    from agents.scoring import capture_step, is_success

    envs = gym.make_vec("LorentzPendulum-v0", num_envs=episodes, action_type=action_type)
    policy = make_policy(name, envs, **policy_kwargs)
    obs, info = envs.reset(seed=seed)
    starts = {k: np.asarray(info[k], dtype=np.float64).copy() for k in ("theta", "theta_dot", "target")}
    tol = envs.unwrapped.config.success_tolerance
    dist = np.empty((steps + 1, episodes))
    dist[0] = info["distance"]
    alive = np.ones(episodes, bool)
    first_in = np.zeros(episodes, int)
    state, start = None, np.ones(episodes, bool)
    t0 = time.perf_counter()
    for k in range(1, steps + 1):
        actions, state = policy.predict(obs, state=state, episode_start=start)
        start[:] = False
        obs, _, terminated, _, info = envs.step(actions)
        dist[k] = info["distance"]
        inside = dist[k] <= tol
        first_in = np.where(alive & inside & (first_in == 0), k, first_in)
        alive &= ~terminated
    envs.close()
    # after a termination the vector env resets: that episode's later distances are not its own
    ok = np.array([is_success(dist[:, j], not alive[j], tol) for j in range(episodes)])
    capture = [capture_step(dist[:, j], tol) if ok[j] else None for j in range(episodes)]
    out: dict[str, Any] = {
        "episodes": episodes,
        "success_rate": float(ok.mean()),
        "median_capture_step": float(np.median([c for c in capture if c is not None])) if ok.any() else math.nan,
        "median_first_entry_step": float(np.median(first_in[ok])) if ok.any() else math.nan,
        "tumbled": int((~alive).sum()),
        "wall_seconds": time.perf_counter() - t0,
    }
    if per_episode:
        out["per_episode"] = {
            **{k: v.tolist() for k, v in starts.items()},
            "success": ok.tolist(),
            "capture_step": capture,
        }
    return out


def paper_scenario(action_type: str) -> dict[str, float | None]:
    """The paper's start (pi, 0.0015 rad/s) and target 5pi/3: each switching policy's closest approach and capture."""
    from agents.scoring import capture_step, is_success

    env = gym.make("LorentzPendulum-v0", action_type=action_type)
    tol = env.unwrapped.config.success_tolerance
    out: dict[str, float | None] = {}
    for name in ("paper-switching", "energy-switching"):
        policy = make_policy(name, env)
        obs, info = env.reset(options={"theta": math.pi, "theta_dot": 0.0015, "target": 5 * math.pi / 3})
        state, dist, terminated = None, [info["distance"]], False
        for _ in range(400):
            action, state = policy.predict(obs, state=state)
            obs, _, terminated, truncated, info = env.step(action)
            dist.append(info["distance"])
            if terminated or truncated:
                break
        out[f"{name}/min_distance"] = float(np.min(dist[1:]))
        held = is_success(dist, terminated, tol)
        out[f"{name}/capture_step"] = float(capture_step(dist, tol)) if held else None
    opt = make_policy("optimal", env)
    out["optimal/min_time_periods"] = opt.min_time(math.pi, 0.0015, 5 * math.pi / 3) / env.unwrapped.config.dt
    return out


def grid_study(n_states: int = 2000, seed: int = 0) -> dict[str, Any]:
    """Continuous DP at 5pi/3 on 360x240 and 600x400 versus 900x600: value differences (periods), |v| <= 2."""
    cfg = gym.make("LorentzPendulum-v0").unwrapped.config
    rng = np.random.default_rng(seed)
    th, v = rng.uniform(0, 2 * math.pi, n_states), rng.uniform(-2, 2, n_states)
    ref = solve(cfg, 5 * math.pi / 3, 900, 600).interpolate(th, v)
    out: dict[str, Any] = {}
    for n_theta, n_v in ((360, 240), (600, 400)):
        diff = solve(cfg, 5 * math.pi / 3, n_theta, n_v).interpolate(th, v) - ref
        out[f"{n_theta}x{n_v}"] = {"mean": float(diff.mean()), "p95_abs": float(np.quantile(np.abs(diff), 0.95))}
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--seed", type=int, default=20261213)
    parser.add_argument("--dp-targets", type=int, default=2)
    parser.add_argument(
        "--optimal-episodes", type=int, default=0, help="also run the DP policy (one solve per episode)"
    )
    parser.add_argument("--grid-study", action="store_true", help="also compare DP grids (900x600 reference)")
    args = parser.parse_args(argv)
    out: dict[str, object] = {"seed": args.seed}
    for action_type in ("continuous", "discrete"):
        out[f"paper_scenario/{action_type}"] = paper_scenario(action_type)
    if args.grid_study:
        out["grid_study/5pi3"] = grid_study()
    cfg_continuous = gym.make("LorentzPendulum-v0").unwrapped.config
    for action_type in ("continuous", "discrete"):
        for name in ("energy-switching", "paper-switching"):
            out[f"{name}/{action_type}"] = success_rate(name, action_type, args.episodes, args.seed)
        cfg = gym.make("LorentzPendulum-v0", action_type=action_type).unwrapped.config
        times = []
        for target in np.random.default_rng(args.seed).uniform(0, 2 * math.pi, args.dp_targets):
            t0 = time.perf_counter()
            sol = solve(cfg, float(target), use_cache=False)
            times.append({"target": float(target), "seconds": time.perf_counter() - t0, "iterations": sol.iterations})
        out[f"dp_solve/{action_type}"] = times
        if args.optimal_episodes:
            out[f"optimal/{action_type}"] = success_rate("optimal", action_type, args.optimal_episodes, args.seed)
    out["bang_bang_check/5pi3"] = bang_bang_check(cfg_continuous, 5 * math.pi / 3)
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
