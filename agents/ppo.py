"""The shipped PPO agents: load them and predict without wrapping the env.

``load_ppo_policy(env)`` picks ``agents/trained/ppo-<action_type>.zip`` for the env's
``config.action_type``, reads the VecNormalize observation statistics it was trained
with and applies them by hand (``clip((obs - mean) / sqrt(var + eps), -clip, clip)``),
so a plain ``gym.make("LorentzPendulum-v0")``, the native vector env or an SB3 VecEnv
can all be driven by it. Prediction is deterministic and follows SB3's
``predict(observation, state=None, episode_start=None, deterministic=True) -> (action, state)``
convention for one observation or a batch.

Stable-Baselines3 and torch are imported only when a policy is loaded.
"""

from __future__ import annotations

import json
import pickle
import warnings
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["TRAINED_DIR", "PPOPolicy", "load_ppo_policy", "load_ppo_policy_from_files", "trained_paths"]

TRAINED_DIR = Path(__file__).resolve().parent / "trained"


def trained_paths(action_type: str, directory: str | Path = TRAINED_DIR) -> dict[str, Path]:
    """Paths of the shipped model zip, VecNormalize statistics and manifest for ``action_type``."""
    if action_type not in ("continuous", "discrete"):
        raise ValueError(f"action_type must be 'continuous' or 'discrete', got {action_type!r}")
    d = Path(directory)
    stem = f"ppo-{action_type}"
    return {
        "model": d / f"{stem}.zip",
        "vecnormalize": d / f"{stem}.vecnormalize.pkl",
        "manifest": d / f"{stem}.manifest.json",
    }


class PPOPolicy:
    """A trained SB3 PPO model plus the observation normalization it was trained with.

    Attributes:
        model: the ``stable_baselines3.PPO`` model (CPU).
        obs_mean, obs_var: VecNormalize running mean / variance of the observation (None: no normalization).
        clip_obs, epsilon: VecNormalize's clipping bound and epsilon.
        action_type: "continuous" or "discrete".
        manifest: the training manifest (dict; empty if none was found).
    """

    def __init__(
        self,
        model: Any,
        obs_mean: np.ndarray | None,
        obs_var: np.ndarray | None,
        clip_obs: float = 10.0,
        epsilon: float = 1e-8,
        manifest: dict[str, Any] | None = None,
    ) -> None:
        from gymnasium import spaces

        self.model = model
        self.obs_mean = None if obs_mean is None else np.asarray(obs_mean, dtype=np.float64)
        self.obs_var = None if obs_var is None else np.asarray(obs_var, dtype=np.float64)
        self.clip_obs = float(clip_obs)
        self.epsilon = float(epsilon)
        self.manifest = dict(manifest or {})
        self.action_type = "discrete" if isinstance(model.action_space, spaces.Discrete) else "continuous"
        self.observation_space = model.observation_space
        self.action_space = model.action_space
        self._layers = _actor_layers(model)

    def normalize(self, observation: Any) -> np.ndarray:
        """Apply the training-time VecNormalize observation transform (float32)."""
        obs = np.asarray(observation, dtype=np.float64)
        if self.obs_mean is not None:
            obs = np.clip((obs - self.obs_mean) / np.sqrt(self.obs_var + self.epsilon), -self.clip_obs, self.clip_obs)
        return obs.astype(np.float32)

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        """SB3-style prediction: (action, None) for one observation (8,) or a batch (N, 8).

        Continuous actions are the policy's mean clipped to [-1, 1] (shape (1,) or (N, 1));
        discrete ones are the most likely level's index (shape () or (N,)). Deterministic
        predictions run the actor network in float64 numpy (no torch call), with the
        same action for an observation alone or in any batch; ``deterministic=False``
        samples through SB3.
        """
        obs = np.asarray(observation)
        if obs.shape[-1:] != self.observation_space.shape:
            raise ValueError(
                f"observation must have shape {self.observation_space.shape} or (N, "
                f"{self.observation_space.shape[0]}), got {obs.shape}"
            )
        if not deterministic:
            action, _ = self.model.predict(self.normalize(obs), deterministic=False)
            return action, None
        x = self.normalize(obs).astype(np.float64).reshape(-1, obs.shape[-1])
        out = self._forward(x)
        if self.action_type == "discrete":
            action = np.argmax(out, axis=1)
            return (action[0] if obs.ndim == 1 else action), None
        low, high = self.action_space.low, self.action_space.high
        action = np.clip(out, low, high).astype(self.action_space.dtype)
        return (action[0] if obs.ndim == 1 else action), None

    def _forward(self, x: np.ndarray) -> np.ndarray:
        # The actor MLP in float64 numpy, row by row in effect: each output is an elementwise
        # product summed over the input axis, so a row's result does not depend on the batch
        # it is in (a batch gives bit for bit the actions of predicting each row alone).
        for kind, weight, bias in self._layers:
            if kind == "linear":
                x = (x[:, None, :] * weight[None, :, :]).sum(axis=-1) + bias
            elif kind == "tanh":
                x = np.tanh(x)
            else:  # relu
                x = np.maximum(x, 0.0)
        return x

    def __call__(self, observation: Any) -> np.ndarray:
        """Deterministic action(s) for ``observation`` (one or a batch)."""
        return self.predict(observation, deterministic=True)[0]


