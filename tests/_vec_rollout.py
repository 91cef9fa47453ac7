"""Observations of an SB3 VecEnv along a fixed action sequence (for the action-wrapper tests)."""

from __future__ import annotations

import numpy as np


def rollout_observations(venv, actions: np.ndarray, seed: int = 5) -> np.ndarray:
    """``venv`` seeded with ``seed`` and reset, then stepped with ``actions[t]`` (shape (T, n_envs, ...)): the
    observations ``(T + 1, n_envs, obs_dim)``, the reset's first."""
    venv.seed(seed)
    obs = [venv.reset()]
    for a in actions:
        o, _, _, _ = venv.step(a)
        obs.append(o)
    return np.asarray(obs)
