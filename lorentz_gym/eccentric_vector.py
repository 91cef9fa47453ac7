"""A natively batched ``LorentzPendulumEccentric-v0``: one eccentric step for all N envs.

``gym.make_vec("LorentzPendulumEccentric-v0", num_envs=N, **kwargs)`` returns
:class:`LorentzPendulumEccentricVectorEnv`. It is :class:`~lorentz_gym.vector.LorentzPendulumVectorEnv`
(seeding, autoreset, actions, time limit, the reset options' forms) with the eccentric transition
(:func:`lorentz_gym.eccentric.eccentric_transition`) on numpy arrays, the orbit phase as a state,
and the single eccentric env's observations and info; it reproduces N single envs to ~1e-15.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from types import SimpleNamespace
from typing import Any

import numpy as np
from gymnasium.vector.utils import batch_space

from lorentz_gym.eccentric import (
    DEFAULT_ECCENTRICITY,
    ECC_ARRAY,
    ECC_OBS_DIM,
    SHORT_SHIFT_MAX_OFFSET,
    EccentricConfig,
    EccentricState,
    EccentricStepResult,
    eccentric_initial_state,
    eccentric_observation_space,
    eccentric_rate_bounds,
    eccentric_reset_result,
    eccentric_transition,
    sincos_shift_short,
    stage_offset_bound,
)
from lorentz_gym.eccentric_env import eccentric_backend
from lorentz_gym.physics import ARRAY, TAYLOR_MAX_OFFSET, TWO_PI, sincos_shift
from lorentz_gym.validate import finite_real
from lorentz_gym.vector import INFO_KEYS, LorentzPendulumVectorEnv

__all__ = ["ECC_INFO_KEYS", "LorentzPendulumEccentricVectorEnv"]

#: ECC_ARRAY with the RK4 stage trigonometry by angle addition (:func:`lorentz_gym.physics.sincos_shift`,
#: valid for stage offsets up to ``TAYLOR_MAX_OFFSET``): the vector env's numpy step where it holds.
_ARRAY_SHIFT = SimpleNamespace(**{**vars(ECC_ARRAY), "sincos_at": sincos_shift})
#: ECC_ARRAY with the short angle-addition polynomials (:func:`lorentz_gym.eccentric.sincos_shift_short`),
#: for stage offsets up to ``SHORT_SHIFT_MAX_OFFSET``.
_ARRAY_SHIFT_SHORT = SimpleNamespace(**{**vars(ECC_ARRAY), "sincos_at": sincos_shift_short})

#: The keys of ``info``: v0's (:data:`lorentz_gym.vector.INFO_KEYS`), the true anomaly (rad) and the radius (m).
ECC_INFO_KEYS = (*INFO_KEYS, "true_anomaly", "radius")
_EXTRA_INFO_KEYS = ("true_anomaly", "radius")


class LorentzPendulumEccentricVectorEnv(LorentzPendulumVectorEnv):
    r"""``num_envs`` copies of :class:`~lorentz_gym.eccentric_env.LorentzPendulumEccentricEnv`, stepped together.

    Arguments, seeding, autoreset (NEXT_STEP) and reset options as
    :class:`~lorentz_gym.vector.LorentzPendulumVectorEnv`, plus ``eccentricity`` (as the single
    env) and the reset option ``true_anomaly`` (rad; a scalar, an array of N, or per-env dicts).
    Each sub-env draws nu ~ U[0, 2pi) after its other initial values, from its own generator,
    as the single env does. ``backend``: "reference" (also what "auto", the default, gives: the
    numpy path) or "numba" (the compiled kernel of :mod:`lorentz_gym.eccentric_fast`, about a
    minute to compile once per process).
    ``info`` has :data:`ECC_INFO_KEYS`, each with its ``"_key"`` mask.
    """

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int | None = 400,
        render_mode: str | None = None,
        backend: str = "auto",
        eccentricity: float = DEFAULT_ECCENTRICITY,
        **kwargs: Any,
    ) -> None:
        self.eccentric_config = EccentricConfig.from_kwargs(eccentricity=eccentricity, **kwargs)
        self._ecc_consts = self.eccentric_config.consts()
        super().__init__(num_envs, max_episode_steps, render_mode, eccentric_backend(backend), **kwargs)
        n = self.num_envs
        self.single_observation_space = eccentric_observation_space(self.config.max_rate)
        self.observation_space = batch_space(self.single_observation_space, n)
        self.true_anomaly = np.zeros(n)
        self._obs = np.zeros((n, ECC_OBS_DIM), dtype=np.float32)
        self._bind_eccentric_step()

    def _bind_eccentric_step(self) -> None:
        """Choose the compute path once: numpy arrays (reference) or the compiled kernel (numba)."""
        if self.backend == "numba":
            from lorentz_gym import eccentric_fast

            self._ecc_kernels: dict[tuple[bool, bool], Any] = {}  # (taylor, short) -> kernel, compiled on first use
            self._kernel_consts = eccentric_fast.consts_array(self._ecc_consts)
            self._rate_bounds = eccentric_rate_bounds(self._ecc_consts)
            self._step_batch = self._step_eccentric_numba
        else:
            self._step_batch = self._step_reference

    @property
    def eccentricity(self) -> float:
        """Orbit eccentricity."""
        return self.eccentric_config.eccentricity

    # -- reset ---------------------------------------------------------------------------
    def _anomaly_option(self, value: Any, mask: np.ndarray) -> np.ndarray:
        """The ``true_anomaly`` option of a dict ``options`` as float64 (N,), validated like v0's options."""
        n = self.num_envs
        if isinstance(value, (bool, np.bool_, str, bytes)) or np.asarray(value).dtype == np.bool_:
            raise ValueError(
                f"reset option 'true_anomaly' must be a real number (rad) or an array of {n}, got {value!r}"
            )
        try:
            arr = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(
                f"reset option 'true_anomaly' must be a real number (rad) or an array of {n}, got {value!r}"
            ) from None
        if arr.ndim == 0:
            arr = np.full(n, float(arr))
        if arr.shape != (n,):
            raise ValueError(f"reset option 'true_anomaly' must be a scalar or have shape ({n},), got {arr.shape}")
        if not np.all(np.isfinite(arr[mask])):
            raise ValueError(f"reset option 'true_anomaly' must be finite (rad), got {value!r}")
        return arr

    def _parse_options(self, options: Any) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """v0's option parsing, with ``true_anomaly`` taken out first (NaN = not set)."""
        if isinstance(options, Mapping) and "true_anomaly" in options:
            rest = dict(options)
            raw = rest.pop("true_anomaly")
            mask, values = super()._parse_options(rest)
            values["true_anomaly"] = self._anomaly_option(raw, mask)
            return mask, values
        if isinstance(options, Sequence) and not isinstance(options, str) and len(options) == self.num_envs:
            nu = np.full(self.num_envs, np.nan)
            stripped = []
            for i, opt in enumerate(options):
                if isinstance(opt, Mapping) and "true_anomaly" in opt:
                    opt = dict(opt)
                    nu[i] = finite_real("reset option 'true_anomaly'", opt.pop("true_anomaly"), unit="rad")
                stripped.append(opt)
            mask, values = super()._parse_options(stripped)
            if not np.all(np.isnan(nu)):
                values["true_anomaly"] = nu
            return mask, values
        return super()._parse_options(options)

    def _draw_initial(self, idx: np.ndarray, values: dict[str, np.ndarray]) -> None:
        """v0's initial states of envs ``idx``, then nu ~ U[0, 2pi) from each env's generator (options override)."""
        nu_opt = values.get("true_anomaly")
        super()._draw_initial(idx, {k: v for k, v in values.items() if k != "true_anomaly"})
        rngs = self.sub_np_random
        for i in idx.tolist():
            self.true_anomaly[i] = rngs[i].uniform(0.0, TWO_PI)
        if nu_opt is not None:
            sel = idx[~np.isnan(nu_opt[idx])]
            self.true_anomaly[sel] = nu_opt[sel]

    # -- the v0 vector env's hooks, for the eccentric dynamics ------------------------------------
    def _state(self) -> EccentricState:
        return EccentricState(self.theta, self.theta_dot, self.target, self._energy_error, self.true_anomaly)

    def _store(self, state: EccentricState) -> None:
        super()._store(state)
        self.true_anomaly = state.true_anomaly

    def _fresh_state(self, idx: np.ndarray) -> EccentricState:
        state = eccentric_initial_state(
            self.theta[idx], self.theta_dot[idx], self.target[idx], self.true_anomaly[idx], self._ecc_consts, ARRAY
        )
        self._energy_error[idx] = state.energy_error
        self.true_anomaly[idx] = state.true_anomaly
        return state

    def _applied_alpha(self, res: Any, alpha: np.ndarray) -> np.ndarray:
        """The command itself: the eccentric dynamics apply alpha at once (no charge lag)."""
        return alpha

    def _transition(self, state: EccentricState, alpha: np.ndarray, noise_theta: Any, noise_rate: Any) -> Any:
        """The numpy step: the RK4 stage trigonometry by angle addition where every env's stage offsets
        allow it (:func:`~lorentz_gym.eccentric.stage_offset_bound`), as the compiled kernel does: the
        short polynomials (:data:`_ARRAY_SHIFT_SHORT`) up to ``SHORT_SHIFT_MAX_OFFSET``, else the full
        ones (:data:`_ARRAY_SHIFT`) up to ``TAYLOR_MAX_OFFSET``, else direct. Same results to ~1e-16 per
        step, at a third to a half of the cost of np.sin/np.cos."""
        consts = self._ecc_consts
        xp = ECC_ARRAY
        if len(alpha) > 0:
            bound = stage_offset_bound(float(np.abs(state.theta_dot).max()), float(np.abs(alpha).max()), consts)
            if bound <= SHORT_SHIFT_MAX_OFFSET:
                xp = _ARRAY_SHIFT_SHORT
            elif bound <= TAYLOR_MAX_OFFSET:
                xp = _ARRAY_SHIFT
        return eccentric_transition(state, alpha, consts, xp, noise_theta, noise_rate)

    def _reset_outputs(self, state: EccentricState, noise_theta: Any, noise_rate: Any) -> Any:
        return eccentric_reset_result(state, self._ecc_consts, ARRAY, noise_theta, noise_rate)

    # -- step ------------------------------------------------------------------------------
    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every env (NEXT_STEP autoreset), as the v0 vector env; info adds nu and the radius."""
        obs, reward, terminated, truncated, info = super().step(actions)
        for key in _EXTRA_INFO_KEYS:
            info["_" + key] = info["_theta"]
        return obs, reward, terminated, truncated, info

    @staticmethod
    def _info_columns(res: Any, alpha: np.ndarray, time: np.ndarray) -> dict[str, np.ndarray]:
        """:data:`ECC_INFO_KEYS` as arrays, from a batched EccentricStepResult (fresh arrays)."""
        columns = LorentzPendulumVectorEnv._info_columns(res, alpha, time)
        columns["true_anomaly"] = res.state.true_anomaly.copy()
        columns["radius"] = res.radius
        return columns

    def _step_eccentric_numba(self, alpha: np.ndarray, noise: np.ndarray, reset_idx: np.ndarray) -> EccentricStepResult:
        """The compiled step (:func:`lorentz_gym.eccentric_fast.vector_step_kernel`), same results to ~1e-15.

        The kernel is valid while theta, the target and nu stay in [0, 2pi] (reset and the step
        keep them there) and a step changes theta and nu by less than pi; else the numpy path runs.
        It uses the stage trigonometry by angle addition where
        :func:`~lorentz_gym.eccentric.stage_offsets_small_eccentric` holds for every env, with the short
        polynomials where :func:`~lorentz_gym.eccentric.stage_offset_bound` <= ``SHORT_SHIFT_MAX_OFFSET``.
        """
        from lorentz_gym import eccentric_fast

        consts = self._ecc_consts
        b = self._rate_bounds
        dt = consts.step.dt
        w_abs = float(np.abs(self.theta_dot).max())
        a_abs = float(np.abs(alpha).max())
        if dt * (w_abs + dt * (b.accel_0 + b.accel_1 * a_abs)) >= math.pi or dt * b.nu_dot_max >= math.pi:
            return self._step_reference(alpha, noise, reset_idx)
        bound = stage_offset_bound(w_abs, a_abs, consts)
        tier = (bool(bound <= TAYLOR_MAX_OFFSET), bool(bound <= SHORT_SHIFT_MAX_OFFSET))  # (taylor, short)
        kernel = self._ecc_kernels.get(tier)
        if kernel is None:
            kernel = self._ecc_kernels[tier] = eccentric_fast.vector_step_kernel(consts.step.substeps, *tier)
        return kernel(
            self._kernel_consts,
            self.theta,
            self.theta_dot,
            self.target,
            self._energy_error,
            self.true_anomaly,
            alpha,
            np.ascontiguousarray(noise[0]),
            np.ascontiguousarray(noise[1]),
            reset_idx.astype(np.int64),
        )

    def __getstate__(self) -> dict[str, Any]:
        state = super().__getstate__()
        state.pop("_ecc_kernels", None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._bind_eccentric_step()
