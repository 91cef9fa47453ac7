"""Score trained probe runs on the learning-curve draw and print one JSON line per run.

Usage::

    python benchmarks/probe_curve_score.py runs/probe/cF_g995_b1024e10/s100 runs/probe/cM_w128/s100 ...
    python benchmarks/probe_curve_score.py RUN ... --seed 40000000 --curve-episodes 500   # a fresh draw
    python benchmarks/probe_curve_score.py RUN ... --scenarios standard   # also the control benchmark's suite

Each argument is a ``lorentz-gym train --out`` folder (its ``<algo>-<action>.zip``, ``.vecnormalize.npz``
and ``.manifest.json``; the manifest's SHA-256s are checked on load). The selected checkpoint (the one
the trainer wrote) is rolled out deterministically on the fixed held-out draw of
``benchmarks/learning.py`` (``--curve-episodes`` episodes, episode i reset with seed
:data:`agents.learned_eval.CURVE_EVAL_SEED` + i, or ``--seed`` + i; default 100, the report's draw), so a probe's number
compares with the "selected" column of ``benchmarks/results/learning.md``. Printed per run: the
trainer's held-out success (``final_eval``, 200 episodes, seed 10 000 000 + i) and median capture (s),
the selected checkpoint's step, the curve-draw success and median capture (s), and the failed
curve-draw episodes (index, start theta rad, theta_dot / omega0, target rad); with ``--per-episode``
also ``curve_capture_s``, every episode's capture time (s; null where it failed), for paired
comparisons of two runs on the same draw. ``--scenarios SUITE`` (a shipped suite's name, e.g.
``standard``, or a scenario file) also rolls the checkpoint out on that suite as
``benchmarks/control.py`` does (:func:`agents.evaluate.evaluate`, no optimal times) and adds
``suite``: its name, the success count and rate, and the names of the failed scenarios;
``--suite-env-kwargs JSON`` rolls the suite out on a changed env (e.g. ``'{"alpha_gain": 0.7}'``, a
weaker actuator the policy is not told about; merged over the manifest's env kwargs, recorded as the
suite's ``env_kwargs``; the curve draw stays on the trained env).
``--dp-times DIR`` (on the default curve draw only) adds ``curve_median_capture_over_optimal``: the median over
the captured episodes of capture time / the DP minimum time from the same start, the learning report's
per-seed *capture / optimal* column; the DP times are read from DIR's cache of ``benchmarks/learning.py
--runs-dir DIR`` (``optimal-times-<seed>-<n>.json``), or computed and cached there as that script does.
``--reference RUN`` scores RUN on the same draw too and adds
``paired``: over the episodes both capture, their count, each run's median capture (s), the median
of the per-episode ratio (run / reference) and the share of them the run captures later.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from agents.learned import load_learned_policy_from_files  # noqa: E402
from agents.learned_eval import CURVE_EVAL_SEED, evaluate_policy_success  # noqa: E402


def _load(run_dir: Path) -> tuple[Any, dict[str, Any]]:
    """(policy, manifest) of the one ``<algo>-<action>`` checkpoint in ``run_dir`` (hashes checked)."""
    manifests = sorted(run_dir.glob("*.manifest.json"))
    if len(manifests) != 1:
        raise ValueError(f"run_dir must hold exactly one *.manifest.json, found {len(manifests)} in {run_dir}")
    manifest_path = manifests[0]
    stem = manifest_path.name[: -len(".manifest.json")]
    manifest = json.loads(manifest_path.read_text())
    policy = load_learned_policy_from_files(
        run_dir / f"{stem}.zip", run_dir / f"{stem}.vecnormalize.npz", manifest_path
    )
    return policy, manifest


def score_run(run_dir: Path, n_episodes: int, seed: int = CURVE_EVAL_SEED, per_episode: bool = False) -> dict[str, Any]:
    """Curve-draw score of the checkpoint in ``run_dir`` (see the module docstring); ``seed``: first episode seed.

    ``per_episode``: also return ``curve_capture_s`` (s per episode, None where it failed).
    """
    from lorentz_gym import SatelliteParams

    policy, manifest = _load(run_dir)
    ev = evaluate_policy_success(policy, manifest.get("env_kwargs") or {}, n_episodes, seed)
    omega0 = SatelliteParams().omega0
    failed = [
        {"episode": i, "theta": round(s[0], 3), "rate_over_omega0": round(s[1] / omega0, 3), "target": round(s[2], 3)}
        for i, (ok, s) in enumerate(zip(ev["success"], ev["start"], strict=True))
        if not ok
    ]
    final = manifest.get("final_eval") or {}
    row: dict[str, Any] = {
        "run": str(run_dir),
        "seed": manifest.get("seed"),
        "held_out_success": final.get("success_rate"),
        "held_out_median_capture_s": final.get("median_capture_time_s"),
        "selected_timesteps": (manifest.get("best_checkpoint") or {}).get("timesteps"),
        "steps_per_second": manifest.get("steps_per_second"),
        "curve_seed": int(seed),
        "curve_n_episodes": int(n_episodes),
        "curve_success": ev["success_rate"],
        "curve_median_capture_s": None if math.isnan(ev["median_capture_time_s"]) else ev["median_capture_time_s"],
        "curve_failed": failed,
    }
    if per_episode:
        row["curve_capture_s"] = [
            float(t) if ok and math.isfinite(t) else None
            for ok, t in zip(ev["success"], ev["capture_time_s"], strict=True)
        ]
    return row


def score_suite(run_dir: Path, suite: str, env_kwargs: dict[str, Any] | None = None) -> dict[str, Any]:
    """The checkpoint in ``run_dir`` on a scenario suite (a shipped suite's name or a file), on the trained
    env with ``env_kwargs`` merged over its kwargs (None: unchanged).

    Rolled out as the control benchmark rolls its policies out (:func:`agents.evaluate.evaluate`)."""
    from agents.evaluate import evaluate
    from agents.scenarios import load_scenarios

    policy, manifest = _load(run_dir)
    scenarios = load_scenarios(suite)
    kwargs = {**(manifest.get("env_kwargs") or {}), **(env_kwargs or {})}
    _, episodes = evaluate(policy, scenarios, kwargs, optimal=False)
    n_ok = sum(bool(e.success) for e in episodes)
    return {
        "scenarios": suite,
        "env_kwargs": kwargs,
        "n": len(episodes),
        "n_success": n_ok,
        "success_rate": n_ok / len(episodes),
        "failed": [e.name for e in episodes if not e.success],
    }


def _learning_script() -> Any:
    """``benchmarks/learning.py`` as a module (benchmarks/ holds scripts, not a package)."""
    import importlib.util

    name = "_probe_curve_score_learning"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, Path(__file__).resolve().parent / "learning.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def capture_over_dp(capture: list[float | None], dp_dir: Path) -> float | None:
    """The learning report's capture / optimal of per-episode capture times (s) on the curve draw, with the DP
    times of ``dp_dir`` (cached there by :func:`benchmarks.learning.optimal_times`)."""
    learning = _learning_script()
    return learning.capture_over_optimal(capture, learning.optimal_times(dp_dir, len(capture)))


def paired_capture(times: list[float | None], reference: list[float | None]) -> dict[str, Any]:
    """Capture times (s) of two runs on the same episodes, over the episodes both capture."""
    if len(times) != len(reference):
        raise ValueError(f"times and reference must cover the same episodes, got {len(times)} and {len(reference)}")
    both = [(t, r) for t, r in zip(times, reference, strict=True) if t is not None and r is not None]
    if not both:
        return {"n_both": 0}
    run_t = [t for t, _ in both]
    ref_t = [r for _, r in both]
    ratios = [t / r for t, r in both if r > 0]
    return {
        "n_both": len(both),
        "median_capture_s": statistics.median(run_t),
        "reference_median_capture_s": statistics.median(ref_t),
        "median_ratio": statistics.median(ratios) if ratios else None,
        "share_later": sum(t > r for t, r in both) / len(both),
    }


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point; returns the exit status."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", type=Path, help="lorentz-gym train --out folders")
    p.add_argument("--curve-episodes", type=int, default=100, help="episodes of the curve draw (default 100)")
    p.add_argument(
        "--seed",
        type=int,
        default=CURVE_EVAL_SEED,
        help=f"first episode seed (default {CURVE_EVAL_SEED}, the curve draw; another value scores a fresh draw)",
    )
    p.add_argument(
        "--per-episode", action="store_true", help="also print every episode's capture time (s; null if failed)"
    )
    p.add_argument(
        "--reference",
        type=Path,
        default=None,
        help="a train --out folder scored on the same draw; adds paired capture-time statistics",
    )
    p.add_argument(
        "--dp-times",
        type=Path,
        default=None,
        metavar="DIR",
        help="add the capture / DP minimum time of the curve draw (default --seed only), with the DP times cached "
        "in DIR (a benchmarks/learning.py --runs-dir; computed there if missing)",
    )
    p.add_argument(
        "--scenarios",
        default=None,
        metavar="SUITE",
        help="also score each run on a scenario suite (a shipped suite's name, e.g. standard, or a file)",
    )
    p.add_argument(
        "--suite-env-kwargs",
        default=None,
        metavar="JSON",
        help="with --scenarios: env kwargs of the suite's rollouts, e.g. '{\"alpha_gain\": 0.7}'",
    )
    args = p.parse_args(argv)
    suite_kwargs = None
    if args.suite_env_kwargs is not None:
        from agents.commands._common import parse_env_kwargs

        if args.scenarios is None:
            p.error("--suite-env-kwargs needs --scenarios")
        try:
            suite_kwargs = parse_env_kwargs(args.suite_env_kwargs, "--suite-env-kwargs")
        except ValueError as exc:
            p.error(str(exc))
    if args.curve_episodes < 1:
        p.error(f"--curve-episodes must be an integer >= 1, got {args.curve_episodes}")
    if args.seed < 0:
        p.error(f"--seed must be an integer >= 0, got {args.seed}")
    if args.dp_times is not None and args.seed != CURVE_EVAL_SEED:
        p.error(f"--dp-times scores the curve draw only (--seed {CURVE_EVAL_SEED}), got --seed {args.seed}")
    try:
        ref = None if args.reference is None else score_run(args.reference, args.curve_episodes, args.seed, True)
    except (OSError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for run in args.runs:
        try:
            need_times = args.per_episode or ref is not None or args.dp_times is not None
            row = score_run(run, args.curve_episodes, args.seed, need_times)
            if args.dp_times is not None:
                row["curve_median_capture_over_optimal"] = capture_over_dp(row["curve_capture_s"], args.dp_times)
            if ref is not None:
                row["paired"] = {
                    "reference": str(args.reference),
                    **paired_capture(row["curve_capture_s"], ref["curve_capture_s"]),
                }
            if not args.per_episode and "curve_capture_s" in row:
                del row["curve_capture_s"]
            if args.scenarios is not None:
                row["suite"] = score_suite(run, args.scenarios, suite_kwargs)
        except (OSError, ValueError) as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        print(json.dumps(row), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
