"""Train the learned baselines (Stable-Baselines3 PPO, A2C, SAC, TD3, DQN) on LorentzPendulum-v0.

::

    lorentz-gym train --algo ppo|a2c|sac|td3|dqn --action-type continuous|discrete [--timesteps N]
                      [--seed S] [--n-envs N] [--out DIR] [--log-dir DIR] [--eval-freq N]
                      [--hyperparams FILE] [--hp KEY=VALUE] [--vec-env auto|native|native-numpy|dummy]
                      [--torch-threads N]
    python -m agents.train ...   (the same)

SAC and TD3 take continuous actions only, DQN discrete only (``ValueError`` naming the supported
pairs otherwise). The hyperparameters come from ``agents/hyperparams/<algo>.yml`` in RL Baselines3
Zoo's format (:mod:`agents.learned_hparams`). Training runs on the batched SB3 adapter
:func:`lorentz_gym.make_sb3_vec_env` by default (``--vec-env dummy``: SB3's DummyVecEnv).

The run writes, into ``--out`` (:func:`agents.learned.trained_paths`):

* ``<algo>-<action_type>.zip``: the SB3 model (the best checkpoint of the periodic evaluation),
* ``<algo>-<action_type>.vecnormalize.npz``: its VecNormalize observation statistics as plain
  arrays (when the YAML normalizes),
* ``<algo>-<action_type>.manifest.json``: the exact command, versions, seed, timesteps, wall time,
  steps/s, hyperparameters, every periodic evaluation, the final evaluation on a held-out seeded
  draw of episodes and the SHA-256 of the other files (checked when the agent is loaded).

Success is the task's one rule (:func:`agents.evaluate.capture_step`): the satellite comes within
``success_tolerance`` and stays there until the end of the 400-step episode.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import shlex
import shutil
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

import lorentz_gym
from agents.checks import require_integers
from agents.learned import ALGOS, check_algo_action_type, sha256_of, trained_paths, write_obs_stats
from agents.learned_eval import FINAL_EVAL_SEED, PERIODIC_EVAL_SEED, evaluate_policy_success, summary
from agents.learned_hparams import (
    ENV_IDS,
    activation_name,
    check_torch_threads,
    hyperparams_path,
    load_hyperparams,
    parse_override,
    prepare_hyperparams,
)
from lorentz_gym import DISCRETE_ENV_ID, ENV_ID

__all__ = [
    "ALGOS",
    "DISCRETE_ENV_ID",
    "ENV_IDS",
    "FINAL_EVAL_SEED",
    "PERIODIC_EVAL_EPISODES",
    "PERIODIC_EVAL_SEED",
    "VEC_ENV_KINDS",
    "artifact_paths",
    "evaluate_policy_success",
    "load_hyperparams",
    "main",
    "make_train_vec_env",
    "prepare_hyperparams",
    "train",
]

VEC_ENV_KINDS = ("auto", "native", "native-numpy", "dummy")
#: episodes of each periodic (model-selection) evaluation: the shipped checkpoint is the best of these
#: evaluations, and with 100 episodes the success estimate has a standard error of ~2 points near 95%,
#: as large as the differences between late checkpoints; 300 cost ~1 s per evaluation (batched)
PERIODIC_EVAL_EPISODES = 300


def _algo_class(algo: str) -> Any:
    import stable_baselines3 as sb3

    return {"ppo": sb3.PPO, "a2c": sb3.A2C, "sac": sb3.SAC, "td3": sb3.TD3, "dqn": sb3.DQN}[algo]


def usable_cores() -> int:
    """CPU cores this process may run on (its affinity mask on Linux, else ``os.cpu_count()``)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def training_torch_threads(torch_threads: int | None, recipe_threads: int | None) -> int:
    """Torch threads of a training run: ``torch_threads`` when given (checked by :func:`check_torch_threads`),
    else the recipe's ``torch_threads`` setting (``recipe_threads``) but no more than :func:`usable_cores`, else 1.

    The thread count is a matter of speed: on one thread and on two, torch's matrix products and element-wise
    kernels give the same float32 values for the shipped continuous PPO recipe (its YAML asks for 2;
    ``tests/test_train_threads.py`` trains it both ways and compares the parameters bit for bit), but not for
    every recipe: a reduction of 32 768 elements or more, or a matrix product that the math library splits
    along its inner dimension, is summed in another order on two threads, so the other shipped recipes
    (discrete PPO, A2C, DQN measured) train to different last bits on two threads, and they keep one."""
    if torch_threads is not None:
        return check_torch_threads(torch_threads)
    if recipe_threads is not None:
        return min(check_torch_threads(recipe_threads), usable_cores())
    return 1


