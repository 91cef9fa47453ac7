"""The control task on top of the physics: observation, reward and success.

Pure functions of the state, shared by :class:`~lorentz_gym.env.LorentzPendulumEnv`
and :class:`~lorentz_gym.vector.LorentzPendulumVectorEnv` (and by the policies
that decode observations), so the single and the vector env cannot drift
apart. Like :mod:`lorentz_gym.physics` they take ``xp=SCALAR`` for Python
floats or ``xp=np`` for arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from lorentz_gym.physics import energy

__all__ = [
    "OBS_DIM",
    "OBS_NAMES",
    "RewardWeights",
    "decode_observation",
    "equilibrium_alpha",
    "observation_bounds",
    "observation_components",
    "reward",
    "target_energy_error",
]

#: Names of the observation entries, in order.
OBS_NAMES = (
    "cos_theta",
    "sin_theta",
    "rate",  # theta_dot / omega0, clipped to +-max_rate
    "cos_target",
    "sin_target",
    "sin_error",  # sin(theta - target)
    "cos_error",  # cos(theta - target)
    "energy_error",  # tanh((J*(s) - J*(target)) / R), J* about alpha* of the target
)
OBS_DIM = len(OBS_NAMES)


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the per-step reward (see :func:`reward`).

    Attributes:
        distance: weight of the dense closeness term ``C(d)`` in [0, 1] (1 at the target, 0 at d >= pi).
        hold: bonus per step while ``d <= success_tolerance``.
        energy: weight of the potential-based energy shaping term.
        charge: cost per step of ``|alpha| / alpha_max`` (charge use).
        tumble: penalty (subtracted) on the step that terminates by tumbling.
        distance_scale: scale ``d0`` (> 0, same units as ``d``) of the closeness term's logarithmic
            profile ``C(d) = 1 - ln(1 + min(d, pi)/d0) / ln(1 + pi/d0)``: small ``d0`` makes it steep near
            the target (a strong pull from d ~ 0.1 into the tolerance), large ``d0`` (>> pi) makes it the
            linear ``1 - min(d, pi)/pi``.
    """

    distance: float = 1.0
    hold: float = 5.0
    energy: float = 1.0
    charge: float = 0.05
    tumble: float = 50.0
    distance_scale: float = 0.05

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
                raise ValueError(f"reward weight {f.name!r} must be a real number, got {value!r}")
            if not math.isfinite(float(value)) or float(value) < 0.0:
                raise ValueError(f"reward weight {f.name!r} must be finite and >= 0, got {value!r}")
            object.__setattr__(self, f.name, float(value))
        if self.distance_scale <= 0.0:
            raise ValueError(f"reward weight 'distance_scale' must be finite and > 0, got {self.distance_scale!r}")


def equilibrium_alpha(target: Any, xp: Any = np) -> Any:
    """The charge ratio alpha* = -2 cos(target) for which (target, 0) is an equilibrium."""
    return -2.0 * xp.cos(target)


def target_energy_error(theta: Any, theta_dot: Any, target: Any, R: float, xp: Any = np) -> Any:
    """(J*(theta, theta_dot) - J*(target, 0)) / R, with J* the energy at alpha* of the target.

    Zero on the target's separatrix (for targets that are saddles of alpha*);
    its sign says whether energy must be removed (> 0) or added (< 0).
    """
    a_star = equilibrium_alpha(target, xp)
    return (energy(theta, theta_dot, a_star, R, xp) - energy(target, 0.0 * target, a_star, R, xp)) / R


def observation_components(
    theta: Any, theta_dot: Any, target: Any, R: float, omega0: float, max_rate: float, xp: Any = np
) -> tuple[Any, ...]:
    """The observation entries (see :data:`OBS_NAMES`) as a tuple, float64."""
    c, s = xp.cos(theta), xp.sin(theta)
    ct, st = xp.cos(target), xp.sin(target)
    rate = xp.minimum(xp.maximum(theta_dot / omega0, -max_rate), max_rate)
    e = xp.tanh(target_energy_error(theta, theta_dot, target, R, xp))
    # sin/cos of (theta - target) from the angle-difference identities
    return (c, s, rate, ct, st, s * ct - c * st, c * ct + s * st, e)


def observation_bounds(max_rate: float) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) float32 bounds of the observation."""
    high = np.ones(OBS_DIM, dtype=np.float32)
    high[2] = max_rate
    return -high, high


def decode_observation(obs: Any, omega0: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Recover (theta [rad, in [0, 2pi)], theta_dot [rad/s], target [rad, in [0, 2pi)]) from observations.

    Works on one observation (shape ``(OBS_DIM,)``) or a batch ``(N, OBS_DIM)``.
    ``theta_dot`` is exact only below the clipping limit ``max_rate``.
    """
    o = np.asarray(obs, dtype=np.float64)
    theta = np.arctan2(o[..., 1], o[..., 0]) % (2.0 * np.pi)
    target = np.arctan2(o[..., 4], o[..., 3]) % (2.0 * np.pi)
    return theta, o[..., 2] * omega0, target


def reward(
    distance_after: Any,
    energy_error_before: Any,
    energy_error_after: Any,
    alpha: Any,
    alpha_max: float,
    success_tolerance: float,
    weights: RewardWeights,
    xp: Any = np,
) -> Any:
    """Per-step reward (without the tumbling penalty, which the env adds).

    ``r = w_d C(d) + w_h [d <= tol] + w_e (Phi' - Phi) - w_c |alpha|/alpha_max``

    with ``d`` the distance to the target after the step,

    * the closeness ``C(d) = 1 - ln(1 + min(d, pi)/d0) / ln(1 + pi/d0)`` in [0, 1], ``d0 =
      weights.distance_scale``: decreasing in ``d``, 1 at the target, 0 for ``d >= pi``; its
      logarithmic profile keeps a useful slope both far away and close in (at the default
      ``d0 = 0.05`` the slope at ``d = 0.05`` is 7 times that of ``1 - d/pi``), so a policy
      that settles next to the target, not in the tolerance, is penalized;
    * the holding bonus ``[d <= tol]``: the task's success condition, paid every step it holds;
    * the potential-based energy shaping with ``Phi = -tanh(|J* - J*_target| / R)``
      (``energy_error_*`` are the signed ``(J* - J*_target)/R`` before and after the step): it
      guides toward the target's energy level (the separatrix through the target saddle)
      without changing which policies are optimal (up to discounting); it lies in (-w_e, w_e);
    * the charge cost ``|alpha| / alpha_max``.

    Every term but the shaping depends only on the distance to the target and the charge
    used, so the reward states "reach the target attitude and hold it, with little charge".
    The whole reward lies in ``[-w_e - w_c, w_d + w_h + w_e]`` (``alpha`` within the
    action bound).
    """
    d0 = weights.distance_scale
    closeness = 1.0 - xp.log1p(xp.minimum(distance_after, math.pi) / d0) / xp.log1p(math.pi / d0)
    held = 1.0 * (distance_after <= success_tolerance)
    shaping = xp.tanh(xp.abs(energy_error_before)) - xp.tanh(xp.abs(energy_error_after))
    return (
        weights.distance * closeness
        + weights.hold * held
        + weights.energy * shaping
        - weights.charge * xp.abs(alpha) / alpha_max
    )
