"""Where a policy's capture time goes: the approach (to the first entry into the tolerance) or the settling.

Usage::

    python benchmarks/capture_split.py            # the DPs, energy-switching, every shipped agent; standard suite
    python benchmarks/capture_split.py --policies ppo,sac --scenarios quick --out-dir out/split
    python benchmarks/capture_split.py --policies ppo --action-types continuous --agents-dir runs/mine --out-dir out
    python benchmarks/capture_split.py --policies optimal-bank --action-types continuous --out-dir out/bank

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
``--gamma`` (default 0.995, a 200-step horizon: DQN's and TD3's discount; both PPO entries train at 0.99)
and not discounted, the means over all the suite's episodes (successful or not; every policy runs the same
episodes): whether the reward the agents are trained on prefers the DP's fast captures to their own slower
ones. *DP periods lost* (:func:`time_lost`): where along the approach a policy falls behind the DP, by the
charge it commanded there. Writes ``capture-split.md`` and ``capture-split.json`` into ``--out-dir``
(default ``benchmarks/results``).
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
#: the bank DP policy (agents.policies.optimal.BankOptimalPolicy: the lookahead on a bank of 128 solved targets),
#: the teacher of agents.imitation's demonstrations; not a make_policy name
BANK = "optimal-bank"
ACTION_TYPES = ("continuous", "discrete")
#: the DP optimum first (its first entry / DP time is ~1: the yardstick's own check), the bank DP (continuous: the
#: demonstrations' teacher), then the heuristic and every shipped learned agent; the paper's switching law captures
#: almost nothing on the suite
DEFAULT_POLICIES = ("optimal", BANK, "energy-switching", *ALGOS)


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


#: the charge classes of :func:`time_lost`: full (``|alpha| >= 0.95 alpha_max``), partial (>= 0.3) and low
CHARGE_CLASSES = ("full", "partial", "low")


def time_lost(steps_to_go: np.ndarray, alphas: np.ndarray, first: int, alpha_max: float) -> dict[str, float] | None:
    """The DP time (control periods) an approach loses, by the charge of the commands that lost it.

    ``steps_to_go[i]``: the DP's minimum periods to the target from the episode's ``i``-th state; a command
    ``alphas[i]`` (``i`` = 1..``first``) that takes state ``i - 1`` to ``i`` loses ``T(s_i) + 1 - T(s_{i-1})``
    periods (0 on the DP's own path; the sum over the approach is the first entry's lateness plus the DP time
    left at the entry). Sums per class of ``|alpha| / alpha_max``: ``full`` >= 0.95, ``partial`` >= 0.3,
    ``low`` below; None when the episode starts inside."""
    if first < 1:
        return None
    t = np.asarray(steps_to_go, dtype=np.float64)[: first + 1]
    lost = t[1:] + 1.0 - t[:-1]
    fraction = np.abs(np.asarray(alphas, dtype=np.float64)[1 : first + 1]) / alpha_max
    classes = np.where(fraction >= 0.95, 0, np.where(fraction >= 0.3, 1, 2))
    return {name: float(lost[classes == k].sum()) for k, name in enumerate(CHARGE_CLASSES)}


def discounted_return(rewards: np.ndarray, gamma: float) -> float:
    """``sum_k gamma^k r_k`` of one episode's rewards ``r_0, r_1, ...`` (its steps in order)."""
    r = np.asarray(rewards, dtype=np.float64)
    return float(np.sum(r * gamma ** np.arange(r.size)))


def measure(
    name: str,
    action_type: str,
    scenarios: list[Any],
    progress: bool,
    gamma: float = 0.995,
    agents_dir: str | None = None,
) -> dict[str, Any]:
    """The split of one policy x action type over the suite (per episode and the medians), and its mean
    return (discounted at ``gamma`` and not) over all the episodes; a learned policy from ``agents_dir``
    (what ``lorentz-gym train --out DIR`` wrote; None: the shipped agent)."""
    import gymnasium as gym

    import lorentz_gym
    from agents.evaluate import observed_target
    from agents.rollouts import env_config

    kwargs = {"action_type": action_type}
    env = gym.make(lorentz_gym.ENV_ID, **kwargs)
    if name == BANK:
        from agents.policies.optimal import BankOptimalPolicy

        policy = BankOptimalPolicy(env_config(kwargs))
    elif name in ALGOS and agents_dir is not None:
        policy = make_policy(name, env, directory=agents_dir)
    else:
        policy = make_policy(name, env)
    cfg = env_config(kwargs)
    tolerance = cfg.success_tolerance
    dp = make_policy("optimal", env)
    optimal = compute_optimal_times(scenarios, kwargs, optimal_policy=dp, progress=progress)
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
        solution = dp.solution(observed_target(scenarios[scenario_index].target, cfg.to_kwargs()))
        to_go = solution.interpolate(res.trajectory["theta"], res.trajectory["theta_dot"] / cfg.omega0)
        lost = time_lost(to_go, res.trajectory["alpha"], first, cfg.alpha_max)
        rows.append(
            {
                "index": scenario_index,
                "name": res.name,
                "optimal_s": t_opt,
                **parts,
                "approach_charge": charge,
                "dp_periods_lost": lost,
            }
        )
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
    losses = [r["dp_periods_lost"] for r in rows if r["dp_periods_lost"] is not None]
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
        "mean_dp_periods_lost": {k: float(np.mean([x[k] for x in losses])) for k in CHARGE_CLASSES},
        **returns,
        "rows": rows,
    }


