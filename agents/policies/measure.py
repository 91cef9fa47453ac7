"""Measure the reference policies: ``python -m agents.policies.measure [--episodes N] [--seed S] [--dp-targets K]``.

Prints JSON: for each action type the energy-switching (and paper-switching)
success rate over N seeded episodes (vector env, env i seeded S + i) of the
env's default start/target distribution (captured and held ``d <= success_tolerance`` from some step to
the end of the 400-step episode, no tumbling), the median capture step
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
    name: str, action_type: str, episodes: int, seed: int, steps: int = 400, **policy_kwargs: Any
) -> dict[str, float]:
    """Run ``episodes`` envs of the vector env (``gym.make_vec``, seeded ``seed + i``) with batch predicts."""
    envs = gym.make_vec("LorentzPendulum-v0", num_envs=episodes, action_type=action_type)
    policy = make_policy(name, envs, **policy_kwargs)
    obs, _ = envs.reset(seed=seed)
    tol = envs.unwrapped.config.success_tolerance
    alive = np.ones(episodes, bool)
    last_out = np.zeros(episodes, int)
    first_in = np.zeros(episodes, int)
    state, start = None, np.ones(episodes, bool)
    t0 = time.perf_counter()
    for k in range(1, steps + 1):
        actions, state = policy.predict(obs, state=state, episode_start=start)
        start[:] = False
        obs, _, terminated, _, info = envs.step(actions)
        inside = info["distance"] <= tol
        first_in = np.where(alive & inside & (first_in == 0), k, first_in)
        last_out = np.where(alive & ~inside, k, last_out)
        alive &= ~terminated
    ok = alive & (last_out < steps)
    return {
        "episodes": episodes,
        "success_rate": float(ok.mean()),
        "median_capture_step": float(np.median(last_out[ok] + 1)) if ok.any() else math.nan,
        "median_first_entry_step": float(np.median(first_in[ok])) if ok.any() else math.nan,
        "tumbled": int((~alive).sum()),
        "wall_seconds": time.perf_counter() - t0,
    }


def paper_scenario(action_type: str) -> dict[str, float | None]:
    """The paper's start (pi, 0.0015 rad/s) and target 5pi/3: each switching policy's closest approach and capture."""
    env = gym.make("LorentzPendulum-v0", action_type=action_type)
    out: dict[str, float | None] = {}
    for name in ("paper-switching", "energy-switching"):
        policy = make_policy(name, env)
        obs, _ = env.reset(options={"theta": math.pi, "theta_dot": 0.0015, "target": 5 * math.pi / 3})
        state, dist = None, []
        for _ in range(400):
            action, state = policy.predict(obs, state=state)
            obs, _, terminated, truncated, info = env.step(action)
            dist.append(info["distance"])
            if terminated or truncated:
                break
        d = np.array(dist)
        out[f"{name}/min_distance"] = float(d.min())
        held = len(d) == 400 and d[-1] <= 0.05
        out[f"{name}/capture_step"] = float(np.nonzero(d > 0.05)[0][-1] + 2) if held else None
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