# -- environments --------------------------------------------------------------------------------
def make_train_vec_env(n_envs: int, seed: int, env_kwargs: dict[str, Any], kind: str = "auto") -> tuple[Any, str]:
    """The training VecEnv and its description; env i's first reset is seeded with ``seed + i``.

    ``kind``: "native" is lorentz_gym's batched SB3 adapter (:func:`lorentz_gym.make_sb3_vec_env`,
    wrapped in VecMonitor; numba backend when installed, compiled once per process), "native-numpy"
    the same adapter on its numpy backend (no compilation), "dummy" SB3's ``make_vec_env``
    (DummyVecEnv over ``gym.make`` with Monitor), "auto" native-numpy. Both simulate the same env;
    they draw episodes from different RNG streams.
    """
    if kind not in VEC_ENV_KINDS:
        raise ValueError(f"vec env kind must be one of {VEC_ENV_KINDS}, got {kind!r}")
    if kind == "auto":
        kind = "native-numpy"
    if kind in ("native", "native-numpy"):
        from stable_baselines3.common.vec_env import VecMonitor

        from lorentz_gym import make_sb3_vec_env

        extra = {"backend": "reference"} if kind == "native-numpy" else {}
        venv = VecMonitor(make_sb3_vec_env(n_envs, seed=seed, **env_kwargs, **extra))
        return venv, "lorentz_gym.make_sb3_vec_env" + (" (numpy backend)" if extra else "")
    from stable_baselines3.common.env_util import make_vec_env

    venv = make_vec_env(ENV_ID, n_envs=n_envs, seed=seed, env_kwargs={"disable_env_checker": True, **env_kwargs})
    return venv, "stable_baselines3.make_vec_env(DummyVecEnv over gym.make)"


def make_training_venv(
    algo: str,
    settings: dict[str, Any],
    algo_kwargs: dict[str, Any],
    n_envs: int,
    seed: int,
    env_kwargs: dict[str, Any],
    kind: str = "auto",
) -> tuple[Any, Any, str]:
    """The training VecEnv every trainer here builds from prepared hyperparameters (``settings``,
    ``algo_kwargs`` of :func:`agents.learned_hparams.prepare_hyperparams`): :func:`make_train_vec_env`, seeded
    with ``seed`` (its action space too), the ``vec_env_wrapper`` list (:func:`agents.curriculum.apply_wrapper`,
    with the algorithm's gamma) and VecNormalize when ``settings["normalize"]`` asks for it. Returns (venv, the
    VecNormalize or None, a description for the manifest)."""
    from stable_baselines3.common.vec_env import VecNormalize

    venv, described = make_train_vec_env(n_envs, seed, env_kwargs, kind)
    venv.seed(seed)
    venv.action_space.seed(seed)
    if settings["vec_env_wrapper"] is not None:
        from agents.curriculum import apply_wrapper

        venv, wrappers = apply_wrapper(venv, settings["vec_env_wrapper"], seed, gamma=algo_gamma(algo, algo_kwargs))
        described += f" + {wrappers}"
    vec_normalize = None
    if settings["normalize"] is not None:
        venv = vec_normalize = VecNormalize(venv, **settings["normalize"])
    return venv, vec_normalize, described


def make_model(
    algo: str,
    policy: str,
    venv: Any,
    seed: int,
    algo_kwargs: dict[str, Any],
    tensorboard_log: str | None = None,
) -> Any:
    """The SB3 model of ``algo`` that every trainer here builds (``agents.train``, the eccentric trainer, the
    throughput benchmark): CPU, silent, with :func:`agents.sb3_speedups.trainer_algo_defaults` (the
    torch-gathered rollout buffer of PPO and A2C) unless ``algo_kwargs`` names its own. Train it inside
    :func:`agents.sb3_speedups.learning_speedups`; both leave training bit-identical to plain SB3."""
    from agents.sb3_speedups import trainer_algo_defaults

    return _algo_class(algo)(
        policy,
        venv,
        seed=seed,
        device="cpu",
        verbose=0,
        tensorboard_log=tensorboard_log,
        **{**trainer_algo_defaults(algo), **algo_kwargs},
    )


