"""Train the PPO baselines (Stable-Baselines3) on LorentzPendulum-v0.

::

    python -m agents.train --action-type continuous|discrete [--timesteps N] [--seed S]
                           [--n-envs N] [--out DIR] [--log-dir DIR] [--eval-freq N] [--no-progress-bar]

The hyperparameters come from ``agents/hyperparams/ppo.yml`` in RL Baselines3 Zoo's
format: the entry ``LorentzPendulum-v0`` (continuous actions) or
``LorentzPendulumDiscrete-v0`` (the same env with ``action_type="discrete"``; ``import lorentz_gym``
registers both ids, so the Zoo finds them with ``--gym-packages lorentz_gym``).

The run writes, into ``--out``:

* ``ppo-<action_type>.zip``: the SB3 model (the best checkpoint of the periodic evaluation),
* ``ppo-<action_type>.vecnormalize.pkl``: its VecNormalize statistics (if ``normalize``),
* ``ppo-<action_type>.manifest.json``: the exact command, versions, seed, timesteps, wall time,
  hyperparameters and the final evaluation on a held-out seeded draw of episodes.

Success is the task's: the satellite reaches ``d <= success_tolerance`` and stays there
until the end of the 400-step episode (:func:`evaluate_policy_success`); the
last-step flag ``info["is_success"]`` is logged beside it.
"""

from __future__ import annotations

import argparse
import hashlib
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
from lorentz_gym import DISCRETE_ENV_ID, ENV_ID

__all__ = [
    "DISCRETE_ENV_ID",
    "ENV_IDS",
    "FINAL_EVAL_SEED",
    "HYPERPARAMS_PATH",
    "PERIODIC_EVAL_SEED",
    "artifact_paths",
    "evaluate_policy_success",
    "load_hyperparams",
    "main",
    "register_discrete_env",
    "train",
]

#: action_type -> the env id that keys its entry in the hyperparameter file
ENV_IDS = {"continuous": ENV_ID, "discrete": DISCRETE_ENV_ID}
HYPERPARAMS_PATH = Path(__file__).resolve().parent / "hyperparams" / "ppo.yml"
#: first episode seed of the periodic (model-selection) evaluation: episode i uses seed + i
PERIODIC_EVAL_SEED = 1_000_000
#: first episode seed of the final held-out evaluation (never used in training or model selection)
FINAL_EVAL_SEED = 10_000_000


def register_discrete_env() -> None:
    """Make sure ``LorentzPendulumDiscrete-v0`` is registered (``import lorentz_gym`` registers it)."""
    lorentz_gym._register()


register_discrete_env()


# -- hyperparameters (RL Zoo format) -------------------------------------------------------------
def load_hyperparams(action_type: str, path: str | Path = HYPERPARAMS_PATH) -> dict[str, Any]:
    """The raw Zoo-format hyperparameter entry for ``action_type`` ("continuous" or "discrete")."""
    import yaml

    if action_type not in ENV_IDS:
        raise ValueError(f"action_type must be one of {sorted(ENV_IDS)}, got {action_type!r}")
    with open(path) as f:
        data = yaml.safe_load(f)
    key = ENV_IDS[action_type]
    if key not in data:
        raise ValueError(f"{path} has no entry {key!r} (keys: {sorted(data)})")
    return dict(data[key])


def _schedule(value: Any) -> Any:
    """Zoo convention: ``lin_X`` is a linear schedule from X to 0; numbers stay constant."""
    if isinstance(value, str):
        if not value.startswith("lin_"):
            raise ValueError(f"schedule must be a number or 'lin_<float>', got {value!r}")
        initial = float(value[4:])

        def linear(progress_remaining: float) -> float:
            return progress_remaining * initial

        return linear
    return float(value)


def _eval_kwargs(text: str) -> dict[str, Any]:
    """Evaluate a Zoo ``policy_kwargs`` / ``normalize`` string (``nn`` in scope, as in the Zoo)."""
    from torch import nn

    value = eval(text, {"__builtins__": {}}, {"dict": dict, "nn": nn, "True": True, "False": False})  # noqa: S307
    if not isinstance(value, dict):
        raise ValueError(f"expected a dict expression, got {text!r}")
    return value


