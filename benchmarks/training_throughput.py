"""PPO training throughput: the earlier PPO configurations against the shipped one, side by side.

Usage::

    python benchmarks/training_throughput.py              # 3 rounds x 262 144 steps each, writes the results
    python benchmarks/training_throughput.py --quick      # 1 round x 16 384 steps (a smoke run)
    python benchmarks/training_throughput.py --variant 'w32e4b2048={"n_epochs": 4, "batch_size": 2048}'

``--variant NAME=JSON`` (repeatable) measures one more configuration in the same alternating rounds:
the shipped continuous entry (with ``"action_type": "discrete"`` the shipped discrete one) with the JSON
object's keys replaced (any of ``n_envs``, ``n_steps``, ``batch_size``, ``n_epochs``, ``learning_rate``,
``policy_kwargs``, ``vec_env_wrapper``, ``torch_threads``; the learning rate does not change the cost, but the JSON then
records a probe's whole recipe) and a ``width`` shortcut
for the two-layer networks' hidden width (``"width": 16`` is a 16-16 network, everything else of the
shipped ``policy_kwargs`` kept).

*Previous* is how the PPO agents were trained before issue 12: SB3's ``DummyVecEnv`` of 16
``gym.make`` envs (``stable_baselines3.make_vec_env``), ``n_steps`` 512, minibatch 512, 10 epochs
(160 gradient steps per 8 192 samples). *Batched-64* is round 2's shipped recipe:
``lorentz_gym.make_sb3_vec_env`` (numpy backend), 64 envs x 128 steps, minibatch 1 024, 10 epochs.
Both use the 64-64 tanh networks they shipped with. *Shipped* is ``agents/hyperparams/ppo.yml``
(continuous entry) as it is now, every PPO setting of it (envs, rollout, minibatch, epochs,
network); *shipped-discrete* its discrete entry on discrete actions (more gradient steps per
sample); *round-3* round 3's shipped continuous recipe (minibatch 4 096, 6 epochs), for the speed
the round-4 recipe gave up for seed robustness; *round-4* round 4's shipped continuous recipe (probe
cF: 256 envs, no curriculum), which round 6's c6bV (the shipped entry now: 512 envs and the
``vec_env_wrapper`` training curriculum, applied as ``agents.train`` applies it) replaced; *round-10*
rounds 10-17's shipped continuous recipe (probe c10FF: minibatch 1 024 x 15 epochs on 64-64 networks,
with its training curriculum and input features), which round 18's few-pass GW replaced (round 20's G99S0,
the shipped entry now, is GW at gamma 0.99, GAE lambda 0.95 and log_std_init 0: the same compute per step).
*Shipped* and *shipped-discrete* (and every ``--variant``) train as ``lorentz-gym train`` does:
with :mod:`agents.sb3_speedups` (the torch-gathered rollout buffer, torch.distributions without
argument checks and the done-only episode statistics, all bit-identical to plain SB3);
*shipped-plain-sb3* is the shipped entry on plain SB3, as every earlier configuration ran (column "SB3").
*Shipped-1-thread* is *shipped* on one torch thread. All: VecNormalize of observations and rewards, torch on
the threads each configuration trains on (the shipped entries their ``torch_threads`` as ``lorentz-gym train``
gives them, at most the usable cores: 2 for the continuous entry since round 21; the earlier configurations 1,
as their trainer ran; ``--torch-threads N`` puts every configuration on N), no evaluations; steps/s = env
steps / wall time of ``model.learn`` (rollouts
and updates), and steps per CPU s = env steps / CPU seconds of the process over that call
(``time.process_time``: on a shared machine the wall-time ratio swings with the other jobs' load,
the CPU-time ratio much less). The rounds alternate (previous, shipped, shipped-plain-sb3, batched-64,
...; previous and shipped next to each other, so the headline ratio's two measurements of a round are
seconds apart) so a load change on a shared machine hits all; the
tables give every round and the medians. Each measurement is one ``model.learn`` call of ``--steps``
env steps (default 262 144: 16 updates of the 512-env recipes). Its fixed cost (the first reset of every
env, with the training curriculum's re-resets one env at a time, and SB3's set-up) is paid once per call,
as it is once per 3M-step training run, and at the 65 536 steps of rounds 14-17 (4 updates) it weighed on
the fast recipes' measured time. Writes ``benchmarks/results/training-throughput.md`` and
``.json``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import platform
import shlex
import statistics
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

RESULTS = ROOT / "benchmarks" / "results"
#: the 64-64 tanh actor-critic both earlier recipes trained
NET_64 = "dict(log_std_init=-1.0, ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
PREVIOUS = {
    "n_envs": 16,
    "n_steps": 512,
    "batch_size": 512,
    "n_epochs": 10,
    "vec_env": "dummy",
    "policy_kwargs": NET_64,
}
#: round 3's shipped continuous recipe (256 envs x 32 steps, minibatch 4 096, 6 epochs): faster per step
#: than the round-4 recipe, but seed-fragile (agents/README.md, "Round-4 probes")
ROUND_3 = {
    "n_envs": 256,
    "n_steps": 32,
    "batch_size": 4096,
    "n_epochs": 6,
    "vec_env": "native-numpy",
    "policy_kwargs": "dict(log_std_init=-0.844, ortho_init=True, activation_fn=nn.Tanh, "
    "net_arch=dict(pi=[64, 64], vf=[64, 64]))",
}
#: round 2's shipped batched recipe (64 envs x 128 steps, minibatch 1 024, 10 epochs)
BATCHED_64 = {
    "n_envs": 64,
    "n_steps": 128,
    "batch_size": 1024,
    "n_epochs": 10,
    "vec_env": "native-numpy",
    "policy_kwargs": NET_64,
}


#: round 4's shipped continuous recipe (probe cF: 256 envs x 32 steps, minibatch 1 024 x 10 epochs, no
#: curriculum), which round 6's c6bV replaced (agents/README.md, "Round 6b")
ROUND_4 = {
    "n_envs": 256,
    "n_steps": 32,
    "batch_size": 1024,
    "n_epochs": 10,
    "vec_env": "native-numpy",
    "vec_env_wrapper": None,
    "policy_kwargs": "dict(log_std_init=-0.844, ortho_init=True, activation_fn=nn.Tanh, "
    "net_arch=dict(pi=[64, 64], vf=[64, 64]))",
}


#: rounds 10-17's shipped continuous recipe (probe c10FF: 512 envs x 32 steps, minibatch 1 024 x 15 epochs,
#: 64-64 tanh networks), which round 18's GW replaced (agents/README.md, "Round 18"), with its
#: ``vec_env_wrapper`` list: the training curriculum and the input features
ROUND_10 = {
    "n_envs": 512,
    "n_steps": 32,
    "batch_size": 1024,
    "n_epochs": 15,
    "vec_env": "native-numpy",
    "vec_env_wrapper": [
        {
            "agents.curriculum.RestStartCurriculum": {
                "fraction": 0.25,
                "target_fraction": 0.4,
                "target_window": 0.1,
                "fast_fraction": 0.15,
            }
        },
        "agents.features.PolePhaseFeatures",
    ],
    "policy_kwargs": "dict(log_std_init=-0.844, ortho_init=True, activation_fn=nn.Tanh, "
    "net_arch=dict(pi=[64, 64], vf=[64, 64]))",
}


def _configs() -> dict[str, dict[str, Any]]:
    from agents.learned_hparams import load_hyperparams
    from agents.train import training_torch_threads

    keys = ("n_envs", "n_steps", "batch_size", "n_epochs", "policy_kwargs", "vec_env_wrapper", "imitation")
    entries = {t: load_hyperparams("ppo", t) for t in ("continuous", "discrete")}
    # torch threads as lorentz-gym train gives them: the entry's torch_threads (at most the usable cores), else 1
    threads = {t: training_torch_threads(None, e.get("torch_threads")) for t, e in entries.items()}
    shipped = {**{k: v for k, v in entries["continuous"].items() if k in keys}, "torch_threads": threads["continuous"]}
    discrete = {**{k: v for k, v in entries["discrete"].items() if k in keys}, "torch_threads": threads["discrete"]}
    # previous and shipped first and next to each other: the headline ratio's two measurements of a round run
    # seconds apart, not minutes (the machine's speed drifts within minutes, up to 30 % within the hour)
    return {
        "previous": PREVIOUS,
        "shipped": {**shipped, "vec_env": "native-numpy", "trainer_speedups": True},
        "shipped-1-thread": {**shipped, "vec_env": "native-numpy", "trainer_speedups": True, "torch_threads": 1},
        "shipped-plain-sb3": {**shipped, "vec_env": "native-numpy", "torch_threads": 1},
        "batched-64": BATCHED_64,
        "round-3": ROUND_3,
        "shipped-discrete": {
            **discrete,
            "vec_env": "native-numpy",
            "action_type": "discrete",
            "trainer_speedups": True,
        },
        "round-4": ROUND_4,
        "round-10": ROUND_10,
    }


#: keys a ``--variant`` may replace (see the module docstring)
VARIANT_KEYS = (
    "n_envs",
    "n_steps",
    "batch_size",
    "n_epochs",
    "learning_rate",
    "policy_kwargs",
    "vec_env_wrapper",
    "width",
    "action_type",
    "torch_threads",
    "imitation",
)


def parse_variant(
    text: str, shipped: dict[str, Any], shipped_discrete: dict[str, Any] | None = None
) -> tuple[str, dict[str, Any]]:
    """``NAME=JSON`` of ``--variant`` as (name, configuration): the shipped continuous entry with the JSON
    object's keys replaced, or with ``"action_type": "discrete"`` the shipped discrete entry
    (``shipped_discrete``). Raises ``ValueError`` naming the problem (no ``=``, bad JSON, unknown key,
    an action type other than continuous or discrete)."""
    import re

    from agents.commands._common import json_object

    name, sep, body = text.partition("=")
    if not sep or not name.strip():
        raise ValueError(f"--variant must be NAME=JSON, got {text!r}")
    over = json_object(body, f"--variant {name}: the part after '='")
    unknown = sorted(set(over) - set(VARIANT_KEYS))
    if unknown:
        raise ValueError(f"--variant {name}: unknown key(s) {unknown}; allowed: {', '.join(VARIANT_KEYS)}")
    action_type = over.get("action_type", "continuous")
    if action_type not in ("continuous", "discrete"):
        raise ValueError(f"--variant {name}: action_type must be 'continuous' or 'discrete', got {action_type!r}")
    if action_type == "discrete" and shipped_discrete is None:
        raise ValueError(f"--variant {name}: a discrete variant needs the shipped discrete entry")
    base = shipped_discrete if action_type == "discrete" else shipped
    cfg = {**base, **{k: v for k, v in over.items() if k != "width"}}
    if "torch_threads" in over:
        from agents.learned_hparams import check_torch_threads

        cfg["torch_threads"] = check_torch_threads(over["torch_threads"], f"--variant {name}: torch_threads")
    if "width" in over:
        width = over["width"]
        if not isinstance(width, int) or not 1 <= width <= 1024:
            raise ValueError(f"--variant {name}: width must be an integer in [1, 1024], got {width!r}")
        kwargs, n = re.subn(r"(pi|vf)=\[\s*\d+\s*,\s*\d+\s*\]", rf"\1=[{width}, {width}]", cfg["policy_kwargs"])
        if n != 2:  # pi and vf: anything else is not the two-layer network the shortcut is for
            raise ValueError(
                f"--variant {name}: width needs a policy_kwargs with two-layer pi=[.., ..] and vf=[.., ..], "
                f"got {cfg['policy_kwargs']!r}; give policy_kwargs instead"
            )
        cfg["policy_kwargs"] = kwargs
    return name.strip(), cfg


def _net(policy_kwargs: str) -> str:
    """``pi=[64, 64]`` of a policy_kwargs string, as ``64-64``."""
    import re

    m = re.search(r"pi=\[([0-9, ]*)\]", policy_kwargs)
    return "-".join(x.strip() for x in m.group(1).split(",")) if m else "?"


def config_threads(config: dict[str, Any], forced: int | None = None) -> int:
    """The torch threads ``config`` is measured on: ``forced`` (``--torch-threads``) when given, else the
    configuration's own ``torch_threads``, else 1 (the earlier configurations, as their trainer ran)."""
    return forced if forced is not None else config.get("torch_threads", 1)