# -- evaluation during training ------------------------------------------------------------------
def model_predictor(
    model: Any, vec_normalize: Any, observation_features: str | None = None, action_scale: float | None = None
) -> Callable[[np.ndarray], np.ndarray]:
    """Deterministic env actions of an SB3 ``model`` for a batch of the env's raw observations, as in training:
    the policy input features appended (:func:`agents.features.with_features`), then ``vec_normalize``'s
    observation transform (None: none); continuous actions through the policy output scale
    (:func:`agents.actions.scaled_action`; None: none)."""
    from agents.actions import scaled_action
    from agents.features import with_features

    def predict(obs: np.ndarray) -> np.ndarray:
        o = with_features(obs, observation_features) if observation_features is not None else obs
        o = vec_normalize.normalize_obs(o) if vec_normalize is not None else o
        action, _ = model.predict(o, deterministic=True)
        return action if action_scale is None else scaled_action(action, action_scale)

    return predict


def _save_checkpoint(model: Any, vec_normalize: Any, directory: Path) -> None:
    directory.mkdir(parents=True, exist_ok=True)
    model.save(directory / "best_model.zip")
    if vec_normalize is not None:
        rms = vec_normalize.obs_rms
        write_obs_stats(
            directory / "best_obs_stats.npz", rms.mean, rms.var, vec_normalize.clip_obs, vec_normalize.epsilon
        )


def _make_eval_callback(
    eval_freq: int,
    n_eval_episodes: int,
    env_kwargs: dict[str, Any],
    best_dir: Path,
    verbose: bool,
    on_eval: Callable[[dict[str, Any], Callable[[np.ndarray], np.ndarray]], None] | None = None,
    env_id: str = "LorentzPendulum-v0",
    observation_features: str | None = None,
    action_scale: float | None = None,
) -> Any:
    """The periodic evaluation callback of every trainer (``lorentz-gym train`` and the eccentric one):
    ``n_eval_episodes`` episodes of ``env_id`` with ``env_kwargs`` every ``eval_freq`` env steps, the best
    checkpoint (zip and observation statistics) in ``best_dir``; ``observation_features`` and ``action_scale``:
    the policy input features and output scale the model was trained with (:mod:`agents.features`,
    :mod:`agents.actions`)."""
    from stable_baselines3.common.callbacks import BaseCallback

    class SuccessEvalCallback(BaseCallback):
        """Every ``eval_freq`` env steps: deterministic evaluation, logging, best-model checkpoint.

        ``on_eval(row, predict)`` is called after each evaluation with the evaluated model's
        deterministic predictor of raw observations (:func:`model_predictor`; the learning curves and
        the tuner use it; its time counts as evaluation, not training; an exception it raises, e.g.
        ``optuna.TrialPruned``, ends the training run).
        """

        def __init__(self) -> None:
            super().__init__()
            self.best_success = -1.0
            self.best_timestep = 0
            self.history: list[dict[str, Any]] = []
            self._next = eval_freq
            self._t0 = time.perf_counter()
            self.eval_wall_s = 0.0

        def _on_training_start(self) -> None:
            self._t0 = time.perf_counter()

        def _on_step(self) -> bool:
            if self.num_timesteps >= self._next:
                while self._next <= self.num_timesteps:
                    self._next += eval_freq
                self.run_eval()
            return True

        def run_eval(self) -> None:
            t_eval = time.perf_counter()
            vn = self.model.get_vec_normalize_env()
            predict = model_predictor(self.model, vn, observation_features, action_scale)
            ev = evaluate_policy_success(predict, env_kwargs, n_eval_episodes, PERIODIC_EVAL_SEED, env_id=env_id)
            self.eval_wall_s += time.perf_counter() - t_eval
            row = {
                "timesteps": int(self.num_timesteps),
                "train_wall_time_s": round(time.perf_counter() - self._t0 - self.eval_wall_s, 2),
                **summary(ev),
            }
            self.history.append(row)
            for key in ("success_rate", "final_step_success_rate", "tumble_rate", "mean_return"):
                self.logger.record(f"eval/{key}", ev[key])
            if not math.isnan(ev["median_capture_time_s"]):
                self.logger.record("eval/median_capture_time_s", ev["median_capture_time_s"])
            better = ev["success_rate"] >= self.best_success  # ties: the later, longer-trained one
            if better:
                self.best_success = ev["success_rate"]
                self.best_timestep = int(self.num_timesteps)
                _save_checkpoint(self.model, vn, best_dir)
            if on_eval is not None:
                t_hook = time.perf_counter()
                on_eval(row, predict)
                self.eval_wall_s += time.perf_counter() - t_hook  # not training time either
            if verbose:
                print(
                    f"[eval] t={self.num_timesteps:>9d}  success(held)={ev['success_rate']:.3f}  "
                    f"last-step={ev['final_step_success_rate']:.3f}  tumble={ev['tumble_rate']:.3f}  "
                    f"capture={ev['median_capture_time_s']:.0f}s  return={ev['mean_return']:.1f}  "
                    f"wall={row['train_wall_time_s']:.0f}s" + ("  *best*" if better else ""),
                    flush=True,
                )

    return SuccessEvalCallback()


