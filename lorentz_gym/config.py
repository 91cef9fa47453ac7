"""Validated configuration shared by the single and the vector env.

Every keyword argument of ``LorentzPendulum-v0`` is checked here once, so the
single env and the vector env accept exactly the same arguments and reject bad
ones with the same ``ValueError`` (naming the argument and its allowed range).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from gymnasium import spaces

from lorentz_gym.physics import SatelliteParams
from lorentz_gym.task import RewardWeights, observation_bounds

__all__ = ["ACTION_TYPES", "DEFAULT_ALPHA_LEVELS", "EnvConfig"]

ACTION_TYPES = ("continuous", "discrete")
DEFAULT_ALPHA_LEVELS = (-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0)


def _real(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return value


def _positive(name: str, value: Any) -> float:
    value = _real(name, value)
    if value <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return value


@dataclass(frozen=True)
class EnvConfig:
    """All settings of a LorentzPendulum env, validated (see the env's docstring for meanings)."""

    action_type: str = "continuous"
    alpha_max: float = 3.0
    alpha_levels: tuple[float, ...] = DEFAULT_ALPHA_LEVELS
    dt: float = 30.0
    substeps: int = 4
    target: float | None = None
    params: SatelliteParams = field(default_factory=SatelliteParams)
    reward_weights: RewardWeights = field(default_factory=RewardWeights)
    success_tolerance: float = 0.05
    max_rate: float = 6.0
    R_scale: float = 1.0
    alpha_gain: float = 1.0
    obs_noise: float = 0.0

    @classmethod
    def from_kwargs(
        cls,
        action_type: str = "continuous",
        alpha_max: float = 3.0,
        alpha_levels: Sequence[float] | None = None,
        dt: float = 30.0,
        substeps: int = 4,
        target: float | None = None,
        params: SatelliteParams | Mapping[str, float] | None = None,
        reward_weights: RewardWeights | Mapping[str, float] | None = None,
        success_tolerance: float = 0.05,
        max_rate: float = 6.0,
        R_scale: float = 1.0,
        alpha_gain: float = 1.0,
        obs_noise: float = 0.0,
    ) -> EnvConfig:
        """Validate the env's keyword arguments; ``ValueError`` names the first bad one."""
        if action_type not in ACTION_TYPES:
            raise ValueError(f"action_type must be one of {ACTION_TYPES}, got {action_type!r}")
        alpha_max = _positive("alpha_max", alpha_max)
        if alpha_levels is None:
            levels = DEFAULT_ALPHA_LEVELS
        else:
            if isinstance(alpha_levels, (str, bytes)) or not isinstance(alpha_levels, (Sequence, np.ndarray)):
                raise ValueError(f"alpha_levels must be a sequence of real numbers, got {alpha_levels!r}")
            levels = tuple(_real("alpha_levels[...]", v) for v in alpha_levels)
            if len(levels) < 2:
                raise ValueError(f"alpha_levels must hold at least 2 levels, got {len(levels)}")
            if len(set(levels)) != len(levels):
                raise ValueError(f"alpha_levels must be distinct, got {levels}")
        dt = _positive("dt", dt)
        if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) or not 1 <= substeps <= 1000:
            raise ValueError(f"substeps must be an integer in [1, 1000], got {substeps!r}")
        if target is not None:
            target = _real("target", target) % (2.0 * math.pi)
        if params is None:
            params = SatelliteParams()
        elif isinstance(params, Mapping):
            params = SatelliteParams(**params)
        elif not isinstance(params, SatelliteParams):
            raise ValueError(f"params must be a SatelliteParams or a mapping of its fields, got {params!r}")
        if reward_weights is None:
            reward_weights = RewardWeights()
        elif isinstance(reward_weights, Mapping):
            unknown = set(reward_weights) - set(RewardWeights.__dataclass_fields__)
            if unknown:
                raise ValueError(
                    f"reward_weights has unknown keys {sorted(unknown)}; allowed: "
                    f"{sorted(RewardWeights.__dataclass_fields__)}"
                )
            reward_weights = RewardWeights(**reward_weights)
        elif not isinstance(reward_weights, RewardWeights):
            raise ValueError(f"reward_weights must be a RewardWeights or a mapping, got {reward_weights!r}")
        success_tolerance = _positive("success_tolerance", success_tolerance)
        max_rate = _positive("max_rate", max_rate)
        # RK4 stability/accuracy: the fastest linear rate is sqrt(2 + |alpha|) omega0
        h_omega = dt / int(substeps) * params.omega0 * math.sqrt(2.0 + max(alpha_max, *map(abs, levels)))
        if h_omega > 1.0:
            raise ValueError(
                f"dt / substeps = {dt / int(substeps):g} s is too long for RK4 on this system "
                f"(need dt/substeps * omega0 * sqrt(2 + alpha_max) <= 1, got {h_omega:.3g}); "
                "raise substeps or lower dt"
            )
        R_scale = _positive("R_scale", R_scale)
        alpha_gain = _real("alpha_gain", alpha_gain)
        obs_noise = _real("obs_noise", obs_noise)
        if obs_noise < 0.0:
            raise ValueError(f"obs_noise must be >= 0, got {obs_noise!r}")
        return cls(
            action_type=action_type,
            alpha_max=alpha_max,
            alpha_levels=levels,
            dt=dt,
            substeps=int(substeps),
            target=target,
            params=params,
            reward_weights=reward_weights,
            success_tolerance=success_tolerance,
            max_rate=max_rate,
            R_scale=R_scale,
            alpha_gain=alpha_gain,
            obs_noise=obs_noise,
        )

    # -- derived --------------------------------------------------------------
    @property
    def R(self) -> float:
        """Nominal R (s^-2) that policies and observations use."""
        return self.params.R

    @property
    def true_R(self) -> float:
        """R (s^-2) of the simulated plant: params.R * R_scale."""
        return self.params.R * self.R_scale

    @property
    def omega0(self) -> float:
        """Nominal omega0 = sqrt(R), rad/s."""
        return self.params.omega0

    @property
    def alpha_bound(self) -> float:
        """Largest |alpha| a policy can command with this action space."""
        if self.action_type == "continuous":
            return self.alpha_max
        return max(abs(v) for v in self.alpha_levels)

    def action_space(self) -> spaces.Space:
        """The single-env action space."""
        if self.action_type == "continuous":
            return spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        return spaces.Discrete(len(self.alpha_levels))

    def observation_space(self) -> spaces.Box:
        """The single-env observation space."""
        low, high = observation_bounds(self.max_rate)
        return spaces.Box(low, high, dtype=np.float32)

    def commanded_alpha(self, action: Any) -> float:
        """alpha (before the actuator gain) for one single-env action.

        Continuous: ``alpha_max * clip(a, -1, 1)`` (out-of-range values are
        clipped; NaN/inf raise ``ValueError``). Discrete: ``alpha_levels[a]``.
        """
        if self.action_type == "continuous":
            if type(action) is np.ndarray and action.shape == (1,):  # the common case, ~4x faster
                x = float(action[0])
            else:
                a = np.asarray(action, dtype=np.float64).reshape(-1)
                if a.size != 1:
                    raise ValueError(f"action must hold exactly 1 value, got shape {np.shape(action)}")
                x = float(a[0])
            if not math.isfinite(x):
                raise ValueError(f"action must be finite (in [-1, 1]; larger values are clipped), got {x!r}")
            return self.alpha_max * min(max(x, -1.0), 1.0)
        try:
            i = int(action)
        except (TypeError, ValueError):
            raise ValueError(
                f"action must be an integer in [0, {len(self.alpha_levels) - 1}], got {action!r}"
            ) from None
        if i != action or not 0 <= i < len(self.alpha_levels):
            raise ValueError(f"action must be an integer in [0, {len(self.alpha_levels) - 1}], got {action!r}")
        return self.alpha_levels[i]

    def commanded_alpha_batch(self, actions: Any, num_envs: int) -> np.ndarray:
        """Vectorized :meth:`commanded_alpha` for ``num_envs`` actions; float64 array (N,)."""
        if self.action_type == "continuous":
            a = np.asarray(actions, dtype=np.float64).reshape(num_envs, -1)
            if a.shape[1] != 1:
                raise ValueError(f"actions must have shape ({num_envs}, 1), got {np.shape(actions)}")
            a = a[:, 0]
            if not np.all(np.isfinite(a)):
                raise ValueError("actions must be finite (in [-1, 1]; larger values are clipped), got NaN or inf")
            return self.alpha_max * np.clip(a, -1.0, 1.0)
        a = np.asarray(actions)
        if a.shape != (num_envs,) or not np.issubdtype(a.dtype, np.integer):
            ok = a.shape == (num_envs,) and np.all(np.isfinite(a)) and np.all(a == np.round(a))
            if not ok:
                raise ValueError(
                    f"actions must be {num_envs} integers in [0, {len(self.alpha_levels) - 1}], got {actions!r}"
                )
        idx = a.astype(np.int64)
        if np.any(idx < 0) or np.any(idx >= len(self.alpha_levels)):
            raise ValueError(f"actions must be integers in [0, {len(self.alpha_levels) - 1}], got {actions!r}")
        return np.asarray(self.alpha_levels, dtype=np.float64)[idx]

    def to_kwargs(self) -> dict[str, Any]:
        """Plain-Python keyword arguments that rebuild this configuration (JSON-friendly)."""
        from dataclasses import asdict

        return {
            "action_type": self.action_type,
            "alpha_max": self.alpha_max,
            "alpha_levels": list(self.alpha_levels),
            "dt": self.dt,
            "substeps": self.substeps,
            "target": self.target,
            "params": asdict(self.params),
            "reward_weights": asdict(self.reward_weights),
            "success_tolerance": self.success_tolerance,
            "max_rate": self.max_rate,
            "R_scale": self.R_scale,
            "alpha_gain": self.alpha_gain,
            "obs_noise": self.obs_noise,
        }
