"""Measure the reference policies: ``python -m agents.policies.measure [--episodes N] [--seed S] [--dp-targets K]``.

Prints JSON: for each action type the energy-switching (and paper-switching)
success rate over N seeded episodes of the env's default start/target
distribution (captured and held ``d <= success_tolerance`` from some step to
the end of the 400-step episode, no tumbling), the median capture step
(first step of the final in-tolerance run), and the DP solve time of K
targets on the default grid (uncached; wall seconds on this machine).
"""

from __future__ import annotations

import argparse
import json
import math
import time

import gymnasium as gym
import numpy as np

import lorentz_gym  # noqa: F401  (registers the env)
from agents.policies import make_policy
from agents.policies.optimal import solve


def success_rate(name: str, action_type: str, episodes: int, seed: int, steps: int = 400) -> dict[str, float]:
    """Run ``episodes`` single envs in lockstep (one batch predict per step); success and capture stats."""
    envs = [gym.make("LorentzPendulum-v0", action_type=action_type) for _ in range(episodes)]
    policy = make_policy(name, envs[0])
    seeds = np.random.default_rng(seed).integers(0, 2**31, episodes)
    obs = np.stack([env.reset(seed=int(s))[0] for env, s in zip(envs, seeds, strict=True)])
    tol = envs[0].unwrapped.config.success_tolerance
    alive = np.ones(episodes, bool)
    last_out = np.zeros(episodes, int)
    state, start = None, np.ones(episodes, bool)
    for k in range(1, steps + 1):
        actions, state = policy.predict(obs, state=state, episode_start=start)
        start[:] = False
        for i, env in enumerate(envs):
            if alive[i]:
                obs[i], _, terminated, _, info = env.step(actions[i])
                alive[i] = not terminated
                if info["distance"] > tol:
                    last_out[i] = k
    ok = alive & (last_out < steps)
    return {
        "episodes": episodes,
        "success_rate": float(ok.mean()),
        "median_capture_step": float(np.median(last_out[ok] + 1)) if ok.any() else math.nan,
        "tumbled": int((~alive).sum()),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--seed", type=int, default=20261213)
    parser.add_argument("--dp-targets", type=int, default=2)
    args = parser.parse_args(argv)
    out: dict[str, object] = {"seed": args.seed}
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
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
