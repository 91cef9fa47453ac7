"""``lorentz-gym sweep``: one recipe over seeds through an Optuna storage (see :func:`agents.tune.run_sweep`)."""

from __future__ import annotations

import argparse
import sys

HELP = "train one recipe over seeds (e.g. --seeds 0-4), one Optuna trial per seed, shareable by many workers"


def add_arguments(p: argparse.ArgumentParser) -> None:
    from agents.learned import ALGOS

    p.add_argument("--algo", choices=list(ALGOS), required=True, help="SB3 algorithm")
    p.add_argument("--action-type", choices=["continuous", "discrete"], required=True, help="continuous or discrete")
    p.add_argument("--seeds", default="0-4", help="seeds, e.g. 0-4 or 0,2,5 (default 0-4)")
    p.add_argument("--timesteps", type=int, default=None, help="env steps per seed (default: the YAML's)")
    p.add_argument("--storage", default=None, help="Optuna storage URL (default sqlite:///runs/tune/<study>.db)")
    p.add_argument("--study", default=None, help="study name (default sweep-<algo>-<action-type>)")
    p.add_argument("--jobs", type=int, default=1, help="local worker processes (default 1)")
    p.add_argument("--eval-freq", type=int, default=100_000, help="env steps between evaluations (default 100000)")
    p.add_argument(
        "--eval-episodes", type=int, default=100, help="learning-curve draw episodes per evaluation (default 100)"
    )
    p.add_argument("--hyperparams", default=None, help="Zoo YAML (default agents/hyperparams/<algo>.yml)")
    p.add_argument("--hp", action="append", default=[], metavar="KEY=VALUE", help="override a YAML hyperparameter")


def _seeds(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.strip().partition("-")
        if not lo.isdigit() or (hi and not hi.isdigit()):
            raise ValueError(f"--seeds must be like 0-4 or 0,2,5, got {text!r}")
        out += list(range(int(lo), int(hi) + 1)) if hi else [int(lo)]
    return out


def run(args: argparse.Namespace) -> int:
    try:
        from agents import tune
    except ModuleNotFoundError as exc:
        print(
            f"lorentz-gym sweep: error: {exc.name} is not installed (pip install 'lorentz-gym[tune]')", file=sys.stderr
        )
        return 2
    try:
        study = tune.run_sweep(
            args.algo,
            args.action_type,
            _seeds(args.seeds),
            timesteps=args.timesteps,
            study=args.study,
            storage=args.storage,
            jobs=args.jobs,
            eval_freq=args.eval_freq,
            eval_episodes=args.eval_episodes,
            hyperparams=args.hyperparams,
            overrides=args.hp,
        )
        print(tune.summary_table(study, top=100))
    except KeyboardInterrupt:
        print("lorentz-gym sweep: interrupted; finished seeds are kept in the storage", file=sys.stderr)
        return 130
    except ValueError as exc:
        print(f"lorentz-gym sweep: error: {exc}", file=sys.stderr)
        return 2
    return 0
