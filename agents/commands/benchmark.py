"""``lorentz-gym benchmark``: the control benchmark (:mod:`agents.benchmark`; also ``benchmarks/control.py``)."""

from __future__ import annotations

import argparse
import sys

HELP = "run the control benchmark (every policy x action type x robustness variant; --quick for a subset)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    from agents.benchmark import add_arguments as _add

    _add(p)


def run(args: argparse.Namespace) -> int:
    from agents.benchmark import run as _run

    argv = sys.argv[2:] if len(sys.argv) > 1 and sys.argv[1] == "benchmark" else []
    return int(_run(args, argv) or 0)
