"""Wall time and agreement of the DP solvers (numpy reference vs compiled numba), one target, uncached.

``python -m agents.policies.dp_timing [--grid 600 400] [--target 5.236]`` prints JSON per action type:
the wall time (s) and iterations (numpy: Jacobi iterations; numba: Gauss-Seidel sweeps) of each solver,
the time of the shared transition set-up, and the largest and mean difference of the value functions
(periods) over the reachable nodes. The numba kernel is compiled first (not timed).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections.abc import Sequence

import numpy as np


def compare(action_type: str, target: float, n_theta: int, n_v: int) -> dict[str, float | int]:
    """Time both solvers on one uncached problem and compare their value functions."""
    from agents.policies import optimal
    from lorentz_gym.config import EnvConfig

    cfg = EnvConfig.from_kwargs(action_type=action_type)
    optimal.solve(cfg, target, 60, 40, use_cache=False, solver="numba")  # compile
    grid = optimal.grid_for(cfg, target, n_theta, n_v)
    t0 = time.perf_counter()
    optimal._transitions(cfg, target, optimal.dp_alphas(cfg, target), grid, compiled=True)
    setup = time.perf_counter() - t0
    out: dict[str, float | int] = {"transitions_s": setup}
    sols = {}
    for solver in ("numpy", "numba"):
        t0 = time.perf_counter()
        sols[solver] = optimal.solve(cfg, target, n_theta, n_v, use_cache=False, solver=solver)
        out[f"{solver}_s"] = time.perf_counter() - t0
        out[f"{solver}_iterations"] = sols[solver].iterations
    a, b = sols["numpy"], sols["numba"]
    reach = a.steps < a.horizon - 1
    diff = np.abs(a.steps - b.steps)[reach]
    out["speedup"] = out["numpy_s"] / out["numba_s"]
    out["max_abs_diff_periods"] = float(diff.max())
    out["mean_abs_diff_periods"] = float(diff.mean())
    out["reachability_mismatches"] = int((reach != (b.steps < b.horizon - 1)).sum())
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """CLI: print the comparison for both action types as JSON."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", type=int, nargs=2, default=(600, 400), metavar=("N_THETA", "N_V"))
    ap.add_argument("--target", type=float, default=5.0 * math.pi / 3.0, help="rad")
    args = ap.parse_args(argv)
    res = {at: compare(at, args.target, *args.grid) for at in ("continuous", "discrete")}
    print(json.dumps({"grid": list(args.grid), "target": args.target, **res}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
