"""Low charge: every policy at ``alpha_max = 0.3`` (|q/m| <= 9.5e-6 C/kg), with an episode length the DP says is enough.

The paper's alpha = 3 needs |q/m| = 9.5e-5 C/kg, about 43 MV on a 0.5 m sphere per end
(:mod:`lorentz_gym.charge`); ``alpha_max = 0.3`` is ten times less. With so little authority the
manoeuvres take several orbits, longer than the registered 400 steps. This script:

1. solves the minimum-time DP (:class:`agents.policies.optimal.OptimalPolicy`, horizon
   ``--horizon-orbits``) for every scenario of the suite at ``alpha_max = 0.3`` (continuous) and
   reports the minimum times;
2. sets the episode length to ``--margin`` times the largest finite minimum time (whole 30 s steps);
3. evaluates every policy (paper-switching, energy-switching, optimal, each shipped learned agent;
   continuous ``alpha = 0.3 a``, discrete levels ``0.1 * (-3..3)``) with that length through
   :func:`agents.evaluate.evaluate` (the one success rule), the DP times as the yardstick.

Writes ``low-charge.md`` and ``low-charge.json`` into ``--out-dir`` (default ``benchmarks/results``).
"""

from __future__ import annotations

import argparse
import math
import shlex
import sys
import time
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from agents.benchmark import versions  # noqa: E402
from agents.evaluate import compute_optimal_times, evaluate  # noqa: E402
from agents.learned import ALGOS  # noqa: E402
from agents.outputs import check_output_dir, write_json  # noqa: E402
from agents.policies.optimal import OptimalPolicy  # noqa: E402
from agents.scenarios import load_scenarios, scenario_source  # noqa: E402
from lorentz_gym.charge import specific_charge  # noqa: E402
from lorentz_gym.config import EnvConfig  # noqa: E402

ALPHA_MAX = 0.3
ACTION_TYPES = ("continuous", "discrete")
POLICIES = ("paper-switching", "energy-switching", "optimal", *ALGOS)


def env_kwargs(action_type: str, alpha_max: float = ALPHA_MAX) -> dict[str, Any]:
    """The env at ``alpha_max``: continuous ``alpha = alpha_max a``; discrete 7 levels ``alpha_max / 3 * (-3..3)``."""
    kw: dict[str, Any] = {"action_type": action_type, "alpha_max": alpha_max}
    if action_type == "discrete":
        kw["alpha_levels"] = [alpha_max * k / 3.0 for k in range(-3, 4)]
    return kw


def holdable(target: float, alpha_max: float, tolerance: float) -> bool:
    """Whether (target, 0) can be held with |alpha| <= alpha_max: an equilibrium of an allowed alpha.

    (theta*, 0) is an equilibrium for alpha* = -2 cos theta* (needs |alpha*| <= alpha_max); theta = 0 and
    pi are equilibria for every alpha (stable for |alpha| < 2), so a target within ``tolerance`` (rad)
    of them is held by sitting there.
    """
    near_pole = min(abs(math.remainder(target, math.pi)), math.pi) <= tolerance
    return abs(2.0 * math.cos(target)) <= alpha_max or near_pole


