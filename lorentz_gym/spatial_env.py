"""``LorentzDumbbell3D-v0``: v0's pitch task on the 3-D charged dumbbell in the Earth's tilted, rotating dipole."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from lorentz_gym.env import LorentzPendulumEnv
from lorentz_gym.physics import TWO_PI
from lorentz_gym.spatial import (
    DEFAULT_DIPOLE_TILT,
    DEFAULT_OUT_OF_PLANE_BOUND,
    SpatialConfig,
    SpatialState,
    SpatialStepResult,
    check_spatial_reset_options,
    spatial_initial_state,
    spatial_reset_result,
    spatial_transition,
)

__all__ = ["LorentzDumbbell3DEnv"]

_BACKENDS = ("reference", "auto")


class LorentzDumbbell3DEnv(LorentzPendulumEnv):
    r"""``LorentzPendulum-v0``'s task on the rigid 3-D dumbbell in a tilted dipole rotating with the Earth.

    ## Description

    The plant is the charged dumbbell of ``LorentzPendulum-v0`` as a rigid body in three
    dimensions (:mod:`lorentz_gym.spatial`): its centre of mass starts on the circular equatorial
    orbit of radius ``params.r0``; each end mass feels exact point-mass gravity and the exact
    Lorentz force ``q_i (v_i - omega_E x r_i) x B(r_i)`` of a dipole tilted by ``dipole_tilt``
    degrees (default 9.5) from the rotation axis, turning with the Earth. The tilted field has an
    in-plane component that torques the rod out of the orbit plane, which the planar model
    (eq. 20) does not have. The action means the same charge as in v0 (eq. 19 with ``params.v_rel``:
    at the default params ``|alpha| = 1`` is ``|q/m| = 3.15e-5 C/kg``); the force uses the physical
    velocity relative to the field. At ``dipole_tilt = 0`` it is v0 with
    ``params=SatelliteParams.physical()`` (to about 1e-9 rad over 100 steps; tests/test_spatial.py).

    ## Action and Observation Spaces

    Exactly v0's (``action_type`` "continuous" or "discrete"; ``Box(float32, (8,))``), computed from
    the projection of the rod on the orbit plane: theta is the angle of the projection from the
    local vertical (positive along the motion), theta' its rate relative to the rotating local
    vertical. Every policy made for v0 runs unchanged (and does not see the out-of-plane motion).

    ## Rewards, Termination

    v0's (:func:`lorentz_gym.task.outcome` on the projection): the reward, tumbling test and
    distance do not look at the out-of-plane angle. Where the rod swings toward the orbit normal
    (|out_of_plane| -> 90 deg) the projected rate theta' grows without bound, so the episode ends
    as a tumble.

    ## Success

    ``info["is_success"]``: v0's ``d <= success_tolerance`` and ``|out_of_plane| <=
    out_of_plane_bound`` (deg, default 10). ``info["in_bounds"]`` is the second condition alone; the
    evaluator's success rule (:func:`agents.scoring.capture_step`) requires both to hold from the
    capture step to the episode's end.

    ## Starting State

    v0's draws (theta, theta_dot, target from ``self.np_random``), then ``dipole_longitude ~ U[0, 2pi)``;
    the rod starts in the orbit plane at rest out of it. ``reset(options=...)`` takes v0's ``theta``
    (rad), ``theta_dot`` (rad/s), ``target`` (rad), plus ``out_of_plane`` (rad, in (-pi/2, pi/2)),
    ``out_of_plane_rate`` (rad/s) (both 0 when absent) and ``dipole_longitude`` (rad: at t = 0,
    the angle in the equatorial plane from the satellite's position, along the motion, to the
    meridian of the geomagnetic north pole). Other keys or bad values raise ``ValueError``.

    ## Info

    v0's keys, plus ``out_of_plane`` (rad, signed angle between the rod and the orbit plane),
    ``out_of_plane_rate`` (rad/s), ``in_bounds`` (bool, see Success) and ``dipole_longitude``
    (rad, this episode's L).

    ## Arguments

    v0's keyword arguments (``R_scale`` scales the plant's torques), plus ``dipole_tilt`` (deg, in
    [0, 90], default 9.5) and ``out_of_plane_bound`` (deg, in (0, 90], default 10). ``backend``:
    "reference" (default; "auto" gives the same): Python floats, no compiled path.

    ## Version History

    * v0: initial version.
    """

    def __init__(
        self,
        render_mode: str | None = None,
        *,
        backend: str = "reference",
        dipole_tilt: float = DEFAULT_DIPOLE_TILT,
        out_of_plane_bound: float = DEFAULT_OUT_OF_PLANE_BOUND,
        **kwargs: Any,
    ) -> None:
        if backend not in _BACKENDS:
            raise ValueError(f"backend must be one of {_BACKENDS} for LorentzDumbbell3D-v0, got {backend!r}")
        self.spatial_config = SpatialConfig.from_kwargs(
            dipole_tilt=dipole_tilt, out_of_plane_bound=out_of_plane_bound, **kwargs
        )
        self._spatial_consts = self.spatial_config.consts()
        super().__init__(render_mode, backend="reference", **kwargs)
        self._state: SpatialState | None = None

    def _bind_step(self) -> None:
        """The 3-D env has one compute path (:func:`lorentz_gym.spatial.spatial_transition`)."""

    @property
    def dipole_tilt(self) -> float:
        """psi, deg."""
        return self.spatial_config.dipole_tilt

    @property
    def out_of_plane(self) -> float:
        """The current out-of-plane angle, rad."""
        return 0.0 if self._state is None else self._state.out_of_plane

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        gym.Env.reset(self, seed=seed)
        opts = check_spatial_reset_options(options)
        rng = self.np_random
        cfg = self.config
        theta = rng.uniform(0.0, 2.0 * math.pi)
        theta_dot = rng.uniform(-2.0 * cfg.omega0, 2.0 * cfg.omega0)
        target = rng.uniform(0.0, 2.0 * math.pi) if cfg.target is None else cfg.target
        longitude = rng.uniform(0.0, TWO_PI)
        state = spatial_initial_state(
            opts.get("theta", float(theta)),
            opts.get("theta_dot", float(theta_dot)),
            opts.get("target", float(target)),
            opts.get("out_of_plane", 0.0),
            opts.get("out_of_plane_rate", 0.0),
            opts.get("dipole_longitude", float(longitude)),
            self._spatial_consts,
        )
        self.alpha = 0.0
        self.time = 0.0
        noise_theta, noise_rate = self._noise()
        res = spatial_reset_result(state, self._spatial_consts, noise_theta, noise_rate)
        self._accept(res)
        if self.render_mode == "human":
            self.render()
        return np.array(res.task.obs, dtype=np.float32), self._info(res, 0.0)

    def step(self, action: Any):
        if self._state is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        alpha = self._alpha_gain * self._commanded_alpha(action)
        noise_theta, noise_rate = self._noise() if self._obs_noise > 0.0 else (0.0, 0.0)
        res = spatial_transition(self._state, alpha, self._spatial_consts, noise_theta, noise_rate)
        self._accept(res)
        self.alpha = alpha
        self.time = res.state.time
        if self.render_mode == "human":
            self.render()
        t = res.task
        return np.array(t.obs, dtype=np.float32), t.reward, bool(t.terminated), False, self._info(res, alpha)

    def _accept(self, res: SpatialStepResult) -> None:
        self._state = res.state
        task = res.state.task
        self.theta, self.theta_dot, self.target, self._energy_error = (
            task.theta,
            task.theta_dot,
            task.target,
            task.energy_error,
        )

    def _info(self, res: SpatialStepResult, alpha: float) -> dict[str, Any]:
        """v0's info keys plus the out-of-plane motion, ``in_bounds`` and ``dipole_longitude``."""
        t = res.task
        s = res.state
        return {
            "theta": t.theta_wrapped,
            "theta_dot": s.task.theta_dot,
            "target": s.task.target,
            "alpha": alpha,
            "q_over_m": t.q_over_m,
            "energy": t.energy,
            "distance": t.distance,
            "time": s.time,
            "is_success": bool(res.is_success),
            "out_of_plane": s.out_of_plane,
            "out_of_plane_rate": s.out_of_plane_rate,
            "in_bounds": bool(res.in_bounds),
            "dipole_longitude": s.dipole_longitude,
        }
