"""Which targets discrete levels can hold within a tolerance: the rate-jump criterion against the hold test.

``python -m agents.policies.hold_map --tolerance 0.01`` prints JSON: for targets evenly spaced on
``[0.01, pi - 0.01]`` (the map is symmetric about pi) the rate jump ``a + b`` of the levels bracketing
alpha* (:func:`agents.policies.disk_hold.rate_jump`), whether it fits the disk's width ``2 tol``, and the
constructive nominal test :func:`agents.policies.disk_hold.holdable`, with the count of targets where the two agree.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from agents.policies.disk_hold import holdable, rate_jump
from lorentz_gym.config import EnvConfig
from lorentz_gym.task import equilibrium_alpha


def main(argv: list[str] | None = None) -> int:
    """CLI: the rate-jump criterion against the nominal hold test, per target, as JSON."""
    ap = argparse.ArgumentParser(description="Which targets discrete levels can hold within a tolerance (issue 14)")
    ap.add_argument("--tolerance", type=float, default=0.01, help="success_tolerance (default 0.01)")
    ap.add_argument("--targets", type=int, default=37, help="targets evenly spaced on [0.01, pi - 0.01]")
    ap.add_argument("--starts", type=int, default=21, help="start rates of the hold test")
    args = ap.parse_args(argv)
    try:
        cfg = EnvConfig.from_kwargs(action_type="discrete", success_tolerance=args.tolerance)
        if not 1 <= args.targets <= 1000 or not 1 <= args.starts <= 201:
            raise ValueError("--targets must be in [1, 1000] and --starts in [1, 201]")
    except ValueError as exc:
        print(f"disk_hold: {exc}", file=sys.stderr)
        return 2
    rows = []
    for target in np.linspace(0.01, math.pi - 0.01, args.targets):
        jump = rate_jump(cfg, float(target))
        ok, worst = holdable(cfg, float(target), starts=args.starts)
        rows.append(
            {
                "target": float(target),
                "sin": float(math.sin(target)),
                "alpha_star": float(equilibrium_alpha(target)),
                "rate_jump": jump,
                "criterion_holds": jump <= 2.0 * cfg.success_tolerance,
                "hold_test": ok,
                "hold_test_largest_d": worst,
            }
        )
    agree = sum(r["criterion_holds"] == r["hold_test"] for r in rows)
    print(json.dumps({"tolerance": args.tolerance, "agree": agree, "targets": rows}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