def rows() -> list[tuple[str, str]]:
    """(policy, action type) pairs: the analytic and optimal policies both ways, the learned as shipped."""
    return [(p, at) for p in POLICIES for at in ACTION_TYPES if at in ALGOS.get(p, ACTION_TYPES)]


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def run(scenario_file: str, horizon_orbits: float, margin: float, only: Sequence[str] | None) -> dict[str, Any]:
    """The DP minimum times, the episode length and every policy's results."""
    scenarios = load_scenarios(scenario_file)
    cfg = EnvConfig(**env_kwargs("continuous"))
    orbit_s, dt = cfg.params.orbital_period, cfg.dt
    horizon = int(math.ceil(horizon_orbits * orbit_s / dt))
    t0 = time.perf_counter()
    dp = {"continuous": OptimalPolicy(cfg, horizon=horizon)}
    min_times = compute_optimal_times(scenarios, env_kwargs("continuous"), dp["continuous"], progress=False)
    dp_wall = time.perf_counter() - t0
    finite = [t for t in min_times if t is not None]
    if not finite:
        raise ValueError("the DP reaches no target within the horizon; raise --horizon-orbits")
    steps = int(math.ceil(margin * max(finite) / dt))
    _log(f"DP: {len(finite)}/{len(scenarios)} feasible, longest {max(finite) / orbit_s:.2f} orbits; {steps} steps")
    runs: dict[str, Any] = {}
    for name, at in rows():
        if only and name not in only and f"{name}/{at}" not in only:
            continue
        kw = env_kwargs(at)
        policy: Any = name
        if name == "optimal":
            if at not in dp:
                dp[at] = OptimalPolicy(EnvConfig(**kw), horizon=horizon)
            policy = dp[at]
        t1 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # the learned agents were trained at alpha_max = 3
            doc, _ = evaluate(policy, scenarios, kw, policy_name=name, optimal=min_times, max_episode_steps=steps)
        s = doc["summary"]
        runs[f"{name}/{at}"] = {
            "policy": name,
            "action_type": at,
            "env_kwargs": kw,
            "wall_time_s": time.perf_counter() - t1,
            "summary": s,
            "episodes": doc["episodes"],
        }
        _log(f"{name}/{at}: {s['successes']}/{s['episodes']}")
    return {
        "alpha_max": ALPHA_MAX,
        "q_over_m_max_C_per_kg": specific_charge(ALPHA_MAX, cfg.params),
        "dp_horizon_periods": horizon,
        "dp_horizon_orbits": horizon * dt / orbit_s,
        "dp_wall_time_s": dp_wall,
        "margin": margin,
        "max_episode_steps": steps,
        "episode_orbits": steps * dt / orbit_s,
        "scenarios": [s.name for s in scenarios],
        "targets": [s.target for s in scenarios],
        "holdable": [holdable(s.target, ALPHA_MAX, cfg.success_tolerance) for s in scenarios],
        "dp_min_time_s": min_times,
        "runs": runs,
    }


def _f(x: Any, spec: str) -> str:
    return "-" if x is None else format(x, spec)


