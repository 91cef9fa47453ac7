"""Where a policy's capture time goes: the approach (to the first entry into the tolerance) or the settling.

Usage::

    python benchmarks/capture_split.py            # the DP, energy-switching, every shipped agent; standard suite
    python benchmarks/capture_split.py --policies ppo,sac --scenarios quick --out-dir out/split

Every policy x action type is rolled out on the suite (``LorentzPendulum-v0``, the registered 400 steps,
:func:`agents.evaluate.run_episodes` with trajectories) and, over its successful episodes with a finite
DP minimum time (:func:`agents.evaluate.compute_optimal_times`, the same DP per action type as the
control benchmark's capture / optimal column), each capture time is split at the first step inside the
tolerance (:func:`agents.scoring.first_entry_step`): *first entry / DP* says how late the policy
arrives, *first entry to capture* how long it then takes to stay (:func:`agents.scoring.capture_step`,
the success rule), and *re-entries* how often it leaves the tolerance and comes back before that.
*Approach charge* (:func:`approach_charge`) is how hard the policy pumps on the way: the mean of
``|alpha| / alpha_max`` over the charge commands before the first entry, and the share of them at
``|alpha| >= 0.95 alpha_max`` (a minimum-time swing-up is bang-bang: the DP sits at full charge).
Medians over the episodes. *Return*: the env's own reward summed over each episode, discounted at
``--gamma`` (default 0.995, the learned recipes' discount) and not discounted, the means over all the
suite's episodes (successful or not; every policy runs the same episodes): whether the reward the agents
are trained on prefers the DP's fast captures to their own slower ones. Writes ``capture-split.md`` and
``capture-split.json`` into ``--out-dir`` (default ``benchmarks/results``).
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from agents.benchmark import versions  # noqa: E402
from agents.evaluate import compute_optimal_times, run_episodes  # noqa: E402
from agents.learned import ALGOS  # noqa: E402
from agents.outputs import check_output_dir, write_json  # noqa: E402
from agents.policies import make_policy  # noqa: E402
from agents.scenarios import load_scenarios, scenario_source  # noqa: E402
from agents.scoring import capture_step, first_entry_step  # noqa: E402

ANALYTIC = ("paper-switching", "energy-switching", "optimal")
ACTION_TYPES = ("continuous", "discrete")
#: the DP optimum first (its first entry / DP time is ~1: the yardstick's own check), then the heuristic and
#: every shipped learned agent; the paper's switching law captures almost nothing on the suite
DEFAULT_POLICIES = ("optimal", "energy-switching", *ALGOS)


def split_episode(times: np.ndarray, distances: np.ndarray, tolerance: float) -> dict[str, float | int] | None:
    """First entry (s), capture (s) and re-entries of one episode's trajectory; None if never captured."""
    capture = capture_step(distances, tolerance)
    if capture is None:
        return None
    first = first_entry_step(distances, tolerance)
    inside = np.asarray(distances, dtype=np.float64) <= tolerance
    entries = int(np.sum(inside[1:] & ~inside[:-1])) + int(inside[0])
    return {"first_entry_s": float(times[first]), "capture_s": float(times[capture]), "re_entries": entries - 1}


def approach_charge(alphas: np.ndarray, first: int, alpha_max: float) -> dict[str, float] | None:
    """Mean ``|alpha| / alpha_max`` and the share at ``>= 0.95 alpha_max`` of the commands before step ``first``.

    ``alphas[i]`` is the charge ratio that brought the episode to its ``i``-th state (``alphas[0]``, the
    reset, is not a command), so the approach is ``alphas[1 : first + 1]``; None when it starts inside."""
    commands = np.abs(np.asarray(alphas, dtype=np.float64)[1 : first + 1]) / alpha_max
    if commands.size == 0:
        return None
    return {"mean_abs_alpha_fraction": float(commands.mean()), "full_charge_share": float(np.mean(commands >= 0.95))}


