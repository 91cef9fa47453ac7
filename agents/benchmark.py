"""The control benchmark: learned (SB3 agents) vs analytic (paper's switching, energy switching) vs optimal (DP).

Every policy x both action types on one scenario suite, scored by :mod:`agents.evaluate` (the
success metric: captured and held to the episode's end), plus robustness columns on the same
suite, produced by env kwargs that the policies do not know about: observation noise, a +-10 %
error in R (the plant's gravity-gradient coefficient) and in the alpha actuator gain, and a coarser
control period (dt = 60 s, which the policies do know; same 12 000 s horizon).

Writes, into ``--out-dir`` (default ``benchmarks/results``; ``--quick``: ``out/benchmark-quick``; both
relative to the working directory; checked to be writable before anything runs):

* ``control.md``: the headline table (policy x metric), the robustness table, a per-group table,
  timings, the command and the versions;
* ``control.json``: all summaries and timings; ``control-<policy>-<action_type>.json``: the full
  ``lorentz-gym evaluate`` results of the nominal runs; ``control-robustness.json``: the
  per-episode outcome of every robustness run;
* ``control-paths.png`` (each policy's path on the paper's scenario over the J* contours),
  ``control-alpha.png`` (alpha(t) on the paper's scenario), ``control-ratios.png`` (capture time /
  optimal time), ``control-policy-maps.png`` (alpha chosen over the phase plane for the target
  5 pi / 3, with the target's separatrix).

Run ``python benchmarks/control.py`` (the full benchmark) or ``python benchmarks/control.py --quick``
(a subset; prints the table), or the same through ``lorentz-gym benchmark``. The suites are package
data (``agents/scenarios_data/``, :mod:`agents.scenarios`): ``--scenarios standard`` / ``quick`` by
name, or any scenario file by path; nothing is read from a source checkout.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import shlex
import shutil
import subprocess
import sys
import time
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.evaluate import (
    EpisodeResult,
    compute_optimal_times,
    evaluate,
    observed_target,
    resolve_rollout,
)
from agents.learned import ALGOS as LEARNED_ACTION_TYPES
from agents.outputs import check_output_dir, write_json
from agents.policies import make_policy
from agents.scenarios import PAPER_SCENARIO, Scenario, load_scenarios, scenario_source

POLICIES = ("paper-switching", "energy-switching", "optimal", *LEARNED_ACTION_TYPES)
ACTION_TYPES = ("continuous", "discrete")
HORIZON_S = 12_000.0  # the registered 400 steps x 30 s

#: (key, column label, env kwargs added to the action type, dt in s)
VARIANTS: tuple[tuple[str, str, dict[str, Any], float], ...] = (
    ("nominal", "nominal", {}, 30.0),
    ("obs_noise", "obs noise 0.01", {"obs_noise": 0.01}, 30.0),
    ("R_0.9", "R x0.9", {"R_scale": 0.9}, 30.0),
    ("R_1.1", "R x1.1", {"R_scale": 1.1}, 30.0),
    ("gain_0.9", "gain x0.9", {"alpha_gain": 0.9}, 30.0),
    ("gain_1.1", "gain x1.1", {"alpha_gain": 1.1}, 30.0),
    ("dt_60", "dt 60 s", {"dt": 60.0}, 60.0),
)
#: env kwargs that the policies do not know about (model error, actuator error, sensor noise)
HIDDEN = ("obs_noise", "R_scale", "alpha_gain")
QUICK_POLICIES = POLICIES
QUICK_VARIANTS = ("nominal", "R_1.1")
#: the shipped suites, by name (package data, see :mod:`agents.scenarios`)
DEFAULT_SCENARIOS = "standard"
QUICK_SCENARIOS = "quick"
#: the most processes ``--jobs`` may start for the DP solves (here and in benchmarks/robustness.py)
MAX_JOBS = 16


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _env_kwargs(action_type: str, extra: Mapping[str, Any], dt: float) -> dict[str, Any]:
    kw: dict[str, Any] = {"action_type": action_type, **extra}
    if dt != 30.0:
        kw["dt"] = dt
    return kw


def _steps(dt: float) -> int:
    return int(round(HORIZON_S / dt))


def _make_env(kwargs: Mapping[str, Any], steps: int) -> Any:
    import gymnasium as gym

    import lorentz_gym  # noqa: F401

    return gym.make("LorentzPendulum-v0", max_episode_steps=steps, **kwargs)


def versions() -> dict[str, str]:
    """Versions of the software that produced the results (and the git commit, when available)."""
    import gymnasium

    import lorentz_gym

    out = {"python": platform.python_version(), "numpy": np.__version__, "gymnasium": gymnasium.__version__}
    out["lorentz_gym"] = lorentz_gym.__version__
    for mod in ("stable_baselines3", "torch", "scipy", "numba"):
        try:
            out[mod] = __import__(mod).__version__
        except ImportError:
            pass
    try:
        out["git_commit"] = subprocess.run(
            # the commit of the checkout this package runs from (none for an installed wheel)
            ["git", "rev-parse", "--short", "HEAD"],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        pass
    out["machine"] = f"{platform.machine()}, {platform.system()}"
    return out


# -- the optimal policy's DP solutions (the expensive part) ---------------------------------------------
def _solve_target(job: tuple[dict[str, Any], float]) -> tuple[float, float, int]:
    """Worker: solve (or load) the DP for one (env kwargs, target); returns (target, solve seconds, iterations)."""
    from lorentz_gym.config import EnvConfig

    kwargs, target = job
    sol = make_policy("optimal", EnvConfig.from_kwargs(**kwargs)).solution(target)
    return target, float(sol.solve_seconds), int(sol.iterations)


def precompute_solutions(
    scenarios: Sequence[Scenario],
    action_types: Sequence[str],
    dts: Sequence[float],
    jobs: int = 1,
    progress: bool = True,
) -> dict[str, Any]:
    """Solve the optimal policy's DP for every distinct target x action type x dt, ``jobs`` processes at once.

    The solutions land in the optimal policy's on-disk cache, from which the benchmark's optimal runs and
    optimal times then load them. Returns the number of solves and the sum of their recorded solve times
    (s; for solutions already cached, the time recorded when they were solved) and the wall time.
    """
    # the targets as the policy decodes them from the float32 observation (what the optimal policy solves for)
    targets = sorted({observed_target(s.target) for s in scenarios})
    # nominal control period first (the headline needs it), then the coarser ones
    work = [
        (_env_kwargs(at, {}, dt), t)
        for dt in sorted(dts, key=lambda d: d != 30.0)
        for at in action_types
        for t in targets
    ]
    t0 = time.perf_counter()
    results: list[tuple[float, float, int]] = []
    it: Any
    if jobs > 1 and len(work) > 1:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("fork")) as pool:
            it = pool.map(_solve_target, work, chunksize=1)
            if progress:
                from tqdm.auto import tqdm

                it = tqdm(it, total=len(work), desc=f"DP solves ({jobs} jobs)", unit="solve", file=sys.stderr)
            results = list(it)
    else:
        it = work
        if progress:
            from tqdm.auto import tqdm

            it = tqdm(work, desc="DP solves", unit="solve", file=sys.stderr)
        results = [_solve_target(job) for job in it]
    return {
        "solves": len(work),
        "distinct_targets": len(targets),
        "solve_seconds_sum": float(sum(r[1] for r in results)),
        "wall_s": time.perf_counter() - t0,
        "jobs": jobs,
    }


# -- running ---------------------------------------------------------------------------------------
def run_benchmark(
    scenarios: Sequence[Scenario],
    policies: Sequence[str] = POLICIES,
    action_types: Sequence[str] = ACTION_TYPES,
    variants: Sequence[str] = tuple(v[0] for v in VARIANTS),
    rollout: str | None = None,
    progress: bool = True,
    optimal: bool = True,
    backend: str | None = None,
    partial_dir: str | Path | None = None,
) -> dict[str, Any]:
    """Evaluate every (policy, action type, variant); returns summaries, episodes and timings.

    Optimal times (the yardstick) are computed once per (action type, dt) with the optimal policy
    of the nominal env and shared by all policies and all variants with that dt (the perturbations
    obs_noise / R_scale / alpha_gain are unknown to the policies, so the nominal yardstick applies).
    ``optimal=False`` skips them (no DP solved; the "optimal" policy must not be among ``policies``).
    ``rollout``: see :func:`agents.evaluate.run_episodes` (``backend`` is its deprecated spelling).
    ``partial_dir``: each run streams its episodes to ``<partial_dir>/<policy>-<action>-<variant>.jsonl``
    as they end, and a rerun resumes from there (:func:`agents.evaluate.evaluate`'s ``partial``).
    """
    rollout = resolve_rollout(rollout, backend)
    if not optimal and "optimal" in policies:
        raise ValueError("optimal=False (--no-optimal) skips the dynamic programs; remove 'optimal' from policies")
    var = {v[0]: v for v in VARIANTS}
    unknown = [v for v in variants if v not in var]
    if unknown:
        raise ValueError(f"unknown variants {unknown}; allowed: {list(var)}")
    if "nominal" not in variants:
        raise ValueError("variants must include 'nominal'")
    for key in variants:  # one policy object per dt is valid only for kwargs the policies do not see
        assert set(var[key][2]) <= {"dt", *HIDDEN}, key
    runs: dict[str, dict[str, dict[str, Any]]] = {}
    episodes: dict[tuple[str, str, str], list[EpisodeResult]] = {}
    docs: dict[tuple[str, str], dict[str, Any]] = {}
    unavailable: dict[str, str] = {}
    timings: dict[str, float] = {}
    built: dict[tuple[str, str], Any] = {}
    for at in action_types:
        for dt in sorted({var[v][3] for v in variants}):
            kw = _env_kwargs(at, {}, dt)
            t0 = time.perf_counter()
            try:
                if not optimal:
                    raise RuntimeError("skipped (--no-optimal)")
                opt = make_policy("optimal", _make_env(kw, _steps(dt)))
                times = compute_optimal_times(scenarios, kw, opt, progress=progress)
            except Exception as exc:  # noqa: BLE001 - report and carry on without the yardstick
                _log(f"optimal times unavailable for {at}, dt={dt:g}: {exc!r}")
                opt, times = None, [None] * len(scenarios)
            timings[f"optimal_times/{at}/dt{dt:g}"] = time.perf_counter() - t0
            _log(f"optimal times {at} dt={dt:g} s: {timings[f'optimal_times/{at}/dt{dt:g}']:.1f} s")
            for name in policies:
                if at not in LEARNED_ACTION_TYPES.get(name, ACTION_TYPES):
                    continue  # e.g. SAC/TD3 take continuous actions only, DQN discrete only
                # a policy knows the nominal configuration only (action type, dt, parameters), so one
                # object, built from the nominal env, serves every variant with this dt; the variants'
                # hidden kwargs (obs_noise, R_scale, alpha_gain) act on the plant alone
                t1 = time.perf_counter()
                try:
                    policy: Any = (
                        opt if name == "optimal" and opt is not None else make_policy(name, _make_env(kw, _steps(dt)))
                    )
                except Exception as exc:  # noqa: BLE001 - e.g. PPO agents not shipped yet
                    unavailable[f"{name}/{at}"] = f"{type(exc).__name__}: {exc}"
                    _log(f"skipping {name} ({at}, dt={dt:g}): {exc!r}")
                    continue
                if dt == 30.0:
                    built[(name, at)] = policy
                build_s = time.perf_counter() - t1
                for key in variants:
                    _, label, extra, vdt = var[key]
                    if vdt != dt:
                        continue
                    kwargs = _env_kwargs(at, extra, dt)
                    t1 = time.perf_counter() - build_s
                    build_s = 0.0
                    doc, eps = evaluate(
                        policy,
                        scenarios,
                        kwargs,
                        policy_name=name,
                        optimal=times,
                        rollout=rollout,
                        max_episode_steps=_steps(dt),
                        progress=progress,
                        keep_trajectories=(lambda s: s.name == PAPER_SCENARIO.name) if key == "nominal" else False,
                        partial=None if partial_dir is None else Path(partial_dir) / f"{name}-{at}-{key}.jsonl",
                    )
                    wall = time.perf_counter() - t1
                    doc["summary"]["wall_time_s"] = wall
                    timings[f"{name}/{at}/{key}"] = wall
                    runs.setdefault(f"{name}/{at}", {})[key] = doc["summary"]
                    episodes[(name, at, key)] = eps
                    if key == "nominal":
                        docs[(name, at)] = doc
                    s = doc["summary"]
                    _log(f"{name:16s} {at:10s} {label:14s} success {s['successes']:3d}/{s['episodes']} ({wall:.1f} s)")
    return {
        "runs": runs,
        "episodes": episodes,
        "docs": docs,
        "unavailable": unavailable,
        "timings": timings,
        "policies": built,
        "variants": list(variants),
    }


# -- tables ------------------------------------------------------------------------------------------
def _f(x: Any, spec: str, none: str = "-") -> str:
    return none if x is None else format(x, spec)


def headline_table(result: Mapping[str, Any], q_unit: float = 1e-5) -> str:
    """Markdown table: one row per (policy, action type), the nominal metrics."""
    rows = [
        "| policy | action | success | success (feasible) | median capture [orbits] | p90 capture [orbits] "
        "| capture / optimal (median) | mean abs alpha | mean abs q/m [1e-5 C/kg] | switches (median) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for key, by_var in result["runs"].items():
        name, at = key.split("/")
        s = by_var["nominal"]
        rows.append(
            f"| {name} | {at} | {s['successes']}/{s['episodes']} ({_f(s['success_rate'], '.0%')}) "
            f"| {_f(s['success_rate_feasible'], '.1%')} "
            f"| {_f(s['median_capture_time_orbits'], '.3f')} | {_f(s['p90_capture_time_orbits'], '.3f')} "
            f"| {_f(s['median_capture_over_optimal'], '.2f')} | {_f(s['mean_abs_alpha'], '.2f')} "
            f"| {_f(None if s['mean_abs_q_over_m'] is None else s['mean_abs_q_over_m'] / q_unit, '.2f')} "
            f"| {_f(s['median_switches'], '.0f')} |"
        )
    for key, why in result["unavailable"].items():
        if key not in result["runs"]:
            name, at = key.split("/")
            short = why if len(why) <= 90 else why[:87] + "..."
            rows.append(f"| {name} | {at} | not available ({short}) |" + " |" * 7)
    return "\n".join(rows)


def robustness_table(result: Mapping[str, Any]) -> str:
    """Markdown table: success rate per (policy, action type) under each variant."""
    labels = {v[0]: v[1] for v in VARIANTS}
    keys = result["variants"]
    rows = [
        "| policy | action | " + " | ".join(labels[k] for k in keys) + " |",
        "|---|---|" + "---|" * len(keys),
    ]
    for key, by_var in result["runs"].items():
        name, at = key.split("/")
        cells = [_f(by_var[k]["success_rate"], ".0%") if k in by_var else "-" for k in keys]
        rows.append(f"| {name} | {at} | " + " | ".join(cells) + " |")
    return "\n".join(rows)


#: Where the learning-curve report keeps its seed statistics (benchmarks/learning.py).
LEARNING_RESULTS = Path("benchmarks/results/learning.json")
#: Where the sim-to-real run on the standard suite keeps its results (benchmarks/sim_to_real.py).
SIM_TO_REAL_RESULTS = Path("benchmarks/results/sim-to-real-standard/sim-to-real.json")


def load_learning_results(path: str | Path) -> dict[tuple[str, str], Mapping[str, Any]]:
    """The per-(algo, action type) rows of a learning-curve report JSON, checked; ``ValueError`` if malformed."""
    p = Path(path)
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ValueError(f"--learning-results {str(p)!r}: cannot read a JSON document ({exc})") from None
    rows = doc.get("rows") if isinstance(doc, dict) else None
    if not isinstance(rows, list):
        raise ValueError(f"--learning-results {str(p)!r}: expected a learning-curve report with a 'rows' list")
    out: dict[tuple[str, str], Mapping[str, Any]] = {}
    for k, row in enumerate(rows):
        sel = row.get("selected_success") if isinstance(row, dict) else None
        ok = (
            isinstance(sel, dict)
            and isinstance(row.get("algo"), str)
            and isinstance(row.get("action_type"), str)
            and isinstance(row.get("seeds"), list)
            and all(isinstance(sel.get(f), (int, float)) for f in ("mean", "iqm"))
            and len(sel.get("mean_ci", ())) == 2
            and isinstance(sel.get("scores"), list)
            and len(sel["scores"]) == len(row["seeds"])
        )
        if not ok:
            raise ValueError(f"--learning-results {str(p)!r}: row {k} lacks algo/action_type/seeds/selected_success")
        out[(row["algo"], row["action_type"])] = row
    return out


def seed_spread_table(result: Mapping[str, Any], learning: Mapping[tuple[str, str], Mapping[str, Any]]) -> str:
    """The learned rows: this run's shipped seed next to the seed statistics of the learning-curve report."""
    lines = [
        "| policy | action | shipped seed here (nominal) | seeds | mean success over seeds [95% CI] "
        "| IQM [95% CI] | per-seed success |",
        "|---|---|---|---|---|---|---|",
    ]
    for key, by_var in result["runs"].items():
        name, at = key.split("/")
        if name not in LEARNED_ACTION_TYPES:
            continue
        here = _f(100 * by_var["nominal"]["success_rate"], ".0f") + "%"
        row = learning.get((name, at))
        if row is None:
            lines.append(f"| {name} | {at} | {here} | - | not in the learning-curve report | - | - |")
            continue
        sel = row["selected_success"]
        lo, hi = sel["mean_ci"]
        ilo, ihi = sel.get("iqm_ci", (float("nan"), float("nan")))
        lines.append(
            f"| {name} | {at} | {here} | {len(row['seeds'])} "
            f"| {100 * sel['mean']:.1f}% [{100 * lo:.1f}, {100 * hi:.1f}] "
            f"| {100 * sel['iqm']:.1f}% [{100 * ilo:.1f}, {100 * ihi:.1f}] "
            f"| {', '.join(f'{100 * s:.0f}' for s in sel['scores'])} |"
        )
    return "\n".join(lines)


def group_table(result: Mapping[str, Any], scenarios: Sequence[Scenario]) -> str:
    """Markdown table: nominal successes by scenario group (paper's case, hard cases, draws)."""
    kinds = [k for k in ("paper", "hard", "draw") if any(s.kind == k for s in scenarios)]
    rows = [
        "| policy | action | paper's case: capture [s] | "
        + " | ".join(f"{k} ({sum(s.kind == k for s in scenarios)})" for k in kinds if k != "paper")
        + " | infeasible starts (optimal: none) |",
        "|---|---|---|" + "---|" * (len([k for k in kinds if k != "paper"]) + 1),
    ]
    for (name, at, var), eps in result["episodes"].items():
        if var != "nominal":
            continue
        by = {e.name: e for e in eps}
        paper = by.get(PAPER_SCENARIO.name)
        pcell = "-" if paper is None else (f"{paper.capture_time_s:.0f}" if paper.success else "not captured")
        cells = []
        for k in kinds:
            if k == "paper":
                continue
            members = [by[s.name] for s in scenarios if s.kind == k]
            cells.append(f"{sum(e.success for e in members)}/{len(members)}")
        infeasible = [e for e in eps if e.optimal_time_s is None]
        cells.append(f"{len(infeasible)} ({sum(e.success for e in infeasible)} captured)")
        rows.append(f"| {name} | {at} | {pcell} | " + " | ".join(cells) + " |")
    return "\n".join(rows)


def findings(result: Mapping[str, Any]) -> list[str]:
    """Plain-language statements computed from the results (no hand-written numbers)."""
    labels = {v[0]: v[1] for v in VARIANTS}
    out = []
    by_at: dict[str, list[tuple[str, dict[str, Any]]]] = {}
    for key, by_var in result["runs"].items():
        name, at = key.split("/")
        by_at.setdefault(at, []).append((name, by_var))
    for at, rows in by_at.items():
        nom = [(n, v["nominal"]) for n, v in rows]
        best = max(nom, key=lambda r: r[1]["success_rate"])
        out.append(
            f"{at}: highest success rate {best[1]['success_rate']:.0%} ({best[0]}); "
            + ", ".join(f"{n} {s['success_rate']:.0%}" for n, s in nom if n != best[0])
            + "."
        )
        timed = [(n, s) for n, s in nom if s["median_capture_over_optimal"] is not None]
        if timed:
            parts = [
                f"{n} {s['median_capture_over_optimal']:.2f}x (p90 {s['p90_capture_over_optimal']:.2f}x)"
                for n, s in sorted(timed, key=lambda r: r[1]["median_capture_over_optimal"])
            ]
            out.append(f"{at}: median capture time relative to the DP optimum: " + ", ".join(parts) + ".")
        charge = sorted(nom, key=lambda r: r[1]["mean_abs_q_over_m"])
        out.append(
            f"{at}: mean charge |q/m| (C/kg): "
            + ", ".join(f"{n} {s['mean_abs_q_over_m']:.2e} (|alpha| {s['mean_abs_alpha']:.2f})" for n, s in charge)
            + "."
        )
        for n, v in rows:
            worst = [(k, v[k]["success_rate"]) for k in v if k != "nominal"]
            if worst:
                k, rate = min(worst, key=lambda r: r[1])
                out.append(
                    f"{at}: {n}: worst robustness column {labels[k]} at {rate:.0%} "
                    f"(nominal {v['nominal']['success_rate']:.0%})."
                )
    return out


# -- figures -------------------------------------------------------------------------------------------
def _phase_grid(target: float, R: float, omega0: float, n_theta: int = 361, n_rate: int = 241, rate_max: float = 3.0):
    from lorentz_gym.physics import energy
    from lorentz_gym.task import equilibrium_alpha

    th = np.linspace(0.0, 2 * math.pi, n_theta)
    rate = np.linspace(-rate_max, rate_max, n_rate)
    T, W = np.meshgrid(th, rate)
    a_star = float(equilibrium_alpha(target))
    J = energy(T, W * omega0, a_star, R) / R
    J_target = float(energy(target, 0.0, a_star, R)) / R
    return th, rate, T, W, J, J_target, a_star


def _wrapped_path(theta: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Break a path where theta wraps around 2 pi (NaN between), for line plots."""
    th = np.mod(theta, 2 * math.pi)
    jumps = np.flatnonzero(np.abs(np.diff(th)) > math.pi) + 1
    return np.insert(th, jumps, np.nan), np.insert(np.asarray(y, dtype=float), jumps, np.nan)


def _policy_rows(result: Mapping[str, Any]) -> list[tuple[str, str]]:
    return [tuple(k.split("/")) for k in result["runs"]]  # type: ignore[misc]


def plot_paths(result: Mapping[str, Any], path: Path) -> Path:
    """Each policy's path on the paper's scenario over the J* contours (alpha* of the target)."""
    from lorentz_gym.config import EnvConfig
    from lorentz_gym.render import import_pyplot

    plt = import_pyplot()
    cfg = EnvConfig.from_kwargs()
    target = PAPER_SCENARIO.target
    th, rate, T, W, J, Jt, a_star = _phase_grid(target, cfg.R, cfg.omega0)
    pairs = _policy_rows(result)
    names = list(dict.fromkeys(p[0] for p in pairs))
    ats = list(dict.fromkeys(p[1] for p in pairs))
    fig, axes = plt.subplots(len(ats), len(names), figsize=(3.6 * len(names), 3.0 * len(ats)), squeeze=False)
    levels = np.linspace(np.nanmin(J), min(np.nanmax(J), Jt + 6), 25)
    for i, at in enumerate(ats):
        for j, name in enumerate(names):
            ax = axes[i][j]
            ax.contour(T / math.pi, W, J, levels=levels, colors="0.8", linewidths=0.5)
            ax.contour(T / math.pi, W, J, levels=[Jt], colors="k", linewidths=1.2)
            eps = result["episodes"].get((name, at, "nominal"))
            ep = None if eps is None else next(e for e in eps if e.name == PAPER_SCENARIO.name)
            if ep is not None and ep.trajectory is not None:
                tr = ep.trajectory
                x, y = _wrapped_path(tr["theta"], tr["theta_dot"] / cfg.omega0)
                ax.plot(x / math.pi, y, color="C3", lw=1.2)
                ax.plot(tr["theta"][0] / math.pi, tr["theta_dot"][0] / cfg.omega0, "o", color="C0", ms=5)
                verdict = f"captured at {ep.capture_time_s:.0f} s" if ep.success else "not captured"
            else:
                verdict = "not run"
            ax.plot(target / math.pi, 0.0, "*", color="gold", mec="k", ms=12, zorder=5)
            ax.set_title(f"{name} ({at})\n{verdict}", fontsize=9)
            ax.set_xlim(0, 2)
            ax.set_ylim(rate[0], rate[-1])
            if i == len(ats) - 1:
                ax.set_xlabel(r"$\theta/\pi$")
            if j == 0:
                ax.set_ylabel(r"$\dot\theta/\omega_0$")
    fig.suptitle(
        rf"Paper's scenario ($\pi$, 0.0015 rad/s) $\to$ 5$\pi$/3: paths over $J^*$ contours "
        rf"($\alpha^*={a_star:.0f}$; black: the target's separatrix)",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_alpha(result: Mapping[str, Any], path: Path) -> Path:
    """alpha(t) of each policy on the paper's scenario (and the distance to the target)."""
    from lorentz_gym.config import EnvConfig
    from lorentz_gym.render import import_pyplot

    plt = import_pyplot()
    period = EnvConfig.from_kwargs().params.orbital_period
    pairs = _policy_rows(result)
    names = list(dict.fromkeys(p[0] for p in pairs))
    ats = list(dict.fromkeys(p[1] for p in pairs))
    fig, axes = plt.subplots(
        len(names), len(ats), figsize=(5.5 * len(ats), 1.7 * len(names) + 0.6), squeeze=False, sharex=True
    )
    for j, at in enumerate(ats):
        for i, name in enumerate(names):
            ax = axes[i][j]
            eps = result["episodes"].get((name, at, "nominal"))
            ep = None if eps is None else next(e for e in eps if e.name == PAPER_SCENARIO.name)
            if ep is not None and ep.trajectory is not None:
                tr = ep.trajectory
                t = tr["time"][:-1] / period  # alpha[k] acts over step k: from time[k-1] to time[k]
                ax.step(t, tr["alpha"][1:], where="post", color="C0", lw=1)
                ax2 = ax.twinx()
                ax2.plot(tr["time"] / period, tr["distance"], color="C3", lw=0.8, alpha=0.7)
                ax2.set_yscale("log")
                ax2.axhline(0.05, color="C3", ls=":", lw=0.8)
                ax2.tick_params(labelsize=7, colors="C3")
                if ep.success:
                    ax.axvline(ep.capture_time_s / period, color="k", ls="--", lw=0.8)
            ax.set_ylim(-3.3, 3.3)
            ax.set_ylabel(r"$\alpha$", fontsize=8)
            ax.set_title(f"{name} ({at})", fontsize=9)
            ax.tick_params(labelsize=7)
        axes[-1][j].set_xlabel("time [orbits]")
    fig.suptitle(
        r"$\alpha(t)$ (blue) and distance to target (red, log; dotted: tolerance) on the paper's scenario", fontsize=10
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_ratios(result: Mapping[str, Any], path: Path) -> Path:
    """Distribution of capture time / optimal time over the successful episodes, per policy."""
    from lorentz_gym.render import import_pyplot

    plt = import_pyplot()
    labels, data, rates = [], [], []
    for (name, at, var), eps in result["episodes"].items():
        if var != "nominal":
            continue
        r = [
            e.capture_time_s / e.optimal_time_s
            for e in eps
            if e.success and e.optimal_time_s is not None and e.optimal_time_s > 0
        ]
        labels.append(f"{name}\n({at})")
        data.append(r if r else [np.nan])
        rates.append(sum(e.success for e in eps) / len(eps))
    fig, ax = plt.subplots(figsize=(1.3 * len(labels) + 2, 4.2))
    ax.boxplot([d for d in data], showfliers=False, whis=(5, 95))
    rng = np.random.default_rng(0)
    for i, d in enumerate(data):
        ax.scatter(i + 1 + rng.uniform(-0.18, 0.18, len(d)), d, s=6, alpha=0.5, color="C0")
        ax.text(
            i + 1,
            0.02,
            f"{rates[i]:.0%} succeed",
            ha="center",
            va="bottom",
            fontsize=8,
            transform=ax.get_xaxis_transform(),
        )
    ax.axhline(1.0, color="k", lw=0.8, ls="--")
    ax.set_yscale("log")
    ax.set_xticks(range(1, len(labels) + 1), labels, fontsize=7)
    ax.set_ylabel("capture time / optimal time")
    ax.set_title("Capture time relative to the DP optimum (successful episodes; whiskers 5-95 %)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def policy_map(policy: Any, config: Any, target: float, theta: np.ndarray, rate: np.ndarray) -> np.ndarray:
    """alpha chosen by ``policy`` on the grid (theta [rad], rate = theta_dot/omega0), at an episode's first step."""
    from lorentz_gym.task import observation_components

    T, W = np.meshgrid(theta, rate)
    comps = observation_components(
        T.ravel(), W.ravel() * config.omega0, np.full(T.size, target), config.R, config.omega0, config.max_rate
    )
    obs = np.stack(comps, axis=1).astype(np.float32)
    actions, _ = policy.predict(obs, state=None, episode_start=np.ones(T.size, dtype=bool), deterministic=True)
    return config.commanded_alpha_batch(np.asarray(actions), T.size).reshape(T.shape)


def plot_policy_maps(
    result: Mapping[str, Any], path: Path, target: float = 5 * math.pi / 3, n_theta: int = 241, n_rate: int = 121
) -> Path:
    """alpha chosen by each policy over the phase plane for one target, side by side, with the target's separatrix."""
    from lorentz_gym.config import EnvConfig
    from lorentz_gym.render import import_pyplot

    plt = import_pyplot()
    pairs = _policy_rows(result)
    names = list(dict.fromkeys(p[0] for p in pairs))
    ats = list(dict.fromkeys(p[1] for p in pairs))
    cfg0 = EnvConfig.from_kwargs()
    th, rate, T, W, J, Jt, a_star = _phase_grid(target, cfg0.R, cfg0.omega0, n_theta, n_rate)
    fig, axes = plt.subplots(len(ats), len(names), figsize=(3.6 * len(names), 3.0 * len(ats) + 0.6), squeeze=False)
    im = None
    for i, at in enumerate(ats):
        for j, name in enumerate(names):
            ax = axes[i][j]
            env = _make_env({"action_type": at}, 400)
            try:
                pol = result.get("policies", {}).get((name, at)) or make_policy(name, env)
                A = policy_map(pol, env.unwrapped.config, target, th, rate)
                im = ax.pcolormesh(th / math.pi, rate, A, cmap="coolwarm", vmin=-3, vmax=3, shading="auto")
            except Exception as exc:  # noqa: BLE001
                ax.text(0.5, 0.5, f"unavailable:\n{type(exc).__name__}", ha="center", transform=ax.transAxes)
            ax.contour(T / math.pi, W, J, levels=[Jt], colors="k", linewidths=1.0)
            ax.plot(target / math.pi, 0, "*", color="gold", mec="k", ms=11)
            ax.set_title(f"{name} ({at})", fontsize=9)
            if i == len(ats) - 1:
                ax.set_xlabel(r"$\theta/\pi$")
            if j == 0:
                ax.set_ylabel(r"$\dot\theta/\omega_0$")
    if im is not None:
        fig.colorbar(im, ax=axes, shrink=0.8, label=r"$\alpha$")
    fig.suptitle(
        rf"Policy maps: $\alpha$ chosen over the phase plane for the target 5$\pi$/3 "
        rf"(black: its separatrix at $\alpha^*={a_star:.0f}$; first step of an episode)",
        fontsize=10,
    )
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# -- writing -----------------------------------------------------------------------------------------
def _command(argv: Sequence[str]) -> str:
    return "python benchmarks/control.py " + " ".join(shlex.quote(a) for a in argv)


def write_outputs(
    result: Mapping[str, Any],
    scenarios: Sequence[Scenario],
    scenario_file: str | Path,
    out_dir: Path,
    argv: Sequence[str],
    total_wall: float,
    figures: Mapping[str, Path],
) -> Path:
    """Write control.md, control.json, the nominal results JSONs and the robustness episodes."""
    out_dir.mkdir(parents=True, exist_ok=True)
    ver = versions()
    for (name, at), doc in result["docs"].items():
        doc = dict(doc, scenarios={"file": _rel(scenario_file)})
        write_json(out_dir / f"control-{name}-{at}.json", doc)
    rob = {
        f"{name}/{at}/{var}": [[e.name, e.success, e.capture_time_s] for e in eps]
        for (name, at, var), eps in result["episodes"].items()
    }
    write_json(
        out_dir / "control-robustness.json", {"columns": ["name", "success", "capture_time_s"], "runs": rob}, None
    )
    summary = {
        "command": _command(argv),
        "scenarios": _rel(scenario_file),
        "episodes_per_run": len(scenarios),
        "versions": ver,
        "variants": {v[0]: {"label": v[1], "env_kwargs": v[2], "dt": v[3]} for v in VARIANTS},
        "runs": result["runs"],
        "unavailable": result["unavailable"],
        "dp": result.get("dp"),
        "timings_s": result["timings"],
        "total_wall_time_s": total_wall,
    }
    write_json(out_dir / "control.json", summary)
    md = render_markdown(result, scenarios, scenario_file, argv, ver, total_wall, figures, out_dir)
    path = out_dir / "control.md"
    path.write_text(md)
    return path


def _rel(p: str | Path) -> str:
    """A scenario source as results name it: a shipped suite's package path, else the path relative to the cwd."""
    label = scenario_source(p)
    if label != str(p):
        return label
    try:
        return str(Path(p).resolve().relative_to(Path.cwd()))
    except ValueError:
        return str(p)


def render_markdown(
    result: Mapping[str, Any],
    scenarios: Sequence[Scenario],
    scenario_file: str | Path,
    argv: Sequence[str],
    ver: Mapping[str, str],
    total_wall: float,
    figures: Mapping[str, Path],
    out_dir: Path,
) -> str:
    """The text of control.md (every number in it comes from ``result``)."""
    n = len(scenarios)
    lines = [
        "# Control benchmark: learned vs analytic vs optimal",
        "",
        f"Generated by `{_command(argv)}` in {total_wall / 60:.1f} min "
        f"on {n} scenarios from `{_rel(scenario_file)}` "
        f"({sum(s.kind == 'draw' for s in scenarios)} draws from the env's default distribution, "
        f"{sum(s.kind == 'hard' for s in scenarios)} hand-picked hard cases, the paper's case). "
        "Each episode: `LorentzPendulum-v0`, 400 steps of 30 s (2.1 orbits), success = captured and held "
        "(d <= 0.05 from the capture step to the episode's end, no tumbling). Capture times are over the "
        "successful episodes; *capture / optimal* divides by the optimal policy's minimum time to target "
        "from the same start (its DP value function); *feasible* excludes the starts the optimal policy reports "
        "as infeasible (e.g. theta_dot = 0 at theta = 0 or pi, equilibria for every alpha).",
        "",
        "## Headline (nominal plant)",
        "",
        headline_table(result),
        "",
        "## Findings (computed from the tables)",
        "",
        *[f"- {line}" for line in findings(result)],
        "",
        "## Robustness: success rate on the same scenarios",
        "",
        "Perturbations the policies do not know about (env kwargs): `obs_noise=0.01` (Gaussian noise on theta [rad] "
        "and theta_dot/omega0), `R_scale` (plant R = 0.9 / 1.1 x nominal), `alpha_gain` (applied alpha = 0.9 / 1.1 x "
        "commanded); and a coarser control period `dt=60` (known to the policies; 200 steps, the same 12 000 s).",
        "",
        robustness_table(result),
        "",
        "## By scenario group (nominal)",
        "",
        group_table(result, scenarios),
        "",
    ]
    learning = result.get("learning")
    if learning:
        lines += [
            "## Learned rows: the shipped seed and the spread over seeds",
            "",
            f"The learned rows above are one seed each (the shipped agent). The seed statistics come from "
            f"`{learning['path']}` (`benchmarks/learning.py`: every seed of the same recipe scored on that "
            "report's own fixed held-out draw of 100 episodes, selected checkpoints, rliable mean and IQM with "
            "95% stratified-bootstrap intervals), so the two columns are on different episode sets.",
            "",
            seed_spread_table(result, learning["rows"]),
            "",
        ]
    sim = result.get("sim_to_real")
    if sim:
        from agents.sim_to_real_report import pairs, success_table

        doc = sim["doc"]
        lines += [
            "## Sim-to-real: the same policies on the 3-D plant",
            "",
            f"From `{sim['path']}` (`{doc.get('command', 'benchmarks/sim_to_real.py')}`): each policy on the planar "
            "env and on `LorentzDumbbell3D-v0` (the rigid dumbbell in the Earth's tilted dipole, physical relative "
            "speed) at the tilts of the columns, successes / episodes with the out-of-plane bound (10°), the in-plane "
            "rule alone in brackets. Capture times and out-of-plane angles are in that run's report.",
            "",
            *success_table(doc["runs"], doc["plants"], pairs(doc["runs"])),
            "",
        ]
    if figures:
        lines += ["## Figures", ""]
        for title, p in figures.items():
            lines.append(f"![{title}]({p.name})")
            lines.append("")
    lines += ["## Timings", ""]
    dp = result.get("dp")
    if dp:
        lines += [
            f"The optimal policy's dynamic programming: {dp['solves']} solutions ({dp['distinct_targets']} distinct "
            f"targets x action types x control periods), {dp['solve_seconds_sum'] / 60:.1f} min of solving in total "
            "(the solve times recorded when each was solved; they are cached on disk afterwards, and this run's "
            f"precompute with {dp['jobs']} processes took {dp['wall_s']:.0f} s). This is the benchmark's bottleneck; "
            "`--jobs N` spreads it over N processes.",
            "",
        ]
    lines += ["| run | wall [s] |", "|---|---|"]
    lines += [f"| {k} | {v:.1f} |" for k, v in result["timings"].items()]
    lines += ["", "## Versions", ""]
    lines += [f"- {k}: {v}" for k, v in ver.items()]
    if result["unavailable"]:
        lines += ["", "## Not run", ""]
        lines += [f"- {k}: {v}" for k, v in result["unavailable"].items()]
    return "\n".join(lines) + "\n"


# -- entry point -----------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="benchmarks/control.py", description=__doc__.splitlines()[0])
    add_arguments(p)
    return p


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of the benchmark (shared with ``lorentz-gym benchmark``)."""
    p.add_argument(
        "--quick",
        action="store_true",
        help="quick subset: the 'quick' suite, variants nominal and R x1.1 (~minutes)",
    )
    p.add_argument(
        "--scenarios",
        default=None,
        help="a shipped suite by name ('standard', 'quick') or a scenario file (default: standard; --quick: quick)",
    )
    p.add_argument("--policies", nargs="+", default=None, choices=POLICIES, help="policies (default: all)")
    p.add_argument("--action-types", nargs="+", default=list(ACTION_TYPES), choices=ACTION_TYPES)
    p.add_argument(
        "--variants",
        nargs="+",
        default=None,
        choices=[v[0] for v in VARIANTS],
        help="robustness variants (default: all; --quick: nominal R_1.1)",
    )
    p.add_argument(
        "--out-dir", default=None, help="output folder (default benchmarks/results; --quick: out/benchmark-quick)"
    )
    p.add_argument("--no-figures", action="store_true", help="skip the PNGs")
    p.add_argument(
        "--rollout",
        default=None,
        choices=("single", "batch", "vector"),
        help="how episodes are rolled out (default batch)",
    )
    p.add_argument("--backend", default=None, choices=("single", "batch", "vector"), help="deprecated: --rollout")
    p.add_argument(
        "--no-optimal",
        action="store_true",
        help="skip the optimal policy's dynamic programs (no optimal times; 'optimal' left out of the policies)",
    )
    p.add_argument("--no-progress", action="store_true")
    p.add_argument(
        "--jobs",
        type=int,
        default=None,
        help=f"processes for the DP solves, 1..{MAX_JOBS} (default: the number of CPUs, at most {MAX_JOBS})",
    )
    p.add_argument(
        "--learning-results",
        default=None,
        help=f"learning-curve report JSON whose seed statistics go next to the learned rows "
        f"(default {LEARNING_RESULTS} when it exists; 'none' leaves them out)",
    )
    p.add_argument(
        "--sim-to-real-results",
        default=None,
        help=f"sim-to-real results JSON whose success table goes into control.md "
        f"(default {SIM_TO_REAL_RESULTS} when it exists; 'none' leaves it out)",
    )
    p.add_argument(
        "--precompute-only",
        action="store_true",
        help="only solve (and cache) the DP for every target of the suite, then exit",
    )


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    return run(args, argv)


def run(args: argparse.Namespace, argv: Sequence[str]) -> int:
    """Run the benchmark described by ``args`` and write its outputs; prints the tables."""
    t0 = time.perf_counter()
    if args.jobs is not None and not 1 <= args.jobs <= MAX_JOBS:
        raise ValueError(f"--jobs must be between 1 and {MAX_JOBS} (left out: the number of CPUs), got {args.jobs}")
    scenario_file = args.scenarios or (QUICK_SCENARIOS if args.quick else DEFAULT_SCENARIOS)
    if args.backend is not None:
        _log("lorentz-gym benchmark: warning: --backend is deprecated; use --rollout")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # said above, once
        rollout = resolve_rollout(args.rollout, args.backend)
    out_dir = check_output_dir(
        args.out_dir or ("out/benchmark-quick" if args.quick else "benchmarks/results"), "--out-dir"
    )
    scenarios = load_scenarios(scenario_file)
    learning_path = args.learning_results
    if learning_path is None and LEARNING_RESULTS.is_file():
        learning_path = str(LEARNING_RESULTS)
    learning = None
    if learning_path is not None and learning_path != "none":
        learning = {"path": learning_path, "rows": load_learning_results(learning_path)}  # checked before the work
    sim_path = args.sim_to_real_results
    if sim_path is None and SIM_TO_REAL_RESULTS.is_file():
        sim_path = str(SIM_TO_REAL_RESULTS)
    sim_to_real = None
    if sim_path is not None and sim_path != "none":
        from agents.sim_to_real_report import load_sim_to_real

        sim_to_real = {"path": sim_path, "doc": load_sim_to_real(sim_path)}
    policies = args.policies or list(QUICK_POLICIES if args.quick else POLICIES)
    if args.no_optimal:
        if args.policies and "optimal" in args.policies:
            raise ValueError("--no-optimal skips the dynamic programs; remove 'optimal' from --policies")
        policies = [p for p in policies if p != "optimal"]
        if args.precompute_only:
            raise ValueError("--precompute-only solves the dynamic programs; it contradicts --no-optimal")
    variants = args.variants or (list(QUICK_VARIANTS) if args.quick else [v[0] for v in VARIANTS])
    if "nominal" not in variants:
        variants = ["nominal", *variants]
    var = {v[0]: v for v in VARIANTS}
    dts = sorted({var[v][3] for v in variants})
    dp: dict[str, Any] | None = None
    if ("optimal" in policies or args.precompute_only) and not args.no_optimal:
        import os

        jobs = args.jobs or min(os.cpu_count() or 1, MAX_JOBS)
        dp = precompute_solutions(scenarios, args.action_types, dts, jobs, progress=not args.no_progress)
        _log(
            f"DP: {dp['solves']} solutions ({dp['distinct_targets']} targets x {len(args.action_types)} action types "
            f"x {len(dts)} dt), {dp['solve_seconds_sum']:.0f} s of solving (as recorded), {dp['wall_s']:.0f} s wall now"
        )
        if args.precompute_only:
            return 0
    partial_dir = out_dir / ".partial"  # finished episodes, kept until the outputs are written
    try:
        result = run_benchmark(
            scenarios,
            policies,
            args.action_types,
            variants,
            rollout=rollout,
            progress=not args.no_progress,
            optimal=not args.no_optimal,
            partial_dir=partial_dir,
        )
    except KeyboardInterrupt:
        _log(f"interrupted: finished episodes are kept in {partial_dir}/; rerun the same command to resume")
        raise
    if dp is not None:
        result["timings"]["dp_precompute_wall"] = dp["wall_s"]
        result["dp"] = dp
    if learning is not None:
        result["learning"] = learning
    if sim_to_real is not None:
        result["sim_to_real"] = sim_to_real
    figures: dict[str, Path] = {}
    if not args.no_figures and result["runs"]:
        out_dir.mkdir(parents=True, exist_ok=True)
        t1 = time.perf_counter()
        figures["paths on the paper's scenario"] = plot_paths(result, out_dir / "control-paths.png")
        figures["alpha(t) on the paper's scenario"] = plot_alpha(result, out_dir / "control-alpha.png")
        figures["capture time / optimal"] = plot_ratios(result, out_dir / "control-ratios.png")
        res = (121, 61) if args.quick else (241, 121)  # paper-switching plans per state: ~3 ms per grid point
        figures["policy maps for the target 5pi/3"] = plot_policy_maps(
            result, out_dir / "control-policy-maps.png", n_theta=res[0], n_rate=res[1]
        )
        result["timings"]["figures"] = time.perf_counter() - t1
    md = write_outputs(result, scenarios, scenario_file, out_dir, argv, time.perf_counter() - t0, figures)
    shutil.rmtree(partial_dir, ignore_errors=True)
    print(headline_table(result))
    print()
    print(robustness_table(result))
    print(f"\nwrote {md} ({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