def render(result: Mapping[str, Any], meta: Mapping[str, Any]) -> str:
    """low-charge.md (every number from ``result``)."""
    orbit_s = EnvConfig().params.orbital_period
    times = result["dp_min_time_s"]
    finite = [t for t in times if t is not None]
    lines = [
        f"# Low charge: alpha_max = {result['alpha_max']:g} (|q/m| ≤ {result['q_over_m_max_C_per_kg']:.3g} C/kg)",
        "",
        f"Command: `{meta['command']}` ({meta['wall_time_s']:.0f} s wall, of which the continuous DP "
        f"{result['dp_wall_time_s']:.0f} s; {meta['versions']['machine']}, "
        f"commit {meta['versions'].get('git_commit')}).",
        "",
        f"Suite `{meta['scenarios']}` ({len(times)} scenarios). The minimum-time DP at "
        f"α_max = {result['alpha_max']:g} (horizon {result['dp_horizon_orbits']:.1f} orbits) reaches "
        f"{len(finite)} of them; the longest minimum time is {max(finite) / orbit_s:.2f} orbits "
        f"(median {np.median(finite) / orbit_s:.2f}). Episodes are {result['margin']:g} × that: "
        f"{result['max_episode_steps']} steps of 30 s = {result['episode_orbits']:.2f} orbits "
        "(the registered 400 steps are 2.1).",
        "",
        "Success needs the target held to the episode's end, which at this authority only a target that is an "
        f"equilibrium of an allowed α allows (|2 cos θ*| ≤ {result['alpha_max']:g}, or θ* within the tolerance of "
        f"0 or π): {sum(result['holdable'])} of the {len(times)} targets. The DP's minimum time is the time to "
        "first reach the tolerance ball.",
        "",
        "| scenario | θ* (rad) | α* = −2 cos θ* | holdable | DP minimum time (orbits) |",
        "|---|---|---|---|---|",
        *(
            f"| {n} | {th:.3f} | {-2.0 * math.cos(th):.2f} | {'yes' if ok else 'no'} "
            f"| {_f(None if t is None else t / orbit_s, '.2f')} |"
            for n, th, ok, t in zip(result["scenarios"], result["targets"], result["holdable"], times, strict=True)
        ),
        "",
        "| policy | action | success | on holdable targets | median capture (orbits) | p90 (orbits) "
        "| capture / DP optimum (median) | mean \\|α\\| |",
        "|---|---|---|---|---|---|---|---|",
    ]
    ok = result["holdable"]
    for r in result["runs"].values():
        s = r["summary"]
        wins = sum(e["success"] for e, h in zip(r["episodes"], ok, strict=True) if h)
        lines.append(
            f"| {r['policy']} | {r['action_type']} | {s['successes']}/{s['episodes']} | {wins}/{sum(ok)} "
            f"| {_f(s['median_capture_time_orbits'], '.2f')} | {_f(s['p90_capture_time_orbits'], '.2f')} "
            f"| {_f(s['median_capture_over_optimal'], '.2f')} | {_f(s['mean_abs_alpha'], '.3f')} |"
        )
    odd = [
        f"{r['policy']} ({r['action_type']}) on {e['name']}, captured "
        f"{(result['max_episode_steps'] * 30.0 - e['capture_time_s']) / 30.0:.0f} steps before the end"
        for r in result["runs"].values()
        for e, h in zip(r["episodes"], ok, strict=True)
        if e["success"] and not h
    ]
    lines += [
        "",
        "Successes on targets that cannot be held are passes through the tolerance ball at the episode's end: "
        + ("; ".join(odd) if odd else "none")
        + ". The DP solutions come from the optimal policy's disk cache when present (then the DP takes ~0 s).",
        "",
        "The learned agents were trained at α_max = 3 and act here in the same normalized action (continuous: "
        "α = 0.3 a; discrete: the 7 levels 0.1 × (−3..3)); their observations are unchanged.",
        "",
    ]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """``python benchmarks/low_charge.py [--scenarios quick] [--horizon-orbits 9] [--margin 1.5] [--out-dir DIR]``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenarios", default="quick", help="scenario suite name or file (default quick)")
    p.add_argument("--horizon-orbits", type=float, default=9.0, help="DP horizon, orbits (default 9)")
    p.add_argument("--margin", type=float, default=1.5, help="episode length / longest DP time (default 1.5)")
    p.add_argument(
        "--policies",
        default=None,
        help="comma-separated subset: policy names or policy/action_type pairs, e.g. optimal/continuous (default all)",
    )
    p.add_argument("--out-dir", default="benchmarks/results", help="output directory")
    args = p.parse_args(argv)
    only = [s for s in args.policies.split(",") if s] if args.policies else None
    try:
        out_dir = check_output_dir(args.out_dir, "--out-dir")
        bad = sorted(set(only or ()) - set(POLICIES) - {f"{n}/{a}" for n, a in rows()})
        if bad:
            raise ValueError(f"--policies: unknown {bad}; known: {list(POLICIES)}")
        if not (math.isfinite(args.horizon_orbits) and 0.5 <= args.horizon_orbits <= 30.0):
            raise ValueError(f"--horizon-orbits must be in [0.5, 30], got {args.horizon_orbits}")
        if not (math.isfinite(args.margin) and 1.0 <= args.margin <= 10.0):
            raise ValueError(f"--margin must be in [1, 10], got {args.margin}")
        load_scenarios(args.scenarios)
    except (ValueError, OSError) as exc:
        print(f"low_charge.py: error: {exc}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    result = run(args.scenarios, args.horizon_orbits, args.margin, only)
    meta = {
        "command": "python benchmarks/low_charge.py " + " ".join(shlex.quote(a) for a in argv),
        "wall_time_s": time.perf_counter() - t0,
        "versions": versions(),
        "scenarios": scenario_source(args.scenarios),
    }
    write_json(out_dir / "low-charge.json", {**meta, **result})
    text = render(result, meta)
    (out_dir / "low-charge.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
