"""Policy input features: the size and phase of the swing about the nearest pole (theta = 0 or pi).

Why (agents/README.md, rounds 6-10): every learned agent failed the starts within ~0.01 rad or
0.01 omega0 of rest at theta = 0 or pi with a far target. There the swing grows only under a charge
that is timed to its phase (bang-bang pumping: destabilizing while the swing moves out, restoring while
it comes back) or held destabilizing (alpha < -2 near 0, > 2 near pi), and the env's observation shows
the swing as ``sin(theta)`` and ``theta_dot / omega0`` of a few 1e-3: a tanh network is nearly constant
over that patch, so it cannot switch with the phase there, nor tell a swing of 0.01 rad from one of
0.1. Rolled out, the agents held a charge inside the stable band -2 < alpha < 2, where the swing never
grows. Curricula (round 8's tiny starts) and reward shaping (round 9's :mod:`agents.shaping`) did not
change that. Round 10 gave the network these inputs instead (agents/README.md, "Round 10": what they
changed, over 5 seeds each, and what they did not).

The features are the action-angle coordinates of the linearized swing at alpha = 0 (frequency
sqrt(2) omega0 about either pole), computed from the observation alone::

    a       = sin(theta)**2 + (theta_dot / omega0)**2 / 2       # E0 / R: the squared swing size, 0 at rest
    size    = ln(a + eps)                                         # eps = 1e-6: -13.8 at rest, <= ln(19)
    phase_s = sin(theta) / sqrt(a + eps)                          # the swing's phase: cos and sin of the
    phase_r = theta_dot / omega0 / sqrt(2 (a + eps))              #   angle on the linear swing's circle

``size`` resolves every swing from 1e-3 rad to a full turn on one scale; the phase pair is scale-free
(|phase| <= 1, 0 at exact rest), so "switch the charge with the phase" reads the same at 0.01 rad as
at 0.5. Far from the poles they are smooth functions of the observation like any other.

:class:`PolePhaseFeatures` appends them to the observation of an SB3 VecEnv (a Zoo
``vec_env_wrapper`` entry, after any start curriculum, inside ``VecNormalize``); the trainer, every
evaluation it runs and :class:`agents.learned.LearnedPolicy` apply :func:`with_features` to the env's
observation the same way (the manifest records ``observation_features``), so the env, its observation
space and its contracts are unchanged: the features are part of the policy, not of the task.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvObs, VecEnvStepReturn

from lorentz_gym.task import OBS_NAMES

__all__ = [
    "FEATURE_SETS",
    "POLE_PHASE_NAMES",
    "PolePhaseFeatures",
    "feature_dim",
    "pole_phase_features",
    "swing_size_squared",
    "with_features",
]

_SIN, _RATE = OBS_NAMES.index("sin_theta"), OBS_NAMES.index("rate")
#: the floor added to ``a`` before the logarithm and the square root (the squared size of a 1e-3 rad swing)
SIZE_EPSILON = 1e-6
#: the names of the features :func:`pole_phase_features` returns, in order
POLE_PHASE_NAMES = ("log_swing_size", "phase_sin", "phase_rate")


def swing_size_squared(sin_theta: Any, rate: Any) -> Any:
    """``a = sin(theta)^2 + (theta_dot / omega0)^2 / 2`` (= E0 / R, dimensionless): 0 at rest at theta = 0 or pi.

    ``rate`` is ``theta_dot / omega0`` (the observation's entry). Near either pole ``sqrt(a)`` is the
    amplitude (rad) of the linearized swing at alpha = 0.
    """
    return sin_theta * sin_theta + 0.5 * rate * rate


def pole_phase_features(obs: Any) -> np.ndarray:
    """The features ``(ln(a + eps), sin(theta) / sqrt(a + eps), rate / sqrt(2 (a + eps)))`` of each
    observation (shape ``(..., 8)`` -> ``(..., 3)``, float64); see the module docstring."""
    o = np.asarray(obs, dtype=np.float64)
    s, rate = o[..., _SIN], o[..., _RATE]
    a = swing_size_squared(s, rate) + SIZE_EPSILON
    root = np.sqrt(a)
    return np.stack([np.log(a), s / root, rate / (math.sqrt(2.0) * root)], axis=-1)


#: feature set name -> (function of the observation, its feature count)
FEATURE_SETS: dict[str, tuple[Callable[[Any], np.ndarray], int]] = {
    "pole-phase": (pole_phase_features, len(POLE_PHASE_NAMES)),
}


def _check_name(name: str) -> None:
    if name not in FEATURE_SETS:
        raise ValueError(f"observation_features must be one of {sorted(FEATURE_SETS)} or None, got {name!r}")


def feature_dim(name: str | None) -> int:
    """How many inputs the feature set ``name`` adds to the observation (0 for None)."""
    if name is None:
        return 0
    _check_name(name)
    return FEATURE_SETS[name][1]


def with_features(obs: Any, name: str | None) -> np.ndarray:
    """The observation(s) with the feature set ``name`` appended (float32, as SB3 feeds them; None: unchanged)."""
    if name is None:
        return np.asarray(obs, dtype=np.float32)
    _check_name(name)
    o = np.asarray(obs, dtype=np.float32)
    extra = FEATURE_SETS[name][0](o)
    return np.concatenate([o, extra.astype(np.float32)], axis=-1)


def _feature_bounds(max_rate: float) -> tuple[np.ndarray, np.ndarray]:
    a_max = 1.0 + 0.5 * max_rate * max_rate
    low = np.array([math.log(SIZE_EPSILON), -1.0, -1.0], dtype=np.float32)
    high = np.array([math.log(a_max + SIZE_EPSILON), 1.0, 1.0], dtype=np.float32)
    return low, high


class PolePhaseFeatures(VecEnvWrapper):
    """Append :func:`pole_phase_features` to every observation of ``venv`` (and to ``terminal_observation``).

    Its observation space is the env's with three more entries (bounds: ``size`` in
    [ln(eps), ln(1 + max_rate^2 / 2 + eps)], the phases in [-1, 1]). ``seed`` is accepted and unused
    (the trainer passes its seed to every wrapper).
    """

    #: the feature set this wrapper appends (the manifest's ``observation_features``)
    feature_set = "pole-phase"

    def __init__(self, venv: VecEnv, seed: int | None = None) -> None:
        del seed
        low, high = venv.observation_space.low, venv.observation_space.high
        if low.shape != (len(OBS_NAMES),):
            raise ValueError(
                f"PolePhaseFeatures wraps a LorentzPendulum-v0 VecEnv (observation shape ({len(OBS_NAMES)},)), "
                f"got {low.shape}"
            )
        f_low, f_high = _feature_bounds(float(high[_RATE]))
        space = spaces.Box(np.concatenate([low, f_low]), np.concatenate([high, f_high]), dtype=np.float32)
        super().__init__(venv, observation_space=space)

    def reset(self) -> VecEnvObs:
        return with_features(self.venv.reset(), self.feature_set)

    def step_wait(self) -> VecEnvStepReturn:
        obs, rewards, dones, infos = self.venv.step_wait()
        for info in infos:
            if "terminal_observation" in info:
                info["terminal_observation"] = with_features(info["terminal_observation"], self.feature_set)
        return with_features(obs, self.feature_set), rewards, dones, infos
