"""The ``lorentz-gym`` command line.

Each verb lives in its own module under :mod:`agents.commands` exposing
``HELP`` (one line), ``add_arguments(parser)`` and ``run(args) -> int``; the
module is imported only when its verb runs, so ``lorentz-gym --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

#: verb -> module that implements it
VERBS: dict[str, str] = {
    "reproduce": "agents.commands.reproduce",
    "train": "agents.commands.train",
    "evaluate": "agents.commands.evaluate",
    "scenarios": "agents.commands.scenarios",
    "benchmark": "agents.commands.benchmark",
    "tune": "agents.commands.tune",
    "sweep": "agents.commands.sweep",
}


def _available() -> dict[str, object]:
    mods = {}
    for verb, name in VERBS.items():
        try:
            mods[verb] = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name != name:  # a real missing dependency inside the module: surface it
                raise
    return mods


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="lorentz-gym",
        description="Lorentz-force attitude control of a charged pendulum satellite: env, agents, benchmarks.",
    )
    sub = parser.add_subparsers(dest="verb", metavar="VERB")
    for verb, mod in _available().items():
        p = sub.add_parser(verb, help=mod.HELP, description=mod.HELP)
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.verb is None:
        parser.print_help()
        return 0
    return int(args._run(args) or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