def _file_records(paths: dict[str, Path]) -> dict[str, dict[str, Any]]:
    """The manifest's ``files``: name, size and sha256 of every written agent file but the manifest."""
    return {
        name: {"path": p.name, "bytes": p.stat().st_size, "sha256": sha256_of(p)}
        for name, p in paths.items()
        if name != "manifest" and p.exists()
    }


def _best_checkpoint(callback: Any, n_eval_episodes: int) -> dict[str, Any]:
    """The manifest's ``best_checkpoint``: when the shipped checkpoint was taken and what it scored."""
    return {
        "timesteps": callback.best_timestep,
        "periodic_eval_success_rate": callback.best_success,
        "periodic_eval_episodes": n_eval_episodes,
        "periodic_eval_seed": PERIODIC_EVAL_SEED,
    }


# -- manifest helpers ----------------------------------------------------------------------------
def artifact_paths(out_dir: str | Path, action_type: str, algo: str = "ppo") -> dict[str, Path]:
    """Paths of the model zip, observation statistics and manifest of ``algo``/``action_type`` in ``out_dir``."""
    return trained_paths(algo, action_type, out_dir)


def _versions() -> dict[str, str]:
    import gymnasium
    import stable_baselines3
    import torch

    return {
        "python": platform.python_version(),
        "lorentz_gym": lorentz_gym.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
        "gymnasium": gymnasium.__version__,
        "numpy": np.__version__,
    }


def _git_state() -> dict[str, Any]:
    root = Path(__file__).resolve().parent.parent
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=10, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            [
                "git",
                "status",
                "--porcelain",
                "--",
                "lorentz_gym",
                "agents/train.py",
                "agents/learned*.py",
                "agents/hyperparams",
            ],
            cwd=root,
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        return {"commit": commit, "dirty_env_or_trainer": bool(dirty)}
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "dirty_env_or_trainer": None}


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, (str, int, float, bool)) or value is None:
        return value
    if isinstance(value, np.generic):
        return _jsonable(value.item())
    return repr(value)


def _check_out_dir(out: Path) -> None:
    """Fail before training if ``out`` cannot hold the results."""
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out} exists and is not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / f".write-test-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise ValueError(f"--out {out} is not writable ({exc.strerror or exc})") from exc


def _zero(_: float) -> float:
    return 0.0


def _self_check(
    model: Any,
    vec_normalize: Any,
    policy: Any,
    action_type: str,
    obs_space: Any = None,
    observation_features: str | None = None,
    action_scale: float | None = None,
    n: int = 256,
) -> float:
    """SB3's deterministic actions vs the numpy policy's on random observations of the env's ``obs_space``
    (default: the model's, which is the env's unless the policy has input features).

    Continuous: the largest absolute difference; discrete: the fraction of different levels
    (float32 torch vs float64 numpy may split near-ties).
    """
    rng = np.random.default_rng(0)
    obs_space = model.observation_space if obs_space is None else obs_space
    low, high = np.maximum(obs_space.low, -3), np.minimum(obs_space.high, 3)
    obs = rng.uniform(low, high, size=(n, *obs_space.shape)).astype(np.float32)
    ours = np.asarray(policy.predict(obs)[0], dtype=np.float64)
    theirs = model_predictor(model, vec_normalize, observation_features, action_scale)(obs)
    theirs = np.asarray(theirs, dtype=np.float64)
    if action_type == "discrete":
        return float(np.mean(ours != theirs))
    return float(np.max(np.abs(ours - theirs)))


