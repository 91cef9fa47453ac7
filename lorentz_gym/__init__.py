"""lorentz-gym: Lorentz-force attitude control of a charged satellite as a Gymnasium benchmark.

Importing this package registers ``LorentzPendulum-v0`` (idempotent). It never
imports SB3, torch or matplotlib; those come with the ``agents`` and
``render`` extras and are loaded only where they are used.
"""

from __future__ import annotations

from typing import Any

from gymnasium.envs.registration import register, registry

from lorentz_gym.config import EnvConfig
from lorentz_gym.env import LorentzPendulumEnv
from lorentz_gym.physics import SatelliteParams
from lorentz_gym.task import RewardWeights

__version__ = "0.1.0"

ENV_ID = "LorentzPendulum-v0"
#: the same env with ``action_type="discrete"`` (its own id, so RL Zoo's YAML can key it)
DISCRETE_ENV_ID = "LorentzPendulumDiscrete-v0"
MAX_EPISODE_STEPS = 400
#: the pitch task on an eccentric orbit (``eccentricity`` kwarg, default 0.05; lorentz_gym.eccentric)
ECCENTRIC_ENV_ID = "LorentzPendulumEccentric-v0"
ECCENTRIC_DISCRETE_ENV_ID = "LorentzPendulumEccentricDiscrete-v0"
#: the pitch task on the rigid 3-D dumbbell in the tilted, rotating dipole (``dipole_tilt`` kwarg, deg;
#: lorentz_gym.spatial); ``action_type`` as v0's, no native vector env
SPATIAL_ENV_ID = "LorentzDumbbell3D-v0"

__all__ = [
    "DISCRETE_ENV_ID",
    "ECCENTRIC_DISCRETE_ENV_ID",
    "ECCENTRIC_ENV_ID",
    "ENV_ID",
    "MAX_EPISODE_STEPS",
    "SPATIAL_ENV_ID",
    "EnvConfig",
    "LorentzPendulumEnv",
    "RewardWeights",
    "SatelliteParams",
    "make_sb3_eccentric_vec_env",
    "make_sb3_vec_env",
]


def _register() -> None:
    """Register v0, its discrete id, the eccentric ids and ``LorentzDumbbell3D-v0``; idempotent."""
    for env_id, kwargs in ((ENV_ID, {}), (DISCRETE_ENV_ID, {"action_type": "discrete"})):
        if env_id in registry:
            continue
        register(
            id=env_id,
            entry_point="lorentz_gym.env:LorentzPendulumEnv",
            vector_entry_point="lorentz_gym.vector:LorentzPendulumVectorEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
            kwargs=kwargs,
        )
    for env_id, kwargs in ((ECCENTRIC_ENV_ID, {}), (ECCENTRIC_DISCRETE_ENV_ID, {"action_type": "discrete"})):
        if env_id in registry:
            continue
        register(
            id=env_id,
            entry_point="lorentz_gym.eccentric_env:LorentzPendulumEccentricEnv",
            vector_entry_point="lorentz_gym.eccentric_vector:LorentzPendulumEccentricVectorEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
            kwargs=kwargs,
        )
    if SPATIAL_ENV_ID not in registry:
        register(
            id=SPATIAL_ENV_ID,
            entry_point="lorentz_gym.spatial_env:LorentzDumbbell3DEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
        )


_register()


def make_sb3_vec_env(n_envs: int, seed: int | None = None, **env_kwargs: Any) -> Any:
    """A Stable-Baselines3 ``VecEnv`` over the native vector env (SB3 is imported lazily)."""
    from lorentz_gym.sb3 import make_sb3_vec_env as _make

    return _make(n_envs, seed=seed, **env_kwargs)


def make_sb3_eccentric_vec_env(n_envs: int, seed: int | None = None, **env_kwargs: Any) -> Any:
    """A Stable-Baselines3 ``VecEnv`` over the native ``LorentzPendulumEccentric-v0`` vector env (SB3 lazily)."""
    from lorentz_gym.eccentric_sb3 import make_sb3_eccentric_vec_env as _make

    return _make(n_envs, seed=seed, **env_kwargs)
