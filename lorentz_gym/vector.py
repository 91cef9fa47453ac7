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
from lorentz_gym.backends import resolve_backend
from lorentz_gym.config import EnvConfig
from lorentz_gym.env import RESET_OPTION_KEYS, check_reset_options
from lorentz_gym.physics import ARRAY
from lorentz_gym.task import (
    OBS_DIM,
    StepResult,
    TaskState,
    initial_state,
    reset_result,
    stage_offsets_small,
    transition,
)

__all__ = ["INFO_KEYS", "LorentzPendulumVectorEnv"]


def _leaves(res: StepResult) -> list[np.ndarray]:
    """The arrays of a batched StepResult but its observation, in field order."""
    state, *rest, _obs = res
    return [*state, *rest]


#: The keys of ``info`` (as in the single env), each an array of length ``num_envs``
#: with a boolean ``"_" + key`` mask (Gymnasium's vector-info convention).
INFO_KEYS = ("theta", "theta_dot", "target", "alpha", "q_over_m", "energy", "distance", "time", "is_success")


def _per_env_reals(label: str, value: Any, n: int) -> np.ndarray:
    """``value`` (a real number for every env, or an array of ``n``) as float64 ``(n,)``, or ``ValueError``
    naming ``label``; whether the entries are finite is the caller's check (reset options check only the
    envs they reset)."""
    if isinstance(value, (str, bytes)):
        raise ValueError(f"{label} must be a real number or an array of {n}, got {value!r}")
    if np.asarray(value).dtype == np.bool_:
        raise ValueError(f"{label} must be real numbers, got booleans")
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{label} must be a real number or an array of {n}, got {value!r}") from None
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(f"{label} must be a scalar or have shape ({n},), got {arr.shape}")
    return arr