# -- training ------------------------------------------------------------------------------------
def train(
    action_type: str,
    timesteps: int | None = None,
    seed: int = 0,
    n_envs: int | None = None,
    out_dir: str | Path = "runs/train",
    log_dir: str | Path | None = None,
    eval_freq: int = 100_000,
    n_eval_episodes: int = PERIODIC_EVAL_EPISODES,
    n_final_episodes: int = 200,
    hyperparams_path: str | Path | None = None,
    overrides: Sequence[str] = (),
    env_kwargs: dict[str, Any] | None = None,
    progress_bar: bool = True,
    command: str | None = None,
    verbose: bool = True,
    vec_env: str = "auto",
    algo: str = "ppo",
    on_eval: Callable[[dict[str, Any], Callable[[np.ndarray], np.ndarray]], None] | None = None,
    torch_threads: int | None = None,
) -> dict[str, Any]:
    """Train ``algo`` for ``action_type`` and write the model, statistics and manifest; returns the manifest.

    ``timesteps`` / ``n_envs`` default to the YAML's ``n_timesteps`` / ``n_envs``; ``overrides``
    are ``KEY=VALUE`` strings (YAML values) applied to the YAML entry; ``env_kwargs`` go to the
    env on top of ``action_type`` (e.g. ``reward_weights``); ``vec_env`` picks the training VecEnv
    (:func:`make_train_vec_env`); ``on_eval(row, predict)`` runs after every periodic
    evaluation; ``torch_threads`` is torch's thread count (None: the recipe's, see :func:`training_torch_threads`),
    recorded in the manifest. Bad arguments raise ``ValueError`` before any work.
    """
    check_algo_action_type(algo, action_type)
    counts = [("timesteps", timesteps), ("n_envs", n_envs), ("eval_freq", eval_freq)]
    require_integers([*counts, ("n_eval_episodes", n_eval_episodes), ("n_final_episodes", n_final_episodes)])
    if vec_env not in VEC_ENV_KINDS:
        raise ValueError(f"vec_env must be one of {VEC_ENV_KINDS}, got {vec_env!r}")
    hp_path = Path(hyperparams_path) if hyperparams_path is not None else hyperparams_path_default(algo)
    raw = load_hyperparams(algo, action_type, hp_path)
    for text in overrides:
        key, value = parse_override(text)
        raw[key] = value
    kwargs = {**(env_kwargs or {}), "action_type": action_type}
    from lorentz_gym.config import EnvConfig

    cfg = EnvConfig.from_kwargs(
        **{k: v for k, v in kwargs.items() if k not in ("backend", "render_mode", "max_episode_steps")}
    )
    n_actions = len(cfg.alpha_levels) if action_type == "discrete" else 1
    settings, algo_kwargs = prepare_hyperparams(raw, algo, n_actions=1)
    threads = training_torch_threads(torch_threads, settings["torch_threads"])  # checked before any work
    if settings["imitation"] is not None:
        from agents.imitation import check_imitation

        check_imitation(algo, action_type)
    activation = activation_name(algo_kwargs.get("policy_kwargs"), algo)
    _check_algo_kwargs(algo, algo_kwargs, hp_path)
    n_envs = int(n_envs if n_envs is not None else settings["n_envs"])
    total = int(timesteps if timesteps is not None else settings["n_timesteps"])
    out = Path(out_dir)
    _check_out_dir(out)
    paths = artifact_paths(out, action_type, algo)
    logs = Path(log_dir) if log_dir is not None else Path("runs") / "train-logs" / f"{algo}-{action_type}-s{seed}"
    shutil.rmtree(logs / "best", ignore_errors=True)
    logs.mkdir(parents=True, exist_ok=True)

    import torch
    from stable_baselines3.common.utils import set_random_seed

    torch.set_num_threads(threads)
    set_random_seed(seed)
    git_state = _git_state()  # of the code that trains
    venv, vec_normalize, venv_kind = make_training_venv(algo, settings, algo_kwargs, n_envs, seed, kwargs, vec_env)
    from agents.curriculum import action_scale, observation_features

    features = observation_features(settings["vec_env_wrapper"])
    scale = action_scale(settings["vec_env_wrapper"])
    try:
        import tensorboard  # noqa: F401

        tb_log: str | None = str(logs / "tb")
    except ImportError:
        tb_log = None
    from stable_baselines3.common.callbacks import CallbackList

    from agents.sb3_speedups import learning_speedups

    model = make_model(algo, settings["policy"], venv, seed, algo_kwargs, tensorboard_log=tb_log)
    imitation, cloning = None, None
    if settings["imitation"] is not None:  # the DP's demonstrations: a warm start, then cloning beside PPO
        from agents.imitation import warm_start

        if verbose:
            print("collecting the DP's demonstrations and fitting the warm start (agents.imitation)", flush=True)
        imitation, cloning = warm_start(model, venv, settings["imitation"], seed)
        if verbose:
            print(
                f"warm start: {imitation['env_steps']} env steps of demonstrations, {imitation['wall_time_s']:.0f} s",
                flush=True,
            )
    callback = _make_eval_callback(
        eval_freq,
        n_eval_episodes,
        kwargs,
        logs / "best",
        verbose,
        on_eval,
        observation_features=features,
        action_scale=scale,
    )
    if verbose:
        print(
            f"training {algo.upper()} ({action_type}) for {total} steps, {n_envs} envs via {venv_kind}, seed {seed}",
            flush=True,
        )
    t0 = time.time()
    with learning_speedups(model):  # the same values, fewer checks and lookups per step (agents.sb3_speedups)
        callbacks = callback if cloning is None else CallbackList([callback, cloning])
        model.learn(total_timesteps=total, callback=callbacks, progress_bar=progress_bar, tb_log_name=algo)
    train_wall = time.time() - t0 - callback.eval_wall_s
    if not callback.history or callback.history[-1]["timesteps"] != model.num_timesteps:
        callback.run_eval()  # the last model competes for "best" too
    venv.close()

    # ship the best checkpoint
    shutil.copyfile(logs / "best" / "best_model.zip", paths["model"])
    if vec_normalize is not None:
        shutil.copyfile(logs / "best" / "best_obs_stats.npz", paths["vecnormalize"])
    elif paths["vecnormalize"].exists():
        paths["vecnormalize"].unlink()
    files = _file_records(paths)
    manifest: dict[str, Any] = {
        "algo": algo,
        "env_id": ENV_ID,
        "hyperparams_key": ENV_IDS[action_type],
        "hyperparams_file": str(hp_path),
        "action_type": action_type,
        "observation_shape": list(cfg.observation_space().shape),
        "observation_features": features,
        "action_scale": scale,
        "n_actions": n_actions,
        "activation": activation,
        "env_kwargs": kwargs,
        "command": command if command is not None else "python -m agents.train " + shlex.join(sys.argv[1:]),
        "seed": seed,
        "n_envs": n_envs,
        "timesteps_requested": total,
        "timesteps_trained": int(model.num_timesteps),
        "train_wall_time_s": round(train_wall, 1),
        "periodic_eval_wall_time_s": round(callback.eval_wall_s, 1),
        "steps_per_second": round(model.num_timesteps / max(train_wall, 1e-9), 1),
        "vec_env": venv_kind,
        "hyperparams": raw,
        "hyperparams_overrides": list(overrides),
        "normalize": settings["normalize"],
        "replay_ratio": _replay_ratio(algo, algo_kwargs, n_envs),
        "imitation": (
            None if imitation is None else {**imitation, "cloning_steps": cloning.steps_taken if cloning else 0}
        ),
        "best_checkpoint": _best_checkpoint(callback, n_eval_episodes),
        "periodic_eval": callback.history,
        "versions": _versions(),
        "git": git_state,
        "machine": {"platform": platform.platform(), "cpu_count": os.cpu_count(), "torch_threads": threads},
        "files": files,
    }
    paths["manifest"].write_text(json.dumps(_jsonable(manifest), indent=2) + "\n")

    from agents.learned import load_learned_policy_from_files

    shipped = load_learned_policy_from_files(
        paths["model"], paths["vecnormalize"] if vec_normalize else None, paths["manifest"]
    )
    custom = {"learning_rate": 0.0, "lr_schedule": _zero, "clip_range": _zero, "exploration_schedule": _zero}
    best = _algo_class(algo).load(logs / "best" / "best_model.zip", device="cpu", custom_objects=custom)
    stats = _StatsOnly(shipped) if vec_normalize is not None else None
    gap = _self_check(best, stats, shipped, action_type, cfg.observation_space(), features, scale)
    if gap > (1e-4 if action_type == "continuous" else 0.02):
        raise RuntimeError(f"the numpy policy differs from SB3's on random observations ({gap})")
    t1 = time.time()
    final = evaluate_policy_success(lambda o: shipped.predict(o)[0], kwargs, n_final_episodes, FINAL_EVAL_SEED)
    manifest["final_eval_wall_time_s"] = round(time.time() - t1, 1)
    manifest["numpy_vs_sb3_action_difference"] = gap
    manifest["final_eval"] = {
        "description": (
            f"deterministic policy on {n_final_episodes} held-out episodes of {ENV_ID} "
            f"(default start/target distribution), episode i reset with seed {FINAL_EVAL_SEED} + i; "
            "success = captured and held to the episode's end (agents.evaluate.capture_step)"
        ),
        **summary(final),
    }
    paths["manifest"].write_text(json.dumps(_jsonable(manifest), indent=2) + "\n")
    if verbose:
        fe = manifest["final_eval"]
        print(
            f"final held-out eval ({n_final_episodes} episodes): success={fe['success_rate']:.3f}  "
            f"last-step={fe['final_step_success_rate']:.3f}  median capture={fe['median_capture_time_s']:.0f}s  "
            f"train wall time {train_wall:.0f}s ({manifest['steps_per_second']:.0f} steps/s)",
            flush=True,
        )
        print(f"wrote {paths['model']}, {paths['manifest']}", flush=True)
    return _jsonable(manifest)


