"""Train the PPO agents of ``LorentzPendulumEccentric-v0`` (shipped as ``agents/trained/ppo-eccentric-*``).

Usage::

    python benchmarks/eccentric_train.py --action-type continuous|discrete [--timesteps N] [--seed S]
        [--eccentricity E] [--out DIR] [--eval-freq N] [--eval-episodes N] [--final-episodes N]
        [--backend reference|numba] [--no-progress-bar]

``lorentz-gym train`` is LorentzPendulum-v0's trainer; this script is the same recipe on the
eccentric env: SB3 PPO with the Zoo-format entry ``LorentzPendulumEccentric-v0`` /
``LorentzPendulumEccentricDiscrete-v0`` of ``agents/hyperparams/ppo.yml`` (the fast batched recipe,
256 envs on :func:`lorentz_gym.make_sb3_eccentric_vec_env`), built and trained as ``agents.train``
does (:func:`agents.train.make_model` and :func:`agents.sb3_speedups.learning_speedups`, bit-identical
to plain SB3), torch on the entry's ``torch_threads`` (none set: one thread), a periodic
deterministic evaluation on held-out seeded episodes of the eccentric env through the project's
one success rule (:func:`agents.learned_eval.evaluate_policy_success`), the best checkpoint
shipped. It writes, into ``--out`` (default ``agents/trained``), the files
:func:`agents.learned.trained_paths` names with ``family="eccentric"``: ``ppo-eccentric-TYPE.zip``,
``.vecnormalize.npz`` (plain arrays) and ``.manifest.json`` (command, seed, versions, hyperparameters,
evaluations, SHA-256 of the files), so that ``agents.make_policy("ppo", env)`` loads them on a
``LorentzPendulumEccentric-v0`` env.
"""

from __future__ import annotations

import argparse
import json
import shlex
import shutil
import sys
import time
from pathlib import Path
from typing import Any

from agents.learned import load_learned_policy_from_files, trained_paths
from agents.learned_eval import FINAL_EVAL_SEED, evaluate_policy_success, summary
from agents.learned_hparams import activation_name, hyperparams_path, parse_override, prepare_hyperparams
from agents.sb3_speedups import learning_speedups
from agents.train import (
    _best_checkpoint,
    _file_records,
    _git_state,
    _jsonable,
    _make_eval_callback,
    _self_check,
    _StatsOnly,
    _versions,
    _zero,
    make_model,
)
from lorentz_gym import ECCENTRIC_DISCRETE_ENV_ID, ECCENTRIC_ENV_ID
from lorentz_gym.eccentric import DEFAULT_ECCENTRICITY, ECC_OBS_DIM, EccentricConfig

__all__ = ["ECC_ENV_IDS", "load_eccentric_hyperparams", "train_eccentric"]

#: action_type -> the env id keying its entry in agents/hyperparams/ppo.yml
ECC_ENV_IDS = {"continuous": ECCENTRIC_ENV_ID, "discrete": ECCENTRIC_DISCRETE_ENV_ID}


def load_eccentric_hyperparams(action_type: str, path: str | Path | None = None) -> dict[str, Any]:
    """The raw Zoo-format PPO entry of the eccentric env id for ``action_type`` (``ValueError`` if absent)."""
    import yaml

    if action_type not in ECC_ENV_IDS:
        raise ValueError(f"action_type must be one of {sorted(ECC_ENV_IDS)}, got {action_type!r}")
    path = Path(path) if path is not None else hyperparams_path("ppo")
    with open(path, encoding="utf-8") as f:
        data = yaml.safe_load(f)
    key = ECC_ENV_IDS[action_type]
    if not isinstance(data, dict) or not isinstance(data.get(key), dict):
        raise ValueError(f"hyperparams {path}: no entry {key!r}")
    return dict(data[key])


