"""Optuna search spaces of ``lorentz-gym tune``, one function per algorithm, in Zoo hyperparameter names.

Each function takes an ``optuna.Trial`` and the action type and returns the hyperparameters to
override in the algorithm's YAML entry (``agents/hyperparams/<algo>.yml``), with the values written
the way the YAML writes them (``lin_X`` schedules, ``policy_kwargs`` strings), so the best trial
exports as a Zoo entry unchanged. Ranges centre on the shipped values.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

__all__ = ["SEARCH_SPACES", "suggest"]


def _net(trial: Any, default_act: str, actor_critic: bool, log_std: bool) -> str:
    width = trial.suggest_categorical("net_width", [32, 64, 128, 256])
    depth = trial.suggest_int("net_depth", 1, 3)
    act = trial.suggest_categorical("activation_fn", ["tanh", "relu"]) if actor_critic else default_act
    layers = [width] * depth
    fn = "nn.Tanh" if act == "tanh" else "nn.ReLU"
    if actor_critic:
        extra = ""
        if log_std:
            extra = f"log_std_init={trial.suggest_float('log_std_init', -2.0, 0.0):.3f}, "
        return f"dict({extra}ortho_init=True, activation_fn={fn}, net_arch=dict(pi={layers}, vf={layers}))"
    return f"dict(activation_fn={fn}, net_arch={layers})"


def ppo(trial: Any, action_type: str) -> dict[str, Any]:
    """PPO on the batched adapter: envs, rollout, minibatch, epochs, learning rate, gamma, lambda, clip, entropy, net.

    The space is the fast regime, where the env steps cost little next to the gradient steps:
    ``n_envs * n_steps`` samples per update (8 192-32 768; fewer, as 128 x 16, ran at a third of the
    speed on 2 cores), minibatches of ``batch_size`` (every size listed divides every rollout), so an
    update takes ``n_epochs * n_envs * n_steps / batch_size`` gradient steps. gamma reaches 0.998:
    the episode is 400 steps and a swing-up from rest takes 100-200 of them (horizon
    1 / (1 - gamma) = 100-500 steps).
    """
    width = trial.suggest_categorical("net_width", [64, 128])
    log_std = ""
    if action_type == "continuous":
        log_std = f"log_std_init={trial.suggest_float('log_std_init', -2.0, 0.0):.3f}, "
    return {
        "n_envs": trial.suggest_categorical("n_envs", [256, 512]),
        "n_steps": trial.suggest_categorical("n_steps", [32, 64]),
        "batch_size": trial.suggest_categorical("batch_size", [1024, 2048, 4096]),
        "n_epochs": trial.suggest_int("n_epochs", 3, 10),
        "learning_rate": f"lin_{trial.suggest_float('learning_rate', 3e-4, 3e-3, log=True):.3g}",
        "gamma": trial.suggest_categorical("gamma", [0.99, 0.995, 0.998]),
        "gae_lambda": trial.suggest_categorical("gae_lambda", [0.9, 0.95, 0.98]),
        "clip_range": trial.suggest_categorical("clip_range", [0.1, 0.2, 0.3]),
        "ent_coef": trial.suggest_float("ent_coef", 1e-8, 1e-2, log=True),
        "policy_kwargs": (
            f"dict({log_std}ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[{width}, {width}], "
            f"vf=[{width}, {width}]))"
        ),
    }


def a2c(trial: Any, action_type: str) -> dict[str, Any]:
    """A2C: learning rate, rollout length, gamma, GAE lambda, entropy, network."""
    return {
        "learning_rate": f"lin_{trial.suggest_float('learning_rate', 1e-4, 3e-3, log=True):.3g}",
        "n_steps": trial.suggest_categorical("n_steps", [5, 8, 16, 32]),
        "gamma": trial.suggest_categorical("gamma", [0.98, 0.99, 0.995]),
        "gae_lambda": trial.suggest_categorical("gae_lambda", [0.9, 0.95, 0.97, 1.0]),  # 0.97: the shipped recipes
        "ent_coef": trial.suggest_float("ent_coef", 1e-8, 1e-2, log=True),
        "policy_kwargs": _net(trial, "tanh", True, action_type == "continuous"),
    }


def _off_policy(trial: Any) -> dict[str, Any]:
    return {
        "learning_rate": trial.suggest_float("learning_rate", 1e-4, 3e-3, log=True),
        "batch_size": trial.suggest_categorical("batch_size", [128, 256, 512, 1024]),
        "gradient_steps": trial.suggest_categorical("gradient_steps", [2, 4, 8]),  # replay ratio = this / n_envs
        "gamma": trial.suggest_categorical("gamma", [0.98, 0.99, 0.995]),
        "learning_starts": trial.suggest_categorical("learning_starts", [1000, 10000]),
    }


def sac(trial: Any, action_type: str) -> dict[str, Any]:
    """SAC: learning rate, batch, replay ratio, gamma, tau, entropy target, network."""
    return {
        **_off_policy(trial),
        "tau": trial.suggest_categorical("tau", [0.005, 0.01, 0.02]),
        "ent_coef": trial.suggest_categorical("ent_coef", ["auto", "auto_0.1", "auto_0.01"]),
        "policy_kwargs": _net(trial, "relu", False, False),
    }


def td3(trial: Any, action_type: str) -> dict[str, Any]:
    """TD3: learning rate, batch, replay ratio, gamma, tau, exploration noise, network."""
    return {
        **_off_policy(trial),
        "tau": trial.suggest_categorical("tau", [0.005, 0.01, 0.02]),
        "noise_std": trial.suggest_float("noise_std", 0.05, 0.5),
        "policy_kwargs": _net(trial, "relu", False, False),
    }


def dqn(trial: Any, action_type: str) -> dict[str, Any]:
    """DQN: learning rate, batch, replay ratio, gamma, exploration schedule, target updates, network."""
    return {
        **_off_policy(trial),
        "exploration_fraction": trial.suggest_float("exploration_fraction", 0.05, 0.5),
        "exploration_final_eps": trial.suggest_float("exploration_final_eps", 0.01, 0.1),
        "target_update_interval": trial.suggest_categorical("target_update_interval", [1000, 10000, 30000]),
        "policy_kwargs": _net(trial, "relu", False, False),
    }


SEARCH_SPACES: dict[str, Callable[[Any, str], dict[str, Any]]] = {
    "ppo": ppo,
    "a2c": a2c,
    "sac": sac,
    "td3": td3,
    "dqn": dqn,
}


def suggest(algo: str, trial: Any, action_type: str) -> dict[str, Any]:
    """The trial's hyperparameters for ``algo`` (``ValueError`` for an unknown one)."""
    if algo not in SEARCH_SPACES:
        raise ValueError(f"algo must be one of {list(SEARCH_SPACES)}, got {algo!r}")
    return SEARCH_SPACES[algo](trial, action_type)
