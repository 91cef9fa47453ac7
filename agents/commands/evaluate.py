"""``lorentz-gym evaluate``: run a policy on a scenario file (or seeded draws) and write results JSON."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

HELP = "evaluate a policy on scenarios (a file, or N seeded draws) and write per-episode results and a summary"


def parse_env_kwargs(text: str, flag: str = "--env-kwargs") -> dict[str, Any]:
    """A JSON object of env kwargs from the command line; ``ValueError`` otherwise."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{flag} must be a JSON object, got {text!r}: {exc}") from exc
    if not isinstance(value, dict):
        raise ValueError(f"{flag} must be a JSON object, got {text!r}")
    return value


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--policy", required=True, help="policy name for make_policy (paper-switching, energy-switching, optimal, ppo)"
    )
    p.add_argument(
        "--action-type",
        choices=("continuous", "discrete"),
        default=None,
        help="the env's action type (default: from --env-kwargs, else continuous)",
    )
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--scenarios", metavar="FILE", help="scenario file (JSON, see agents/scenarios.py)")
    src.add_argument("--n", type=int, help="evaluate on N draws from the env's default distribution (with --seed)")
    p.add_argument(
        "--seed",
        type=int,
        default=0,
        help="with --n: seed of the draws (env.reset(seed=S), then env.reset()); episode i always "
        "resets with seed S + i (observation noise). Default 0",
    )
    p.add_argument(
        "--env-kwargs", default="{}", help="JSON object of LorentzPendulum-v0 kwargs, e.g. '{\"obs_noise\": 0.01}'"
    )
    p.add_argument("--max-episode-steps", type=int, default=None, help="episode length (default: 400)")
    p.add_argument(
        "--backend",
        choices=("single", "batch", "vector"),
        default="batch",
        help="rollout backend (identical results; default batch)",
    )
    p.add_argument("--no-optimal", action="store_true", help="skip the optimal times (optimal_time_s = null)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--out", required=True, help="results JSON file")


def run(args: argparse.Namespace) -> int:
    from agents.evaluate import evaluate
    from agents.scenarios import draw_scenarios, load_scenarios

    env_kwargs = parse_env_kwargs(args.env_kwargs)
    if args.action_type is not None:
        if env_kwargs.get("action_type", args.action_type) != args.action_type:
            raise ValueError(
                f"--action-type {args.action_type} contradicts env_kwargs action_type {env_kwargs['action_type']!r}"
            )
        env_kwargs["action_type"] = args.action_type
    env_kwargs.setdefault("action_type", "continuous")
    if args.scenarios:
        scenarios = load_scenarios(args.scenarios)
        source: dict[str, Any] = {"file": args.scenarios}
    else:
        # the draws depend on the target and the parameters (omega0) only, so that robustness
        # variants (obs_noise, R_scale, alpha_gain, dt) are evaluated on the same starts
        draw_kwargs = {k: v for k, v in env_kwargs.items() if k in ("target", "params")}
        scenarios = draw_scenarios(args.n, args.seed, draw_kwargs)
        source = {"draws": args.n, "seed": args.seed}
    doc, _ = evaluate(
        args.policy,
        scenarios,
        env_kwargs,
        optimal=not args.no_optimal,
        backend=args.backend,
        max_episode_steps=args.max_episode_steps,
        seed=args.seed,
        progress=not args.no_progress,
    )
    doc["scenarios"] = source
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(doc, indent=1, allow_nan=False) + "\n")
    s = doc["summary"]

    def fmt(x: Any, spec: str) -> str:
        return "n/a" if x is None else format(x, spec)

    print(
        f"{args.policy} ({env_kwargs['action_type']}): success {s['successes']}/{s['episodes']} "
        f"({fmt(s['success_rate'], '.1%')}), median capture {fmt(s['median_capture_time_orbits'], '.3f')} orbits "
        f"(p90 {fmt(s['p90_capture_time_orbits'], '.3f')}), "
        f"capture/optimal {fmt(s['median_capture_over_optimal'], '.2f')}, "
        f"mean |alpha| {fmt(s['mean_abs_alpha'], '.2f')}, wall {s['wall_time_s']:.1f} s",
        file=sys.stdout,
    )
    print(f"wrote {out}")
    return 0