def measure(
    config: dict[str, Any], steps: int, seed: int = 0, threads: int | None = None
) -> tuple[float, float, float, float, float]:
    """``PPO.learn`` for ``steps`` env steps with ``config`` and torch on ``threads`` threads (None: the
    configuration's ``torch_threads``, else 1): (env steps
    per wall s, env steps per CPU s, CPU s per env step in rollout collection, CPU s per env step in the
    updates, wall s of the DP demonstrations' warm start before ``learn``, 0 without one).

    The split times ``collect_rollouts`` and ``train`` of the model instance (``time.process_time``);
    what is left of the CPU time (logging, the learn loop) is small. A configuration with an ``imitation``
    entry trains as ``agents.train`` does: the warm start first (timed apart: a fixed cost per run, like the
    first reset), then ``learn`` with the cloning beside PPO, whose steps run in ``collect_rollouts`` (SB3
    calls ``on_rollout_start`` there) and count in the steps/s."""
    import torch
    from stable_baselines3 import PPO

    from agents.learned_hparams import load_hyperparams, prepare_hyperparams
    from agents.sb3_speedups import learning_speedups
    from agents.train import make_model, make_training_venv

    torch.set_num_threads(config_threads(config, threads))
    action_type = config.get("action_type", "continuous")
    raw = load_hyperparams("ppo", action_type)
    raw.pop("vec_env_wrapper", None)
    raw.pop("torch_threads", None)
    raw.pop("imitation", None)  # only a configuration that names it has demonstrations
    skip = ("n_envs", "vec_env", "action_type", "trainer_speedups", "torch_threads")
    raw.update({k: v for k, v in config.items() if k not in skip})
    settings, kwargs = prepare_hyperparams(raw, "ppo")
    env_kwargs = {"action_type": action_type}  # the env stack as agents.train builds it
    venv, _, _ = make_training_venv("ppo", settings, kwargs, config["n_envs"], seed, env_kwargs, config["vec_env"])
    speedups = bool(config.get("trainer_speedups"))
    if speedups:  # as agents.train builds and trains it
        model = make_model("ppo", settings["policy"], venv, seed, kwargs)
    else:  # plain SB3
        model = PPO(settings["policy"], venv, seed=seed, device="cpu", verbose=0, **kwargs)
    split = {"collect_rollouts": 0.0, "train": 0.0}

    def timed(name: str) -> Any:
        method = getattr(model, name)

        def call(*args: Any, **kw: Any) -> Any:
            c = time.process_time()
            try:
                return method(*args, **kw)
            finally:
                split[name] += time.process_time() - c

        return call

    cloning, warm_s = None, 0.0
    if settings["imitation"] is not None:
        from agents.imitation import warm_start

        w0 = time.perf_counter()
        _, cloning = warm_start(model, venv, settings["imitation"], seed)
        warm_s = time.perf_counter() - w0
    model.collect_rollouts = timed("collect_rollouts")  # instance attributes: PPO itself is untouched
    model.train = timed("train")
    t0, c0 = time.perf_counter(), time.process_time()
    with learning_speedups(model) if speedups else contextlib.nullcontext():
        model.learn(total_timesteps=steps, callback=cloning)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    n = model.num_timesteps
    venv.close()
    return n / wall, n / cpu, split["collect_rollouts"] / n, split["train"] / n, warm_s