class _StatsOnly:
    """``normalize_obs`` from a loaded policy's statistics (for the self-check)."""

    def __init__(self, policy: Any) -> None:
        self.policy = policy

    def normalize_obs(self, obs: np.ndarray) -> np.ndarray:
        return self.policy.normalize(obs)


def _check_algo_kwargs(algo: str, kwargs: dict[str, Any], source: Path) -> None:
    """Every hyperparameter must be an argument of the SB3 algorithm (``ValueError`` listing the valid ones)."""
    import inspect

    params = set(inspect.signature(_algo_class(algo).__init__).parameters) - {"self", "env", "policy", "seed", "device"}
    params -= {"verbose", "tensorboard_log", "_init_setup_model"}
    unknown = sorted(set(kwargs) - params)
    if unknown:
        raise ValueError(
            f"hyperparameters {unknown} (from {source} or --hp) are not {algo.upper()} arguments; "
            f"valid: {sorted(params)} plus n_envs, n_timesteps, policy, normalize, noise_type, noise_std, "
            "vec_env_wrapper, torch_threads, imitation"
        )


def algo_gamma(algo: str, kwargs: dict[str, Any]) -> float:
    """The discount the algorithm will use: ``gamma`` from the hyperparameters, else SB3's default."""
    import inspect

    if "gamma" in kwargs:
        return float(kwargs["gamma"])
    return float(inspect.signature(_algo_class(algo).__init__).parameters["gamma"].default)


