"""Validated configuration shared by the single and the vector env.

Every keyword argument of ``LorentzPendulum-v0`` is checked here once, so the
single env and the vector env accept exactly the same arguments and reject bad
ones with the same ``ValueError`` (naming the argument and its allowed range).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields, is_dataclass
from typing import Any

import numpy as np
from gymnasium import spaces

from lorentz_gym.physics import TWO_PI, SatelliteParams
from lorentz_gym.task import RewardWeights, StepConsts, observation_bounds
from lorentz_gym.validate import finite_real, integer_in_range

__all__ = ["ACTION_TYPES", "DEFAULT_ALPHA_LEVELS", "MAX_OBS_NOISE", "MAX_SUBSTEPS", "EnvConfig"]

ACTION_TYPES = ("continuous", "discrete")
DEFAULT_ALPHA_LEVELS = (-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0)
#: Largest ``substeps`` accepted.
MAX_SUBSTEPS = 1000
#: Largest ``obs_noise`` accepted (rad on theta, omega0 on the rate): far beyond any useful
#: sensor model, and it keeps the noisy angles inside the compiled kernels' trigonometry range.
MAX_OBS_NOISE = 10.0


def _check_numeric(name: str, value: Any) -> None:
    """``ValueError`` unless ``value`` holds numbers (no strings, bytes or objects)."""
    if isinstance(value, (str, bytes)) or np.asarray(value).dtype.kind not in "biuf":
        raise ValueError(f"{name} must be numbers, got {value!r}")


def _settings(name: str, value: Any, cls: type) -> Any:
    """``value`` as a ``cls`` (a settings dataclass): itself, None (the defaults) or a mapping of its fields."""
    if value is None:
        return cls()
    if isinstance(value, Mapping):
        allowed = [f.name for f in fields(cls)]
        unknown = sorted(set(value) - set(allowed))
        if unknown:
            raise ValueError(f"{name} has unknown keys {unknown}; allowed: {allowed}")
        return cls(**value)
    if not isinstance(value, cls):
        raise ValueError(f"{name} must be a {cls.__name__} or a mapping of its fields, got {value!r}")
    return value


@dataclass(frozen=True)
class EnvConfig:
    """All settings of a LorentzPendulum env, validated (see the env's docstring for meanings).

    The fields are listed once, here: ``EnvConfig(**kwargs)`` (or :meth:`from_kwargs`) validates
    and normalizes them in ``__post_init__`` (a ``ValueError`` names the first bad one and its
    allowed range), and :meth:`to_kwargs` is derived from the same fields.
    """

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
    charge_time_constant: float = 0.0

    def __post_init__(self) -> None:
        def put(name: str, value: Any) -> None:
            object.__setattr__(self, name, value)

        if self.action_type not in ACTION_TYPES:
            raise ValueError(f"action_type must be one of {ACTION_TYPES}, got {self.action_type!r}")
        put("alpha_max", finite_real("alpha_max", self.alpha_max, low=0.0, low_open=True))
        levels = DEFAULT_ALPHA_LEVELS if self.alpha_levels is None else self.alpha_levels
        if isinstance(levels, (str, bytes)) or not isinstance(levels, (Sequence, np.ndarray)):
            raise ValueError(f"alpha_levels must be a sequence of real numbers, got {levels!r}")
        levels = tuple(finite_real("alpha_levels[...]", v) for v in levels)
        if len(levels) < 2:
            raise ValueError(f"alpha_levels must hold at least 2 levels, got {len(levels)}")
        if len(set(levels)) != len(levels):
            raise ValueError(f"alpha_levels must be distinct, got {levels}")
        put("alpha_levels", levels)
        put("dt", finite_real("dt", self.dt, low=0.0, low_open=True, unit="s"))
        put("substeps", integer_in_range("substeps", self.substeps, 1, MAX_SUBSTEPS))
        if self.target is not None:
            put("target", finite_real("target", self.target, unit="rad") % TWO_PI)
        put("params", _settings("params", self.params, SatelliteParams))
        put("reward_weights", _settings("reward_weights", self.reward_weights, RewardWeights))
        put("success_tolerance", finite_real("success_tolerance", self.success_tolerance, low=0.0, low_open=True))
        put("max_rate", finite_real("max_rate", self.max_rate, low=0.0, low_open=True))
        # RK4 stability/accuracy: the fastest linear rate is sqrt(2 + |alpha|) omega0
        h = self.dt / self.substeps
        h_omega = h * self.params.omega0 * math.sqrt(2.0 + max(self.alpha_max, *map(abs, levels)))
        if h_omega > 1.0:
            raise ValueError(
                f"dt / substeps = {h:g} s is too long for RK4 on this system "
                f"(need dt/substeps * omega0 * sqrt(2 + alpha_max) <= 1, got {h_omega:.3g}); "
                "raise substeps or lower dt"
            )
        put("R_scale", finite_real("R_scale", self.R_scale, low=0.0, low_open=True))
        put("alpha_gain", finite_real("alpha_gain", self.alpha_gain))
        put("obs_noise", finite_real("obs_noise", self.obs_noise, low=0.0, high=MAX_OBS_NOISE))
        put("charge_time_constant", finite_real("charge_time_constant", self.charge_time_constant, low=0.0, unit="s"))

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> EnvConfig:
        """Validate the env's keyword arguments; ``ValueError`` names the first bad one (or unknown ones)."""
        names = [f.name for f in fields(cls)]
        unknown = sorted(set(kwargs) - set(names))
        if unknown:
            raise ValueError(f"unknown env argument(s) {unknown}; valid: {names}")
        return cls(**kwargs)

    def step_consts(self) -> StepConsts:
        """The constants :func:`lorentz_gym.task.transition` reads for this configuration."""
        return StepConsts(
            true_R=self.true_R,
            R=self.R,
            omega0=self.omega0,
            dt=self.dt,
            substeps=self.substeps,
            max_rate=self.max_rate,
            alpha_max=self.alpha_max,
            success_tolerance=self.success_tolerance,
            alpha_per_q_over_m=self.params.q_over_m_to_alpha(1.0),
            obs_noise=self.obs_noise,
            charge_time_constant=self.charge_time_constant,
            weights=self.reward_weights.values(),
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
            # the common case (a float array of shape (1,)) first: item() gives a Python float only for floats
            x = action.item() if type(action) is np.ndarray and action.shape == (1,) else None
            if type(x) is not float:
                _check_numeric("action", action)
                a = np.asarray(action, dtype=np.float64).reshape(-1)
                if a.size != 1:
                    raise ValueError(f"action must hold exactly 1 value, got shape {np.shape(action)}")
                x = float(a[0])
            if not math.isfinite(x):
                raise ValueError(f"action must be finite (in [-1, 1]; larger values are clipped), got {x!r}")
            return self.alpha_max * min(max(x, -1.0), 1.0)
        try:
            _check_numeric("action", action)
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
        _check_numeric("actions", actions)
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
        out = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if is_dataclass(value):
                value = asdict(value)
            elif isinstance(value, tuple):
                value = list(value)
            out[f.name] = value
        return out