class LorentzPendulumVectorEnv(VectorEnv):
    r"""``num_envs`` copies of :class:`~lorentz_gym.env.LorentzPendulumEnv`, stepped together.

    ## Arguments

    ``gym.make_vec("LorentzPendulum-v0", num_envs=N, **kwargs)`` or
    ``LorentzPendulumVectorEnv(num_envs, max_episode_steps=400, render_mode=None, backend="auto", **kwargs)``:

    * every keyword argument of the single env (same validation, same ``ValueError``);
    * ``num_envs`` (int >= 1); ``max_episode_steps`` (int >= 1 or None, default 400 as registered):
      the env's own time limit, ``truncated`` at that many steps;
    * ``render_mode``: None or "rgb_array" (``render()`` gives one frame per env);
    * ``backend``: "auto" (numba if installed, else reference), "numba" or "reference" (the
      vocabulary of :mod:`lorentz_gym.backends`; "numpy" is a deprecated spelling of
      "reference"). Both run :func:`lorentz_gym.task.transition`: "reference" on numpy arrays,
      "numba" compiled into loops over the envs, with the RK4 stages' sin/cos by angle addition
      (:func:`~lorentz_gym.physics.sincos_shift`) and branch-free polynomial sin/cos/tanh so
      the loops vectorize. The two agree to ~1e-15 (tests check 1e-12).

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
    ``sub_np_random`` / ``sub_np_random_seed`` are the tuples of the sub-envs' generators and
    seeds; ``np_random`` / ``np_random_seed`` are VectorEnv's own single generator and seed
    (seeded by an int ``reset(seed=...)``; the sub-envs do not draw from it).

    ## Reset options

    ``options`` is a dict with keys from ``theta`` (rad), ``theta_dot`` (rad/s), ``target``
    (rad), each a scalar (all envs) or an array of length N, plus optionally Gymnasium's
    ``reset_mask`` (bool array of length N: reset only those envs); or a list of N dicts (or
    None) with scalar values, one per env.

    ## Per-env actuator gains

    :meth:`set_alpha_gains` gives each env its own actuator gain (applied alpha = gain *
    commanded, in place of the shared ``alpha_gain``) until it is called again (``None``: back
    to ``alpha_gain``). The training wrapper
    ``agents.randomization.ActuatorGainRandomization`` sets them per episode on discrete actions.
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
        self.backend = resolve_backend(backend)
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
        self._consts = cfg.step_consts()
        self._consts_array = fast.consts_array(self._consts)
        self._omega0 = cfg.omega0
        self.theta = np.zeros(n)
        self.theta_dot = np.zeros(n)
        self.target = np.full(n, 0.0 if cfg.target is None else cfg.target)
        self.alpha = np.zeros(n)
        self.time = np.zeros(n)
        self.elapsed_steps = np.zeros(n, dtype=np.int64)
        self._energy_error = np.zeros(n)
        self._autoreset = np.zeros(n, dtype=np.bool_)
        self._obs = np.zeros((n, OBS_DIM), dtype=np.float32)
        self._zero_noise = np.zeros((2, n))
        self._no_reset = np.zeros(0, dtype=np.int64)
        self._sub_rngs: list[np.random.Generator | None] = [None] * n
        self._sub_seeds: list[int | None] = [None] * n
        self._alpha_gains: np.ndarray | None = None
        self._reset_called = False
        self._renderer: Any = None
        self._kernels: dict[bool, Any] = {}
        # the compute path, chosen once
        self._step_batch = self._step_numba if self.backend == "numba" else self._step_reference

    # -- seeding -----------------------------------------------------------------------
    @property
    def sub_np_random(self) -> tuple[np.random.Generator, ...]:
        """The sub-envs' own generators (seeded by :meth:`reset`; fresh random ones if never seeded).

        ``np_random`` is VectorEnv's one generator of the vector env itself (seeded by an int
        ``reset(seed=...)``); the sub-envs draw their states and noise from these.
        """
        for i, rng in enumerate(self._sub_rngs):
            if rng is None:
                self._sub_rngs[i], self._sub_seeds[i] = seeding.np_random()
        return tuple(self._sub_rngs)  # type: ignore[arg-type]

    @property
    def sub_np_random_seed(self) -> tuple[int | None, ...]:
        """The seeds of the sub-envs' generators (-1 where not set through a seed)."""
        self.sub_np_random  # noqa: B018 - make sure every env has one
        return tuple(self._sub_seeds)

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
                arr = _per_env_reals(f"reset option {key!r}", value, n)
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
        rngs = self.sub_np_random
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
        if values:  # options may set angles outside [0, 2pi): reduce them as a reset does
            init = initial_state(th[idx], w[idx], tg[idx], self._consts, ARRAY)
            th[idx], tg[idx] = init.theta, init.target
        self.alpha[idx] = 0.0
        self.time[idx] = 0.0
        self.elapsed_steps[idx] = 0

    def _noise(self) -> np.ndarray:
        """Observation noise (2, N): N(0, obs_noise) on theta (rad) and on theta_dot/omega0, per env stream."""
        sigma = self.config.obs_noise
        if sigma <= 0.0:
            return self._zero_noise
        rngs = self.sub_np_random
        return np.array([rngs[i].normal(0.0, sigma, size=2) for i in range(self.num_envs)]).T

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | Sequence[dict[str, Any] | None] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset all envs (or those in ``options["reset_mask"]``); see the class docstring."""
        seeds = self._seed_list(seed)
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            super().reset(seed=int(seed))  # VectorEnv's own generator
        mask, values = self._parse_options(options)
        idx = np.flatnonzero(mask)
        for i in idx.tolist():
            if seeds[i] is not None or self._sub_rngs[i] is None:
                self._sub_rngs[i], self._sub_seeds[i] = seeding.np_random(seeds[i])
        self._draw_initial(idx, values)
        self._autoreset[idx] = False
        self._reset_called = True
        noise = self._noise()[:, idx]
        state = self._fresh_state(idx)
        res = self._reset_outputs(state, noise[0], noise[1])
        obs = self._obs.copy()
        obs[idx] = np.stack(res.obs, axis=1).astype(np.float32)
        self._obs = obs
        info: dict[str, Any] = {}
        for key, column in self._info_columns(res, self.alpha[idx], self.time[idx]).items():
            full = np.zeros(self.num_envs, dtype=column.dtype)
            full[idx] = column
            info[key] = full
            info["_" + key] = mask.copy()
        return obs, info

    # -- actuator gains ----------------------------------------------------------------
    @property
    def alpha_gains(self) -> np.ndarray:
        """Each env's actuator gain (float64 (N,), a copy): :meth:`set_alpha_gains`' or the shared ``alpha_gain``."""
        if self._alpha_gains is None:
            return np.full(self.num_envs, self.config.alpha_gain)
        return self._alpha_gains.copy()

    def set_alpha_gains(self, gains: Any) -> None:
        """Give env ``i`` the actuator gain ``gains[i]`` (applied alpha = gain * commanded) from the next step on.

        ``gains``: a scalar or an array of N finite reals (dimensionless), or None (every env back to the
        config's ``alpha_gain``). The values are copied.
        """
        if gains is None:
            self._alpha_gains = None
            return
        arr = np.array(_per_env_reals("gains", gains, self.num_envs))  # a copy
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"gains must be finite, got {gains!r}")
        self._alpha_gains = arr

    # -- step --------------------------------------------------------------------------
    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every env (NEXT_STEP autoreset: envs that ended on the previous step are reset instead)."""
        if not self._reset_called:
            raise gym.error.ResetNeeded("Cannot call step() before reset() on LorentzPendulumVectorEnv")
        cfg = self.config
        gain = cfg.alpha_gain if self._alpha_gains is None else self._alpha_gains
        alpha = gain * cfg.commanded_alpha_batch(actions, self.num_envs)
        resetting = self._autoreset
        if resetting.any():
            reset_idx = np.flatnonzero(resetting)
            self._draw_initial(reset_idx, {})
            alpha[reset_idx] = 0.0
        else:
            reset_idx = self._no_reset
        noise = self._noise()
        res = self._step_batch(alpha, noise, reset_idx)
        self._store(res.state)
        self.alpha = self._applied_alpha(res, alpha)
        stepping = ~resetting
        self.time += cfg.dt * stepping  # + 0.0 for the envs that were just reset
        self.elapsed_steps += stepping
        if self.max_episode_steps is None:
            truncated = np.zeros(self.num_envs, dtype=np.bool_)
        else:
            truncated = stepping & (self.elapsed_steps >= self.max_episode_steps)
        terminated = res.terminated
        self._autoreset = terminated | truncated
        self._obs = res.obs
        info: dict[str, Any] = self._info_columns(res, self.alpha, self.time)
        mask = np.ones(self.num_envs, dtype=np.bool_)
        mask.flags.writeable = False  # one all-True mask, shared by the keys (read-only)
        for key in INFO_KEYS:
            info["_" + key] = mask
        return res.obs, res.reward, terminated, truncated, info

    # -- the hooks a variant of the task (another dynamics) overrides ------------------------------
    def _state(self) -> TaskState:
        """The batched state the transition takes."""
        return TaskState(self.theta, self.theta_dot, self.target, self._energy_error, self.alpha)

    def _applied_alpha(self, res: StepResult, alpha: np.ndarray) -> np.ndarray:
        """The alpha applied at the end of the step (``alpha``, the command, without a charge lag)."""
        return res.state.alpha

    def _store(self, state: TaskState) -> None:
        """Keep the batched state after a step."""
        self.theta, self.theta_dot, self._energy_error = state.theta, state.theta_dot, state.energy_error

    def _fresh_state(self, idx: np.ndarray) -> TaskState:
        """The state of the freshly drawn envs ``idx`` (:func:`~lorentz_gym.task.initial_state`), stored."""
        state = initial_state(self.theta[idx], self.theta_dot[idx], self.target[idx], self._consts, ARRAY)
        self._energy_error[idx] = state.energy_error
        return state

    def _transition(self, state: TaskState, alpha: np.ndarray, noise_theta: Any, noise_rate: Any) -> StepResult:
        """:func:`~lorentz_gym.task.transition` on numpy arrays."""
        return transition(state, alpha, self._consts, ARRAY, noise_theta, noise_rate)

    def _reset_outputs(self, state: TaskState, noise_theta: Any, noise_rate: Any) -> StepResult:
        """:func:`~lorentz_gym.task.reset_result` on numpy arrays."""
        return reset_result(state, self._consts, ARRAY, noise_theta, noise_rate)

    def _step_reference(self, alpha: np.ndarray, noise: np.ndarray, reset_idx: np.ndarray) -> StepResult:
        """The reference step: the transition on numpy arrays; the envs in ``reset_idx`` get their reset outputs."""
        res = self._transition(self._state(), alpha, noise[0], noise[1])
        res = res._replace(obs=np.stack(res.obs, axis=1).astype(np.float32))
        if len(reset_idx):
            i = reset_idx
            new = self._reset_outputs(self._fresh_state(i), noise[0][i], noise[1][i])
            for column, value in zip(_leaves(res), _leaves(new), strict=True):
                if column is not self.target:
                    column[i] = value
            res.obs[i] = np.stack(new.obs, axis=1)
        return res

    def _step_numba(self, alpha: np.ndarray, noise: np.ndarray, reset_idx: np.ndarray) -> StepResult:
        """The compiled step (:func:`lorentz_gym.fast.vector_step_kernel`); the reference where it does not apply.

        The compiled loops are valid while every angle stays in ``mod_two_pi_near``'s range: theta
        and target in [0, 2pi] (reset and the step keep them there) and a step's change of theta
        below pi; they use the Taylor stage trigonometry where
        :func:`~lorentz_gym.task.stage_offsets_small` holds for every env.
        """
        consts = self._consts
        w_abs = float(np.abs(self.theta_dot).max())
        a_abs = max(float(np.abs(alpha).max()), float(np.abs(self.alpha).max()))
        # max |theta_dot| over the step <= |theta_dot| + dt R (2 + |alpha|); theta must move by < pi
        if consts.dt * (w_abs + consts.dt * consts.true_R * (2.0 + a_abs)) > math.pi:
            return self._step_reference(alpha, noise, reset_idx)
        taylor = bool(stage_offsets_small(w_abs, a_abs, consts))
        kernel = self._kernels.get(taylor)
        if kernel is None:
            kernel = self._kernels[taylor] = fast.vector_step_kernel(consts.substeps, taylor)
        return kernel(
            self._consts_array,
            self.theta,
            self.theta_dot,
            self.target,
            self._energy_error,
            self.alpha,
            alpha,
            np.ascontiguousarray(noise[0]),
            np.ascontiguousarray(noise[1]),
            reset_idx,
        )

    # -- info --------------------------------------------------------------------------
    @staticmethod
    def _info_columns(res: StepResult, alpha: np.ndarray, time: np.ndarray) -> dict[str, np.ndarray]:
        """The info keys (:data:`INFO_KEYS`) as arrays, from a batched StepResult (fresh arrays)."""
        return {
            "theta": res.theta_wrapped,
            "theta_dot": res.state.theta_dot,
            "target": res.state.target.copy(),
            "alpha": alpha.copy(),
            "q_over_m": res.q_over_m,
            "energy": res.energy,
            "distance": res.distance,
            "time": time.copy(),
            "is_success": res.is_success,
        }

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
        state.pop("_step_batch", None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._step_batch = self._step_numba if self.backend == "numba" else self._step_reference