def discounted_return(rewards: np.ndarray, gamma: float) -> float:
    """``sum_k gamma^k r_k`` of one episode's rewards ``r_0, r_1, ...`` (its steps in order)."""
    r = np.asarray(rewards, dtype=np.float64)
    return float(np.sum(r * gamma ** np.arange(r.size)))


def measure(name: str, action_type: str, scenarios: list[Any], progress: bool, gamma: float = 0.995) -> dict[str, Any]:
    """The split of one policy x action type over the suite (per episode and the medians), and its mean
    return (discounted at ``gamma`` and not) over all the episodes."""
    import gymnasium as gym

    import lorentz_gym
    from agents.rollouts import env_config

    kwargs = {"action_type": action_type}
    env = gym.make(lorentz_gym.ENV_ID, **kwargs)
    policy = make_policy(name, env)
    cfg = env_config(kwargs)
    tolerance = cfg.success_tolerance
    optimal = compute_optimal_times(scenarios, kwargs, progress=progress)
    results = run_episodes(policy, scenarios, kwargs, keep_trajectories=True, progress=progress)
    returns = {
        "gamma": gamma,
        "mean_discounted_return": float(
            np.mean([discounted_return(r.trajectory["reward"][1:], gamma) for r in results])
        ),
        "mean_return": float(np.mean([r.return_ for r in results])),
    }
    rows = []
    for scenario_index, (res, t_opt) in enumerate(zip(results, optimal, strict=True)):
        if not res.success or t_opt is None or t_opt <= 0:
            continue
        parts = split_episode(res.trajectory["time"], res.trajectory["distance"], tolerance)
        if parts is None:  # success implies a capture step; kept as a guard against a changed rule
            raise RuntimeError(f"episode {res.name}: a success without a capture step")
        first = first_entry_step(res.trajectory["distance"], tolerance)
        charge = approach_charge(res.trajectory["alpha"], first, cfg.alpha_max)
        rows.append({"index": scenario_index, "name": res.name, "optimal_s": t_opt, **parts, "approach_charge": charge})
    if not rows:
        return {
            "policy": name,
            "action_type": action_type,
            "episodes": len(scenarios),
            "successes": 0,
            **returns,
            "rows": [],
        }
    first = np.array([r["first_entry_s"] / r["optimal_s"] for r in rows])
    capture = np.array([r["capture_s"] / r["optimal_s"] for r in rows])
    settle = np.array([r["capture_s"] - r["first_entry_s"] for r in rows])
    late = np.array([r["first_entry_s"] - r["optimal_s"] for r in rows])
    charges = [r["approach_charge"] for r in rows if r["approach_charge"] is not None]
    return {
        "policy": name,
        "action_type": action_type,
        "episodes": len(scenarios),
        "successes": sum(r.success for r in results),
        "scored": len(rows),
        "median_first_entry_over_optimal": float(np.median(first)),
        "median_capture_over_optimal": float(np.median(capture)),
        "median_first_entry_minus_optimal_s": float(np.median(late)),
        "median_first_entry_to_capture_s": float(np.median(settle)),
        "share_re_entering": float(np.mean([r["re_entries"] > 0 for r in rows])),
        "median_approach_abs_alpha_fraction": float(np.median([c["mean_abs_alpha_fraction"] for c in charges])),
        "median_approach_full_charge_share": float(np.median([c["full_charge_share"] for c in charges])),
        **returns,
        "rows": rows,
    }


