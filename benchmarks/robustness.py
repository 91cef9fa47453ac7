"""Robustness sweep: success of every policy and action type vs plant and actuator errors the policies don't know.

Usage::

    python benchmarks/robustness.py                          # quick suite (16 scenarios), every axis, a few minutes
    python benchmarks/robustness.py --scenarios standard     # the 119-scenario suite (longer: a DP per target and dt)
    python benchmarks/robustness.py --axes gain R --policies energy-switching optimal

Axes (one env kwarg varied at a time, the others nominal):

* ``gain``: ``alpha_gain`` 0.7 ... 1.3 (the applied alpha is ``alpha_gain`` x the command);
* ``R``: ``R_scale`` 0.8 ... 1.2 (the plant's gravity-gradient coefficient R against the nominal one);
* ``noise``: ``obs_noise`` 0 ... 0.03 (Gaussian noise on the observed angle and rate, see the env);
* ``dt``: the control period 15 ... 120 s (which the policies do know: each policy is built for it;
  the episode keeps the 12 000 s horizon, i.e. ``12000 / dt`` steps);
* ``lag``: ``charge_time_constant`` (s), the first-order lag of the applied alpha behind the command
  inside the control step; skipped (with a note) where the env does not have that option yet.

The policies are built by :func:`agents.policies.make_policy` from the nominal env of each action type
and dt (so the learned agents are whatever is shipped under ``agents/trained`` when this runs) and see
only what a policy sees there; the hidden kwargs (``alpha_gain``, ``R_scale``, ``obs_noise``,
``charge_time_constant``) act on the plant alone. Success is the benchmark's (:mod:`agents.scoring`:
captured and held ``d <= success_tolerance`` to the episode's end, no tumbling), over all scenarios
(the few infeasible starts fail for every policy). The nominal runs also get the optimal policy's
minimum time from each start (its DP value function), so the nominal table has each policy's median
capture / optimal time, and the DP accuracy table lists, per scenario, the DP value at the start
against the time the optimal policy achieved.

Writes ``robustness.md``, ``robustness.json`` and ``robustness.png`` (one panel per axis, success vs the
axis value, one line per policy and action type) into ``--out-dir`` (default ``benchmarks/results``).
"""

from __future__ import annotations

import argparse
import shlex
import statistics
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # `python benchmarks/robustness.py` from anywhere in a checkout
    sys.path.insert(0, str(ROOT))

from agents.benchmark import MAX_JOBS, POLICIES, precompute_solutions, versions  # noqa: E402
from agents.evaluate import compute_optimal_times, evaluate  # noqa: E402
from agents.learned import ALGOS as LEARNED_ACTION_TYPES  # noqa: E402
from agents.outputs import check_output_dir, write_json  # noqa: E402
from agents.policies import make_policy  # noqa: E402
from agents.scenarios import load_scenarios, scenario_source  # noqa: E402

ACTION_TYPES = ("continuous", "discrete")
HORIZON_S = 12_000.0
NOMINAL_DT = 30.0
#: (key, env kwarg, label, values, nominal value); ``dt`` is known to the policies, the rest are hidden
AXES: tuple[tuple[str, str, str, tuple[float, ...], float], ...] = (
    ("gain", "alpha_gain", "actuator gain", (0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3), 1.0),
    ("R", "R_scale", "R scale", (0.8, 0.9, 1.0, 1.1, 1.2), 1.0),
    ("noise", "obs_noise", "observation noise", (0.0, 0.01, 0.02, 0.03), 0.0),
    ("dt", "dt", "control period (s)", (15.0, 30.0, 60.0, 120.0), NOMINAL_DT),
    ("lag", "charge_time_constant", "charge time constant (s)", (0.0, 15.0, 30.0, 60.0, 120.0), 0.0),
)
AXIS_KEYS = tuple(a[0] for a in AXES)
#: the columns the issue's target names (success >= 90 % for the reference policies)
TARGET_COLUMNS = (("gain", 0.9), ("gain", 1.1), ("R", 0.9), ("R", 1.1), ("noise", 0.01))


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _make_env(kwargs: Mapping[str, Any]) -> Any:
    import gymnasium as gym

    import lorentz_gym  # noqa: F401

    dt = float(kwargs.get("dt", NOMINAL_DT))
    return gym.make("LorentzPendulum-v0", max_episode_steps=int(round(HORIZON_S / dt)), **kwargs)


def axis_available(kwarg: str, value: float) -> str | None:
    """None when the env takes ``kwarg=value``, else the reason (the env's own error message)."""
    from lorentz_gym.config import EnvConfig

    try:
        EnvConfig.from_kwargs(**{kwarg: value})
    except (TypeError, ValueError) as exc:
        return f"{type(exc).__name__}: {exc}"
    return None


