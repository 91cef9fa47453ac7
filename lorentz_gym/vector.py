"""A natively batched ``LorentzPendulum-v0``: one physics step for all N envs.

``gym.make_vec("LorentzPendulum-v0", num_envs=N, **kwargs)`` returns
:class:`LorentzPendulumVectorEnv` (the registration's ``vector_entry_point``).
It takes the single env's keyword arguments (validated by the same
:meth:`EnvConfig.from_kwargs`), computes with the same core functions
(:mod:`lorentz_gym.physics`, :mod:`lorentz_gym.task`) on float64 arrays, and
gives the same observations, rewards, flags and info as N single envs (to
~1e-15; the tests check 1e-10).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from lorentz_gym import fast
from lorentz_gym.config import EnvConfig
from lorentz_gym.env import RESET_OPTION_KEYS, check_reset_options
from lorentz_gym.physics import TAYLOR_MAX_OFFSET, TWO_PI, distance, energy, rk4_step, wrap_to_2pi
from lorentz_gym.task import observation_components, reward, target_energy_error

__all__ = ["INFO_KEYS", "LorentzPendulumVectorEnv"]

#: The keys of ``info`` (as in the single env), each an array of length ``num_envs``
#: with a boolean ``"_" + key`` mask (Gymnasium's vector-info convention).
INFO_KEYS = ("theta", "theta_dot", "target", "alpha", "q_over_m", "energy", "distance", "time", "is_success")


class LorentzPendulumVectorEnv(VectorEnv):
    r"""``num_envs`` copies of :class:`~lorentz_gym.env.LorentzPendulumEnv`, stepped together.

    ## Arguments

    ``gym.make_vec("LorentzPendulum-v0", num_envs=N, **kwargs)`` or
    ``LorentzPendulumVectorEnv(num_envs, max_episode_steps=400, render_mode=None, backend="auto", **kwargs)``:

    * every keyword argument of the single env (same validation, same ``ValueError``);
    * ``num_envs`` (int >= 1); ``max_episode_steps`` (int >= 1 or None, default 400 as registered):
      the env's own time limit, ``truncated`` at that many steps;
    * ``render_mode``: None or "rgb_array" (``render()`` gives one frame per env);
    * ``backend``: "auto" (numba if installed, else numpy), "numba" or "numpy". "numpy" is the
      reference (the core's functions on arrays); "numba" compiles the same functions into one
      loop over the envs, with the RK4 stages' sin/cos by angle addition
      (:func:`~lorentz_gym.physics.sincos_shift`) and branch-free polynomial sin/cos/tanh so
      the loop vectorizes. The two agree to ~1e-15 (tests check 1e-12).

    ## Semantics

    Spaces: ``single_observation_space`` / ``single_action_space`` are the single env's, the
    batched ones come from ``batch_space``. State is float64. ``metadata["autoreset_mode"]`` is
    ``AutoresetMode.NEXT_STEP``: the step after an env ends resets it (its action is ignored,
    reward 0, both flags False, obs/info those of the reset), exactly like ``SyncVectorEnv``.

    ``info`` carries the single env's keys (:data:`INFO_KEYS`) as arrays of length N, each with a
    ``"_key"`` mask (all True on a step; the reset envs on a masked reset).

    ## Seeding

    Every sub-env has its own ``np.random.Generator``, made as the single env makes it:
    ``reset(seed=s)`` seeds sub-env ``i`` with ``s + i`` (a list gives one seed per env, None
    keeps the current generators, or draws fresh ones on the first reset). Sub-env ``i`` then
    draws its initial states, autoreset states and observation noise from its own stream in the
    single env's order, so it reproduces ``gym.make("LorentzPendulum-v0").reset(seed=s + i)``
    followed by the same actions, autoresets included (the same as ``SyncVectorEnv``).
    ``np_random`` / ``np_random_seed`` are the tuples of the sub-envs' generators and seeds.

    ## Reset options

    ``options`` is a dict with keys from ``theta`` (rad), ``theta_dot`` (rad/s), ``target``
    (rad), each a scalar (all envs) or an array of length N, plus optionally Gymnasium's
    ``reset_mask`` (bool array of length N: reset only those envs); or a list of N dicts (or
    None) with scalar values, one per env.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 15, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int | None = 400,
        render_mode: str | None = None,
        backend: str = "auto",
        **kwargs: Any,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if max_episode_steps is not None and (
            isinstance(max_episode_steps, bool)
            or not isinstance(max_episode_steps, (int, np.integer))
            or max_episode_steps < 1
        ):
            raise ValueError(f"max_episode_steps must be an integer >= 1 or None, got {max_episode_steps!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        self.config = EnvConfig.from_kwargs(**kwargs)
        self.backend = fast.backend_name(backend)
        self.num_envs = int(num_envs)
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        self.render_mode = render_mode
        cfg = self.config
        self.single_action_space = cfg.action_space()
        self.single_observation_space = cfg.observation_space()
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.metadata = dict(self.metadata)

        n = self.num_envs
        self._R = cfg.R
        self._true_R = cfg.true_R
        self._omega0 = cfg.omega0
        self.theta = np.zeros(n)
        self.theta_dot = np.zeros(n)
        self.target = np.full(n, 0.0 if cfg.target is None else cfg.target)
        self.alpha = np.zeros(n)
        self.time = np.zeros(n)
        self.elapsed_steps = np.zeros(n, dtype=np.int64)
        self._energy_error = np.zeros(n)
        self._autoreset = np.zeros(n, dtype=np.bool_)
        self._obs = np.zeros((n, 8), dtype=np.float32)
        self._zero_noise = np.zeros((n, 2))
        self._zero_noise_row = np.zeros(n)
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._seeds: list[int | None] = [None] * n
        self._reset_called = False
        self._renderer: Any = None
        self._weights = fast.weights_tuple(cfg.reward_weights) if self.backend == "numba" else None
        self._h = cfg.dt / cfg.substeps
        self._kernels: dict[bool, Any] = {}

    # -- seeding -----------------------------------------------------------------------
    @property
    def np_random(self) -> tuple[np.random.Generator, ...]:  # type: ignore[override]
        """The sub-envs' generators (seeded by :meth:`reset`; fresh random ones if never seeded)."""
        for i, rng in enumerate(self._rngs):
            if rng is None:
                self._rngs[i], self._seeds[i] = seeding.np_random()
        return tuple(self._rngs)  # type: ignore[arg-type]

    @property
    def np_random_seed(self) -> tuple[int | None, ...]:  # type: ignore[override]
        """The seeds of the sub-envs' generators (-1 where not set through a seed)."""
        self.np_random  # noqa: B018 - make sure every env has one
        return tuple(self._seeds)

    def _seed_list(self, seed: int | Sequence[int | None] | None) -> list[int | None]:
        n = self.num_envs
        if seed is None:
            return [None] * n
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            return [int(seed) + i for i in range(n)]
        if isinstance(seed, Sequence) and not isinstance(seed, str) and len(seed) == n:
            return list(seed)
        raise ValueError(f"seed must be None, an int or a sequence of {n} ints/None, got {seed!r}")

    # -- reset -------------------------------------------------------------------------
    def _parse_options(self, options: Any) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """(reset mask, {key: float64 array (N,) with NaN = not set}) from ``options``."""
        n = self.num_envs
        mask = np.ones(n, dtype=np.bool_)
        values: dict[str, np.ndarray] = {}
        if options is None:
            return mask, values
        if isinstance(options, Mapping):
            options = dict(options)
            if "reset_mask" in options:
                m = options.pop("reset_mask")
                if not isinstance(m, np.ndarray) or m.dtype != np.bool_ or m.shape != (n,):
                    raise ValueError(f"options['reset_mask'] must be a bool numpy array of shape ({n},), got {m!r}")
                if not m.any():
                    raise ValueError("options['reset_mask'] must contain at least one True value")
                mask = m.copy()
            unknown = set(options) - set(RESET_OPTION_KEYS)
            if unknown:
                raise ValueError(
                    f"unknown reset option(s) {sorted(unknown)}; allowed: {list(RESET_OPTION_KEYS)} and 'reset_mask'"
                )
            for key, value in options.items():
                if isinstance(value, bool) or isinstance(value, (str, bytes)):
                    raise ValueError(f"reset option {key!r} must be a real number or an array of {n}, got {value!r}")
                try:
                    arr = np.asarray(value, dtype=np.float64)
                except (TypeError, ValueError):
                    raise ValueError(
                        f"reset option {key!r} must be a real number or an array of {n}, got {value!r}"
                    ) from None
                if np.asarray(value).dtype == np.bool_:
                    raise ValueError(f"reset option {key!r} must be real numbers, got booleans")
                if arr.ndim == 0:
                    arr = np.full(n, float(arr))
                if arr.shape != (n,):
                    raise ValueError(f"reset option {key!r} must be a scalar or have shape ({n},), got {arr.shape}")
                if not np.all(np.isfinite(arr[mask])):
                    raise ValueError(f"reset option {key!r} must be finite, got {value!r}")
                values[key] = arr
            return mask, values
        if isinstance(options, Sequence) and not isinstance(options, str):
            if len(options) != n:
                raise ValueError(f"options as a list must hold {n} dicts (or None), got {len(options)}")
            for i, opt in enumerate(options):
                for key, v in check_reset_options(opt).items():
                    values.setdefault(key, np.full(n, np.nan))[i] = v
            return mask, values
        raise ValueError(f"options must be a dict, a list of {n} dicts or None, got {options!r}")

    def _draw_initial(self, idx: np.ndarray, values: dict[str, np.ndarray]) -> None:
        """Initial states of envs ``idx``, each from its own generator in the single env's order."""
        cfg = self.config
        w2 = 2.0 * self._omega0
        if cfg.target is None:
            low = np.array([0.0, -w2, 0.0])
            high = np.array([2.0 * math.pi, w2, 2.0 * math.pi])
        else:
            low = np.array([0.0, -w2])
            high = np.array([2.0 * math.pi, w2])
        rngs = self.np_random
        th, w, tg = self.theta, self.theta_dot, self.target
        # one call per env for its uniforms, then the scaling batched: Generator.uniform(lo, hi)
        # is lo + (hi - lo) * random(), so this equals the single env's draws bit for bit
        u = np.empty((len(idx), len(low)))
        for j, i in enumerate(idx.tolist()):
            rngs[i].random(out=u[j])
        draw = low + (high - low) * u
        th[idx] = draw[:, 0]
        w[idx] = draw[:, 1]
        tg[idx] = draw[:, 2] if cfg.target is None else cfg.target
        for key, arr in values.items():
            state = {"theta": th, "theta_dot": w, "target": tg}[key]
            sel = idx[~np.isnan(arr[idx])]
            state[sel] = arr[sel]
        self.alpha[idx] = 0.0
        self.time[idx] = 0.0
        self.elapsed_steps[idx] = 0

    def _noise(self) -> np.ndarray:
        """Observation noise (N, 2): N(0, obs_noise) on theta (rad) and on theta_dot/omega0, per env stream."""
        sigma = self.config.obs_noise
        if sigma <= 0.0:
            return self._zero_noise
        rngs = self.np_random
        return np.array([rngs[i].normal(0.0, sigma, size=2) for i in range(self.num_envs)])

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | Sequence[dict[str, Any] | None] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset all envs (or those in ``options["reset_mask"]``); see the class docstring."""
        seeds = self._seed_list(seed)
        mask, values = self._parse_options(options)
        idx = np.flatnonzero(mask)
        for i in idx.tolist():
            if seeds[i] is not None or self._rngs[i] is None:
                self._rngs[i], self._seeds[i] = seeding.np_random(seeds[i])
        self._draw_initial(idx, values)
        self._autoreset[idx] = False
        self._reset_called = True
        th, w, tg = self.theta[idx], self.theta_dot[idx], self.target[idx]
        self._energy_error[idx] = target_energy_error(th, w, tg, self._R)
        noise = self._noise()[idx]
        obs = self._obs.copy()
        obs[idx] = self._observation_np(th, w, tg, noise)
        self._obs = obs
        d = distance(th, w, tg, self._omega0)
        info = self._info_np(idx, d, mask)
        return obs, info

    # -- step --------------------------------------------------------------------------
    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every env (NEXT_STEP autoreset: envs that ended on the previous step are reset instead)."""
        if not self._reset_called:
            raise gym.error.ResetNeeded("Cannot call step() before reset() on LorentzPendulumVectorEnv")
        cfg = self.config
        alpha = cfg.alpha_gain * cfg.commanded_alpha_batch(actions, self.num_envs)
        resetting = self._autoreset
        stepping = ~resetting
        if resetting.any():
            self._draw_initial(np.flatnonzero(resetting), {})
            alpha[resetting] = 0.0
        noise = self._noise()
        taylor = self._numba_ok(alpha, noise) if self.backend == "numba" else None
        if taylor is not None:
            obs, rew, terminated, d, info_theta, info_energy, success = self._step_numba(alpha, stepping, noise, taylor)
        else:
            obs, rew, terminated, d, info_theta, info_energy, success = self._step_np(alpha, stepping, noise)
        self.alpha = alpha
        self.time += cfg.dt * stepping  # + 0.0 for the envs that were just reset
        self.elapsed_steps += stepping
        if self.max_episode_steps is None:
            truncated = np.zeros(self.num_envs, dtype=np.bool_)
        else:
            truncated = stepping & (self.elapsed_steps >= self.max_episode_steps)
        self._autoreset = terminated | truncated
        self._obs = obs
        info = self._pack_info(info_theta, d, info_energy, success)
        return obs, rew, terminated, truncated, info

    def _step_np(self, alpha: np.ndarray, stepping: np.ndarray, noise: np.ndarray) -> tuple[np.ndarray, ...]:
        """The reference step: the core's functions on arrays."""
        cfg = self.config
        th0, w0, tg = self.theta, self.theta_dot, self.target
        th1, w1 = rk4_step(th0, w0, alpha, self._true_R, cfg.dt, cfg.substeps)
        th = np.where(stepping, th1 % TWO_PI, th0)
        w = np.where(stepping, w1, w0)
        e_before = self._energy_error
        e_new = target_energy_error(th, w, tg, self._R)
        d = distance(th, w, tg, self._omega0)
        terminated = stepping & (np.abs(w) > cfg.max_rate * self._omega0)
        r = reward(d, e_before, e_new, alpha, cfg.alpha_max, cfg.success_tolerance, cfg.reward_weights)
        r = np.where(terminated, r - cfg.reward_weights.tumble, r)
        r = np.where(stepping, r, 0.0)
        self.theta, self.theta_dot, self._energy_error = th, w, e_new
        obs = self._observation_np(th, w, tg, noise)
        info_energy = energy(th, w, alpha, self._true_R)
        return obs, r, terminated, d, wrap_to_2pi(th), info_energy, d <= cfg.success_tolerance

    def _numba_ok(self, alpha: np.ndarray, noise: np.ndarray) -> bool | None:
        """None if the compiled step does not cover this step, else whether its RK4 may use the Taylor shift.

        Covered: its polynomial sin/cos and its fmod-free ``% 2pi`` (exact for angles in [-2pi, 4pi))
        hold for every angle it will see: theta in [-pi, 3pi), target in [0, 2pi], a step changes
        theta by less than pi.
        """
        cfg = self.config
        th = self.theta
        tg = self.target
        if th.min() < -math.pi or th.max() >= 3.0 * math.pi or tg.min() < 0.0 or tg.max() > TWO_PI:
            return None
        if noise is not self._zero_noise and np.abs(noise[:, 0]).max() > 1.0e4:
            return None
        # max |theta_dot| over the step <= |theta_dot| + dt R (2 + |alpha|)
        w_max = np.abs(self.theta_dot).max() + cfg.dt * self._true_R * (2.0 + np.abs(alpha).max())
        if cfg.dt * w_max > math.pi:  # the step's change of theta must stay below pi
            return None
        return bool(self._h * w_max <= TAYLOR_MAX_OFFSET)  # |RK4 stage offsets| <= h max |theta_dot|

    def _kernel(self, taylor: bool) -> Any:
        k = self._kernels.get(taylor)
        if k is None:
            k = self._kernels[taylor] = fast.vector_step_kernel(self.config.substeps, taylor)
        return k

    def _step_numba(
        self, alpha: np.ndarray, stepping: np.ndarray, noise: np.ndarray, taylor: bool
    ) -> tuple[np.ndarray, ...]:
        """The compiled step (same functions; see :mod:`lorentz_gym.fast`)."""
        cfg = self.config
        kernel = self._kernel(taylor)
        use_noise = noise is not self._zero_noise
        out = kernel(
            self.theta,
            self.theta_dot,
            self.target,
            alpha,
            self._energy_error,
            stepping,
            np.ascontiguousarray(noise[:, 0]) if use_noise else self._zero_noise_row,
            np.ascontiguousarray(noise[:, 1]) if use_noise else self._zero_noise_row,
            use_noise,
            self._true_R,
            self._R,
            self._omega0,
            cfg.dt,
            cfg.max_rate,
            cfg.alpha_max,
            cfg.success_tolerance,
            self._weights,
        )
        # rows of the fresh output array become the new state (views; the next step writes a new array)
        rows, obs = out
        self.theta, self.theta_dot, self._energy_error = rows[0], rows[1], rows[2]
        return obs, rows[3], rows[4] > 0.5, rows[7], rows[5], rows[6], rows[8] > 0.5

    # -- observation and info -------------------------------------------------------------
    def _observation_np(self, th: np.ndarray, w: np.ndarray, tg: np.ndarray, noise: np.ndarray) -> np.ndarray:
        cfg = self.config
        if noise is not self._zero_noise:
            th = th + noise[:, 0]
            w = w + noise[:, 1] * self._omega0
        comps = observation_components(th, w, tg, self._R, self._omega0, cfg.max_rate)
        return np.stack(comps, axis=1).astype(np.float32)

    def _info_np(self, idx: np.ndarray, d: np.ndarray, mask: np.ndarray) -> dict[str, Any]:
        """Reset info for envs ``idx`` (zeros elsewhere, masked out)."""
        n = self.num_envs
        th, w = self.theta[idx], self.theta_dot[idx]
        alpha = self.alpha[idx]
        cols = {
            "theta": wrap_to_2pi(th),
            "theta_dot": w,
            "target": self.target[idx],
            "alpha": alpha,
            "q_over_m": self.config.params.alpha_to_q_over_m(alpha),
            "energy": energy(th, w, alpha, self._true_R),
            "distance": d,
            "time": self.time[idx],
            "is_success": d <= self.config.success_tolerance,
        }
        info: dict[str, Any] = {}
        for key in INFO_KEYS:
            col = cols[key]
            full = np.zeros(n, dtype=np.bool_ if key == "is_success" else np.float64)
            full[idx] = col
            info[key] = full
            info["_" + key] = mask.copy()
        return info

    def _pack_info(self, info_theta: np.ndarray, d: np.ndarray, info_energy: np.ndarray, success: np.ndarray) -> dict:
        n = self.num_envs
        alpha = self.alpha
        info = {
            "theta": info_theta,
            "theta_dot": self.theta_dot.copy(),
            "target": self.target.copy(),
            "alpha": alpha.copy(),
            "q_over_m": self.config.params.alpha_to_q_over_m(alpha),
            "energy": info_energy,
            "distance": d,
            "time": self.time.copy(),
            "is_success": success,
        }
        mask = np.ones(n, dtype=np.bool_)
        mask.flags.writeable = False  # one all-True mask, shared by the keys (read-only)
        for key in INFO_KEYS:
            info["_" + key] = mask
        return info

    # -- rendering -----------------------------------------------------------------------
    def render(self) -> tuple[np.ndarray, ...] | None:
        """One rgb_array frame per env (slow: a matplotlib figure per frame), or None without render_mode."""
        if self.render_mode is None:
            gym.logger.warn(
                "You are calling render() without specifying render_mode; pass render_mode='rgb_array' "
                "to gym.make_vec('LorentzPendulum-v0', ...)."
            )
            return None
        if self._renderer is None:
            from lorentz_gym.render import PhaseRenderer

            self._renderer = PhaseRenderer(self.config, human=False)
        return tuple(
            self._renderer.draw(
                float(self.theta[i]),
                float(self.theta_dot[i]),
                float(self.target[i]),
                float(self.alpha[i]),
                float(self.time[i]),
            )
            for i in range(self.num_envs)
        )

    def close_extras(self, **kwargs: Any) -> None:
        """Close the renderer, if any."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None
        state["_kernels"] = {}
        return state
