"""Learning curves of the SB3 baselines: every algorithm x action type, 5 seeds, with intervals.

Usage::

    python benchmarks/learning.py --algos ppo --action-types continuous,discrete --seeds 0-4
    python benchmarks/learning.py --algos sac,td3 --action-types continuous --seeds 0-4 --timesteps 300000
    python benchmarks/learning.py --report-only          # rebuild the report from runs/learning
    python benchmarks/learning.py --from-study sweep-ppo-continuous-1m   # a lorentz-gym sweep's seeds

Each run is ``agents.train.train`` with the algorithm's YAML (``agents/hyperparams/<algo>.yml``)
and the given seed, on the batched adapter; at every periodic evaluation (``--eval-freq`` env
steps) the current model is also scored on a *fixed held-out draw* of ``--curve-episodes``
episodes (episode i reset with seed 20 000 000 + i, the default start/target distribution;
disjoint from training, model selection and the trainer's final evaluation). Each point records
the success rate (captured and held, :func:`agents.evaluate.capture_step`) and the median over
successes of capture time / DP minimum time (the optimal policy's value function, computed once
for the draw and cached in the runs folder), against env steps and training wall time.

Finished runs are kept in ``--runs-dir`` (one ``curve.json`` each) and skipped on a rerun, so the
report can grow algorithm by algorithm. The report (``benchmarks/results/learning.md``,
``learning.json``, ``learning-curves.png``) gives per algorithm x action type the final
(last checkpoint) and selected (best periodic checkpoint, the one the trainer ships) success over
seeds with IQM and mean and their 95% stratified-bootstrap intervals (``rliable``), the median
capture / optimal ratio, steps/s and wall time. Needs the ``learning`` extra (rliable, matplotlib).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import shlex
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from agents.checks import require_integers  # noqa: E402
from agents.commands._common import parse_env_kwargs  # noqa: E402
from agents.learned import ALGOS, check_algo_action_type  # noqa: E402
from agents.learned_eval import CURVE_EVAL_SEED, evaluate_policy_success  # noqa: E402
from agents.learned_hparams import MAX_TORCH_THREADS  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results"
#: bootstrap resamples of the intervals
REPS = 20_000


def parse_seeds(text: str) -> list[int]:
    """``"0-4"`` -> [0, 1, 2, 3, 4]; ``"0,3,7"`` -> [0, 3, 7]."""
    out: list[int] = []
    for part in text.split(","):
        part = part.strip()
        if "-" in part:
            lo, hi = part.split("-", 1)
            out += list(range(int(lo), int(hi) + 1))
        elif part:
            out.append(int(part))
    if not out or any(s < 0 for s in out):
        raise ValueError(f"--seeds must be like 0-4 or 0,1,2 (non-negative), got {text!r}")
    return out


def optimal_times(runs_dir: Path, n: int) -> list[float | None]:
    """DP minimum times (s) of the curve draw's episodes, computed once and cached in ``runs_dir``."""
    cache = runs_dir / f"optimal-times-{CURVE_EVAL_SEED}-{n}.json"
    if cache.is_file():
        data = json.loads(cache.read_text())
        times = data.get("optimal_time_s") if isinstance(data, dict) else None
        if (
            not isinstance(data, dict)
            or data.get("seed") != CURVE_EVAL_SEED
            or data.get("n") != n
            or not isinstance(times, list)
            or len(times) != n
            or not all(t is None or (isinstance(t, (int, float)) and math.isfinite(t) and t >= 0) for t in times)
        ):
            raise ValueError(
                f"{cache} is not the DP times of the curve draw (seed {CURVE_EVAL_SEED}, {n} episodes, one time "
                "in seconds >= 0 or null per episode): delete it to recompute"
            )
        return times
    from agents.evaluate import compute_optimal_times
    from agents.scenarios import Scenario

    starts = evaluate_policy_success(lambda o: np.zeros((len(o), 1), np.float32), {}, n, CURVE_EVAL_SEED)["start"]
    scenarios = [Scenario(f"curve-{i:03d}", *s) for i, s in enumerate(starts)]
    times = compute_optimal_times(scenarios, {}, progress=True)
    runs_dir.mkdir(parents=True, exist_ok=True)
    cache.write_text(json.dumps({"seed": CURVE_EVAL_SEED, "n": n, "start": starts, "optimal_time_s": times}))
    return times


