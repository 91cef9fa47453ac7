"""``lorentz-gym benchmark``: the control benchmark (a thin wrapper around ``benchmarks/control.py``).

The benchmark lives in the source tree's ``benchmarks/`` (imports run ``benchmarks -> agents``, never
back), so this verb loads that script by path; it needs a source checkout.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
from pathlib import Path
from typing import Any

HELP = "run the control benchmark (every policy x action type x robustness variant; --quick for a subset)"

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "control.py"


def _module() -> dict[str, Any]:
    if not SCRIPT.is_file():
        raise FileNotFoundError(
            f"lorentz-gym benchmark needs the source checkout's benchmarks/control.py (looked at {SCRIPT}); "
            "run it from a clone of the repository (pip install -e .)"
        )
    name = "lorentz_gym_benchmark_control"
    mod = sys.modules.get(name)
    if mod is None:
        spec = importlib.util.spec_from_file_location(name, SCRIPT)
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod  # registered, so that its process-pool workers can be pickled by reference
        spec.loader.exec_module(mod)
    return vars(mod)


def add_arguments(p: argparse.ArgumentParser) -> None:
    if SCRIPT.is_file():
        _module()["add_arguments"](p)
    else:
        p.add_argument("args", nargs=argparse.REMAINDER)


def run(args: argparse.Namespace) -> int:
    mod = _module()
    argv = sys.argv[2:] if len(sys.argv) > 1 and sys.argv[1] == "benchmark" else []
    return int(mod["run"](args, argv) or 0)