def _table(groups: list[dict[str, Any]]) -> str:
    gamma = groups[0]["gamma"]
    head = (
        "| policy | actions | successes | scored | first entry / DP | capture / DP | first entry − DP (s) "
        "| first entry → capture (s) | re-entering | approach mean abs(α)/α_max | approach at full charge "
        f"| mean return (γ = {gamma:g}) | mean return (undiscounted) |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    )
    lines = []
    for g in groups:
        ret = f"| {g['mean_discounted_return']:.1f} | {g['mean_return']:.1f} |"
        if not g["rows"]:
            lines.append(
                f"| {g['policy']} | {g['action_type']} | 0/{g['episodes']} | 0 | – | – | – | – | – | – | – " + ret
            )
            continue
        lines.append(
            f"| {g['policy']} | {g['action_type']} | {g['successes']}/{g['episodes']} | {g['scored']} "
            f"| {g['median_first_entry_over_optimal']:.2f} | {g['median_capture_over_optimal']:.2f} "
            f"| {g['median_first_entry_minus_optimal_s']:.0f} | {g['median_first_entry_to_capture_s']:.0f} "
            f"| {100 * g['share_re_entering']:.0f}% | {g['median_approach_abs_alpha_fraction']:.2f} "
            f"| {100 * g['median_approach_full_charge_share']:.0f}% " + ret
        )
    return head + "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--policies", default=",".join(DEFAULT_POLICIES), help="comma-separated (default: all but paper-switching)"
    )
    p.add_argument("--action-types", default="continuous,discrete", help="comma-separated")
    p.add_argument("--scenarios", default="standard", help="a shipped suite's name or a scenario file")
    p.add_argument("--out-dir", default=str(ROOT / "benchmarks" / "results"))
    p.add_argument("--no-progress", action="store_true")
    p.add_argument(
        "--gamma", type=float, default=0.995, help="discount of the return column, in (0, 1] (default 0.995)"
    )
    args = p.parse_args(argv)
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        out_dir = check_output_dir(args.out_dir)
        policies = [x.strip() for x in args.policies.split(",") if x.strip()]
        types = [x.strip() for x in args.action_types.split(",") if x.strip()]
        known = (*ANALYTIC, *ALGOS)
        for name in policies:
            if name not in known:
                raise ValueError(f"--policies: {name!r} is not one of {list(known)}")
        for t in types:
            if t not in ACTION_TYPES:
                raise ValueError(f"--action-types: {t!r} is not one of {list(ACTION_TYPES)}")
        pairs = [(n, t) for n in policies for t in types if n in ANALYTIC or t in ALGOS[n]]
        if not pairs:
            raise ValueError("--policies and --action-types leave no supported pair")
        if not 0.0 < args.gamma <= 1.0:
            raise ValueError(f"--gamma must be in (0, 1], got {args.gamma!r}")
        scenarios = load_scenarios(args.scenarios)
    except ValueError as exc:
        print(f"capture_split.py: error: {exc}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    groups = []
    for name, t in pairs:
        groups.append(measure(name, t, scenarios, progress=not args.no_progress, gamma=args.gamma))
        g = groups[-1]
        print(f"{name:16s} {t:10s} scored {g.get('scored', 0)} of {g['successes']} successes", flush=True)
    wall = time.perf_counter() - t0
    command = "python benchmarks/capture_split.py " + shlex.join(argv)
    source = scenario_source(args.scenarios)
    doc = {"command": command, "scenarios": source, "wall_s": wall, "versions": versions(), "groups": groups}
    write_json(out_dir / "capture-split.json", doc)
    text = (
        "# Capture time split: the approach and the settling\n\n"
        f"Written by `{command.strip()}` in {wall:.0f} s on {len(scenarios)} scenarios of `{source}` "
        "(LorentzPendulum-v0, 400 steps of 30 s). Over each policy's successful episodes with a finite DP "
        "minimum time: the first step inside the tolerance (d <= 0.05) and the capture step (the success "
        "rule: inside from there to the end), as medians of first entry / DP time, capture / DP time, first "
        "entry − DP time and the time from the first entry to the capture; *re-entering*: the share of "
        "episodes that leave the tolerance after the first entry and come back; *approach*: the charge commands "
        "before the first entry, their mean abs(α)/α_max and the share at >= 0.95 α_max (medians over the "
        "episodes); *mean return*: the env's own reward summed over each episode, discounted and not, the mean "
        "over all the episodes (every policy runs the same ones). Do not edit by hand.\n\n" + _table(groups)
    )
    (out_dir / "capture-split.md").write_text(text, encoding="utf-8")
    print(f"wrote {out_dir / 'capture-split.md'} ({wall:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
