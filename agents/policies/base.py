"""The policy interface shared by the analytic, optimal and learned policies.

Every policy follows Stable-Baselines3's calling convention::

    action, state = policy.predict(observation, state=None, episode_start=None, deterministic=True)

for one observation (shape ``(8,)``) or a batch (shape ``(N, 8)``). A batch
gives exactly the actions that predicting each row on its own gives.

Policies know the env only through its :class:`~lorentz_gym.config.EnvConfig`
(action type, alpha levels / alpha_max, dt, substeps, nominal parameters,
success tolerance, max_rate) and see the plant only through the observation
(:func:`lorentz_gym.task.decode_observation`). They never read the plant's
hidden ``R_scale``, ``alpha_gain`` or ``obs_noise``: robustness tests rely on
the policies being unaware of them.

Memory. Stateless policies return ``state=None``. A policy with per-episode
memory (the paper's switching rule remembers whether it has switched) keeps it
in the ``state`` it returns, an ``(N, k)`` float array, one row per env of the
batch; pass it back on the next call, with ``episode_start`` (bool, shape
``(N,)``) true on the first step of an episode to reset that row (SB3's
``evaluate_policy`` does both). ``state=None`` starts fresh memory for every
row, so a caller that never passes the state back gets a policy that
re-initialises on every call (documented per policy).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lorentz_gym.config import EnvConfig
from lorentz_gym.physics import rk4_step
from lorentz_gym.task import OBS_DIM, decode_observation

__all__ = ["Policy", "config_of"]


def config_of(env: Any) -> EnvConfig:
    """The :class:`EnvConfig` of a single env (wrapped or not), a vector env, or an ``EnvConfig`` itself."""
    if isinstance(env, EnvConfig):
        return env
    for candidate in (env, getattr(env, "unwrapped", None)):
        cfg = getattr(candidate, "config", None)
        if isinstance(cfg, EnvConfig):
            return cfg
    # gymnasium wrappers forward attribute access through get_wrapper_attr
    getter = getattr(env, "get_wrapper_attr", None)
    if getter is not None:
        try:
            cfg = getter("config")
        except AttributeError:
            cfg = None
        if isinstance(cfg, EnvConfig):
            return cfg
    raise ValueError(
        f"env must be a LorentzPendulum env (single or vector, with an EnvConfig at .config) or an EnvConfig, "
        f"got {type(env).__name__}"
    )


class Policy:
    """Base class: decoding, batching, action encoding and memory handling.

    Subclasses implement :meth:`_alpha`, which maps decoded batches to the
    charge ratio alpha to command (and the new memory rows).

    Attributes:
        config: the env configuration the policy was built for.
        name: the registry name of the policy.
        levels: the alphas the policy may command: the env's levels
            (discrete) or ``None`` (continuous, any alpha in [-alpha_max, alpha_max]).
        alpha_min, alpha_max: the commandable range of alpha.
    """

    name = "policy"
    #: number of memory columns per env (0: stateless)
    memory_size = 0

    def __init__(self, config: EnvConfig) -> None:
        self.config = config
        self.R = config.R  # nominal, s^-2
        self.omega0 = config.omega0  # nominal, rad/s
        if config.action_type == "continuous":
            self.levels: np.ndarray | None = None
            self.alpha_min, self.alpha_max = -config.alpha_max, config.alpha_max
        else:
            self.levels = np.asarray(config.alpha_levels, dtype=np.float64)
            self.alpha_min, self.alpha_max = float(self.levels.min()), float(self.levels.max())

    # -- helpers for subclasses ------------------------------------------------
    def predict_next(self, theta: np.ndarray, theta_dot: np.ndarray, alpha: Any) -> tuple[np.ndarray, np.ndarray]:
        """One control period of the nominal model (the core's rk4_step): (theta [rad], theta_dot [rad/s])."""
        cfg = self.config
        return rk4_step(theta, theta_dot, alpha, self.R, cfg.dt, cfg.substeps)

    def nearest_level(self, alpha: np.ndarray) -> np.ndarray:
        """The available alpha nearest to ``alpha`` (clip for continuous, nearest level for discrete)."""
        alpha = np.asarray(alpha, dtype=np.float64)
        if self.levels is None:
            return np.clip(alpha, self.alpha_min, self.alpha_max)
        idx = np.abs(alpha[..., None] - self.levels).argmin(axis=-1)
        return self.levels[idx]

    # -- the SB3-style interface ------------------------------------------------------
    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Action(s) for one observation ``(8,)`` or a batch ``(N, 8)``; SB3's convention.

        Returns ``(action, state)``: continuous actions as float32 ``(1,)`` /
        ``(N, 1)`` (``alpha / alpha_max``), discrete ones as int64 ``()`` /
        ``(N,)`` level indices. ``deterministic`` is accepted for
        compatibility; these policies are deterministic.
        """
        obs = np.asarray(observation, dtype=np.float64)
        single = obs.ndim == 1
        if obs.shape[-1:] != (OBS_DIM,) or obs.ndim not in (1, 2):
            raise ValueError(f"observation must have shape ({OBS_DIM},) or (N, {OBS_DIM}), got {obs.shape}")
        batch = obs.reshape(-1, OBS_DIM)
        n = batch.shape[0]
        memory = self._memory_in(state, episode_start, n)
        theta, theta_dot, target = decode_observation(batch, self.omega0)
        alpha, memory = self._alpha(theta, theta_dot, target, batch, memory)
        action = self.encode_action(np.asarray(alpha, dtype=np.float64).reshape(n))
        if single:
            action = action[0]
        return action, (memory if self.memory_size else None)

    def __call__(self, observation: Any) -> np.ndarray:
        """Shorthand for ``predict(observation)[0]`` (stateless use)."""
        return self.predict(observation)[0]

    # -- internals ------------------------------------------------------------------
    def _memory_in(self, state: Any, episode_start: Any, n: int) -> np.ndarray | None:
        if not self.memory_size:
            return None
        fresh = self.initial_memory(n)
        if state is None:
            return fresh
        mem = np.array(state, dtype=np.float64, copy=True).reshape(n, self.memory_size)
        if episode_start is not None:
            start = np.asarray(episode_start, dtype=bool).reshape(-1)
            if start.size == 1 and n > 1:
                start = np.repeat(start, n)
            mem[start] = fresh[start]
        return mem

    def initial_memory(self, n: int) -> np.ndarray:
        """Fresh memory rows (for policies with ``memory_size > 0``)."""
        return np.full((n, self.memory_size), np.nan)

    def encode_action(self, alpha: np.ndarray) -> np.ndarray:
        """The env actions of charge ratios ``alpha`` (N,): continuous float32 (N, 1) ``alpha / alpha_max`` (clipped
        to the bound), discrete int64 (N,) indices of the nearest levels."""
        if self.levels is None:
            return (np.clip(alpha, self.alpha_min, self.alpha_max) / self.config.alpha_max).astype(np.float32)[:, None]
        return np.abs(alpha[:, None] - self.levels).argmin(axis=1).astype(np.int64)

    def _alpha(
        self,
        theta: np.ndarray,
        theta_dot: np.ndarray,
        target: np.ndarray,
        obs: np.ndarray,
        memory: np.ndarray | None,
    ) -> tuple[np.ndarray, np.ndarray | None]:
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}(action_type={self.config.action_type!r})"
