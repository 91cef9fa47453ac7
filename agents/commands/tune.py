"""``lorentz-gym tune``: Optuna hyperparameter search for one algorithm x action type (see :mod:`agents.tune`)."""

from __future__ import annotations

import argparse
import sys

HELP = "tune an SB3 agent's hyperparameters with Optuna (TPE + median pruning; shared storage for many workers)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    from agents.learned import ALGOS

    p.add_argument("--algo", choices=list(ALGOS), required=True, help="SB3 algorithm")
    p.add_argument("--action-type", choices=["continuous", "discrete"], required=True, help="continuous or discrete")
    p.add_argument("--trials", type=int, default=None, help="finished trials the study should reach (all workers)")
    p.add_argument("--timesteps", type=int, default=None, help="env steps per trial (required with --trials)")
    p.add_argument("--storage", default=None, help="Optuna storage URL (default sqlite:///runs/tune/<study>.db)")
    p.add_argument("--study", default=None, help="study name (default <algo>-<action-type>)")
    p.add_argument("--seed", type=int, default=0, help="TPE sampler seed (default 0)")
    p.add_argument("--jobs", type=int, default=1, help="local worker processes (default 1)")
    p.add_argument("--eval-freq", type=int, default=None, help="env steps between pruning evaluations (default T/4)")
    p.add_argument("--eval-episodes", type=int, default=50, help="held-out episodes per evaluation (default 50)")
    p.add_argument(
        "--seeds-per-trial",
        type=int,
        default=1,
        help="training seeds per trial (0..K-1, one after the other); the objective is their mean (default 1)",
    )
    p.add_argument("--hyperparams", default=None, help="base Zoo YAML (default agents/hyperparams/<algo>.yml)")
    p.add_argument("--hp", action="append", default=[], metavar="KEY=VALUE", help="fixed override on every trial")
    p.add_argument("--heartbeat", type=int, default=10, help="heartbeat interval in s (0: none; default 10)")
    p.add_argument(
        "--enqueue",
        action="append",
        default=[],
        metavar="JSON",
        help='a trial to run first, e.g. \'{"gamma": 0.99, "n_epochs": 5}\' (search-space names; repeatable)',
    )
    p.add_argument("--export", default=None, metavar="FILE", help="write the best trial as a Zoo YAML entry")


def _json(text: str) -> object:
    import json

    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"--enqueue must be JSON, got {text!r} ({exc.msg})") from exc


def run(args: argparse.Namespace) -> int:
    try:
        from agents import tune
    except ModuleNotFoundError as exc:  # optuna missing
        print(
            f"lorentz-gym tune: error: {exc.name} is not installed (pip install 'lorentz-gym[tune]')", file=sys.stderr
        )
        return 2
    try:
        from agents.learned import check_algo_action_type

        check_algo_action_type(args.algo, args.action_type)
        study_name = args.study or f"{args.algo}-{args.action_type}"
        if args.trials is not None:
            if args.timesteps is None:
                raise ValueError("--timesteps is required with --trials")
            study = tune.run_tune(
                args.algo,
                args.action_type,
                args.trials,
                args.timesteps,
                study=study_name,
                storage=args.storage,
                seed=args.seed,
                jobs=args.jobs,
                eval_freq=args.eval_freq,
                eval_episodes=args.eval_episodes,
                heartbeat=args.heartbeat or None,
                overrides=args.hp,
                hyperparams=args.hyperparams,
                enqueue=[_json(text) for text in args.enqueue],
                seeds_per_trial=args.seeds_per_trial,
            )
        elif args.export is None:
            raise ValueError("give --trials N --timesteps T to tune, or --export FILE to export a study's best trial")
        else:
            study = tune.open_study(study_name, args.storage, args.seed, args.heartbeat or None)
        print(tune.summary_table(study))
        if args.export is not None:
            tune.export_best(study, args.algo, args.action_type, args.export)
            print(f"wrote {args.export}")
    except KeyboardInterrupt:
        print("lorentz-gym tune: interrupted; finished trials are kept in the storage", file=sys.stderr)
        return 130
    except ValueError as exc:
        print(f"lorentz-gym tune: error: {exc}", file=sys.stderr)
        return 2
    return 0
