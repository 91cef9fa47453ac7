"""Wall time and agreement of the DP solvers (numpy reference vs compiled numba), one target, uncached.

``python -m agents.policies.dp_timing [--grid 600 400] [--target 5.236] [--repeats 5]`` prints JSON per
action type: the median wall time (s) over ``--repeats`` alternating runs (numpy, numba, numpy, ...: a
machine shared with other work slows both alike) of each solver's whole solve (transitions + iterations),
the iterations (numpy: Jacobi iterations; numba: Gauss-Seidel sweeps), the time of the compiled transition
set-up alone, the speed-up (ratio of the medians, and the median of the per-repeat ratios), and the largest
and mean difference of the value functions (periods) over the reachable nodes. The numba kernels are
compiled first (not timed). ``benchmarks/dp_speed.py`` runs this and writes ``benchmarks/results/dp-speed.*``.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time
from collections.abc import Sequence

import numpy as np


def compare(action_type: str, target: float, n_theta: int, n_v: int, repeats: int = 1) -> dict[str, float | int]:
    """Time both solvers on one uncached problem (``repeats`` alternating runs) and compare their values."""
    from agents.policies import optimal
    from lorentz_gym.config import EnvConfig

    cfg = EnvConfig.from_kwargs(action_type=action_type)
    grid = optimal.grid_for(cfg, target, n_theta, n_v)
    alphas = optimal.dp_alphas(cfg, target)
    optimal.solve(cfg, target, n_theta, n_v, use_cache=False, solver="numba")  # compile (this grid's kernels)
    t0 = time.perf_counter()
    optimal._compact_transitions(cfg, target, alphas, grid)
    out: dict[str, float | int] = {"transitions_s": time.perf_counter() - t0, "repeats": repeats}
    times: dict[str, list[float]] = {"numpy": [], "numba": []}
    sols = {}
    for _ in range(repeats):
        for solver in ("numpy", "numba"):
            t0 = time.perf_counter()
            sols[solver] = optimal.solve(cfg, target, n_theta, n_v, use_cache=False, solver=solver)
            times[solver].append(time.perf_counter() - t0)
    for solver in ("numpy", "numba"):
        out[f"{solver}_s"] = statistics.median(times[solver])
        out[f"{solver}_s_min"] = min(times[solver])
        out[f"{solver}_s_max"] = max(times[solver])
        out[f"{solver}_iterations"] = sols[solver].iterations
    out["speedup"] = out["numpy_s"] / out["numba_s"]
    out["speedup_median_of_ratios"] = statistics.median(
        a / b for a, b in zip(times["numpy"], times["numba"], strict=True)
    )
    a, b = sols["numpy"], sols["numba"]
    reach = a.steps < a.horizon - 1
    diff = np.abs(a.steps - b.steps)[reach]
    out["max_abs_diff_periods"] = float(diff.max())
    out["mean_abs_diff_periods"] = float(diff.mean())
    out["reachability_mismatches"] = int((reach != (b.steps < b.horizon - 1)).sum())
    return out


def run(grid: Sequence[int] = (600, 400), target: float = 5.0 * math.pi / 3.0, repeats: int = 1) -> dict:
    """The comparison for both action types (a JSON-ready dict)."""
    res = {at: compare(at, target, int(grid[0]), int(grid[1]), repeats) for at in ("continuous", "discrete")}
    return {"grid": list(grid), "target": target, **res}


def main(argv: Sequence[str] | None = None) -> int:
    """CLI: print the comparison for both action types as JSON."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", type=int, nargs=2, default=(600, 400), metavar=("N_THETA", "N_V"))
    ap.add_argument("--target", type=float, default=5.0 * math.pi / 3.0, help="rad")
    ap.add_argument("--repeats", type=int, default=1, help="alternating timed runs per solver (median)")
    args = ap.parse_args(argv)
    if args.repeats < 1:
        ap.error(f"--repeats must be >= 1, got {args.repeats}")
    print(json.dumps(run(args.grid, args.target, args.repeats), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
