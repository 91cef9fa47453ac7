"""``lorentz-gym evaluate``: run a policy on a scenario file (or seeded draws) and write results JSON."""

from __future__ import annotations

import argparse
import sys
import warnings
from typing import Any

from agents.commands._common import MAX_EPISODE_STEPS, MAX_EPISODES, check_count, parse_env_kwargs

__all__ = ["HELP", "add_arguments", "parse_env_kwargs", "run"]

HELP = "evaluate a policy on scenarios (a file, or N seeded draws) and write per-episode results and a summary"


#: the envs ``--env`` accepts (v0's spaces, reset options and info keys): v0 and the 3-D plant
ENV_CHOICES = ("LorentzPendulum-v0", "LorentzDumbbell3D-v0")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--env",
        choices=ENV_CHOICES,
        default=ENV_CHOICES[0],
        help="the registered env (default LorentzPendulum-v0; LorentzDumbbell3D-v0 is the 3-D plant, whose "
        "--env-kwargs add dipole_tilt and out_of_plane_bound, deg)",
    )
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
    src.add_argument(
        "--scenarios",
        metavar="FILE",
        help="scenario file (JSON, see agents/scenarios.py) or a shipped suite by name ('standard', 'quick')",
    )
    src.add_argument(
        "--n",
        type=int,
        help=f"evaluate on N draws from the env's default distribution (with --seed; at most {MAX_EPISODES:,})",
    )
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
    p.add_argument(
        "--max-episode-steps",
        type=int,
        default=None,
        help=f"episode length (default: 400; at most {MAX_EPISODE_STEPS:,})",
    )
    p.add_argument(
        "--rollout",
        choices=("single", "batch", "vector"),
        default=None,
        help="how episodes are rolled out (identical results; default batch)",
    )
    p.add_argument("--backend", choices=("single", "batch", "vector"), default=None, help="deprecated: --rollout")
    p.add_argument("--no-optimal", action="store_true", help="skip the optimal times (optimal_time_s = null)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--out",
        required=True,
        help="results JSON file (checked before the run; episodes stream to OUT.partial.jsonl as they end, "
        "and rerunning the same command resumes from it)",
    )


def run(args: argparse.Namespace) -> int:
    from agents.evaluate import evaluate, resolve_rollout
    from agents.outputs import check_output_file, partial_path, write_json
    from agents.rollouts import env_config
    from agents.scenarios import draw_scenarios, load_scenarios
    from lorentz_gym.spatial import SPATIAL_KWARGS

    # everything the user gave is checked before any work
    out = check_output_file(args.out, "--out")
    check_count(args.n, "--n")
    env_kwargs = parse_env_kwargs(args.env_kwargs, extra=SPATIAL_KWARGS if args.env == ENV_CHOICES[1] else ())
    check_count(args.max_episode_steps, "--max-episode-steps", MAX_EPISODE_STEPS)
    if args.seed < 0:
        raise ValueError(f"--seed must be an integer >= 0, got {args.seed}")
    if args.backend is not None:
        print("lorentz-gym evaluate: warning: --backend is deprecated; use --rollout", file=sys.stderr)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # said above, once
        rollout = resolve_rollout(args.rollout, args.backend)
    if args.action_type is not None:
        if env_kwargs.get("action_type", args.action_type) != args.action_type:
            raise ValueError(
                f"--action-type {args.action_type} contradicts env_kwargs action_type {env_kwargs['action_type']!r}"
            )
        env_kwargs["action_type"] = args.action_type
    env_kwargs.setdefault("action_type", "continuous")
    if args.scenarios:
        cfg = env_config(env_kwargs, args.env)
        scenarios = load_scenarios(args.scenarios, max_theta_dot=float(cfg.max_rate * cfg.omega0))
        if len(scenarios) > MAX_EPISODES:
            raise ValueError(f"--scenarios {args.scenarios}: {len(scenarios):,} scenarios, at most {MAX_EPISODES:,}")
        source: dict[str, Any] = {"file": args.scenarios}
    else:
        # the draws depend on the target and the parameters (omega0) only, so that robustness
        # variants (obs_noise, R_scale, alpha_gain, dt) are evaluated on the same starts
        draw_kwargs = {k: v for k, v in env_kwargs.items() if k in ("target", "params")}
        scenarios = draw_scenarios(args.n, args.seed, draw_kwargs)
        source = {"draws": args.n, "seed": args.seed}
    stream = partial_path(out)
    try:
        doc, _ = evaluate(
            args.policy,
            scenarios,
            env_kwargs,
            optimal=not args.no_optimal,
            rollout=rollout,
            max_episode_steps=args.max_episode_steps,
            seed=args.seed,
            progress=not args.no_progress,
            partial=stream,
            env_id=args.env,
        )
    except KeyboardInterrupt:
        if stream.exists():
            msg = f"interrupted: finished episodes are kept in {stream}; rerun the same command to resume"
            print(msg, file=sys.stderr)
        raise
    doc["scenarios"] = source
    write_json(out, doc)
    stream.unlink(missing_ok=True)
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