def train_eccentric(
    action_type: str,
    timesteps: int | None = None,
    seed: int = 0,
    eccentricity: float = DEFAULT_ECCENTRICITY,
    out_dir: str | Path = "agents/trained",
    log_dir: str | Path | None = None,
    eval_freq: int = 250_000,
    n_eval_episodes: int = 100,
    n_final_episodes: int = 200,
    backend: str = "reference",
    progress_bar: bool = True,
    command: str | None = None,
    overrides: tuple[str, ...] = (),
) -> dict[str, Any]:
    """Train PPO on ``LorentzPendulumEccentric-v0`` at ``eccentricity``; write the agent files, return the manifest."""
    env_kwargs: dict[str, Any] = {"action_type": action_type, "eccentricity": float(eccentricity)}
    cfg = EccentricConfig.from_kwargs(**env_kwargs)  # validates before any work
    for name, value in (("eval_freq", eval_freq), ("n_eval_episodes", n_eval_episodes)):
        if int(value) < 1:
            raise ValueError(f"{name} must be >= 1, got {value!r}")
    raw = load_eccentric_hyperparams(action_type)
    for text in overrides:  # KEY=VALUE, a YAML value (as lorentz-gym train --hp)
        key, value = parse_override(text)
        raw[key] = value
    settings, algo_kwargs = prepare_hyperparams(raw, "ppo", n_actions=1)
    n_envs = int(settings["n_envs"])
    total = int(timesteps if timesteps is not None else settings["n_timesteps"])
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = trained_paths("ppo", action_type, out, family="eccentric")
    default_logs = Path("runs") / "train-logs" / f"ppo-eccentric-{action_type}-s{seed}"
    logs = Path(log_dir) if log_dir is not None else default_logs
    best_dir = logs / "best"
    shutil.rmtree(best_dir, ignore_errors=True)
    best_dir.mkdir(parents=True, exist_ok=True)

    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from agents.train import training_torch_threads
    from lorentz_gym import make_sb3_eccentric_vec_env

    threads = training_torch_threads(None, settings["torch_threads"])  # the entry's torch_threads, else 1
    torch.set_num_threads(threads)
    set_random_seed(seed)
    git_state = _git_state()
    venv: Any = VecMonitor(make_sb3_eccentric_vec_env(n_envs, seed=seed, backend=backend, **env_kwargs))
    venv.action_space.seed(seed)
    vec_normalize = None
    if settings["normalize"] is not None:
        venv = vec_normalize = VecNormalize(venv, **settings["normalize"])
    model = make_model("ppo", settings["policy"], venv, seed, algo_kwargs)  # as agents.train builds it

    def evaluate(predict: Any, n: int, first_seed: int) -> dict[str, Any]:
        return evaluate_policy_success(predict, env_kwargs, n, first_seed, batch=n, env_id=ECCENTRIC_ENV_ID)

    callback = _make_eval_callback(
        eval_freq, n_eval_episodes, env_kwargs, best_dir, verbose=True, env_id=ECCENTRIC_ENV_ID
    )
    print(
        f"training PPO ({action_type}) on {ECCENTRIC_ENV_ID} e={eccentricity}: {total} steps, seed {seed}", flush=True
    )
    t0 = time.time()
    with learning_speedups(model):  # bit-identical, as in agents.train
        model.learn(total_timesteps=total, callback=callback, progress_bar=progress_bar)
    train_wall = time.time() - t0 - callback.eval_wall_s
    if not callback.history or callback.history[-1]["timesteps"] != model.num_timesteps:
        callback.run_eval()
    venv.close()

    shutil.copyfile(best_dir / "best_model.zip", paths["model"])
    if vec_normalize is not None:
        shutil.copyfile(best_dir / "best_obs_stats.npz", paths["vecnormalize"])
    files = _file_records(paths)
    if command is None:
        command = "python benchmarks/eccentric_train.py " + shlex.join(sys.argv[1:])
    manifest: dict[str, Any] = {
        "algo": "ppo",
        "env_id": ECCENTRIC_ENV_ID,
        "hyperparams_key": ECC_ENV_IDS[action_type],
        "hyperparams_file": str(hyperparams_path("ppo")),
        "action_type": action_type,
        "observation_shape": [ECC_OBS_DIM],
        "n_actions": len(cfg.env.alpha_levels) if action_type == "discrete" else 1,
        "activation": activation_name(algo_kwargs.get("policy_kwargs"), "ppo"),
        "env_kwargs": env_kwargs,
        "command": command,
        "seed": seed,
        "n_envs": n_envs,
        "timesteps_requested": total,
        "timesteps_trained": int(model.num_timesteps),
        "train_wall_time_s": round(train_wall, 1),
        "periodic_eval_wall_time_s": round(callback.eval_wall_s, 1),
        "steps_per_second": round(model.num_timesteps / max(train_wall, 1e-9), 1),
        "vec_env": f"lorentz_gym.make_sb3_eccentric_vec_env ({backend} backend)",
        "hyperparams": raw,
        "hyperparams_overrides": list(overrides),
        "normalize": settings["normalize"],
        "best_checkpoint": _best_checkpoint(callback, n_eval_episodes),
        "periodic_eval": callback.history,
        "versions": _versions(),
        "git": git_state,
        "torch_threads": threads,
        "files": files,
    }
    paths["manifest"].write_text(json.dumps(_jsonable(manifest), indent=2) + "\n")

    shipped = load_learned_policy_from_files(
        paths["model"], paths["vecnormalize"] if vec_normalize is not None else None, paths["manifest"]
    )
    custom = {"learning_rate": 0.0, "lr_schedule": _zero, "clip_range": _zero}
    best = PPO.load(best_dir / "best_model.zip", device="cpu", custom_objects=custom)
    gap = _self_check(best, _StatsOnly(shipped) if vec_normalize is not None else None, shipped, action_type)
    if gap > (1e-4 if action_type == "continuous" else 0.02):
        raise RuntimeError(f"the numpy policy differs from SB3's on random observations ({gap})")
    final = evaluate(lambda o: shipped.predict(o)[0], n_final_episodes, FINAL_EVAL_SEED)
    manifest["numpy_vs_sb3_action_difference"] = gap
    manifest["final_eval"] = {
        "description": (
            f"deterministic policy on {n_final_episodes} held-out episodes of {ECCENTRIC_ENV_ID} at "
            f"eccentricity {eccentricity} (default start/target/true-anomaly distribution), episode i reset "
            f"with seed {FINAL_EVAL_SEED} + i; success = captured and held to the episode's end"
        ),
        **summary(final),
    }
    paths["manifest"].write_text(json.dumps(_jsonable(manifest), indent=2) + "\n")
    fe = manifest["final_eval"]
    print(
        f"final held-out eval ({n_final_episodes} episodes): success={fe['success_rate']:.3f}  "
        f"median capture={fe['median_capture_time_s']:.0f}s  train wall {train_wall:.0f}s "
        f"({manifest['steps_per_second']:.0f} steps/s); wrote {paths['model']}",
        flush=True,
    )
    return _jsonable(manifest)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--action-type", choices=sorted(ECC_ENV_IDS), required=True)
    p.add_argument("--timesteps", type=int, default=None, help="env steps (default: the YAML's n_timesteps)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--eccentricity", type=float, default=DEFAULT_ECCENTRICITY)
    p.add_argument("--out", default="agents/trained")
    p.add_argument("--log-dir", default=None)
    p.add_argument("--eval-freq", type=int, default=250_000)
    p.add_argument("--eval-episodes", type=int, default=100)
    p.add_argument("--final-episodes", type=int, default=200)
    p.add_argument("--backend", choices=("reference", "numba"), default="reference")
    p.add_argument("--hp", action="append", default=[], metavar="KEY=VALUE", help="override a YAML hyperparameter")
    p.add_argument("--no-progress-bar", action="store_true")
    args = p.parse_args(argv)
    if args.timesteps is not None and args.timesteps < 1:
        p.error("--timesteps must be >= 1")
    command = "python benchmarks/eccentric_train.py " + shlex.join(list(argv) if argv is not None else sys.argv[1:])
    try:
        train_eccentric(
            args.action_type,
            args.timesteps,
            args.seed,
            args.eccentricity,
            args.out,
            args.log_dir,
            args.eval_freq,
            args.eval_episodes,
            args.final_episodes,
            args.backend,
            not args.no_progress_bar,
            command,
            tuple(args.hp),
        )
    except ValueError as exc:
        print(f"eccentric_train: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