def prepare_hyperparams(raw: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """Split a Zoo entry into (run settings, PPO keyword arguments) like the Zoo does.

    Run settings: ``n_envs``, ``n_timesteps``, ``normalize`` (None or VecNormalize kwargs).
    """
    hp = dict(raw)
    settings: dict[str, Any] = {
        "n_envs": int(hp.pop("n_envs", 1)),
        "n_timesteps": int(float(hp.pop("n_timesteps"))),
    }
    normalize = hp.pop("normalize", False)
    if isinstance(normalize, str):
        normalize = _eval_kwargs(normalize)
    elif normalize is True:
        normalize = {}
    elif normalize is False or normalize is None:
        normalize = None
    if normalize is not None and "gamma" in hp:
        normalize.setdefault("gamma", float(hp["gamma"]))
    settings["normalize"] = normalize
    for key in ("learning_rate", "clip_range"):
        if key in hp:
            hp[key] = _schedule(hp[key])
    if isinstance(hp.get("policy_kwargs"), str):
        hp["policy_kwargs"] = _eval_kwargs(hp["policy_kwargs"])
    for unsupported in ("env_wrapper", "frame_stack", "callback", "vec_env_wrapper"):
        if unsupported in hp:
            raise ValueError(f"hyperparameter {unsupported!r} is not supported by agents.train")
    return settings, hp


def _parse_override(text: str) -> tuple[str, Any]:
    import yaml

    if "=" not in text:
        raise ValueError(f"--hp expects KEY=VALUE (YAML value), got {text!r}")
    key, value = text.split("=", 1)
    return key.strip(), yaml.safe_load(value)


# -- environments --------------------------------------------------------------------------------
VEC_ENV_KINDS = ("auto", "native", "native-numpy", "dummy")


def make_train_vec_env(n_envs: int, seed: int, env_kwargs: dict[str, Any], kind: str = "auto") -> tuple[Any, str]:
    """The training VecEnv and its description; env i's first reset is seeded with ``seed + i``.

    ``kind``: "native" is lorentz_gym's batched SB3 adapter (:func:`lorentz_gym.make_sb3_vec_env`,
    wrapped in VecMonitor; numba backend when installed, compiled once per process, which takes
    about a minute), "native-numpy" the same adapter on its numpy backend (no compilation),
    "dummy" SB3's ``make_vec_env`` (DummyVecEnv over ``gym.make`` with Monitor), "auto"
    native-numpy when ``lorentz_gym.sb3`` is available, else dummy. (With 16 envs a step of the
    adapter takes ~0.55 ms on numpy, ~0.4 ms on numba, ~0.75 ms for DummyVecEnv; PPO's updates
    dominate, so numba's compile time does not pay off below some millions of steps.)
    Both simulate the same env; they draw episodes from different RNG streams.
    """
    if kind not in VEC_ENV_KINDS:
        raise ValueError(f"vec env kind must be one of {VEC_ENV_KINDS}, got {kind!r}")
    native = kind in ("native", "native-numpy")
    if kind == "auto":
        import importlib.util

        if importlib.util.find_spec("lorentz_gym.sb3") is not None:
            native, kind = True, "native-numpy"
    if native:
        from stable_baselines3.common.vec_env import VecMonitor

        from lorentz_gym import make_sb3_vec_env

        extra = {"backend": "numpy"} if kind == "native-numpy" else {}
        venv = make_sb3_vec_env(n_envs, seed=seed, **env_kwargs, **extra)
        if not _has_monitor(venv):
            venv = VecMonitor(venv)
        return venv, "lorentz_gym.make_sb3_vec_env" + (" (numpy backend)" if extra else "")
    from stable_baselines3.common.env_util import make_vec_env

    venv = make_vec_env(ENV_ID, n_envs=n_envs, seed=seed, env_kwargs={"disable_env_checker": True, **env_kwargs})
    return venv, "stable_baselines3.make_vec_env(DummyVecEnv over gym.make)"


def _has_monitor(venv: Any) -> bool:
    from stable_baselines3.common.vec_env import VecEnvWrapper, VecMonitor

    v = venv
    while True:
        if isinstance(v, VecMonitor):
            return True
        if not isinstance(v, VecEnvWrapper):
            return False
        v = v.venv


# -- evaluation ----------------------------------------------------------------------------------
def evaluate_policy_success(
    predict: Callable[[np.ndarray], np.ndarray],
    env_kwargs: dict[str, Any] | None = None,
    n_episodes: int = 200,
    seed: int = FINAL_EVAL_SEED,
    batch: int = 50,
) -> dict[str, Any]:
    """Roll out ``predict`` (batch of raw observations -> batch of actions) on seeded episodes.

    Episode ``i`` is ``gym.make(ENV_ID, **env_kwargs).reset(seed=seed + i)`` run to its end
    (400 steps, or a tumble). An episode succeeds when the distance ``d`` is within
    ``success_tolerance`` from some step (the capture) to the last step, i.e. the target is
    reached and held to the episode's end; the capture time (s) is the env time at the first
    step of that final streak (0 if it starts at the reset state), as in
    :func:`agents.evaluate.capture_step`. Returns success_rate, final_step_success_rate (the last step's
    ``info["is_success"]``), tumble_rate, median_capture_time_s (over successes; NaN if none),
    mean_return, n_episodes, seed, and the per-episode lists.
    """
    import gymnasium as gym

    env_kwargs = dict(env_kwargs or {})
    held: list[bool] = []
    last_flag: list[bool] = []
    tumbled: list[bool] = []
    capture: list[float] = []
    returns: list[float] = []
    for start in range(0, n_episodes, batch):
        idx = list(range(start, min(start + batch, n_episodes)))
        envs = [gym.make(ENV_ID, disable_env_checker=True, **env_kwargs) for _ in idx]
        resets = [env.reset(seed=seed + i) for env, i in zip(envs, idx, strict=True)]
        obs = np.stack([o for o, _ in resets])
        n = len(idx)
        alive = np.ones(n, dtype=bool)
        flag = np.array([bool(info["is_success"]) for _, info in resets])
        # env time at the start of the current in-tolerance streak (the reset state counts, at t = 0)
        streak_start = np.where(flag, 0.0, np.nan)
        term = np.zeros(n, dtype=bool)
        ret = np.zeros(n)
        while alive.any():
            actions = np.asarray(predict(obs))
            for j in np.flatnonzero(alive):
                o, r, terminated, truncated, info = envs[j].step(actions[j])
                obs[j] = o
                ret[j] += r
                flag[j] = bool(info["is_success"])
                if flag[j]:
                    if math.isnan(streak_start[j]):
                        streak_start[j] = info["time"]
                else:
                    streak_start[j] = np.nan
                if terminated or truncated:
                    alive[j] = False
                    term[j] = bool(terminated)
        for env in envs:
            env.close()
        for j in range(n):
            ok = bool(flag[j] and not term[j])
            held.append(ok)
            last_flag.append(bool(flag[j]))
            tumbled.append(bool(term[j]))
            capture.append(float(streak_start[j]) if ok else float("nan"))
            returns.append(float(ret[j]))
    caps = [c for c in capture if not math.isnan(c)]
    return {
        "n_episodes": n_episodes,
        "seed": seed,
        "success_rate": float(np.mean(held)),
        "final_step_success_rate": float(np.mean(last_flag)),
        "tumble_rate": float(np.mean(tumbled)),
        "median_capture_time_s": float(np.median(caps)) if caps else float("nan"),
        "mean_return": float(np.mean(returns)),
        "success": held,
        "capture_time_s": capture,
    }


def _summary(ev: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in ev.items() if k not in ("success", "capture_time_s")}


def _model_predictor(model: Any, vec_normalize: Any) -> Callable[[np.ndarray], np.ndarray]:
    def predict(obs: np.ndarray) -> np.ndarray:
        o = vec_normalize.normalize_obs(obs) if vec_normalize is not None else obs
        action, _ = model.predict(o, deterministic=True)
        return action

    return predict


def _make_eval_callback(
    eval_freq: int,
    n_eval_episodes: int,
    env_kwargs: dict[str, Any],
    best_dir: Path,
    verbose: bool,
) -> Any:
    from stable_baselines3.common.callbacks import BaseCallback

    class SuccessEvalCallback(BaseCallback):
        """Every ``eval_freq`` env steps: deterministic evaluation, logging, best-model checkpoint."""

        def __init__(self) -> None:
            super().__init__()
            self.best_success = -1.0
            self.best_timestep = 0
            self.history: list[dict[str, Any]] = []
            self._next = eval_freq

        def _on_step(self) -> bool:
            if self.num_timesteps >= self._next:
                self._next += eval_freq
                self.run_eval()
            return True

        def run_eval(self) -> None:
            vn = self.model.get_vec_normalize_env()
            ev = evaluate_policy_success(
                _model_predictor(self.model, vn), env_kwargs, n_eval_episodes, PERIODIC_EVAL_SEED
            )
            row = {"timesteps": int(self.num_timesteps), **_summary(ev)}
            self.history.append(row)
            self.logger.record("eval/success_rate", ev["success_rate"])
            self.logger.record("eval/final_step_success_rate", ev["final_step_success_rate"])
            self.logger.record("eval/tumble_rate", ev["tumble_rate"])
            self.logger.record("eval/mean_return", ev["mean_return"])
            if not math.isnan(ev["median_capture_time_s"]):
                self.logger.record("eval/median_capture_time_s", ev["median_capture_time_s"])
            better = ev["success_rate"] > self.best_success
            if better:
                self.best_success = ev["success_rate"]
                self.best_timestep = int(self.num_timesteps)
                best_dir.mkdir(parents=True, exist_ok=True)
                self.model.save(best_dir / "best_model.zip")
                if vn is not None:
                    vn.save(str(best_dir / "best_vecnormalize.pkl"))
            if verbose:
                print(
                    f"[eval] t={self.num_timesteps:>9d}  success(held)={ev['success_rate']:.3f}  "
                    f"last-step={ev['final_step_success_rate']:.3f}  tumble={ev['tumble_rate']:.3f}  "
                    f"capture={ev['median_capture_time_s']:.0f}s  return={ev['mean_return']:.1f}"
                    + ("  *best*" if better else ""),
                    flush=True,
                )

    return SuccessEvalCallback()


# -- manifest helpers ----------------------------------------------------------------------------
def artifact_paths(out_dir: str | Path, action_type: str) -> dict[str, Path]:
    """Paths of the model zip, VecNormalize statistics and manifest for ``action_type`` in ``out_dir``."""
    from agents.ppo import trained_paths

    return trained_paths(action_type, out_dir)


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
            ["git", "status", "--porcelain", "--", "lorentz_gym", "agents/train.py", "agents/hyperparams"],
            cwd=root,
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        return {"commit": commit, "dirty_env_or_trainer": bool(dirty)}
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "dirty_env_or_trainer": None}


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, float) and math.isnan(value):
        return None
    if isinstance(value, (str, int, float, bool)) or value is None:
        return value
    if isinstance(value, np.generic):
        return _jsonable(value.item())
    return repr(value)


