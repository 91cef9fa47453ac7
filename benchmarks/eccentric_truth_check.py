"""LorentzPendulumEccentric-v0 against the planar rigid-dumbbell truth model, from random states and phases.

Usage::

    python benchmarks/eccentric_truth_check.py [--cases 10] [--steps 100] [--seed 0] [--out FILE]

For each eccentricity in {0, 0.01, 0.05, 0.1}: ``--cases`` random starts (theta ~ U[0, 2pi),
theta' ~ U[-2, 2] omega0, nu ~ U[0, 2pi), a constant action ~ U[-1, 1]) set through
``reset(options=...)`` of ``gym.make("LorentzPendulumEccentric-v0", eccentricity=e)`` at the
default params, stepped ``--steps`` control steps, and compared with
``agents.truth_planar.simulate_planar`` (DOP853, rtol 1e-12) at the same time. Prints the largest
pitch error (rad), rate error (omega0) and true-anomaly error (rad) per eccentricity.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import gymnasium as gym
import numpy as np

import lorentz_gym  # noqa: F401  (registers the envs)
from agents.truth_planar import simulate_planar

ECCENTRICITIES = (0.0, 0.01, 0.05, 0.1)


def _wrap(x: float) -> float:
    return (x + math.pi) % (2.0 * math.pi) - math.pi


def check(eccentricity: float, cases: int, steps: int, rng: np.random.Generator) -> dict[str, float]:
    """Largest errors of the env against the truth model over ``cases`` random starts."""
    env = gym.make("LorentzPendulumEccentric-v0", eccentricity=eccentricity).unwrapped
    params, w0 = env.params, env.config.omega0
    worst = {"theta_rad": 0.0, "theta_dot_omega0": 0.0, "true_anomaly_rad": 0.0}
    for _ in range(cases):
        theta0 = rng.uniform(0.0, 2.0 * math.pi)
        theta_dot0 = rng.uniform(-2.0, 2.0) * w0
        nu0 = rng.uniform(0.0, 2.0 * math.pi)
        action = np.array([rng.uniform(-1.0, 1.0)], dtype=np.float32)
        alpha = env.config.alpha_max * float(action[0])
        env.reset(seed=0, options={"theta": theta0, "theta_dot": theta_dot0, "true_anomaly": nu0})
        for _ in range(steps):
            info = env.step(action)[4]
        truth = simulate_planar(
            params, theta0, theta_dot0, [steps * env.dt], alpha, eccentricity=eccentricity, true_anomaly0=nu0
        )
        worst["theta_rad"] = max(worst["theta_rad"], abs(_wrap(info["theta"] - truth.theta[-1])))
        worst["theta_dot_omega0"] = max(worst["theta_dot_omega0"], abs(info["theta_dot"] - truth.theta_dot[-1]) / w0)
        worst["true_anomaly_rad"] = max(
            worst["true_anomaly_rad"], abs(_wrap(info["true_anomaly"] - truth.true_anomaly[-1]))
        )
    return worst


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cases", type=int, default=10)
    parser.add_argument("--steps", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    if args.cases < 1 or args.steps < 1:
        parser.error("--cases and --steps must be >= 1")
    rng = np.random.default_rng(args.seed)
    rows = {str(e): check(e, args.cases, args.steps, rng) for e in ECCENTRICITIES}
    print(f"{'e':>5s} {'max |dtheta| rad':>17s} {'max |dtheta_dot| / omega0':>26s} {'max |dnu| rad':>14s}")
    for e, row in rows.items():
        print(f"{e:>5s} {row['theta_rad']:17.2e} {row['theta_dot_omega0']:26.2e} {row['true_anomaly_rad']:14.2e}")
    if args.out is not None:
        args.out.write_text(json.dumps({"rows": rows, "cases": args.cases, "steps": args.steps, "seed": args.seed}))


if __name__ == "__main__":
    main()
