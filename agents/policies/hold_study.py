"""Robustness of the reference policies' hold to a plant they don't know (issue 14), on own seeded draws.

``python -m agents.policies.hold_study --policy energy-switching --n 60 --seed 7`` rolls the policy out on
the vector env (``gym.make_vec``, ``reset(seed=S)``: env i draws its default start and target from
seed S + i) for each plant column (nominal, actuator gain ``alpha_gain``, ``R_scale``, ``obs_noise``), the
policy's memory passed back with ``episode_start`` (SB3's convention), and prints JSON: per column the
success rate (captured and held ``d <= success_tolerance`` from some step to the end of the 400-step
episode, not tumbled), the median capture step (1-based), and over the second half of the episodes the fraction
of steps inside the tolerance and the median of each episode's largest distance (a hold that keeps leaving the
tolerance counts as a success whenever its last step happens to be inside). ``--hold-w/--hold-zeta/--hold-p`` set the
:class:`~agents.policies.switching.HoldController` poles (``--hold-w 0.8 --hold-p 0`` is the PD hold the
policies had before issue 14); ``--env-kwargs`` sets what the policy knows (``success_tolerance``, ``max_rate``);
for ``optimal`` each column also reports the DP's accuracy (median capture step / value at the start).
These draws are not the benchmark's scenario files (nobody tunes on those).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

#: plant columns: label -> hidden env kwargs
COLUMNS: dict[str, dict[str, float]] = {
    "nominal": {},
    "gain 0.8": {"alpha_gain": 0.8},
    "gain 0.9": {"alpha_gain": 0.9},
    "gain 1.1": {"alpha_gain": 1.1},
    "gain 1.2": {"alpha_gain": 1.2},
    "R 0.9": {"R_scale": 0.9},
    "R 1.1": {"R_scale": 1.1},
    "noise 0.01": {"obs_noise": 0.01},
}


def run_column(
    policy_name: str,
    action_type: str,
    plant: Mapping[str, float],
    n: int,
    seed: int,
    hold: Mapping[str, float] | None = None,
    policy_kwargs: Mapping[str, Any] | None = None,
    steps: int = 400,
    env_kwargs: Mapping[str, Any] | None = None,
    vs_optimal: bool = False,
) -> dict[str, Any]:
    """Success rate and median capture step (1-based) of ``n`` seeded episodes on one plant.

    ``env_kwargs``: settings the policy knows (e.g. ``success_tolerance``, ``max_rate``); ``plant``:
    the hidden ones. For ``optimal`` also the DP's value at each start (periods) and the median of
    capture step / value over the successful episodes with a finite value (the DP's accuracy check);
    ``vs_optimal`` gives the same for any policy against the default-grid DP (its minimum time).
    """
    import gymnasium as gym

    from agents.policies import EnergySwitchingPolicy, HoldController, make_policy
    from lorentz_gym.config import EnvConfig

    known = {**dict(env_kwargs or {}), "action_type": action_type}
    envs = gym.make_vec("LorentzPendulum-v0", num_envs=n, backend="reference", **known, **dict(plant))
    nominal = EnvConfig.from_kwargs(**known)
    policy = make_policy(policy_name, nominal, **dict(policy_kwargs or {}))
    if hold is not None:
        controller = HoldController(nominal, **dict(hold))
        capture = policy if isinstance(policy, EnergySwitchingPolicy) else policy.capture
        capture.hold, capture.quantize = controller, controller.quantize
    tol = nominal.success_tolerance
    obs, _ = envs.reset(seed=seed)
    values = None
    oracle = policy if hasattr(policy, "min_time") else make_policy("optimal", nominal) if vs_optimal else None
    if oracle is not None:
        from lorentz_gym.task import decode_observation

        th0, td0, tg0 = decode_observation(obs, nominal.omega0)
        values = [oracle.min_time(a, b, c) for a, b, c in zip(th0, td0, tg0, strict=True)]
    state, start = None, np.ones(n, bool)
    alive, last_out = np.ones(n, bool), np.zeros(n, int)
    dist = np.zeros((steps, n))
    for k in range(1, steps + 1):
        actions, state = policy.predict(obs, state=state, episode_start=start)
        start[:] = False
        obs, _, terminated, _, info = envs.step(actions)
        dist[k - 1] = info["distance"]
        last_out = np.where(alive & (info["distance"] > tol), k, last_out)
        alive &= ~np.asarray(terminated)
    success = alive & (last_out < steps)
    envs.close()
    out: dict[str, Any] = {
        "success_rate": float(success.mean()),
        "median_capture_step": float(np.median(last_out[success] + 1)) if success.any() else None,
        "episodes": n,
        # the second half of the episodes (not tumbled): how much of it is inside the tolerance, and the largest d
        "in_tolerance_second_half": float((dist[steps // 2 :, alive] <= tol).mean()) if alive.any() else None,
        "median_max_d_second_half": float(np.median(dist[steps // 2 :, alive].max(axis=0))) if alive.any() else None,
    }
    if values is not None:
        periods = [None if t is None else t / nominal.dt for t in values]
        feasible = np.array([p is not None for p in periods])
        ratio = [(last_out[j] + 1) / periods[j] for j in range(n) if success[j] and feasible[j] and periods[j] > 0]
        out["feasible"] = int(feasible.sum())
        out["success_rate_feasible"] = float(success[feasible].mean()) if feasible.any() else None
        out["median_capture_over_value"] = float(np.median(ratio)) if ratio else None
    return out


def add_capture_options(ap: argparse.ArgumentParser) -> None:
    """The energy-switching capture options (shared with ``agents.policies.capture_study``)."""
    ap.add_argument("--r-hold", type=float, default=None, help="energy-switching: hold radius (default 0.3)")
    ap.add_argument("--approach-energy", type=float, default=None, help="energy-switching: e_ref on the good branch")
    ap.add_argument(
        "--no-braking",
        action="store_true",
        help="energy-switching: the separatrix approach of before (no braking curve)",
    )
    ap.add_argument("--braking-fraction", type=float, default=None, help="energy-switching: kappa of the curve")
    ap.add_argument("--braking-gain", type=float, default=None, help="energy-switching: g_min of the curve")
    ap.add_argument("--r-arc", type=float, default=None, help="energy-switching: arc-to-hold radius (tolerances)")
    ap.add_argument(
        "--arc-across",
        default=None,
        choices=("none", "pole", "all"),
        help="energy-switching: targets whose braking arc may extend over the pole ahead (default all)",
    )
    ap.add_argument(
        "--no-pole-arc",
        action="store_true",
        help="energy-switching: no braking arc for targets near 0 / pi (their pole law only, as before)",
    )


def capture_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    """EnergySwitchingPolicy keyword arguments from :func:`add_capture_options`' arguments (only those given)."""
    pk: dict[str, Any] = {
        k: v
        for k, v in (
            ("r_hold", args.r_hold),
            ("approach_energy", args.approach_energy),
            ("braking_fraction", args.braking_fraction),
            ("braking_gain", args.braking_gain),
            ("r_arc", args.r_arc),
            ("arc_across", args.arc_across),
        )
        if v is not None
    }
    if args.no_braking:
        pk["braking"] = False
    if args.no_pole_arc:
        pk["pole_arc"] = False
    return pk


def main(argv: Sequence[str] | None = None) -> int:
    """CLI: print the JSON of every column."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", default="energy-switching", choices=("energy-switching", "optimal"))
    ap.add_argument("--action-type", default="continuous", choices=("continuous", "discrete"))
    ap.add_argument("--n", type=int, default=60)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--columns", nargs="*", default=list(COLUMNS), help=f"subset of {list(COLUMNS)}")
    ap.add_argument("--hold-w", type=float, default=None)
    ap.add_argument("--hold-zeta", type=float, default=None)
    ap.add_argument("--hold-p", type=float, default=None)
    ap.add_argument("--grid", type=int, nargs=2, default=None, help="optimal: n_theta n_v (default 600 400)")
    add_capture_options(ap)
    ap.add_argument("--vs-optimal", action="store_true", help="also: median capture / DP minimum time")
    ap.add_argument("--env-kwargs", default="{}", help='JSON: env settings the policy knows, e.g. {"max_rate": 40}')
    args = ap.parse_args(argv)
    if not 1 <= args.n <= 10_000:
        print(f"--n must be in [1, 10000], got {args.n}", file=sys.stderr)
        return 2
    unknown = [c for c in args.columns if c not in COLUMNS]
    if unknown:
        print(f"--columns: unknown {unknown}; known {list(COLUMNS)}", file=sys.stderr)
        return 2
    try:
        env_kwargs = json.loads(args.env_kwargs)
        if not isinstance(env_kwargs, dict):
            raise ValueError("not a JSON object")
    except ValueError as exc:
        print(f"--env-kwargs must be a JSON object: {exc}", file=sys.stderr)
        return 2
    hold = {
        k: v for k, v in (("w", args.hold_w), ("zeta", args.hold_zeta), ("p", args.hold_p)) if v is not None
    } or None
    pk: dict[str, Any] = {}
    if args.grid and args.policy == "optimal":
        pk = {"n_theta": args.grid[0], "n_v": args.grid[1]}
    if args.policy == "energy-switching":
        pk.update(capture_kwargs(args))
    out = {
        "policy": args.policy,
        "action_type": args.action_type,
        "n": args.n,
        "seed": args.seed,
        "hold": hold,
        "policy_kwargs": pk,
        "env_kwargs": env_kwargs,
        "columns": {
            c: run_column(
                args.policy,
                args.action_type,
                COLUMNS[c],
                args.n,
                args.seed,
                hold,
                pk,
                env_kwargs=env_kwargs,
                vs_optimal=args.vs_optimal,
            )
            for c in args.columns
        },
    }
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
