"""Stable-Baselines3 ``VecEnv`` over the native eccentric vector env (SB3 is imported only here).

``lorentz_gym.make_sb3_eccentric_vec_env(n_envs, seed=None, **env_kwargs)``: the SB3 adapter of
:mod:`lorentz_gym.sb3` (SAME_STEP autoreset, ``terminal_observation``, ``TimeLimit.truncated``)
over ``gym.make_vec("LorentzPendulumEccentric-v0", ...)``; ``infos[i]`` also carries
``true_anomaly`` (rad) and ``radius`` (m).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices

from lorentz_gym.eccentric_vector import ECC_INFO_KEYS, LorentzPendulumEccentricVectorEnv
from lorentz_gym.sb3 import LorentzSB3VecEnv

__all__ = ["LorentzEccentricSB3VecEnv", "make_sb3_eccentric_vec_env"]


class LorentzEccentricSB3VecEnv(LorentzSB3VecEnv):
    """:class:`~lorentz_gym.sb3.LorentzSB3VecEnv` over a :class:`LorentzPendulumEccentricVectorEnv`.

    ``get_attr("true_anomaly")`` / ``set_attr("true_anomaly", ...)`` index the per-env orbit phase.
    """

    #: v0's per-env info keys plus ``true_anomaly`` (rad) and ``radius`` (m).
    info_keys = ECC_INFO_KEYS

    def __init__(self, venv: LorentzPendulumEccentricVectorEnv) -> None:
        if not isinstance(venv.unwrapped, LorentzPendulumEccentricVectorEnv):
            raise ValueError(f"venv must be a LorentzPendulumEccentricVectorEnv, got {type(venv).__name__}")
        super().__init__(venv)

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """As the v0 adapter, with ``true_anomaly`` per env."""
        if attr_name == "true_anomaly":
            return [self.venv.true_anomaly[i].item() for i in self._indices(indices)]
        return super().get_attr(attr_name, indices)

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """As the v0 adapter, with ``true_anomaly`` per env."""
        if attr_name == "true_anomaly":
            self.venv.true_anomaly[self._indices(indices)] = value
            return
        super().set_attr(attr_name, value, indices)


def make_sb3_eccentric_vec_env(n_envs: int, seed: int | None = None, **env_kwargs: Any) -> LorentzEccentricSB3VecEnv:
    """An SB3 ``VecEnv`` of ``n_envs`` LorentzPendulumEccentric-v0 envs, natively batched.

    ``env_kwargs``: the single env's (``eccentricity`` included) plus the vector env's
    (``max_episode_steps``, ``render_mode``, ``backend``). With ``seed``, sub-env ``i`` starts
    from ``seed + i`` at the first ``reset()``.
    """
    import lorentz_gym  # noqa: F401  (registers the env)

    if isinstance(n_envs, bool) or not isinstance(n_envs, (int, np.integer)) or n_envs < 1:
        raise ValueError(f"n_envs must be an integer >= 1, got {n_envs!r}")
    venv = gym.make_vec("LorentzPendulumEccentric-v0", num_envs=int(n_envs), **env_kwargs)
    env = LorentzEccentricSB3VecEnv(venv)
    if seed is not None:
        env.seed(seed)
    return env