def curve_starts(runs_dir: Path, n: int) -> list[list[float]]:
    """(theta rad, theta_dot rad/s, target rad) of the curve draw's episodes (the :func:`optimal_times` cache)."""
    optimal_times(runs_dir, n)
    return json.loads((runs_dir / f"optimal-times-{CURVE_EVAL_SEED}-{n}.json").read_text())["start"]


def failures(
    runs: list[dict[str, Any]], starts: list[list[float]], optimal: list[float | None], top: int = 12
) -> list[dict[str, Any]]:
    """The curve-draw episodes the selected checkpoints fail, most-failed first (at most ``top``).

    Each: episode index, start theta (rad), rate theta_dot / omega0, target (rad), the wrapped angle
    to go (rad), the DP minimum time (s; None: infeasible) and the seeds that fail it.
    """
    from lorentz_gym import SatelliteParams

    omega0 = SatelliteParams().omega0
    failed: dict[int, list[int]] = {}
    for r in runs:
        for i, c in enumerate(r["selected"]["capture_time_s"]):
            if c is None:
                failed.setdefault(i, []).append(r["seed"])
    out = []
    for i, seeds in sorted(failed.items(), key=lambda kv: (-len(kv[1]), kv[0]))[:top]:
        theta, rate, target = starts[i]
        out.append(
            {
                "episode": i,
                "theta": theta,
                "rate_over_omega0": rate / omega0,
                "target": target,
                "angle_to_go": (target - theta + math.pi) % (2 * math.pi) - math.pi,
                "optimal_time_s": optimal[i],
                "failed_seeds": seeds,
            }
        )
    return out


def capture_over_optimal(capture: list[float | None], optimal: list[float | None]) -> float | None:
    """Median over the episodes captured (and feasible for the DP) of capture time / DP minimum time; None if none."""
    r = [c / o for c, o in zip(capture, optimal, strict=True) if c is not None and o]
    return float(np.median(r)) if r else None


def run_one(
    algo: str,
    action_type: str,
    seed: int,
    runs_dir: Path,
    timesteps: int | None,
    eval_freq: int,
    n_curve: int,
    overrides: list[str],
    env_kwargs: dict[str, Any] | None = None,
    torch_threads: int | None = 1,
) -> dict[str, Any]:
    """Train one seed, scoring every periodic checkpoint on the curve draw; writes and returns its curve.json.

    ``env_kwargs`` go to the training env only (e.g. ``reward_weights``); the curve draw is always scored on
    the registered env with its defaults. ``torch_threads`` (default 1, so that runs side by side on few cores
    keep their wall-time axis; None: the recipe's, as ``lorentz-gym train``) goes to the trainer."""
    from agents.train import train

    run_dir = runs_dir / f"{algo}-{action_type}" / f"s{seed}"
    points: list[dict[str, Any]] = []
    kw = {"action_type": action_type}

    def on_eval(row: dict[str, Any], predict: Callable[[np.ndarray], np.ndarray]) -> None:
        ev = evaluate_policy_success(predict, kw, n_curve, CURVE_EVAL_SEED)
        points.append(
            {
                "timesteps": row["timesteps"],
                "train_wall_time_s": row["train_wall_time_s"],
                "success_rate": ev["success_rate"],
                "capture_time_s": [None if math.isnan(c) else c for c in ev["capture_time_s"]],
                "model_selection_success_rate": row["success_rate"],
            }
        )

    command = "python benchmarks/learning.py " + shlex.join(sys.argv[1:])
    manifest = train(
        action_type,
        timesteps=timesteps,
        seed=seed,
        out_dir=run_dir,
        log_dir=run_dir / "logs",
        eval_freq=eval_freq,
        progress_bar=False,
        command=command,
        algo=algo,
        on_eval=on_eval,
        overrides=overrides,
        env_kwargs=env_kwargs,
        torch_threads=torch_threads,
    )
    best_t = manifest["best_checkpoint"]["timesteps"]
    selected = next(p for p in points if p["timesteps"] == best_t)
    result = {
        "algo": algo,
        "action_type": action_type,
        "seed": seed,
        "curve_eval": {"seed": CURVE_EVAL_SEED, "n_episodes": n_curve},
        "points": points,
        "final": points[-1],
        "selected": selected,
        "timesteps_trained": manifest["timesteps_trained"],
        "train_wall_time_s": manifest["train_wall_time_s"],
        "steps_per_second": manifest["steps_per_second"],
        "n_envs": manifest["n_envs"],
        "hyperparams": manifest["hyperparams"],
        "overrides": overrides,
        "train_env_kwargs": env_kwargs or {},
        "trainer_final_eval": manifest["final_eval"],
        "command": command,
        "machine": manifest["machine"],
        "imitation": manifest.get("imitation"),
    }
    (run_dir / "curve.json").write_text(json.dumps(result, indent=1) + "\n")
    return result


