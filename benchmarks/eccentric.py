"""The control benchmark on the eccentric orbit: circle-designed, adapted and learned policies vs eccentricity.

Usage::

    python benchmarks/eccentric.py [--n 200] [--seed 30000000] [--eccentricities 0 0.01 0.05 0.1]
                                   [--out benchmarks/results/eccentric]

For each eccentricity ``e`` it rolls out every policy on the same ``--n`` episodes of
``LorentzPendulumEccentric-v0`` (episode i reset with seed ``--seed`` + i: the default start,
target and true-anomaly draws; 400 steps of 30 s, about two orbits) and scores them with the
project's one success rule (:func:`agents.scoring.capture_step`, through
:func:`agents.learned_eval.evaluate_policy_success`): captured and held to the episode's end.
The policies, continuous and discrete:

* ``energy-switching``: :class:`agents.policies.EnergySwitchingPolicy` as designed for the circle
  (perigee R, fed v0's 8 observation entries): how the circular design degrades;
* ``local-energy-switching``: the same policy on the *local* circular problem: with
  R(nu) = 3 mu / (2 r^3) and the along-track relative speed v_t(nu) of the current orbit point, the
  eccentric pitch equation without its forcing terms is eq. (20) in the time
  t sqrt(R(nu) / R_p) with alpha v_t / v_rel: the policy sees the rate rescaled by
  sqrt(R_p / R(nu)) (and the energy error recomputed from it) and its alpha is divided by
  v_t / v_rel (:class:`LocalEnergyAdapter`);
* ``local-energy-switching + feedforward``: the same, with alpha solved so that the eccentric
  torques equal the local circle's *and* cancel the orbit's forcing (the ``2 e sin nu`` term of the
  rotating vertical and the radial-velocity Lorentz term) wherever the Lorentz torque has the authority
  (``LocalEnergyAdapter(feedforward=True)``; the circle's alpha / (v_t / v_rel) near theta = 0, pi);
* ``ppo (circle)``: the shipped PPO agents of LorentzPendulum-v0, fed v0's 8 entries;
* ``ppo-eccentric``: the shipped agents trained on this env at e = 0.05
  (``benchmarks/eccentric_train.py``), loaded by ``agents.make_policy("ppo", env)``.

Writes ``OUT.json`` (every row, the 95 % Wilson interval of each success rate, the settings) and
``OUT.md`` (the table).
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import shlex
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import lorentz_gym
from agents import make_policy
from agents.learned_eval import evaluate_policy_success, summary
from lorentz_gym import ECCENTRIC_ENV_ID
from lorentz_gym.config import EnvConfig
from lorentz_gym.eccentric import EccentricConfig
from lorentz_gym.orbit import OrbitConstants
from lorentz_gym.task import OBS_DIM, decode_observation, observation_components

__all__ = ["BENCH_SEED", "LocalEnergyAdapter", "POLICIES", "run_benchmark", "wilson_interval"]

#: first episode seed of this benchmark (the trainer's periodic / final / curve seeds start at 1e6, 1e7, 2e7)
BENCH_SEED = 30_000_000
#: the rows: name -> (description, builder(action_type, eccentric config) -> predict)
POLICIES = (
    "energy-switching",
    "local-energy-switching",
    "local-energy-switching + feedforward",
    "ppo (circle)",
    "ppo-eccentric",
)
ACTION_TYPES = ("continuous", "discrete")


def wilson_interval(k: int, n: int) -> tuple[float, float]:
    """95 % Wilson score interval of a success rate k / n (scipy's ``binomtest``)."""
    from scipy.stats import binomtest

    ci = binomtest(int(k), int(n)).proportion_ci(confidence_level=0.95, method="wilson")
    return float(ci.low), float(ci.high)


class _Stateful:
    """``predict(obs) -> actions`` over an SB3-style policy, threading its recurrent state.

    One instance per batch of episodes that start together (the evaluator's batch).
    """

    def __init__(self, policy: Any, transform: Callable[[np.ndarray], np.ndarray] | None = None) -> None:
        self.policy = policy
        self.transform = transform
        self.state: Any = None

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        start = self.state is None
        o = self.transform(obs) if self.transform is not None else obs
        action, self.state = self.policy.predict(o, state=self.state, episode_start=np.full(len(obs), start))
        if self.state is None:
            self.state = ()  # stateless policy: remember that the episode started
        return action


def _circle_obs(obs: np.ndarray) -> np.ndarray:
    """v0's 8 observation entries of an eccentric observation (drops cos nu, sin nu)."""
    return obs[:, :OBS_DIM]


class LocalEnergyAdapter:
    """A circle-designed policy applied to the local circular problem of the current orbit point.

    The eccentric pitch equation without its forcing terms (``2 e sin nu`` and the radial-velocity
    Lorentz term) is ``theta'' = -R(nu) (sin 2theta + alpha v_t(nu) / v_rel sin theta)``, with
    R(nu) = 3 mu / (2 r^3): eq. (20) with R -> R(nu) and alpha -> alpha v_t / v_rel. The adapter
    hands the circle policy the state in the circle's time (rate times sqrt(R_p / R(nu)), the
    energy error recomputed from it) and converts the policy's alpha back (divided by v_t / v_rel,
    clipped to alpha_max, or the nearest level). ``predict`` follows SB3's convention on batches of
    eccentric observations (n, 10).
    """

    def __init__(self, policy: Any, config: EnvConfig, orbit: OrbitConstants, feedforward: bool = False) -> None:
        self.policy = policy
        self.config = config
        self.orbit = orbit
        self.feedforward = feedforward
        self.levels = np.asarray(config.alpha_levels, dtype=np.float64)

    def _local(self, cos_nu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(R(nu) / R_p, v_t(nu) / v_rel) at the orbit point."""
        o = self.orbit
        r = o.p / (1.0 + o.e * cos_nu)
        r_p = o.p / (1.0 + o.e)
        v_t = o.h / r - o.omega_earth * r
        return (r_p / r) ** 3, v_t / self.config.params.v_rel

    def _cancel_forcing(
        self, alpha_c: np.ndarray, theta: np.ndarray, cos_nu: np.ndarray, sin_nu: np.ndarray, fallback: np.ndarray
    ) -> np.ndarray:
        """The alpha whose eccentric torque equals the circle's ``-R(nu) alpha_c sin theta`` plus cancels the forcing.

        Solves ``-(3/2) alpha (v_t s + v_r c) / v_rel + 2 e sin nu = -(3/2) alpha_c s`` (torques per
        mu / r^3); where ``|v_t s + v_r c|`` is below 5 % of v_rel (near theta = 0, pi: the Lorentz
        torque has no authority there) it keeps ``fallback``.
        """
        o = self.orbit
        r = o.p / (1.0 + o.e * cos_nu)
        v_t = o.h / r - o.omega_earth * r
        v_r = o.mu_over_h * o.e * sin_nu
        arm = (v_t * np.sin(theta) + v_r * np.cos(theta)) / self.config.params.v_rel
        ok = np.abs(arm) > 0.05
        want = alpha_c * np.sin(theta) + (4.0 / 3.0) * o.e * sin_nu
        return np.where(ok, want / np.where(ok, arm, 1.0), fallback)

    def predict(
        self, observation: np.ndarray, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> tuple[np.ndarray, Any]:
        cfg = self.config
        obs = np.asarray(observation, dtype=np.float64)
        r_ratio, v_ratio = self._local(obs[:, OBS_DIM])
        theta, theta_dot, target = decode_observation(obs[:, :OBS_DIM], cfg.omega0)
        w_circle = theta_dot / np.sqrt(r_ratio)
        circle = np.stack(observation_components(theta, w_circle, target, cfg.R, cfg.omega0, cfg.max_rate, np), 1)
        action, state = self.policy.predict(circle.astype(np.float32), state, episode_start, deterministic)
        if cfg.action_type == "discrete":
            alpha_c = self.levels[np.asarray(action, dtype=np.int64)]
        else:
            alpha_c = np.asarray(action, dtype=np.float64)[:, 0] * cfg.alpha_max
        alpha = alpha_c / v_ratio
        if self.feedforward:
            alpha = self._cancel_forcing(alpha_c, theta, obs[:, OBS_DIM], obs[:, OBS_DIM + 1], alpha)
        if cfg.action_type == "discrete":
            return np.abs(alpha[:, None] - self.levels).argmin(axis=1).astype(np.int64), state
        return (np.clip(alpha, -cfg.alpha_max, cfg.alpha_max) / cfg.alpha_max).astype(np.float32)[:, None], state


def _predictor(name: str, action_type: str, ecc: EccentricConfig) -> Callable[[np.ndarray], np.ndarray]:
    """A fresh ``predict(obs) -> actions`` of policy row ``name`` on the eccentric env ``ecc``."""
    import gymnasium as gym

    if name == "energy-switching":
        return _Stateful(make_policy("energy-switching", ecc.env), _circle_obs)
    if name == "local-energy-switching":
        return _Stateful(LocalEnergyAdapter(make_policy("energy-switching", ecc.env), ecc.env, ecc.consts().orbit))
    if name == "local-energy-switching + feedforward":
        policy = make_policy("energy-switching", ecc.env)
        return _Stateful(LocalEnergyAdapter(policy, ecc.env, ecc.consts().orbit, feedforward=True))
    if name == "ppo (circle)":
        return _Stateful(make_policy("ppo", ecc.env), _circle_obs)
    if name == "ppo-eccentric":
        env = gym.make(ECCENTRIC_ENV_ID, **ecc.to_kwargs())
        return _Stateful(make_policy("ppo", env))
    raise ValueError(f"unknown policy row {name!r}; known: {list(POLICIES)}")


def run_benchmark(
    eccentricities: tuple[float, ...] = (0.0, 0.01, 0.05, 0.1),
    n: int = 200,
    seed: int = BENCH_SEED,
    policies: tuple[str, ...] = POLICIES,
    progress: bool = True,
) -> list[dict[str, Any]]:
    """One row per (policy, action type, eccentricity): the evaluator's summary plus the Wilson interval."""
    rows = []
    for e in eccentricities:
        for action_type in ACTION_TYPES:
            ecc = EccentricConfig.from_kwargs(eccentricity=e, action_type=action_type)
            kwargs = ecc.to_kwargs()
            for name in policies:
                t0 = time.perf_counter()
                ev = evaluate_policy_success(
                    _predictor(name, action_type, ecc), kwargs, n, seed, batch=n, env_id=ECCENTRIC_ENV_ID
                )
                k = int(sum(ev["success"]))
                low, high = wilson_interval(k, n)
                row = {
                    "policy": name,
                    "action_type": action_type,
                    "eccentricity": e,
                    **summary(ev),
                    "successes": k,
                    "success_ci95": [low, high],
                    "wall_s": round(time.perf_counter() - t0, 2),
                }
                rows.append(row)
                if progress:
                    print(
                        f"e={e:<5g} {name:24s} {action_type:10s} success {ev['success_rate']:6.1%} "
                        f"[{low:.1%}, {high:.1%}]  capture {ev['median_capture_time_s']:6.0f} s  "
                        f"tumble {ev['tumble_rate']:5.1%}  ({row['wall_s']:.1f} s)",
                        flush=True,
                    )
    return rows


def _markdown(rows: list[dict[str, Any]], meta: dict[str, Any]) -> str:
    es = sorted({r["eccentricity"] for r in rows})
    lines = [
        "# Control on the eccentric orbit (LorentzPendulumEccentric-v0)",
        "",
        f"Command: `{meta['command']}` ({meta['wall_s']:.0f} s wall). {meta['n']} episodes per cell, episode i "
        f"reset with seed {meta['seed']} + i (default start, target and true-anomaly draws; 400 steps of 30 s). "
        "Success: captured and held to the episode's end (agents.scoring.capture_step). Cell: success rate "
        "[95 % Wilson interval], median capture time of the successes (s). PPO-eccentric was trained at e = 0.05 "
        "only (seeds in its manifest).",
        "",
        "| policy | action | " + " | ".join(f"e = {e:g}" for e in es) + " |",
        "|---|---|" + "---|" * len(es),
    ]
    for name in dict.fromkeys(r["policy"] for r in rows):
        for action_type in ACTION_TYPES:
            cells = []
            for e in es:
                match = [
                    r
                    for r in rows
                    if r["policy"] == name and r["action_type"] == action_type and r["eccentricity"] == e
                ]
                if not match:
                    cells.append("")
                    continue
                r = match[0]
                low, high = r["success_ci95"]
                cap = r["median_capture_time_s"]
                cap_text = "-" if cap is None or (isinstance(cap, float) and math.isnan(cap)) else f"{cap:.0f} s"
                cells.append(f"{r['success_rate']:.1%} [{low:.0%}, {high:.0%}], {cap_text}")
            lines.append(f"| {name} | {action_type} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--n", type=int, default=200, help="episodes per cell (default 200)")
    p.add_argument("--seed", type=int, default=BENCH_SEED, help=f"first episode seed (default {BENCH_SEED})")
    p.add_argument("--eccentricities", type=float, nargs="+", default=[0.0, 0.01, 0.05, 0.1])
    p.add_argument("--policies", nargs="+", choices=POLICIES, default=list(POLICIES))
    p.add_argument("--out", type=Path, default=Path("benchmarks/results/eccentric"), help="OUT.json / OUT.md")
    p.add_argument("--no-progress", action="store_true")
    args = p.parse_args(argv)
    if not 1 <= args.n <= 100_000:
        p.error("--n must be in [1, 100000]")
    for e in args.eccentricities:
        try:
            EccentricConfig.from_kwargs(eccentricity=e)
        except ValueError as exc:
            p.error(str(exc))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    command = " ".join(
        ["python benchmarks/eccentric.py", shlex.join(list(argv) if argv is not None else sys.argv[1:])]
    ).strip()
    t0 = time.perf_counter()
    rows = run_benchmark(tuple(args.eccentricities), args.n, args.seed, tuple(args.policies), not args.no_progress)
    meta = {
        "command": command,
        "n": args.n,
        "seed": args.seed,
        "eccentricities": args.eccentricities,
        "wall_s": round(time.perf_counter() - t0, 1),
        "lorentz_gym": lorentz_gym.__version__,
        "python": platform.python_version(),
    }
    args.out.with_suffix(".json").write_text(
        json.dumps(_jsonable({"meta": meta, "rows": rows}), indent=2, allow_nan=False) + "\n"
    )
    args.out.with_suffix(".md").write_text(_markdown(rows, meta))
    print(f"wrote {args.out.with_suffix('.json')} and {args.out.with_suffix('.md')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