def _actor_layers(model: Any) -> list[tuple[str, np.ndarray | None, np.ndarray | None]]:
    """The deterministic actor of an SB3 ``MlpPolicy`` as (kind, weight, bias) float64 layers."""
    from torch import nn

    policy = model.policy
    layers: list[tuple[str, np.ndarray | None, np.ndarray | None]] = []
    extractor = type(policy.pi_features_extractor).__name__
    if extractor != "FlattenExtractor":
        raise ValueError(f"unsupported features extractor {extractor} (expected an MlpPolicy's FlattenExtractor)")
    modules = list(policy.mlp_extractor.policy_net) + [policy.action_net]
    for m in modules:
        if isinstance(m, nn.Linear):
            w = m.weight.detach().cpu().numpy().astype(np.float64)
            b = m.bias.detach().cpu().numpy().astype(np.float64)
            layers.append(("linear", w, b))
        elif isinstance(m, nn.Tanh):
            layers.append(("tanh", None, None))
        elif isinstance(m, nn.ReLU):
            layers.append(("relu", None, None))
        else:
            raise ValueError(f"unsupported layer {type(m).__name__} in the PPO actor")
    return layers


def _read_obs_rms(path: Path) -> tuple[np.ndarray, np.ndarray, float, float]:
    # VecNormalize.save pickles the wrapper without its venv; we only read its statistics.
    with open(path, "rb") as f:
        vn = pickle.load(f)  # noqa: S301 - our own shipped file
    if not getattr(vn, "norm_obs", True):
        raise ValueError(f"{path} does not normalize observations")
    return (
        np.asarray(vn.obs_rms.mean, dtype=np.float64),
        np.asarray(vn.obs_rms.var, dtype=np.float64),
        float(vn.clip_obs),
        float(vn.epsilon),
    )


def load_ppo_policy_from_files(
    model_path: str | Path, vecnormalize_path: str | Path | None = None, manifest_path: str | Path | None = None
) -> PPOPolicy:
    """Load an SB3 PPO zip (and, if given, its VecNormalize statistics) as a :class:`PPOPolicy`."""
    from stable_baselines3 import PPO

    model_path = Path(model_path)
    if not model_path.is_file():
        raise FileNotFoundError(f"no PPO model at {model_path}")
    custom = {"learning_rate": 0.0, "lr_schedule": lambda _: 0.0, "clip_range": lambda _: 0.0}
    model = PPO.load(model_path, device="cpu", custom_objects=custom)
    mean = var = None
    clip_obs, eps = 10.0, 1e-8
    if vecnormalize_path is not None:
        mean, var, clip_obs, eps = _read_obs_rms(Path(vecnormalize_path))
    manifest = {}
    if manifest_path is not None and Path(manifest_path).is_file():
        manifest = json.loads(Path(manifest_path).read_text())
    return PPOPolicy(model, mean, var, clip_obs, eps, manifest)


def _env_config(env: Any) -> Any:
    """The EnvConfig of a gym env (wrapped or not), the native vector env, an SB3 VecEnv, or an EnvConfig."""
    from lorentz_gym.config import EnvConfig

    if isinstance(env, EnvConfig):
        return env
    for candidate in (env, getattr(env, "unwrapped", None)):
        cfg = getattr(candidate, "config", None)
        if cfg is not None and hasattr(cfg, "action_type"):
            return cfg
    get_attr = getattr(env, "get_attr", None)
    if callable(get_attr):  # SB3 VecEnv
        try:
            cfg = get_attr("config", [0])[0]
        except (AttributeError, IndexError):
            cfg = None
        if cfg is not None and hasattr(cfg, "action_type"):
            return cfg
    raise ValueError(f"env must be a LorentzPendulum env (single, vector or SB3 VecEnv), got {type(env).__name__}")


def load_ppo_policy(env: Any, directory: str | Path = TRAINED_DIR) -> PPOPolicy:
    """Load the shipped PPO agent for ``env``'s action type (``env.unwrapped.config.action_type``).

    Works for a single env (wrapped or not), the native vector env, SB3 VecEnvs and a bare
    :class:`~lorentz_gym.config.EnvConfig`; the env need not be wrapped in VecNormalize.
    Warns if the env's action or observation settings differ from those the agent was
    trained with; raises ``ValueError`` if a discrete env has a different number of levels.
    """
    cfg = _env_config(env)
    paths = trained_paths(cfg.action_type, directory)
    if not paths["model"].is_file():
        raise FileNotFoundError(
            f"no shipped PPO agent at {paths['model']}; train one with "
            f"`python -m agents.train --action-type {cfg.action_type} --out {Path(directory)}`"
        )
    stats = paths["vecnormalize"] if paths["vecnormalize"].is_file() else None
    policy = load_ppo_policy_from_files(paths["model"], stats, paths["manifest"])
    trained = policy.manifest.get("env_kwargs", {})
    if cfg.action_type == "discrete" and policy.action_space.n != len(cfg.alpha_levels):
        raise ValueError(
            f"the shipped discrete PPO agent has {policy.action_space.n} actions, the env has "
            f"{len(cfg.alpha_levels)} alpha_levels"
        )
    current = cfg.to_kwargs()
    for key in ("alpha_max", "alpha_levels", "dt", "max_rate", "params"):
        default = trained.get(key, _DEFAULTS.get(key))
        if default is not None and current.get(key) != default:
            warnings.warn(
                f"env {key}={current.get(key)!r} differs from the PPO agent's training value {default!r}",
                stacklevel=2,
            )
    return policy


def _default_kwargs() -> dict[str, Any]:
    from lorentz_gym.config import EnvConfig

    return EnvConfig().to_kwargs()


_DEFAULTS = _default_kwargs()
