"""Env-steps per second of ``LorentzPendulumEccentric-v0`` side by side with ``LorentzPendulum-v0``.

Usage::

    python benchmarks/eccentric_throughput.py [--repeats 5] [--block-s 0.5] [--num-envs 4096] [--out FILE]
        [--paths single-reference vector-reference single-numba vector-numba]

One process, the cases measured in alternating timed blocks (v0, eccentric, v0, ...) after a
warm-up (numba compiles excluded), so both see the same machine load. Each block is timed in
CPU seconds of this process (``time.process_time``), not wall time: on a loaded machine the wall
clock counts the time the process waits for a core, which swamps the difference between the
cases (as :mod:`benchmarks.compare_throughput` does); the rates are env-steps per CPU second. Cases: the single env
through ``gym.make`` (constant action, reset on episode end) with the reference path, and the
native vector env (``gym.make_vec``) at N envs, each with the reference path and (where numba is
installed) the numba path; ``--paths`` measures only the paths named (default: all four).
Prints a table of medians, the spread (min-max over the repeats) and the ratio eccentric / v0:
the ratio of the medians, and the median and range of the per-repeat ratios of adjacent blocks
(less moved by a load that changes during the run); ``--out`` writes it as JSON.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numpy as np

import lorentz_gym  # noqa: F401  (registers the envs)
from lorentz_gym import fast

#: The compute paths measured, each for both envs: ``kind-backend``.
PATHS = ("single-reference", "vector-reference", "single-numba", "vector-numba")


def _single(env_id: str, backend: str) -> tuple[Callable[[], None], int]:
    env = gym.make(env_id, backend=backend)
    env.reset(seed=0)
    action = np.array([0.3], dtype=np.float32)

    def step() -> None:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()

    return step, 1


def _vector(env_id: str, backend: str, n: int) -> tuple[Callable[[], None], int]:
    venv = gym.make_vec(env_id, num_envs=n, backend=backend)
    venv.reset(seed=0)
    actions = np.full((n, 1), 0.3, dtype=np.float32)

    def step() -> None:
        venv.step(actions)

    return step, n


def _block(step: Callable[[], None], per: int, seconds: float) -> float:
    """Env-steps per CPU second over one block of about ``seconds`` CPU seconds (``time.process_time``)."""
    calls = 0
    t0 = time.process_time()
    while True:
        for _ in range(10):
            step()
        calls += 10
        elapsed = time.process_time() - t0
        if elapsed >= seconds:
            return calls * per / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--block-s", type=float, default=0.5)
    parser.add_argument("--num-envs", type=int, default=4096)
    parser.add_argument("--out", type=Path, default=None)
    parser.add_argument("--paths", nargs="+", choices=PATHS, default=list(PATHS), help="the paths to measure")
    args = parser.parse_args()
    if args.repeats < 1 or args.block_s <= 0.0 or args.num_envs < 1:
        parser.error("--repeats and --num-envs must be >= 1, --block-s > 0")
    warnings.simplefilter("ignore")
    n = args.num_envs
    v0, ecc = "LorentzPendulum-v0", "LorentzPendulumEccentric-v0"
    cases = {}
    for path in args.paths:
        kind, backend = path.split("-")
        if backend == "numba" and not fast.AVAILABLE:
            continue
        for label, env_id in (("v0", v0), ("eccentric", ecc)):
            if kind == "single":
                cases[f"single, {backend}: {label}"] = _single(env_id, backend)
            else:
                cases[f"vector N={n}, {backend}: {label}"] = _vector(env_id, backend, n)
    for step, per in cases.values():  # warm-up
        _block(step, per, 0.2)
    rates: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(args.repeats):
        for name, (step, per) in cases.items():
            rates[name].append(_block(step, per, args.block_s))
    rows = {
        name: {"median": statistics.median(r), "min": min(r), "max": max(r), "repeats": len(r)}
        for name, r in rates.items()
    }
    print(f"{'case':42s} {'steps/CPU s (median)':>20s} {'min-max':>24s}")
    for name, row in rows.items():
        print(f"{name:42s} {row['median']:20,.0f} {row['min']:11,.0f}-{row['max']:<11,.0f}")
    ratios = {}
    paired = {}
    for prefix in ("single, reference", f"vector N={n}, reference", "single, numba", f"vector N={n}, numba"):
        if f"{prefix}: eccentric" not in rows:
            continue
        ratio = rows[f"{prefix}: eccentric"]["median"] / rows[f"{prefix}: v0"]["median"]
        ratios[prefix] = ratio
        # each repeat's eccentric block against the v0 block just before it: a load that changes
        # between repeats moves both alike
        per_repeat = [e / v for e, v in zip(rates[f"{prefix}: eccentric"], rates[f"{prefix}: v0"], strict=True)]
        paired[prefix] = {"median": statistics.median(per_repeat), "min": min(per_repeat), "max": max(per_repeat)}
        p = paired[prefix]
        print(
            f"eccentric / v0, {prefix}: {ratio:.3f} (ratio of the medians; per repeat, adjacent blocks: "
            f"median {p['median']:.3f}, {p['min']:.3f}-{p['max']:.3f})"
        )
    if args.out is not None:
        args.out.write_text(
            json.dumps(
                {
                    "clock": "process_time",
                    "rows": rows,
                    "ratios": ratios,
                    "paired_ratios": paired,
                    "args": vars(args) | {"out": str(args.out)},
                }
            )
        )


if __name__ == "__main__":
    main()