def hyperparams_path_default(algo: str) -> Path:
    """``agents/hyperparams/<algo>.yml``."""
    return hyperparams_path(algo)


def _replay_ratio(algo: str, kwargs: dict[str, Any], n_envs: int) -> float | None:
    """Gradient steps per env step of an off-policy run (None for PPO/A2C)."""
    if algo not in ("sac", "td3", "dqn"):
        return None
    tf = kwargs.get("train_freq", 1)
    every = tf[0] if isinstance(tf, tuple) else int(tf)
    if isinstance(tf, tuple) and tf[1] != "step":
        return None
    grad = int(kwargs.get("gradient_steps", 1))
    grad = every * n_envs if grad == -1 else grad
    return grad / (every * n_envs)


# -- CLI -----------------------------------------------------------------------------------------
def add_arguments(p: argparse.ArgumentParser) -> None:
    """The training options (shared by ``python -m agents.train`` and ``lorentz-gym train``)."""
    p.add_argument("--algo", choices=list(ALGOS), default="ppo", help="SB3 algorithm (default ppo)")
    p.add_argument("--action-type", choices=sorted(ENV_IDS), required=True, help="continuous or discrete alpha")
    p.add_argument("--timesteps", type=int, default=None, help="total env steps (default: the YAML's n_timesteps)")
    p.add_argument("--seed", type=int, default=0, help="seed of torch, numpy and the training envs (default 0)")
    p.add_argument("--n-envs", type=int, default=None, help="parallel training envs (default: the YAML's n_envs)")
    p.add_argument(
        "--out", default="runs/train", help="folder for the model zip, stats and manifest (default runs/train)"
    )
    p.add_argument(
        "--log-dir",
        default=None,
        help="TensorBoard logs and checkpoints (default runs/train-logs/<algo>-<type>-s<seed>)",
    )
    p.add_argument("--eval-freq", type=int, default=100_000, help="env steps between evaluations (default 100000)")
    p.add_argument(
        "--eval-episodes",
        type=int,
        default=PERIODIC_EVAL_EPISODES,
        help=f"episodes per periodic (model-selection) evaluation (default {PERIODIC_EVAL_EPISODES})",
    )
    p.add_argument("--final-episodes", type=int, default=200, help="held-out episodes of the final eval (default 200)")
    p.add_argument("--hyperparams", default=None, help="Zoo-format YAML (default agents/hyperparams/<algo>.yml)")
    p.add_argument(
        "--hp", action="append", default=[], metavar="KEY=VALUE", help="override a YAML hyperparameter (repeatable)"
    )
    p.add_argument(
        "--env-kwargs", default=None, help='JSON dict of extra env kwargs, e.g. \'{"reward_weights": {"hold": 2}}\''
    )
    p.add_argument(
        "--vec-env",
        choices=VEC_ENV_KINDS,
        default="auto",
        help="training VecEnv: lorentz_gym's batched adapter (native: numba if installed; native-numpy), "
        "SB3's DummyVecEnv (dummy), or auto (native-numpy; default)",
    )
    p.add_argument(
        "--torch-threads",
        type=int,
        default=None,
        help="torch threads (default: the YAML entry's torch_threads, at most the usable CPU cores, else 1; "
        "give 1 when several trainings share the cores)",
    )
    p.add_argument("--no-progress-bar", action="store_true", help="no progress bar")