# -- training ------------------------------------------------------------------------------------
def train(
    action_type: str,
    timesteps: int | None = None,
    seed: int = 0,
    n_envs: int | None = None,
    out_dir: str | Path = "runs/ppo",
    log_dir: str | Path | None = None,
    eval_freq: int = 50_000,
    n_eval_episodes: int = 50,
    n_final_episodes: int = 200,
    hyperparams_path: str | Path = HYPERPARAMS_PATH,
    overrides: Sequence[str] = (),
    env_kwargs: dict[str, Any] | None = None,
    progress_bar: bool = True,
    command: str | None = None,
    verbose: bool = True,
    vec_env: str = "auto",
) -> dict[str, Any]:
    """Train PPO for ``action_type`` and write the model, statistics and manifest; returns the manifest.

    ``timesteps`` / ``n_envs`` default to the YAML's ``n_timesteps`` / ``n_envs``;
    ``overrides`` are ``KEY=VALUE`` strings (YAML values) applied to the YAML entry;
    ``env_kwargs`` go to ``gym.make`` on top of ``action_type`` (e.g. ``reward_weights``);
    ``vec_env`` picks the training VecEnv (:func:`make_train_vec_env`).
    """
    if action_type not in ENV_IDS:
        raise ValueError(f"action_type must be one of {sorted(ENV_IDS)}, got {action_type!r}")
    if timesteps is not None and timesteps < 1:
        raise ValueError(f"timesteps must be >= 1, got {timesteps}")
    if n_envs is not None and n_envs < 1:
        raise ValueError(f"n_envs must be >= 1, got {n_envs}")
    if eval_freq < 1:
        raise ValueError(f"eval_freq must be >= 1, got {eval_freq}")
    if n_final_episodes < 1 or n_eval_episodes < 1:
        raise ValueError("n_eval_episodes and n_final_episodes must be >= 1")

    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(1)
    set_random_seed(seed)

    raw = load_hyperparams(action_type, hyperparams_path)
    for text in overrides:
        key, value = _parse_override(text)
        raw[key] = value
    settings, ppo_kwargs = prepare_hyperparams(raw)
    n_envs = int(n_envs if n_envs is not None else settings["n_envs"])
    total = int(timesteps if timesteps is not None else settings["n_timesteps"])
    kwargs = {"action_type": action_type, **(env_kwargs or {})}
    kwargs["action_type"] = action_type

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = artifact_paths(out, action_type)
    logs = Path(log_dir) if log_dir is not None else Path("runs") / "train-logs" / f"ppo-{action_type}-s{seed}"
    if logs.exists():
        shutil.rmtree(logs / "best", ignore_errors=True)
    logs.mkdir(parents=True, exist_ok=True)

    git_state = _git_state()  # of the code that trains
    venv, venv_kind = make_train_vec_env(n_envs, seed, kwargs, vec_env)
    venv.seed(seed)
    venv.action_space.seed(seed)
    vec_normalize = None
    if settings["normalize"] is not None:
        venv = vec_normalize = VecNormalize(venv, **settings["normalize"])

    try:
        import tensorboard  # noqa: F401

        tb_log: str | None = str(logs / "tb")
    except ImportError:
        tb_log = None
    policy = ppo_kwargs.pop("policy", "MlpPolicy")
    model = PPO(policy, venv, seed=seed, device="cpu", verbose=0, tensorboard_log=tb_log, **ppo_kwargs)

    callback = _make_eval_callback(eval_freq, n_eval_episodes, kwargs, logs / "best", verbose)
    if verbose:
        print(f"training PPO ({action_type}) for {total} steps, {n_envs} envs via {venv_kind}, seed {seed}", flush=True)
    t0 = time.time()
    model.learn(total_timesteps=total, callback=callback, progress_bar=progress_bar, tb_log_name="ppo")
    train_wall = time.time() - t0
    callback.run_eval()  # the last model competes for "best" too

    # ship the best checkpoint
    best_model = logs / "best" / "best_model.zip"
    best_stats = logs / "best" / "best_vecnormalize.pkl"
    shutil.copyfile(best_model, paths["model"])
    if vec_normalize is not None:
        shutil.copyfile(best_stats, paths["vecnormalize"])
    elif paths["vecnormalize"].exists():
        paths["vecnormalize"].unlink()
    venv.close()

    from agents.ppo import load_ppo_policy_from_files

    shipped = load_ppo_policy_from_files(paths["model"], paths["vecnormalize"] if vec_normalize else None)
    t1 = time.time()
    final = evaluate_policy_success(
        lambda o: shipped.predict(o, deterministic=True)[0], kwargs, n_final_episodes, FINAL_EVAL_SEED
    )
    eval_wall = time.time() - t1

    manifest = {
        "algo": "ppo",
        "env_id": ENV_ID,
        "hyperparams_key": ENV_IDS[action_type],
        "action_type": action_type,
        "env_kwargs": kwargs,
        "command": command if command is not None else "python -m agents.train " + shlex.join(sys.argv[1:]),
        "seed": seed,
        "n_envs": n_envs,
        "timesteps_requested": total,
        "timesteps_trained": int(model.num_timesteps),
        "train_wall_time_s": round(train_wall, 1),
        "final_eval_wall_time_s": round(eval_wall, 1),
        "steps_per_second": round(model.num_timesteps / train_wall, 1),
        "vec_env": venv_kind,
        "hyperparams": raw,
        "hyperparams_overrides": list(overrides),
        "normalize": settings["normalize"],
        "best_checkpoint": {
            "timesteps": callback.best_timestep,
            "periodic_eval_success_rate": callback.best_success,
            "periodic_eval_episodes": n_eval_episodes,
            "periodic_eval_seed": PERIODIC_EVAL_SEED,
        },
        "periodic_eval": callback.history,
        "final_eval": {
            "description": (
                f"deterministic policy on {n_final_episodes} held-out episodes of {ENV_ID} "
                f"(default start/target distribution), episode i reset with seed {FINAL_EVAL_SEED} + i; "
                "success = d <= success_tolerance from capture to the episode's end"
            ),
            **_summary(final),
        },
        "versions": _versions(),
        "git": git_state,
        "machine": {"platform": platform.platform(), "cpu_count": os.cpu_count(), "torch_threads": 1},
        "files": {
            name: {"path": p.name, "bytes": p.stat().st_size, "sha256": _sha256(p)}
            for name, p in paths.items()
            if name != "manifest" and p.exists()
        },
    }
    paths["manifest"].write_text(json.dumps(_jsonable(manifest), indent=2) + "\n")
    if verbose:
        fe = manifest["final_eval"]
        print(
            f"final held-out eval ({n_final_episodes} episodes): success={fe['success_rate']:.3f}  "
            f"last-step={fe['final_step_success_rate']:.3f}  median capture={fe['median_capture_time_s']:.0f}s  "
            f"train wall time {train_wall:.0f}s",
            flush=True,
        )
        print(f"wrote {paths['model']}, {paths['manifest']}", flush=True)
    return manifest


