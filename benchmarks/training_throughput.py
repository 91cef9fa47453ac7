"""PPO training throughput: the previous shipped configuration against the batched one, side by side.

Usage::

    python benchmarks/training_throughput.py              # 3 rounds x 32 768 steps each, writes the results
    python benchmarks/training_throughput.py --quick      # 1 round x 8 192 steps (a smoke run)

*Previous* is how the PPO agents were trained before issue 12: SB3's ``DummyVecEnv`` of 16
``gym.make`` envs (``stable_baselines3.make_vec_env``), ``n_steps`` 512, minibatch 512, 10 epochs
(160 gradient steps per 8 192 samples). *Batched* is ``agents/hyperparams/ppo.yml`` as shipped
now: ``lorentz_gym.make_sb3_vec_env`` (numpy backend), its ``n_envs``/``n_steps``/``batch_size``/
``n_epochs``. *Batched-fast* is issue 12's untuned setting (256 envs x 32 steps, minibatch 4 096,
5 epochs), which learns worse (agents/README.md) and shows what the update compute costs. All:
VecNormalize of observations and rewards, the same 64-64 tanh networks, torch on one thread, no
evaluations; steps/s = env steps / wall time of ``model.learn`` (rollouts and updates). The rounds
alternate (previous, batched, batched-fast, previous, ...) so a load change on a shared machine
hits all; the tables give every round and the medians. Writes
``benchmarks/results/training-throughput.md`` and ``.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

RESULTS = ROOT / "benchmarks" / "results"
PREVIOUS = {"n_envs": 16, "n_steps": 512, "batch_size": 512, "n_epochs": 10, "vec_env": "dummy"}
#: issue 12's untuned batched setting: half the epochs (half the update compute per sample); it
#: plateaued at 56-60% success (agents/README.md), so it is measured for the trade-off, not shipped
FAST = {"n_envs": 256, "n_steps": 32, "batch_size": 4096, "n_epochs": 5, "vec_env": "native-numpy"}


def _configs() -> dict[str, dict[str, Any]]:
    from agents.learned_hparams import load_hyperparams, prepare_hyperparams

    raw = load_hyperparams("ppo", "continuous")
    settings, kwargs = prepare_hyperparams(raw, "ppo")
    batched = {
        "n_envs": settings["n_envs"],
        "n_steps": kwargs["n_steps"],
        "batch_size": kwargs["batch_size"],
        "n_epochs": kwargs["n_epochs"],
        "vec_env": "native-numpy",
    }
    return {"previous": PREVIOUS, "batched": batched, "batched-fast": FAST}


def measure(config: dict[str, Any], steps: int, seed: int = 0) -> float:
    """Env steps per second of ``PPO.learn`` for ``steps`` env steps with ``config``."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.learned_hparams import load_hyperparams, prepare_hyperparams
    from agents.train import make_train_vec_env

    torch.set_num_threads(1)
    raw = load_hyperparams("ppo", "continuous")
    settings, kwargs = prepare_hyperparams(raw, "ppo")
    kwargs.update({k: config[k] for k in ("n_steps", "batch_size", "n_epochs")})
    venv, _ = make_train_vec_env(config["n_envs"], seed, {"action_type": "continuous"}, config["vec_env"])
    venv = VecNormalize(venv, **settings["normalize"])
    model = PPO(settings["policy"], venv, seed=seed, device="cpu", verbose=0, **kwargs)
    t0 = time.perf_counter()
    model.learn(total_timesteps=steps)
    wall = time.perf_counter() - t0
    n = model.num_timesteps
    venv.close()
    return n / wall


def main(argv: list[str] | None = None) -> int:
    """Alternate the two configurations for ``--rounds`` rounds and write the tables."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rounds", type=int, default=3, help="rounds of (previous, batched, batched-fast) (default 3)")
    p.add_argument("--steps", type=int, default=32_768, help="env steps per measurement (default 32768)")
    p.add_argument("--quick", action="store_true", help="1 round x 8192 steps")
    p.add_argument("--out", default=str(RESULTS), help="results folder (default benchmarks/results)")
    args = p.parse_args(argv)
    rounds, steps = (1, 8_192) if args.quick else (args.rounds, args.steps)
    if rounds < 1 or steps < 8192:
        print("training_throughput.py: error: --rounds must be >= 1 and --steps >= 8192", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    configs = _configs()
    results: dict[str, list[float]] = {name: [] for name in configs}
    for r in range(rounds):
        for name, cfg in configs.items():
            sps = measure(cfg, steps)
            results[name].append(sps)
            print(f"round {r + 1}/{rounds} {name:>8}: {sps:,.0f} steps/s", flush=True)
    med = {name: statistics.median(v) for name, v in results.items()}
    ratio = med["batched"] / med["previous"]
    doc = {
        "command": " ".join(["python benchmarks/training_throughput.py", *(sys.argv[1:] if argv is None else argv)]),
        "steps_per_measurement": steps,
        "rounds": rounds,
        "configs": configs,
        "steps_per_second": results,
        "median_steps_per_second": med,
        "ratio_batched_over_previous": ratio,
        "machine": {
            "platform": platform.platform(),
            "cpu_count": os.cpu_count(),
            "load_average_1m_at_end": os.getloadavg()[0],
        },
    }
    (out / "training-throughput.json").write_text(json.dumps(doc, indent=1) + "\n")
    lines = [
        "# PPO training throughput: previous shipped configuration vs batched",
        "",
        f"Written by `{doc['command']}`; {rounds} alternating rounds of {steps:,} env steps of `PPO.learn` each",
        f"(rollouts + updates, no evaluations), continuous actions, torch on 1 thread; {os.cpu_count()} CPU cores",
        f"shared with other jobs (1-minute load average at the end: {doc['machine']['load_average_1m_at_end']:.1f}).",
        "",
        "| configuration | VecEnv | n_envs | n_steps | minibatch | epochs | steps/s per round | median steps/s |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, cfg in configs.items():
        venv = "DummyVecEnv (16 gym.make)" if cfg["vec_env"] == "dummy" else "lorentz_gym.make_sb3_vec_env"
        per = ", ".join(f"{v:,.0f}" for v in results[name])
        lines.append(
            f"| {name} | {venv} | {cfg['n_envs']} | {cfg['n_steps']} | {cfg['batch_size']} | {cfg['n_epochs']} "
            f"| {per} | **{med[name]:,.0f}** |"
        )
    fast = med["batched-fast"] / med["previous"]
    doc["ratio_batched_fast_over_previous"] = fast
    (out / "training-throughput.json").write_text(json.dumps(doc, indent=1) + "\n")
    lines += [
        "",
        f"Ratio of the medians, batched / previous: **{ratio:.1f}x**; batched-fast / previous: **{fast:.1f}x**.",
        "",
        "All three do 8 192 env steps per PPO update; previous and batched also do the same update compute",
        "(10 epochs over 8 192 samples), so their ratio is the env stepping and per-call overhead; batched-fast",
        "halves the epochs.",
        "",
    ]
    (out / "training-throughput.md").write_text("\n".join(lines))
    print(f"ratio {ratio:.1f}x (fast {fast:.1f}x); wrote {out / 'training-throughput.md'}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