def import_sweep(study: str, storage: str | None, runs_dir: Path) -> list[dict[str, Any]]:
    """Write every finished seed of a ``lorentz-gym sweep`` study as ``runs_dir/<algo>-<type>/s<seed>/curve.json``.

    The sweep scored its checkpoints on the same curve draw as :func:`run_one` (agents.tune), so
    its runs join the report like runs made here; an existing curve.json of the same seed is
    replaced. Returns the imported runs.
    """
    from agents.tune import sweep_runs

    runs = sweep_runs(study, storage)
    for r in runs:
        r["command"] += "; imported by python benchmarks/learning.py " + shlex.join(sys.argv[1:])
        run_dir = runs_dir / f"{r['algo']}-{r['action_type']}" / f"s{r['seed']}"
        run_dir.mkdir(parents=True, exist_ok=True)
        (run_dir / "curve.json").write_text(json.dumps(r, indent=1) + "\n")
    return runs


def carry_previous(previous: Path, runs_dir: Path) -> list[str]:
    """Copy the runs of every algo x action type in a previous ``learning.json`` that ``runs_dir`` lacks.

    The report is rebuilt from ``runs_dir``; this keeps the rows of earlier runs (kept whole in
    the JSON, with their own commands) when only some algorithms are rerun. Returns the groups copied.
    """
    doc = json.loads(previous.read_text())
    have = set(collect(runs_dir)) if runs_dir.is_dir() else set()
    copied = []
    for runs in doc["runs"].values():
        key = (runs[0]["algo"], runs[0]["action_type"])
        if key in have:
            continue
        for r in runs:
            run_dir = runs_dir / f"{r['algo']}-{r['action_type']}" / f"s{r['seed']}"
            run_dir.mkdir(parents=True, exist_ok=True)
            (run_dir / "curve.json").write_text(json.dumps(r, indent=1) + "\n")
        copied.append(f"{key[0]}-{key[1]}")
    return copied


def collect(runs_dir: Path) -> dict[tuple[str, str], list[dict[str, Any]]]:
    """Every finished run's curve.json, grouped by (algo, action_type), sorted by seed."""
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for path in sorted(runs_dir.glob("*/s*/curve.json")):
        r = json.loads(path.read_text())
        groups.setdefault((r["algo"], r["action_type"]), []).append(r)
    for runs in groups.values():
        runs.sort(key=lambda r: r["seed"])
    return dict(sorted(groups.items(), key=lambda kv: (list(ALGOS).index(kv[0][0]), kv[0][1])))


def _fmt_ci(agg: dict[str, Any], key: str) -> str:
    lo, hi = agg[f"{key}_ci"]
    return f"{100 * agg[key]:.1f}% [{100 * lo:.1f}, {100 * hi:.1f}]"