def _points(axes: Sequence[str]) -> list[tuple[str, float, dict[str, Any]]]:
    """(axis, value, plant kwargs without the action type) for every point; the nominal point under each axis."""
    spec = {a[0]: a for a in AXES}
    out = []
    for key in axes:
        _, kwarg, _, values, nominal = spec[key]
        for val in values:
            out.append((key, float(val), {} if val == nominal else {kwarg: float(val)}))
    return out


def run_sweep(
    scenarios: Sequence[Any],
    policies: Sequence[str],
    axes: Sequence[str],
    jobs: int = 1,
    progress: bool = False,
) -> dict[str, Any]:
    """Every (policy, action type) at every axis point; returns the JSON-ready results."""
    points = _points(axes)
    dts = sorted({float(kw.get("dt", NOMINAL_DT)) for _, _, kw in points})
    ats = ACTION_TYPES
    t0 = time.perf_counter()
    dp = None
    if "optimal" in policies:
        dp = precompute_solutions(scenarios, ats, dts, jobs=jobs, progress=progress)
        _log(f"DP solutions: {dp['solves']} in {dp['wall_s']:.0f} s")
    results: dict[str, dict[str, list[dict[str, Any]]]] = {}
    unavailable: dict[str, str] = {}
    accuracy: dict[str, list[dict[str, Any]]] = {}
    done: dict[tuple[str, str, tuple[tuple[str, float], ...]], dict[str, Any]] = {}
    timings: dict[str, float] = {}
    for at in ats:
        for dt in dts:
            base = {"action_type": at, **({} if dt == NOMINAL_DT else {"dt": dt})}
            optimal_times = None
            if dt == NOMINAL_DT:
                opt = make_policy("optimal", _make_env(base))
                optimal_times = compute_optimal_times(scenarios, base, opt)
            for name in policies:
                if at not in LEARNED_ACTION_TYPES.get(name, ACTION_TYPES):
                    continue
                t1 = time.perf_counter()
                try:
                    policy = make_policy(name, _make_env(base))
                except Exception as exc:  # noqa: BLE001 - e.g. an agent not shipped: report and carry on
                    unavailable[f"{name}/{at}/dt{dt:g}"] = f"{type(exc).__name__}: {exc}"
                    _log(f"skipping {name} ({at}, dt={dt:g}): {exc!r}")
                    continue
                for key, val, kw in points:
                    if float(kw.get("dt", NOMINAL_DT)) != dt:
                        continue
                    kwargs = {**base, **{k: v for k, v in kw.items() if k != "dt"}}
                    ident = (name, at, tuple(sorted(kwargs.items())))
                    if ident not in done:
                        nominal = kwargs == base and dt == NOMINAL_DT
                        doc, eps = evaluate(
                            policy,
                            scenarios,
                            kwargs,
                            policy_name=name,
                            optimal=optimal_times if nominal else False,
                            max_episode_steps=int(round(HORIZON_S / dt)),
                        )
                        s = doc["summary"]
                        done[ident] = {
                            "value": val,
                            "env_kwargs": kwargs,
                            "success_rate": s["success_rate"],
                            "successes": s["successes"],
                            "episodes": s["episodes"],
                            "median_capture_time_s": s["median_capture_time_s"],
                            "median_capture_over_optimal": s.get("median_capture_over_optimal"),
                            "failures": [e.name for e in eps if not e.success],
                        }
                        if nominal and name == "optimal":
                            accuracy[at] = [
                                {
                                    "name": e.name,
                                    "dp_value_s": e.optimal_time_s,
                                    "achieved_s": e.capture_time_s,
                                    "ratio": None
                                    if not (e.optimal_time_s and e.capture_time_s)
                                    else e.capture_time_s / e.optimal_time_s,
                                }
                                for e in eps
                            ]
                        _log(f"{name:16s} {at:10s} {key}={val:g}: {s['successes']}/{s['episodes']}")
                    results.setdefault(f"{name}/{at}", {}).setdefault(key, []).append(dict(done[ident], value=val))
                timings[f"{name}/{at}/dt{dt:g}"] = time.perf_counter() - t1
    for runs in results.values():  # points in the axis' order
        for key in runs:
            runs[key].sort(key=lambda r: r["value"])
    return {
        "runs": results,
        "unavailable": unavailable,
        "dp_accuracy": accuracy,
        "dp": dp,
        "timings_s": timings,
        "sweep_wall_s": time.perf_counter() - t0,
    }


