"""The shipped PPO agents (compatibility names over :mod:`agents.learned`, which loads every algorithm).

``load_ppo_policy(env)`` = ``agents.learned.load_learned_policy("ppo", env)``: it picks
``agents/trained/ppo-<action_type>.zip`` for the env's ``config.action_type``, checks every file
against the manifest's SHA-256, reads the observation statistics without unpickling and runs the
actor in numpy. See :mod:`agents.learned` for the file formats and the safety checks.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from agents.learned import TRAINED_DIR, LearnedPolicy, load_learned_policy, load_learned_policy_from_files
from agents.learned import trained_paths as _trained_paths

__all__ = ["TRAINED_DIR", "PPOPolicy", "load_ppo_policy", "load_ppo_policy_from_files", "trained_paths"]

#: the PPO agent's class (every learned agent is a :class:`agents.learned.LearnedPolicy`)
PPOPolicy = LearnedPolicy


def trained_paths(action_type: str, directory: str | Path = TRAINED_DIR) -> dict[str, Path]:
    """Paths of the PPO model zip, observation statistics (.npz) and manifest for ``action_type``."""
    return _trained_paths("ppo", action_type, directory)


def load_ppo_policy(env: Any, directory: str | Path = TRAINED_DIR) -> LearnedPolicy:
    """Load the PPO agent for ``env``'s action type from ``directory`` (default: the shipped one)."""
    return load_learned_policy("ppo", env, directory)


def load_ppo_policy_from_files(
    model_path: str | Path,
    vecnormalize_path: str | Path | None = None,
    manifest_path: str | Path | None = None,
    action_type: str | None = None,
    observation_features: str | None = None,
    action_scale: float | None = None,
) -> LearnedPolicy:
    """Load a PPO zip (weights only) with its ``.npz`` statistics and manifest (see :mod:`agents.learned`;
    ``observation_features`` and ``action_scale``: the policy input features and output scale, needed without a
    manifest for an agent trained with them)."""
    return load_learned_policy_from_files(
        model_path,
        vecnormalize_path,
        manifest_path,
        algo="ppo",
        action_type=action_type,
        observation_features=observation_features,
        action_scale=action_scale,
    )