def run(args: argparse.Namespace, command: str | None = None, prog: str = "lorentz-gym train") -> int:
    """Run training from parsed arguments; returns the exit status (2 with one line on stderr for bad input)."""
    try:
        env_kwargs = json.loads(args.env_kwargs) if args.env_kwargs else None
        if env_kwargs is not None and not isinstance(env_kwargs, dict):
            raise ValueError(f"--env-kwargs must be a JSON object, got {args.env_kwargs!r}")
        check_algo_action_type(args.algo, args.action_type)
        if args.torch_threads is not None:
            check_torch_threads(args.torch_threads, "--torch-threads")
        train(
            args.action_type,
            timesteps=args.timesteps,
            seed=args.seed,
            n_envs=args.n_envs,
            out_dir=args.out,
            log_dir=args.log_dir,
            eval_freq=args.eval_freq,
            n_eval_episodes=args.eval_episodes,
            n_final_episodes=args.final_episodes,
            hyperparams_path=args.hyperparams,
            overrides=args.hp,
            env_kwargs=env_kwargs,
            progress_bar=not args.no_progress_bar,
            command=command,
            vec_env=args.vec_env,
            algo=args.algo,
            torch_threads=args.torch_threads,
        )
    except (ValueError, json.JSONDecodeError) as exc:
        if getattr(args, "debug", False):
            raise
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``python -m agents.train``."""
    parser = argparse.ArgumentParser(prog="python -m agents.train", description=__doc__.split("\n\n")[0])
    add_arguments(parser)
    args = parser.parse_args(argv)
    command = "python -m agents.train " + shlex.join(list(argv) if argv is not None else sys.argv[1:])
    return run(args, command=command, prog="python -m agents.train")


if __name__ == "__main__":
    sys.exit(main())