# -- outputs ---------------------------------------------------------------------------------------
def _pct(r: Mapping[str, Any] | None) -> str:
    return "-" if r is None else f"{100 * r['success_rate']:.0f}"


def _point(runs: Mapping[str, list[dict[str, Any]]], key: str, value: float) -> dict[str, Any] | None:
    return next((r for r in runs.get(key, []) if abs(r["value"] - value) < 1e-12), None)


def axis_table(res: Mapping[str, Any], key: str) -> str:
    """Success (%) per policy x action type (rows) and axis value (columns)."""
    spec = {a[0]: a for a in AXES}[key]
    head = f"| policy, action type | {' | '.join(f'{spec[2]} {v:g}' for v in spec[3])} |"
    lines = [head, "|---" * (len(spec[3]) + 1) + "|"]
    for pa, runs in res["runs"].items():
        if key in runs:
            lines.append(f"| {pa} | " + " | ".join(_pct(_point(runs, key, v)) for v in spec[3]) + " |")
    return "\n".join(lines)


def target_table(res: Mapping[str, Any]) -> str:
    """Nominal success, capture / optimal and the issue's columns (+-10 % gain, +-10 % R, noise 0.01)."""
    cols = [c for c in TARGET_COLUMNS if c[0] in res["axes"]]
    head = "| policy, action type | nominal | median capture / optimal | " + "".join(f"{k} {v:g} | " for k, v in cols)
    lines = [head + "worst |", "|---" * (len(cols) + 4) + "|"]
    first = res["axes"][0]
    nominal_value = {a[0]: a[4] for a in AXES}[first]
    for pa, runs in res["runs"].items():
        nom = _point(runs, first, nominal_value)
        ratio = None if nom is None else nom.get("median_capture_over_optimal")
        cells = [_point(runs, k, v) for k, v in cols]
        rates = [c["success_rate"] for c in cells if c is not None]
        worst = f"{100 * min(rates):.0f}" if rates else "-"
        lines.append(
            f"| {pa} | {_pct(nom)} | {'-' if ratio is None else f'{ratio:.2f}'} | "
            + "".join(f"{_pct(c)} | " for c in cells)
            + f"{worst} |"
        )
    return "\n".join(lines)


def accuracy_table(res: Mapping[str, Any]) -> str:
    """Per scenario: the optimal policy's DP value at the start vs the capture time it achieved."""
    acc = res["dp_accuracy"]
    if not acc:
        return "(the optimal policy was not run)"
    ats = list(acc)
    lines = [
        "| scenario | " + " | ".join(f"{at}: DP value (s) | achieved (s) | ratio" for at in ats) + " |",
        "|---" * (3 * len(ats) + 1) + "|",
    ]

    def cell(x: float | None, spec: str) -> str:
        return "-" if x is None else format(x, spec)

    for i, row in enumerate(acc[ats[0]]):
        parts = []
        for at in ats:
            r = acc[at][i]
            parts += [cell(r["dp_value_s"], ".0f"), cell(r["achieved_s"], ".0f"), cell(r["ratio"], ".2f")]
        lines.append(f"| {row['name']} | " + " | ".join(parts) + " |")
    for at in ats:
        ratios = [r["ratio"] for r in acc[at] if r["ratio"] is not None]
        if ratios:
            lines.append(
                f"\n{at}: median achieved / DP value {statistics.median(ratios):.3f} over {len(ratios)} captured "
                f"feasible starts (min {min(ratios):.2f}, max {max(ratios):.2f})."
            )
    return "\n".join(lines)