def report(runs_dir: Path, out_dir: Path) -> dict[str, Any]:
    """Aggregate the finished runs into learning.md, learning.json and learning-curves.png."""
    from agents.learned_stats import aggregate_over_seeds

    groups = collect(runs_dir)
    if not groups:
        raise ValueError(f"no finished runs under {runs_dir}")
    n_curve = next(iter(groups.values()))[0]["curve_eval"]["n_episodes"]
    optimal = optimal_times(runs_dir, n_curve)
    for runs in groups.values():
        for r in runs:
            for point in r["points"]:
                point["median_capture_over_optimal"] = capture_over_optimal(point["capture_time_s"], optimal)
            r["final"] = r["points"][-1]
            r["selected"] = next(p for p in r["points"] if p["timesteps"] == r["selected"]["timesteps"])
    starts = curve_starts(runs_dir, n_curve)
    rows = []
    for (algo, action_type), runs in groups.items():
        name = f"{algo}-{action_type}"
        final = aggregate_over_seeds({name: [r["final"]["success_rate"] for r in runs]}, reps=REPS)[name]
        selected = aggregate_over_seeds({name: [r["selected"]["success_rate"] for r in runs]}, reps=REPS)[name]
        ratios = [r["selected"]["median_capture_over_optimal"] for r in runs]
        rows.append(
            {
                "algo": algo,
                "action_type": action_type,
                "seeds": [r["seed"] for r in runs],
                "timesteps": [r["timesteps_trained"] for r in runs],
                "train_wall_time_s": [r["train_wall_time_s"] for r in runs],
                "steps_per_second": [r["steps_per_second"] for r in runs],
                "final_success": final,
                "selected_success": selected,
                "selected_median_capture_over_optimal": ratios,
                "steps_to_95": [
                    next((p["timesteps"] for p in r["points"] if p["success_rate"] >= 0.95), None) for r in runs
                ],
                "wall_to_95_s": [
                    next((p["train_wall_time_s"] for p in r["points"] if p["success_rate"] >= 0.95), None) for r in runs
                ],
                "n_envs": runs[0]["n_envs"],
                "failures": failures(runs, starts, optimal),
                "overrides": runs[0]["overrides"],
                "command": runs[0]["command"],
                # every distinct command of the group's runs, in seed order (seeds trained one command each)
                "commands": list(dict.fromkeys(r["command"] for r in runs)),
            }
        )
    doc = {
        "description": (
            "success (captured and held) on a fixed held-out draw of episodes (seed "
            f"{CURVE_EVAL_SEED} + i) at every periodic checkpoint; final = last checkpoint, selected = "
            "the checkpoint the trainer ships (best on its own model-selection episodes); IQM and mean over "
            "seeds with 95% stratified-bootstrap intervals (rliable, 20 000 resamples)"
        ),
        "machine": {"platform": platform.platform(), "cpu_count": os.cpu_count()},
        "rows": rows,
        "runs": {f"{a}-{t}": runs for (a, t), runs in groups.items()},
    }
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "learning.json").write_text(json.dumps(doc, indent=1) + "\n")
    _figure(groups, out_dir / "learning-curves.png")
    (out_dir / "learning.md").write_text(_markdown(rows, groups))
    return doc


