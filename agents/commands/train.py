"""``lorentz-gym train``: train an SB3 agent (same options as ``python -m agents.train``)."""

from __future__ import annotations

import argparse
import shlex
import sys

HELP = "train an SB3 agent (ppo, a2c, sac, td3, dqn; continuous or discrete alpha) with agents/hyperparams/<algo>.yml"


def add_arguments(p: argparse.ArgumentParser) -> None:
    from agents.train import add_arguments as _add

    _add(p)


def run(args: argparse.Namespace) -> int:
    from agents.outputs import check_output_dir
    from agents.train import run as _run

    # the output folders are checked before the (long) training starts
    for flag in ("out", "log_dir"):
        if getattr(args, flag, None):
            check_output_dir(getattr(args, flag), "--" + flag.replace("_", "-"))

    return _run(args, command="lorentz-gym " + shlex.join(sys.argv[1:]))