def plot(res: Mapping[str, Any], path: Path) -> Path:
    """One panel per axis: success vs the axis value, a line per policy (colour) and action type (style)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    spec = {a[0]: a for a in AXES}
    axes = res["axes"]
    ncols = min(3, len(axes))
    nrows = -(-len(axes) // ncols)
    fig, grid = plt.subplots(nrows, ncols, figsize=(4.0 * ncols, 3.3 * nrows + 1.0), sharey=True, squeeze=False)
    panels = grid.reshape(-1)
    for ax in panels[len(axes) :]:
        ax.set_visible(False)
    names = sorted({pa.split("/")[0] for pa in res["runs"]})
    colours = {n: plt.get_cmap("tab10")(i % 10) for i, n in enumerate(names)}
    for ax, key in zip(panels[: len(axes)], axes, strict=True):
        for pa, runs in res["runs"].items():
            if key not in runs:
                continue
            name, at = pa.split("/")
            pts = runs[key]
            ax.plot(
                [p["value"] for p in pts],
                [100 * p["success_rate"] for p in pts],
                marker="o",
                ms=3,
                color=colours[name],
                ls="-" if at == "continuous" else "--",
                label=f"{name} ({at[:4]}.)",
            )
        ax.set_xlabel(spec[key][2])
        ax.axvline(spec[key][4], color="0.8", lw=0.8, zorder=0)
        ax.set_ylim(-3, 103)
        ax.grid(alpha=0.3)
    for row in grid:
        row[0].set_ylabel("success (%)")
    handles, labels = panels[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(5, len(labels)), fontsize=7, frameon=False)
    fig.tight_layout(rect=(0, 0.9 / (3.3 * nrows + 1.0), 1, 1))
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def markdown(res: Mapping[str, Any]) -> str:
    """The text of robustness.md (every number in it comes from ``res``)."""
    spec = {a[0]: a for a in AXES}
    lines = [
        "# Robustness sweep",
        "",
        f"Generated by `{res['command']}` in {res['total_wall_s'] / 60:.1f} min wall "
        f"({res['sweep_wall_s']:.0f} s of it the sweep, DP solves included) on {res['episodes_per_run']} scenarios "
        f"from `{res['scenarios']}`. Each episode: `LorentzPendulum-v0`, 12 000 s (400 steps of 30 s; "
        "12000 / dt steps on the dt axis), success = captured and held to the episode's end (no tumbling), over "
        "all scenarios. One env kwarg varies at a time; the policies are built for the nominal env (and the dt "
        "of the dt axis) and do not know the others. Version: "
        f"{res['versions'].get('git_commit', '?')}.",
        "",
        "![success vs each axis](robustness.png)",
        "",
        "## The issue's columns",
        "",
        target_table(res),
        "",
    ]
    for key in res["axes"]:
        lines += [f"## Success (%) vs {spec[key][2]} (`{spec[key][1]}`)", "", axis_table(res, key), ""]
    if res["skipped_axes"]:
        lines += ["## Axes not run", ""]
        lines += [f"- `{k}`: {why}" for k, why in res["skipped_axes"].items()]
        lines.append("")
    if res["unavailable"]:
        lines += ["## Policies not available", ""]
        lines += [f"- {k}: {why}" for k, why in res["unavailable"].items()]
        lines.append("")
    lines += [
        "## DP accuracy: the optimal policy's value at the start vs the time it achieved (nominal)",
        "",
        accuracy_table(res),
        "",
    ]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """CLI entry point."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", default="quick", help="suite name (quick, standard) or a scenario file")
    ap.add_argument("--policies", nargs="+", default=list(POLICIES), choices=list(POLICIES))
    ap.add_argument("--axes", nargs="+", default=list(AXIS_KEYS), choices=list(AXIS_KEYS))
    ap.add_argument("--jobs", type=int, default=1, help=f"processes for the DP solves (1..{MAX_JOBS})")
    ap.add_argument("--out-dir", type=Path, default=ROOT / "benchmarks" / "results")
    ap.add_argument("--progress", action="store_true", help="progress bars for the DP solves")
    args = ap.parse_args(argv)
    if not 1 <= args.jobs <= MAX_JOBS:
        ap.error(f"--jobs must be in 1..{MAX_JOBS}, got {args.jobs}")
    argv = list(sys.argv[1:] if argv is None else argv)
    t0 = time.perf_counter()
    check_output_dir(args.out_dir)
    scenarios = load_scenarios(args.scenarios)
    spec = {a[0]: a for a in AXES}
    skipped = {k: why for k in args.axes if (why := axis_available(spec[k][1], spec[k][4])) is not None}
    axes = [k for k in args.axes if k not in skipped]
    if not axes:
        ap.error(f"no axis can run: {skipped}")
    res = run_sweep(scenarios, args.policies, axes, jobs=args.jobs, progress=args.progress)
    res.update(
        command="python benchmarks/robustness.py " + " ".join(shlex.quote(a) for a in argv),
        scenarios=scenario_source(args.scenarios),
        episodes_per_run=len(scenarios),
        axes=axes,
        skipped_axes=skipped,
        axis_values={k: {"env_kwarg": spec[k][1], "values": list(spec[k][3]), "nominal": spec[k][4]} for k in axes},
        versions=versions(),
    )
    res["command"] = res["command"].strip()
    plot(res, args.out_dir / "robustness.png")
    res["total_wall_s"] = time.perf_counter() - t0
    write_json(args.out_dir / "robustness.json", res)
    text = markdown(res)
    (args.out_dir / "robustness.md").write_text(text, encoding="utf-8")
    print(target_table(res))
    _log(f"wrote {args.out_dir / 'robustness.md'} ({res['total_wall_s'] / 60:.1f} min)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
