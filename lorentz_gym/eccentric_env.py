"""``LorentzPendulumEccentric-v0``: the pitch task of ``LorentzPendulum-v0`` on an eccentric orbit."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from lorentz_gym.backends import resolve_backend
from lorentz_gym.eccentric import (
    DEFAULT_ECCENTRICITY,
    ECC_OBS_DIM,
    ECC_SCALAR,
    EccentricConfig,
    EccentricState,
    check_eccentric_reset_options,
    eccentric_initial_state,
    eccentric_observation_space,
    eccentric_reset_result,
)
from lorentz_gym.env import LorentzPendulumEnv
from lorentz_gym.physics import SCALAR, TWO_PI

__all__ = ["LorentzPendulumEccentricEnv", "eccentric_backend"]


def eccentric_backend(backend: Any) -> str:
    """The compute path of the eccentric envs for ``backend=``: ``"reference"`` or ``"numba"``.

    The vocabulary of :mod:`lorentz_gym.backends` (deprecated spellings warn as there), except
    that ``"auto"`` gives ``"reference"``: the eccentric kernel (:mod:`lorentz_gym.eccentric_fast`)
    takes about a minute to compile, so it is used only where asked for. ``"numba"`` without
    numba installed raises ``ValueError``.
    """
    if backend == "auto":
        return "reference"
    return resolve_backend(backend)


class LorentzPendulumEccentricEnv(LorentzPendulumEnv):
    r"""``LorentzPendulum-v0``'s pitch task on an eccentric equatorial orbit.

    ## Description

    The charged dumbbell of ``LorentzPendulum-v0`` (see its docstring), its centre of mass on
    a Kepler orbit of eccentricity ``e`` with perigee radius ``params.r0`` (prograde,
    equatorial), in the aligned rotating dipole field, with the physical velocity relative to
    the field ``v - omega_E x r``. The pitch obeys the eccentric pitch equation
    (:mod:`lorentz_gym.orbit`, derived in ``docs/eccentric.md``)::

        theta'' = (mu / r^3) [ 2 e sin nu - 3/2 sin 2theta
                               - (3 alpha / (2 v_rel)) ((h/r - omega_E r) sin theta + (mu e / h) sin nu cos theta) ]
        nu' = h / r^2,   r = p / (1 + e cos nu),   p = r0 (1 + e),   h = sqrt(mu p)

    with theta from the local vertical (positive along the motion), theta' relative to the
    rotating local vertical, nu the true anomaly. The orbit forces the pitch (the 2 e sin nu
    and radial-velocity terms): for e > 0 there are no equilibria and the energy J of eq. (26)
    is not conserved; at e = 0 it is eq. (20) with alpha scaled by
    physical_v_rel / v_rel, i.e. exactly ``LorentzPendulum-v0`` with ``SatelliteParams.physical()``.

    The action means the same charge as in ``LorentzPendulum-v0`` with the same ``params``
    (eq. 19 with ``params.v_rel``; at the default params ``|alpha| = 1`` is
    ``|q/m| = 3.15e-5 C/kg``). Each step holds alpha for ``dt`` seconds and integrates
    (theta, theta', nu) with ``substeps`` RK4 steps (:func:`lorentz_gym.eccentric.advance_eccentric`);
    the reward, success, tumbling and observation code is v0's (:func:`lorentz_gym.task.outcome`),
    with the nominal R = 3 mu / (2 r0^3) of the perigee.

    ## Action Space

    As ``LorentzPendulum-v0`` (``action_type`` "continuous" or "discrete").

    ## Observation Space

    ``Box(float32, (10,))``: v0's 8 entries (cos/sin theta, rate, cos/sin target, sin/cos error,
    energy error), then ``cos_true_anomaly``, ``sin_true_anomaly`` (cos nu, sin nu).

    ## Rewards, Episode End

    As ``LorentzPendulum-v0`` (400 steps of 30 s by default, about 2 orbits; tumbling ends an
    episode with its penalty).

    ## Starting State

    As v0, plus ``nu ~ U[0, 2pi)`` (drawn after the others from ``self.np_random``).
    ``reset(options=...)`` takes v0's ``theta`` (rad), ``theta_dot`` (rad/s), ``target`` (rad)
    and ``true_anomaly`` (rad); other keys or non-finite values raise ``ValueError``.

    ## Info

    v0's keys (``energy`` is J of eq. 26 with the perigee R at the applied alpha), plus
    ``true_anomaly`` (rad, in [0, 2pi)) and ``radius`` (m, of the centre of mass).

    ## Arguments

    v0's keyword arguments plus ``eccentricity`` (default 0.05; in [0, 1); ``params.r0``, the
    perigee radius, must be >= 6478.137 km: Earth's equatorial radius + 100 km). ``R_scale``
    scales the plant's gravity-gradient and Lorentz torques (not the kinematic term).
    ``backend``: "reference" (default; also what "auto" gives) runs the transition on Python
    floats; "numba" (the ``fast`` extra) runs it compiled (:mod:`lorentz_gym.eccentric_fast`),
    after a compile of about a minute on the first such env of each process.

    ## Version History

    * v0: initial version.
    """

    def __init__(
        self,
        render_mode: str | None = None,
        *,
        backend: str = "reference",
        eccentricity: float = DEFAULT_ECCENTRICITY,
        **kwargs: Any,
    ) -> None:
        self.eccentric_config = EccentricConfig.from_kwargs(eccentricity=eccentricity, **kwargs)
        self._ecc_consts = self.eccentric_config.consts()
        self.true_anomaly = 0.0
        self.radius = self.eccentric_config.env.params.r0
        super().__init__(render_mode, backend=eccentric_backend(backend), **kwargs)
        self.observation_space = eccentric_observation_space(self.config.max_rate)

    def _bind_step(self) -> None:
        """Choose the compute path once, as v0 does: :meth:`step` runs
        :func:`~lorentz_gym.eccentric.eccentric_transition`'s parts on floats (the reference); with
        ``backend="numba"`` the instance's ``step`` is :meth:`_step_compiled`
        (:func:`lorentz_gym.eccentric_fast.single_step_kernel`) instead."""
        if self.backend == "numba":
            from lorentz_gym import eccentric_fast

            self._obs_buffer = np.zeros(ECC_OBS_DIM, dtype=np.float32)
            self._step_flat = eccentric_fast.single_step_kernel(self._ecc_consts.step.substeps)  # compiles once
            self._step_consts = eccentric_fast.consts_array(self._ecc_consts)
            self.step = self._step_compiled  # type: ignore[method-assign]

    def __getstate__(self) -> dict[str, Any]:
        state = super().__getstate__()
        for key in ("_step_flat", "_step_consts"):  # bound again on unpickling
            state.pop(key, None)
        return state

    @property
    def eccentricity(self) -> float:
        """Orbit eccentricity."""
        return self.eccentric_config.eccentricity

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        gym.Env.reset(self, seed=seed)
        opts = check_eccentric_reset_options(options)
        rng = self.np_random
        cfg = self.config
        theta = rng.uniform(0.0, 2.0 * math.pi)
        theta_dot = rng.uniform(-2.0 * cfg.omega0, 2.0 * cfg.omega0)
        target = rng.uniform(0.0, 2.0 * math.pi) if cfg.target is None else cfg.target
        nu = rng.uniform(0.0, TWO_PI)
        state = eccentric_initial_state(
            opts.get("theta", float(theta)),
            opts.get("theta_dot", float(theta_dot)),
            opts.get("target", float(target)),
            opts.get("true_anomaly", float(nu)),
            self._ecc_consts,
            SCALAR,
        )
        self.theta, self.theta_dot, self.target, self._energy_error, self.true_anomaly = state
        self.alpha = 0.0
        self.time = 0.0
        noise_theta, noise_rate = self._noise()
        res = eccentric_reset_result(state, self._ecc_consts, SCALAR, noise_theta, noise_rate)
        self.radius = res.radius
        if self.render_mode == "human":
            self.render()
        return np.array(res.obs, dtype=np.float32), self._info(res, 0.0)

    def step(self, action: Any):
        """One control step on Python floats (the reference): :func:`~lorentz_gym.eccentric.eccentric_transition`,
        its parts read directly (:func:`~lorentz_gym.eccentric.eccentric_step_with_phase`, specialised to
        floats as ``ECC_SCALAR.step_with_phase``, without the packing into an EccentricStepResult)."""
        alpha = self._alpha_gain * self._commanded_alpha(action)
        noise_theta, noise_rate = self._noise() if self._obs_noise > 0.0 else (0.0, 0.0)
        consts = self._ecc_consts
        before = EccentricState(self.theta, self.theta_dot, self.target, self._energy_error, self.true_anomaly)
        res, nu, cos_nu, sin_nu, radius = ECC_SCALAR.step_with_phase(
            before, alpha, consts, ECC_SCALAR, noise_theta, noise_rate
        )
        state = res.state
        self.theta = state.theta
        self.theta_dot = theta_dot = state.theta_dot
        self._energy_error = state.energy_error
        self.true_anomaly = nu
        self.radius = radius
        self.alpha = alpha
        self.time += self._dt
        if self.render_mode == "human":
            self.render()
        info = {  # the same keys and values as _step_compiled's
            "theta": res.theta_wrapped,
            "theta_dot": theta_dot,
            "target": self.target,
            "alpha": alpha,
            "q_over_m": res.q_over_m,
            "energy": res.energy,
            "distance": res.distance,
            "time": self.time,
            "is_success": bool(res.is_success),
            "true_anomaly": nu,
            "radius": radius,
        }
        obs = np.fromiter(res.obs + (cos_nu, sin_nu), np.float32, ECC_OBS_DIM)  # EccentricObservation's order
        return obs, res.reward, bool(res.terminated), False, info

    def _step_compiled(self, action: Any):
        """:meth:`step` compiled (:func:`lorentz_gym.eccentric_fast.single_step_kernel`): the numba path."""
        alpha = self._alpha_gain * self._commanded_alpha(action)
        noise_theta, noise_rate = self._noise() if self._obs_noise > 0.0 else (0.0, 0.0)
        obs = self._obs_buffer
        (theta, theta_dot, self._energy_error, nu, r, terminated, d, success, info_theta, info_energy, q_over_m,
         radius) = self._step_flat(
            self._step_consts, self.theta, self.theta_dot, self.target, self._energy_error, self.true_anomaly,
            alpha, noise_theta, noise_rate, obs,
        )  # fmt: skip
        self.theta = theta
        self.theta_dot = theta_dot
        self.true_anomaly = nu
        self.radius = radius
        self.alpha = alpha
        self.time += self._dt
        if self.render_mode == "human":
            self.render()
        info = {  # the same keys and values as step's
            "theta": info_theta,
            "theta_dot": theta_dot,
            "target": self.target,
            "alpha": alpha,
            "q_over_m": q_over_m,
            "energy": info_energy,
            "distance": d,
            "time": self.time,
            "is_success": bool(success),
            "true_anomaly": nu,
            "radius": radius,
        }
        return obs.copy(), r, bool(terminated), False, info

    def _info(self, res: Any, alpha: float) -> dict[str, Any]:
        """v0's info keys plus ``true_anomaly`` (rad) and ``radius`` (m), Python floats/bools."""
        return {
            "theta": res.theta_wrapped,
            "theta_dot": res.state.theta_dot,
            "target": res.state.target,
            "alpha": alpha,
            "q_over_m": res.q_over_m,
            "energy": res.energy,
            "distance": res.distance,
            "time": self.time,
            "is_success": bool(res.is_success),
            "true_anomaly": res.state.true_anomaly,
            "radius": res.radius,
        }