def _figure(groups: dict[tuple[str, str], list[dict[str, Any]]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(12, 8))
    for k, ((algo, action_type), runs) in enumerate(groups.items()):
        color = f"C{k}"
        for j, r in enumerate(runs):
            steps = [p["timesteps"] for p in r["points"]]
            wall = [p["train_wall_time_s"] for p in r["points"]]
            succ = [100 * p["success_rate"] for p in r["points"]]
            ratio = [p["median_capture_over_optimal"] or np.nan for p in r["points"]]
            label = f"{algo} {action_type}" if j == 0 else None
            axes[0, 0].plot(steps, succ, color=color, alpha=0.7, lw=1, label=label)
            axes[0, 1].plot(wall, succ, color=color, alpha=0.7, lw=1, label=label)
            axes[1, 0].plot(steps, ratio, color=color, alpha=0.7, lw=1, label=label)
            axes[1, 1].plot(wall, ratio, color=color, alpha=0.7, lw=1, label=label)
    for ax in axes[0]:
        ax.axhline(95, color="k", ls=":", lw=0.8)
        ax.set_ylabel("held-out success (%)")
        ax.set_ylim(-2, 102)
    for ax in axes[1]:
        ax.axhline(1.5, color="k", ls=":", lw=0.8)
        ax.set_ylabel("median capture time / DP minimum time")
        ax.set_ylim(0.8, 5)
    all_steps = [p["timesteps"] for runs in groups.values() for r in runs for p in r["points"] if p["timesteps"] > 0]
    for ax in axes[:, 0]:
        ax.set_xscale("log")
        if all_steps:  # the limits from the steps, not from the drawn lines: an all-NaN ratio panel has none
            lo, hi = min(all_steps), max(all_steps)
            ax.set_xlim(lo / 1.2, hi * 1.2)
        ax.set_xlabel("env steps (log scale)")
    for ax in axes[:, 1]:
        ax.set_xlabel("training wall time (s; see learning.md on evaluations)")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Learning curves: one line per seed, fixed held-out draw")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _failure(f: dict[str, Any]) -> str:
    dp = "–" if f["optimal_time_s"] is None else f"{f['optimal_time_s']:.0f}"
    n = len(f["failed_seeds"])
    return (
        f"#{f['episode']} θ {f['theta']:.2f}, θ'/ω0 {f['rate_over_omega0']:+.2f}, θ* {f['target']:.2f} "
        f"(to go {f['angle_to_go']:+.2f}, DP {dp} s): {n} seed{'s' if n > 1 else ''}"
    )


def _list(values: list[Any], fmt: str) -> str:
    return ", ".join("–" if v is None else format(v, fmt) for v in values)


def demonstration_notes(groups: dict[tuple[str, str], list[dict[str, Any]]]) -> list[str]:
    """One report line per algorithm x action type whose runs were trained with the DP's demonstrations
    (their curve.json's ``imitation`` entry, :mod:`agents.imitation`): what they cost on top of the table's numbers."""
    return [
        f"* **{algo} {action_type}** is PPO with the DP's demonstrations (`agents.imitation`: a cloned warm start and "
        "a cloning loss beside PPO that fades out), not pure RL: per run "
        f"{_list(sorted({r['imitation']['env_steps'] for r in runs}), ',')} env steps of the DP teacher's "
        f"demonstrations and {_list([r['imitation']['wall_time_s'] for r in runs], '.0f')} s of warm start come "
        "before the steps and wall times above"
        + ("" if len(runs) == len(everyone) else f" ({len(runs)} of the {len(everyone)} runs)")
        + "."
        for (algo, action_type), everyone in groups.items()
        if (runs := [r for r in everyone if r.get("imitation")])
    ]


def _markdown(rows: list[dict[str, Any]], groups: dict[tuple[str, str], list[dict[str, Any]]]) -> str:
    n_curve = next(iter(groups.values()))[0]["curve_eval"]["n_episodes"]
    threads = sorted({int(r.get("machine", {}).get("torch_threads", 1)) for runs in groups.values() for r in runs})
    thread_text = " or ".join(str(t) for t in threads) + (" thread" if threads == [1] else " threads")
    lines = [
        "# Learning curves of the SB3 baselines",
        "",
        "Written by `benchmarks/learning.py` (commands below); do not edit by hand. Success is captured and held",
        f"to the episode's end on a fixed held-out draw of {n_curve} episodes (episode i reset with seed",
        f"{CURVE_EVAL_SEED} + i: never used for training, model selection or tuning), scored at every periodic",
        "checkpoint. *Selected* is the checkpoint the trainer ships (best on its own model-selection episodes,",
        "seeds 1 000 000 + i), *final* the last one. IQM and mean over seeds with 95% stratified-bootstrap",
        "intervals from `rliable` (20 000 resamples). Capture / optimal: per seed, the median over the",
        "successful episodes of capture time / the DP minimum time from the same start. Wall times exclude",
        "the trainer's model-selection evaluations (runs before commit b6e2ce6 include their learning-curve",
        "evaluations, ~1-2 s per checkpoint); the machine had 2 cores shared with other jobs, torch on "
        f"{thread_text} per run.",
        "",
        "| algo | actions | seeds | steps | selected success IQM [95% CI] | mean [95% CI] | final success IQM [95% CI] "
        "| per-seed selected success | per-seed capture / optimal | env steps to 95% | wall s to 95% | steps/s |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        sel, fin = row["selected_success"], row["final_success"]
        steps = sorted(set(row["timesteps"]))
        lines.append(
            f"| {row['algo']} | {row['action_type']} | {len(row['seeds'])} | {_list(steps, ',')} "
            f"| {_fmt_ci(sel, 'iqm')} | {_fmt_ci(sel, 'mean')} | {_fmt_ci(fin, 'iqm')} "
            f"| {_list([100 * s for s in sel['scores']], '.0f')} "
            f"| {_list(row['selected_median_capture_over_optimal'], '.2f')} "
            f"| {_list(row['steps_to_95'], ',')} | {_list(row['wall_to_95_s'], '.0f')} "
            f"| {_list(row['steps_per_second'], '.0f')} |"
        )
    demos = demonstration_notes(groups)
    lines += ["", *demos, *([""] if demos else []), "![learning curves](learning-curves.png)", ""]
    lines += [
        "## Which episodes fail",
        "",
        "Per algorithm x action type, the curve-draw episodes that the selected checkpoints fail, the most-failed",
        "first (at most 12): start attitude, start rate in units of omega0, target, the wrapped angle from start",
        "to target and the DP minimum time (s).",
        "",
    ]
    for row in rows:
        if not row["failures"]:
            continue
        lines += [f"**{row['algo']} {row['action_type']}**: " + "; ".join(_failure(f) for f in row["failures"]), ""]
    lines += ["## Commands", ""]
    for row in rows:
        commands = row.get("commands", [row["command"]])
        lines.append(f"* {row['algo']} {row['action_type']}: " + "; then ".join(f"`{c}`" for c in commands))
    lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run the missing seeds of every requested algorithm x action type, then write the report."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--algos", default="ppo", help="comma-separated algorithms (default ppo)")
    p.add_argument("--action-types", default="continuous,discrete", help="comma-separated action types")
    p.add_argument("--seeds", default="0-4", help="seeds, e.g. 0-4 (default) or 0,2")
    p.add_argument("--timesteps", type=int, default=None, help="env steps per run (default: the YAML's)")
    p.add_argument(
        "--eval-freq", type=int, default=100_000, help="env steps between checkpoints (default 100000, as the trainer)"
    )
    p.add_argument("--curve-episodes", type=int, default=100, help="episodes of the held-out draw (default 100)")
    p.add_argument("--hp", action="append", default=[], metavar="KEY=VALUE", help="override a YAML hyperparameter")
    p.add_argument(
        "--env-kwargs",
        default="{}",
        help='JSON object of training-env kwargs, e.g. \'{"reward_weights": {"charge": 0.0}}\' (the curve draw '
        "is scored on the default env)",
    )
    p.add_argument(
        "--torch-threads",
        type=int,
        default=1,
        help="torch threads per run (default 1: runs side by side keep their wall-time axis; 0: the recipe's, "
        "as lorentz-gym train)",
    )
    p.add_argument("--runs-dir", default="runs/learning", help="where runs are kept (default runs/learning)")
    p.add_argument("--out", default=str(RESULTS), help="report folder (default benchmarks/results)")
    p.add_argument("--report-only", action="store_true", help="only rebuild the report from finished runs")
    p.add_argument(
        "--from-study",
        action="append",
        default=[],
        metavar="NAME",
        help="import a lorentz-gym sweep study's seeds (repeatable), then report",
    )
    p.add_argument("--storage", default=None, help="the sweeps' storage URL (default sqlite:///runs/tune/NAME.db)")
    p.add_argument(
        "--keep-previous",
        default=None,
        metavar="JSON",
        help="copy the runs of algorithms not in --runs-dir from an earlier learning.json (e.g. the committed one)",
    )
    args = p.parse_args(argv)
    try:
        runs_dir = Path(args.runs_dir)
        for study in args.from_study:
            runs = import_sweep(study, args.storage, runs_dir)
            print(f"imported {len(runs)} seeds of sweep {study!r}", flush=True)
        if args.keep_previous is not None:
            for name in carry_previous(Path(args.keep_previous), runs_dir):
                print(f"kept {name} from {args.keep_previous}", flush=True)
        if not args.report_only and not args.from_study:
            algos = [a.strip() for a in args.algos.split(",") if a.strip()]
            types = [t.strip() for t in args.action_types.split(",") if t.strip()]
            seeds = parse_seeds(args.seeds)
            # before any training (--curve-episodes 0 failed only at the first checkpoint)
            counts = [("--curve-episodes", args.curve_episodes), ("--eval-freq", args.eval_freq)]
            require_integers([*counts, ("--timesteps", args.timesteps)])
            if not 0 <= args.torch_threads <= MAX_TORCH_THREADS:
                raise ValueError(
                    f"--torch-threads must be 0 (the recipe's) or in [1, {MAX_TORCH_THREADS}], got {args.torch_threads}"
                )
            threads = args.torch_threads or None
            env_kwargs = parse_env_kwargs(args.env_kwargs)
            if "action_type" in env_kwargs:
                raise ValueError("--env-kwargs: give the action type with --action-types, not action_type")
            pairs = []
            for algo in algos:
                for t in types:
                    if algo in ALGOS and t not in ALGOS[algo] and len(types) > 1:
                        continue  # e.g. --algos ppo,sac --action-types continuous,discrete: skip sac discrete
                    check_algo_action_type(algo, t)
                    pairs.append((algo, t))
            for algo, t in pairs:
                for seed in seeds:
                    if (runs_dir / f"{algo}-{t}" / f"s{seed}" / "curve.json").is_file():
                        print(f"skip {algo} {t} seed {seed} (done)", flush=True)
                        continue
                    t0 = time.time()
                    budget = (args.timesteps, args.eval_freq, args.curve_episodes)
                    r = run_one(algo, t, seed, runs_dir, *budget, args.hp, env_kwargs, threads)
                    print(
                        f"{algo} {t} seed {seed}: selected {100 * r['selected']['success_rate']:.0f}%, "
                        f"final {100 * r['final']['success_rate']:.0f}% ({time.time() - t0:.0f}s)",
                        flush=True,
                    )
        report(runs_dir, Path(args.out))
    except ValueError as exc:
        print(f"benchmarks/learning.py: error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {Path(args.out) / 'learning.md'}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