def _table(groups: list[dict[str, Any]]) -> str:
    gamma = groups[0]["gamma"]
    head = (
        "| policy | actions | successes | scored | first entry / DP | capture / DP | first entry − DP (s) "
        "| first entry → capture (s) | re-entering | approach mean abs(α)/α_max | approach at full charge "
        "| DP periods lost at full / partial / low charge "
        f"| mean return (γ = {gamma:g}) | mean return (undiscounted) |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    )
    lines = []
    for g in groups:
        ret = f"| {g['mean_discounted_return']:.1f} | {g['mean_return']:.1f} |"
        if not g["rows"]:
            lines.append(
                f"| {g['policy']} | {g['action_type']} | 0/{g['episodes']} | 0 | – | – | – | – | – | – | – | – " + ret
            )
            continue
        lost = " / ".join(f"{g['mean_dp_periods_lost'][k]:.1f}" for k in CHARGE_CLASSES)
        lines.append(
            f"| {g['policy']} | {g['action_type']} | {g['successes']}/{g['episodes']} | {g['scored']} "
            f"| {g['median_first_entry_over_optimal']:.2f} | {g['median_capture_over_optimal']:.2f} "
            f"| {g['median_first_entry_minus_optimal_s']:.0f} | {g['median_first_entry_to_capture_s']:.0f} "
            f"| {100 * g['share_re_entering']:.0f}% | {g['median_approach_abs_alpha_fraction']:.2f} "
            f"| {100 * g['median_approach_full_charge_share']:.0f}% | {lost} " + ret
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
        "--agents-dir",
        default=None,
        help="load the learned agents from this folder (what `lorentz-gym train --out DIR` wrote; default: shipped)",
    )
    p.add_argument(
        "--gamma", type=float, default=0.995, help="discount of the return column, in (0, 1] (default 0.995)"
    )
    args = p.parse_args(argv)
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        out_dir = check_output_dir(args.out_dir)
        policies = [x.strip() for x in args.policies.split(",") if x.strip()]
        types = [x.strip() for x in args.action_types.split(",") if x.strip()]
        known = (*ANALYTIC, BANK, *ALGOS)
        for name in policies:
            if name not in known:
                raise ValueError(f"--policies: {name!r} is not one of {list(known)}")
        for t in types:
            if t not in ACTION_TYPES:
                raise ValueError(f"--action-types: {t!r} is not one of {list(ACTION_TYPES)}")
        supported = {**dict.fromkeys(ANALYTIC, ACTION_TYPES), BANK: ("continuous",), **ALGOS}
        pairs = [(n, t) for n in policies for t in types if t in supported[n]]
        if not pairs:
            raise ValueError("--policies and --action-types leave no supported pair")
        if not 0.0 < args.gamma <= 1.0:
            raise ValueError(f"--gamma must be in (0, 1], got {args.gamma!r}")
        if args.agents_dir is not None and not Path(args.agents_dir).is_dir():
            raise ValueError(f"--agents-dir: no folder {args.agents_dir}")
        scenarios = load_scenarios(args.scenarios)
    except ValueError as exc:
        print(f"capture_split.py: error: {exc}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    groups = []
    for name, t in pairs:
        groups.append(
            measure(name, t, scenarios, progress=not args.no_progress, gamma=args.gamma, agents_dir=args.agents_dir)
        )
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
        "episodes); *DP periods lost*: along the approach, each command's T(s') + 1 − T(s), T the DP's minimum "
        "periods to the target (0 on the DP's path), summed per episode by the command's charge: full (abs(α) >= "
        "0.95 α_max), partial (>= 0.3 α_max) and low, the means over the episodes; *mean return*: the env's own "
        "reward summed over each episode, discounted and not, the mean "
        "over all the episodes (every policy runs the same ones). Do not edit by hand.\n\n" + _table(groups)
    )
    (out_dir / "capture-split.md").write_text(text, encoding="utf-8")
    print(f"wrote {out_dir / 'capture-split.md'} ({wall:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