def main(argv: list[str] | None = None) -> int:
    """Alternate the two configurations for ``--rounds`` rounds and write the tables."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rounds", type=int, default=3, help="rounds of every configuration, alternating (default 3)")
    p.add_argument("--steps", type=int, default=262_144, help="env steps per measurement (default 262144)")
    p.add_argument("--quick", action="store_true", help="1 round x 16384 steps")
    p.add_argument("--out", default=str(RESULTS), help="results folder (default benchmarks/results)")
    p.add_argument(
        "--variant",
        action="append",
        default=[],
        metavar="NAME=JSON",
        help='also measure the shipped continuous entry (or with "action_type": "discrete" the discrete one) '
        "with these keys replaced (repeatable)",
    )
    p.add_argument(
        "--torch-threads",
        type=int,
        default=None,
        help="torch threads of every configuration (default: each its own, as it trained: the shipped entries "
        "their torch_threads as lorentz-gym train gives them, the earlier configurations 1)",
    )
    args = p.parse_args(argv)
    from agents.learned_hparams import MAX_TORCH_THREADS

    rounds, steps = (1, 16_384) if args.quick else (args.rounds, args.steps)
    if rounds < 1 or steps < 16_384:
        print("training_throughput.py: error: --rounds must be >= 1 and --steps >= 16384", file=sys.stderr)
        return 2
    if args.torch_threads is not None and not 1 <= args.torch_threads <= MAX_TORCH_THREADS:
        print(
            f"training_throughput.py: error: --torch-threads must be in [1, {MAX_TORCH_THREADS}], "
            f"got {args.torch_threads}",
            file=sys.stderr,
        )
        return 2
    configs = _configs()
    try:
        for text in args.variant:
            name, cfg = parse_variant(text, configs["shipped"], configs["shipped-discrete"])
            if name in configs:
                raise ValueError(f"--variant {name}: the name is taken (taken: {', '.join(configs)})")
            configs[name] = cfg
    except ValueError as exc:
        print(f"training_throughput.py: error: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results: dict[str, list[float]] = {name: [] for name in configs}
    cpu_results: dict[str, list[float]] = {name: [] for name in configs}
    rollout_us: dict[str, list[float]] = {name: [] for name in configs}
    update_us: dict[str, list[float]] = {name: [] for name in configs}
    warm_starts: dict[str, list[float]] = {name: [] for name in configs}
    loads: list[float] = [os.getloadavg()[0]]
    for r in range(rounds):
        for name, cfg in configs.items():
            sps, cps, roll, upd, warm_s = measure(cfg, steps, threads=args.torch_threads)
            results[name].append(sps)
            cpu_results[name].append(cps)
            rollout_us[name].append(1e6 * roll)
            update_us[name].append(1e6 * upd)
            warm_starts[name].append(warm_s)
            loads.append(os.getloadavg()[0])
            print(f"round {r + 1}/{rounds} {name:>8}: {sps:,.0f} steps/s, {cps:,.0f} steps/CPU s", flush=True)
    med = {name: statistics.median(v) for name, v in results.items()}
    cpu_med = {name: statistics.median(v) for name, v in cpu_results.items()}
    roll_med = {name: statistics.median(v) for name, v in rollout_us.items()}
    upd_med = {name: statistics.median(v) for name, v in update_us.items()}
    ratio = med["shipped"] / med["previous"]
    cpu_ratio = cpu_med["shipped"] / cpu_med["previous"]
    # each round's own ratio (the round's two measurements run one after the other, seconds apart)
    round_ratios = [s / p for s, p in zip(results["shipped"], results["previous"], strict=True)]
    cpu_round_ratios = [s / p for s, p in zip(cpu_results["shipped"], cpu_results["previous"], strict=True)]
    doc = {
        "command": shlex.join(
            ["python", "benchmarks/training_throughput.py", *(sys.argv[1:] if argv is None else argv)]
        ),
        "steps_per_measurement": steps,
        "rounds": rounds,
        "torch_threads": args.torch_threads,
        "configs": configs,
        "torch_threads_per_config": {name: config_threads(cfg, args.torch_threads) for name, cfg in configs.items()},
        "steps_per_second": results,
        "median_steps_per_second": med,
        "steps_per_cpu_second": cpu_results,
        "median_steps_per_cpu_second": cpu_med,
        "rollout_cpu_us_per_step": rollout_us,
        "update_cpu_us_per_step": update_us,
        "median_rollout_cpu_us_per_step": roll_med,
        "median_update_cpu_us_per_step": upd_med,
        "warm_start_wall_s": warm_starts,
        "ratio_shipped_over_previous": ratio,
        "ratio_shipped_over_previous_per_round": round_ratios,
        "cpu_ratio_shipped_over_previous_per_round": cpu_round_ratios,
        "ratio_shipped_over_batched_64": med["shipped"] / med["batched-64"],
        "cpu_ratio_shipped_over_previous": cpu_ratio,
        "cpu_ratio_shipped_over_batched_64": cpu_med["shipped"] / cpu_med["batched-64"],
        "cpu_ratio_shipped_discrete_over_previous": cpu_med["shipped-discrete"] / cpu_med["previous"],
        "ratio_round_4_over_previous": med["round-4"] / med["previous"],
        "cpu_ratio_round_4_over_previous": cpu_med["round-4"] / cpu_med["previous"],
        "ratio_round_10_over_previous": med["round-10"] / med["previous"],
        "cpu_ratio_round_10_over_previous": cpu_med["round-10"] / cpu_med["previous"],
        "ratio_shipped_plain_sb3_over_previous": med["shipped-plain-sb3"] / med["previous"],
        "ratio_shipped_1_thread_over_previous": med["shipped-1-thread"] / med["previous"],
        "cpu_ratio_shipped_1_thread_over_previous": cpu_med["shipped-1-thread"] / cpu_med["previous"],
        "ratio_shipped_over_shipped_1_thread": med["shipped"] / med["shipped-1-thread"],
        "cpu_ratio_shipped_plain_sb3_over_previous": cpu_med["shipped-plain-sb3"] / cpu_med["previous"],
        "machine": {
            "platform": platform.platform(),
            "cpu_count": os.cpu_count(),
            "load_average_1m_at_end": os.getloadavg()[0],
            "load_average_1m_range": [min(loads), max(loads)],
        },
    }
    (out / "training-throughput.json").write_text(json.dumps(doc, indent=1) + "\n")
    lines = [
        "# PPO training throughput: earlier PPO configurations vs the shipped one",
        "",
        f"Written by `{doc['command']}`; {rounds} alternating rounds of {steps:,} env steps of `PPO.learn` each",
        "(rollouts + updates, no evaluations), continuous actions unless named, torch on "
        + (
            f"{args.torch_threads} thread{'s' if args.torch_threads > 1 else ''} for every configuration"
            if args.torch_threads
            else "each configuration's own threads (column *threads*: the shipped entries as lorentz-gym train "
            "gives them, the earlier ones 1, as they trained)"
        )
        + f"; {os.cpu_count()} CPU cores",
        f"shared with other jobs (1-minute load average {min(loads):.1f}-{max(loads):.1f} during the run, "
        f"{doc['machine']['load_average_1m_at_end']:.1f} at the end).",
        "Steps per CPU s: env steps / CPU seconds of the training process (`time.process_time`), which",
        "depends much less on the other jobs than wall time does; on two threads it counts both threads' CPU",
        "time (the second one's waiting too), so there it is lower than the wall-time rate.",
        "",
        "| configuration | VecEnv | SB3 | threads | n_envs | n_steps | minibatch | epochs | network "
        "| DP demonstrations | steps/s per round | median steps/s | steps per CPU s per round "
        "| median steps per CPU s |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, cfg in configs.items():
        venv = "DummyVecEnv (16 gym.make)" if cfg["vec_env"] == "dummy" else "lorentz_gym.make_sb3_vec_env"
        per = ", ".join(f"{v:,.0f}" for v in results[name])
        cpu_per = ", ".join(f"{v:,.0f}" for v in cpu_results[name])
        lines.append(
            f"| {name} | {venv} | {'as lorentz-gym train' if cfg.get('trainer_speedups') else 'plain'} "
            f"| {doc['torch_threads_per_config'][name]} | {cfg['n_envs']} | {cfg['n_steps']} | {cfg['batch_size']} "
            f"| {cfg['n_epochs']} "
            f"| {_net(cfg['policy_kwargs'])} | {'yes' if cfg.get('imitation') is not None else 'no'} "
            f"| {per} | **{med[name]:,.0f}** | {cpu_per} | **{cpu_med[name]:,.0f}** |"
        )
    demos = [name for name, cfg in configs.items() if cfg.get("imitation") is not None]
    if demos:
        lines += [
            "",
            "*DP demonstrations* (`agents.imitation`): the configuration trains as `lorentz-gym train` does with its "
            "`imitation` entry, the cloning beside PPO inside the timed `learn` (in the rollout column below) and the "
            "warm start before it, timed apart as a fixed cost per run (the teacher's demonstration steps and the "
            "clone's fit; the DP bank from the disk cache): "
            + "; ".join(
                f"{name} {statistics.median(warm_starts[name]):.1f} s (rounds: "
                + ", ".join(f"{v:.1f}" for v in warm_starts[name])
                + ")"
                for name in demos
            )
            + ".",
        ]
    lines += [
        "",
        f"Ratio of the medians, shipped / previous: **{ratio:.1f}x** in wall time, {cpu_ratio:.1f}x in CPU "
        f"time; shipped-1-thread (the shipped recipe on {doc['torch_threads_per_config']['shipped-1-thread']} torch "
        "thread(s), as previous) / previous: "
        f"**{doc['ratio_shipped_1_thread_over_previous']:.1f}x** wall, "
        f"{doc['cpu_ratio_shipped_1_thread_over_previous']:.1f}x CPU; shipped / shipped-1-thread: "
        f"{doc['ratio_shipped_over_shipped_1_thread']:.2f}x wall; shipped / batched-64: "
        f"{doc['ratio_shipped_over_batched_64']:.1f}x wall, "
        f"{doc['cpu_ratio_shipped_over_batched_64']:.1f}x CPU; shipped-discrete / previous: "
        f"{med['shipped-discrete'] / med['previous']:.1f}x wall, "
        f"{doc['cpu_ratio_shipped_discrete_over_previous']:.1f}x CPU; round-4 (shipped before round 6) / previous: "
        f"{doc['ratio_round_4_over_previous']:.1f}x wall, {doc['cpu_ratio_round_4_over_previous']:.1f}x CPU; "
        f"round-10 (shipped in rounds 10-17) / previous: {doc['ratio_round_10_over_previous']:.1f}x wall, "
        f"{doc['cpu_ratio_round_10_over_previous']:.1f}x CPU; shipped-plain-sb3 (the shipped recipe on SB3's own "
        f"rollout buffer and distribution checks) / previous: {doc['ratio_shipped_plain_sb3_over_previous']:.1f}x "
        f"wall, {doc['cpu_ratio_shipped_plain_sb3_over_previous']:.1f}x CPU.",
        "",
        "Shipped / previous in each round (wall time): "
        + ", ".join(f"{x:.2f}x" for x in round_ratios)
        + f" (range {min(round_ratios):.2f}-{max(round_ratios):.2f}x); in CPU time: "
        + ", ".join(f"{x:.2f}x" for x in cpu_round_ratios)
        + ".",
        "",
        "Per sample the configurations differ in update compute as well as env stepping: gradient steps",
        "per 1 000 env steps = epochs / minibatch x 1 000: "
        + ", ".join(f"{n} {1000 * c['n_epochs'] / c['batch_size']:.1f}" for n, c in configs.items())
        + ".",
        "The update's compute grows with the passes over each sample (the epochs) more than with the number",
        "of minibatches: a smaller minibatch adds per-step overhead, not arithmetic.",
        "",
        "## Where the CPU goes",
        "",
        "CPU microseconds per env step in `collect_rollouts` (env stepping, policy forward, VecNormalize,",
        "the buffer) and in `train` (the PPO updates), medians over the rounds; *update-bound* is the",
        "steps per CPU s the configuration would reach if collecting rollouts cost nothing, and its ratio",
        "to previous's measured steps per CPU s.",
        "",
        "| configuration | rollout µs/step | update µs/step | update share | update-bound steps per CPU s | "
        "update-bound / previous |",
        "|---|---|---|---|---|---|",
    ]
    for name in configs:
        r, u = roll_med[name], upd_med[name]
        bound = 1e6 / u if u > 0 else float("inf")
        lines.append(
            f"| {name} | {r:.1f} | {u:.1f} | {u / (r + u):.0%} | {bound:,.0f} | {bound / cpu_med['previous']:.1f}x |"
        )
    target_us = 1e6 / (10 * cpu_med["previous"])
    one = "shipped-1-thread"  # the CPU budget on one thread, as previous ran
    lines += [
        "",
        f"Ten times previous's steps per CPU s is {10 * cpu_med['previous']:,.0f}: {target_us:.1f} CPU µs per env "
        f"step for rollouts and updates together. The shipped recipe on {doc['torch_threads_per_config'][one]} "
        f"thread(s) takes {roll_med[one]:.1f} µs in "
        f"rollouts and {upd_med[one]:.1f} µs in updates per step "
        f"({(roll_med[one] + upd_med[one]) * 1e-6 * 10 * cpu_med['previous']:.2f}x that budget; its second "
        "thread buys wall time, not CPU time); "
        f"round-10's updates alone took {upd_med['round-10']:.1f} µs "
        f"({upd_med['round-10'] * 1e-6 * 10 * cpu_med['previous']:.1f}x): a 10x recipe does a few passes over "
        "each sample (agents/README.md, rounds 11 and 18).",
        "",
    ]
    (out / "training-throughput.md").write_text("\n".join(lines))
    print(f"ratio shipped / previous {ratio:.1f}x wall, {cpu_ratio:.1f}x CPU; wrote {out}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
