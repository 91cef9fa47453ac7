"""Where energy-switching's capture time goes, per scenario group, on a scenario suite (issue 14).

``python -m agents.policies.capture_study --suite standard --columns nominal "gain 0.9" [--arc-across none]``
runs energy-switching (with the given capture options) on the suite's scenarios for each plant column of
:data:`agents.policies.hold_study.COLUMNS` (hidden plant errors; the policy knows only the nominal model),
both action types unless ``--action-type`` is given, and prints JSON: per column the successes and the
median capture time over the DP minimum time at the start (the optimal policy's value function, default grid,
the very times the control benchmark divides by), overall and per group: targets near 0 or pi
(``|sin theta*| < 0.25``, the pole branch) and the rest (saddle targets), and per scenario kind (draw, hard,
paper). Episodes as in ``agents.evaluate`` (400 steps of 30 s, seed 0 + i), so the nominal column is the
control benchmark's energy-switching row. The DP times are computed once per action type (cached on disk).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from agents.policies.hold_study import COLUMNS, add_capture_options, capture_kwargs

#: |sin theta*| below which the target counts as near a pole (the policy's own s_pole)
S_POLE = 0.25


def _median(values: list[float]) -> float | None:
    return float(np.median(values)) if values else None


def study(suite: str, action_type: str, columns: Sequence[str], policy_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """Per column: successes and median capture / DP minimum time, overall, by target group and kind."""
    from agents.evaluate import compute_optimal_times, evaluate
    from agents.policies.switching import EnergySwitchingPolicy
    from agents.scenarios import load_scenarios
    from lorentz_gym.config import EnvConfig

    scenarios = load_scenarios(suite)
    nominal = {"action_type": action_type}
    with warnings.catch_warnings():  # its "one dynamic program per target" notice: intended here (cached)
        warnings.simplefilter("ignore", RuntimeWarning)
        optimal = compute_optimal_times(scenarios, nominal)
    policy = EnergySwitchingPolicy(EnvConfig.from_kwargs(**nominal), **dict(policy_kwargs))
    out: dict[str, Any] = {}
    for col in columns:
        _, episodes = evaluate(policy, scenarios, {**nominal, **COLUMNS[col]}, optimal=optimal, policy_name="es")
        groups: dict[str, list[float]] = {}
        for sc, ep in zip(scenarios, episodes, strict=True):
            if not (ep.success and ep.optimal_time_s):
                continue
            ratio = ep.capture_time_s / ep.optimal_time_s
            pole = "near 0 / pi" if abs(math.sin(sc.target)) < S_POLE else "saddle"
            for g in ("all", pole, f"kind {sc.kind}"):
                groups.setdefault(g, []).append(ratio)
        out[col] = {
            "successes": int(sum(ep.success for ep in episodes)),
            "episodes": len(episodes),
            "feasible": int(sum(t is not None for t in optimal)),
            "median_capture_over_optimal": {g: _median(r) for g, r in sorted(groups.items())},
            "group_sizes": {g: len(r) for g, r in sorted(groups.items())},
        }
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """CLI: print the JSON."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--suite", default="standard", help="scenario suite name or file (default standard)")
    ap.add_argument("--action-type", choices=("continuous", "discrete"), default=None, help="default: both")
    ap.add_argument("--columns", nargs="*", default=["nominal"], help=f"subset of {list(COLUMNS)}")
    add_capture_options(ap)
    args = ap.parse_args(argv)
    unknown = [c for c in args.columns if c not in COLUMNS]
    if unknown:
        print(f"--columns: unknown {unknown}; known {list(COLUMNS)}", file=sys.stderr)
        return 2
    pk = capture_kwargs(args)
    kinds = [args.action_type] if args.action_type else ["continuous", "discrete"]
    try:
        result = {a: study(args.suite, a, args.columns, pk) for a in kinds}
    except (OSError, ValueError) as exc:
        print(f"capture_study: {exc}", file=sys.stderr)
        return 2
    print(json.dumps({"suite": args.suite, "policy_kwargs": pk, "results": result}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