# -- CLI -----------------------------------------------------------------------------------------
def add_arguments(p: argparse.ArgumentParser) -> None:
    """The training options (shared by ``python -m agents.train`` and ``lorentz-gym train``)."""
    p.add_argument("--action-type", choices=sorted(ENV_IDS), required=True, help="continuous or discrete alpha")
    p.add_argument("--timesteps", type=int, default=None, help="total env steps (default: the YAML's n_timesteps)")
    p.add_argument("--seed", type=int, default=0, help="seed of torch, numpy and the training envs (default 0)")
    p.add_argument("--n-envs", type=int, default=None, help="parallel training envs (default: the YAML's n_envs)")
    p.add_argument("--out", default="runs/ppo", help="folder for the model zip, stats and manifest (default runs/ppo)")
    p.add_argument(
        "--log-dir", default=None, help="TensorBoard logs and checkpoints (default runs/train-logs/ppo-<type>-s<seed>)"
    )
    p.add_argument("--eval-freq", type=int, default=50_000, help="env steps between evaluations (default 50000)")
    p.add_argument("--eval-episodes", type=int, default=50, help="episodes per periodic evaluation (default 50)")
    p.add_argument("--final-episodes", type=int, default=200, help="held-out episodes of the final eval (default 200)")
    p.add_argument("--hyperparams", default=str(HYPERPARAMS_PATH), help="Zoo-format YAML (default agents/hyperparams)")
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
        "SB3's DummyVecEnv (dummy), or auto (native-numpy if available, else dummy; default)",
    )
    p.add_argument("--no-progress-bar", action="store_true", help="no progress bar")


def run(args: argparse.Namespace, command: str | None = None) -> int:
    """Run training from parsed arguments; returns the exit status."""
    env_kwargs = json.loads(args.env_kwargs) if args.env_kwargs else None
    if env_kwargs is not None and not isinstance(env_kwargs, dict):
        raise ValueError(f"--env-kwargs must be a JSON object, got {args.env_kwargs!r}")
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
    )
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``python -m agents.train``."""
    parser = argparse.ArgumentParser(prog="python -m agents.train", description=__doc__.split("\n\n")[0])
    add_arguments(parser)
    args = parser.parse_args(argv)
    command = "python -m agents.train " + shlex.join(list(argv) if argv is not None else sys.argv[1:])
    return run(args, command=command)


if __name__ == "__main__":
    sys.exit(main())
