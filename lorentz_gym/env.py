"""``LorentzPendulum-v0``: pitch control of a charged dumbbell satellite by its charge."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from lorentz_gym import fast
from lorentz_gym.backends import BACKENDS, resolve_backend
from lorentz_gym.config import EnvConfig
from lorentz_gym.physics import SCALAR
from lorentz_gym.task import OBS_DIM, TaskState, initial_state, reset_result, transition
from lorentz_gym.validate import finite_real

__all__ = ["BACKENDS", "RESET_OPTION_KEYS", "LorentzPendulumEnv", "check_reset_options"]

RESET_OPTION_KEYS = ("theta", "theta_dot", "target")
_OPTION_UNITS = {"theta": "rad", "theta_dot": "rad/s", "target": "rad"}


def check_reset_options(options: dict[str, Any] | None) -> dict[str, float]:
    """Validate reset ``options``: only ``theta`` (rad), ``theta_dot`` (rad/s), ``target`` (rad), finite."""
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise ValueError(f"options must be a dict with keys from {RESET_OPTION_KEYS}, got {options!r}")
    unknown = set(options) - set(RESET_OPTION_KEYS)
    if unknown:
        raise ValueError(f"unknown reset option(s) {sorted(unknown)}; allowed: {list(RESET_OPTION_KEYS)}")
    return {key: finite_real(f"reset option {key!r}", value, unit=_OPTION_UNITS[key]) for key, value in options.items()}


class LorentzPendulumEnv(gym.Env[np.ndarray, Any]):
    r"""Attitude (pitch) control of a pendulum-shaped charged satellite with the Lorentz torque.

    ## Description

    The satellite of Yamakawa, Hachiyama & Bando (Acta Astronautica 70, 2012) is
    a dumbbell: two point masses of ``mass / 2`` each on a rigid rod of length
    ``2a``, its centre on a circular equatorial orbit of radius ``r0``. The end
    masses carry charges ``+q`` and ``-q``. Gravity gradient and the Lorentz
    force of the geomagnetic dipole act on the pitch angle ``theta`` (rad, from
    the local vertical), eq. (20) of the paper::

        theta'' = -R (sin 2theta + alpha sin theta),   R = 3 mu / (2 r0^3) = 1.82e-6 s^-2

    The agent chooses the charge ratio ``alpha = (q/m) 2 v_rel B0 / (3 mu a)``
    (eq. 19; ``|alpha| = 1`` is ``|q/m| = 3.15e-5 C/kg``). For constant alpha the
    energy ``J`` (eq. 26) is conserved, and alpha decides which attitudes are
    equilibria and which are stable (Table 1). The task is to steer the pitch to
    a target attitude ``theta*`` and hold it there, with zero rate. ``(theta*, 0)``
    is an equilibrium only for ``alpha* = -2 cos theta*``, and a saddle for
    ``theta*`` away from 0 and pi, so holding it needs feedback.

    Each step holds alpha for ``dt`` seconds (default 30 s; the orbit takes
    about 5 700 s) and integrates eq. (20) with ``substeps`` fixed RK4 steps.

    ## Action Space

    * ``action_type="continuous"`` (default): ``Box(-1, 1, (1,), float32)``;
      ``alpha = alpha_max * a``. Values outside [-1, 1] are clipped; NaN or inf
      raise ``ValueError``.
    * ``action_type="discrete"``: ``Discrete(len(alpha_levels))``;
      ``alpha = alpha_levels[a]`` (default the 7 levels -3, -2, ..., 3).

    The plant applies ``alpha_gain * alpha`` (1 by default; a robustness knob).

    ## Observation Space

    ``Box(float32, (8,))``, bounds [-1, 1] except the rate (``+-max_rate``):

    | idx | name | meaning |
    |---|---|---|
    | 0, 1 | cos_theta, sin_theta | pitch angle |
    | 2 | rate | theta_dot / omega0, clipped to +-max_rate (omega0 = sqrt(R)) |
    | 3, 4 | cos_target, sin_target | target attitude theta* |
    | 5, 6 | sin_error, cos_error | sin and cos of theta - theta* |
    | 7 | energy_error | tanh((J*(s) - J*(theta*, 0)) / R), J* the energy at alpha* |

    Entries 5-7 are functions of 0-4 (features that let one small policy serve
    every target). With ``obs_noise > 0``, Gaussian noise of that standard
    deviation is added to theta (rad) and to theta_dot / omega0 before the
    observation is formed.

    ## Rewards

    Per step, with ``d = sqrt(wrap(theta - theta*)^2 + (theta_dot/omega0)^2)`` after the step::

        r = w_distance C(d)                      dense closeness, in [0, 1]
          + w_hold [d <= success_tolerance]      holding bonus (the success condition)
          + w_energy (Phi(s') - Phi(s))          potential-based energy shaping
          - w_charge |alpha| / alpha_max         charge use
          - w_tumble [terminated]                tumbling penalty

    with the closeness ``C(d) = 1 - ln(1 + min(d, pi)/d0) / ln(1 + pi/d0)`` (``d0 =
    distance_scale``; steep near the target so that settling next to it, outside the
    tolerance, costs reward; ``d0 >> pi`` gives the linear ``1 - min(d, pi)/pi``) and
    ``Phi = -tanh(|J* - J*(theta*, 0)| / R)``. Defaults (``RewardWeights``): distance 1,
    hold 5, energy 1, charge 0.05, tumble 50, distance_scale 0.05. Bounded per step, in
    ``[-w_energy - w_charge - w_tumble, w_distance + w_hold + w_energy]``. See
    ``agents/README.md`` for the ablations behind these values.

    ## Starting State

    ``theta ~ U[0, 2pi)``, ``theta_dot ~ U[-2 omega0, 2 omega0]``, ``theta* ~ U[0, 2pi)``
    (unless fixed by the ``target`` argument), all from ``self.np_random``.
    ``reset(options=...)`` sets ``theta`` (rad), ``theta_dot`` (rad/s) and/or
    ``target`` (rad) exactly; other keys or non-finite values raise ``ValueError``.

    ## Episode End

    * Termination: the satellite tumbles, ``|theta_dot| / omega0 > max_rate``
      (default 6), with the penalty ``w_tumble``.
    * Truncation: ``max_episode_steps`` (default 400 steps = 12 000 s, about 2.1
      orbits) through the registration's ``TimeLimit``.

    ``info`` (at reset and every step; Python floats/bools): ``theta`` (rad, in
    [0, 2pi)), ``theta_dot`` (rad/s), ``target`` (rad), ``alpha`` (applied, at the
    end of the step: see ``charge_time_constant``; 0 at reset), ``q_over_m`` (C/kg
    for that alpha), ``energy`` (J of eq. 26 at the applied alpha, with the plant's
    R, s^-2), ``distance`` (d), ``time`` (s since reset), ``is_success``
    (``d <= success_tolerance``).

    ## Arguments

    ``gym.make("LorentzPendulum-v0", **kwargs)`` with

    * ``action_type``: "continuous" or "discrete".
    * ``alpha_max`` (> 0, default 3): alpha at action +1 (continuous).
    * ``alpha_levels`` (>= 2 distinct reals, default -3..3): discrete alphas.
    * ``dt`` (s, > 0, default 30): control period; ``substeps`` (int in [1, 1000],
      default 4): RK4 steps per control period (4 keeps the energy drift at constant
      alpha below 1e-7 relative over 10 orbits; 3 gives up to 1.7e-7).
    * ``target`` (rad or None): fixed target, or None to draw one per episode.
    * ``params``: ``SatelliteParams`` or a dict of its fields (mu, r0, v_rel, a, B0, mass).
    * ``reward_weights``: ``RewardWeights`` or a dict (distance, hold, energy, charge, tumble, distance_scale).
    * ``success_tolerance`` (> 0, default 0.05): on d.
    * ``max_rate`` (> 0, default 6): tumbling limit on |theta_dot| / omega0.
    * ``R_scale`` (> 0, default 1): the plant's R is ``params.R * R_scale``; policies,
      which read ``params``, do not know it (model error).
    * ``alpha_gain`` (default 1): actuator gain, applied alpha = gain * commanded.
    * ``obs_noise`` (>= 0, default 0): observation noise (see above).
    * ``charge_time_constant`` (s, >= 0, default 0): a first-order charge lag. With tau > 0
      the applied alpha follows the command (gain included) as
      ``d alpha_applied / dt = (alpha_command - alpha_applied) / tau`` inside the control
      step (integrated with the pitch in the RK4, exactly: the exponential at the stage
      times), starting from 0 at reset; ``info["alpha"]``, the energy, ``q_over_m`` and the
      charge cost are at the applied value at the end of the step. 0 applies the command at
      once (the paper's model and the behaviour before this option). Not observed.
    * ``render_mode``: None, "rgb_array" or "human".
    * ``backend`` (default "reference"; :mod:`lorentz_gym.backends`): "reference" runs
      :func:`lorentz_gym.task.transition` on Python floats; "numba" (needs the ``fast`` extra)
      runs the same function compiled into one call per step (about 3.5x Pendulum-v1's steps/s through ``gym.make``,
      against 1x for "python"; ``benchmarks/results/throughput.md``), after a compile of about
      10 s on the first such env of each process (so it is not the default); "auto" is
      "numba" if numba is installed, else "reference" ("python" is a deprecated spelling of
      "reference"). The two agree to ~1e-15 (observations to one float32 ulp). The vector env
      takes the same values.

    ## Version History

    * v0: initial version. Later, backwards-compatible additions: ``charge_time_constant``
      (default 0: unchanged behaviour).
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 15}

    def __init__(self, render_mode: str | None = None, *, backend: str = "reference", **kwargs: Any) -> None:
        self.config = EnvConfig.from_kwargs(**kwargs)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        self.backend = resolve_backend(backend)
        self.render_mode = render_mode
        self.action_space = self.config.action_space()
        self.observation_space = self.config.observation_space()
        cfg = self.config
        self._consts = cfg.step_consts()
        self._consts_array = fast.consts_array(self._consts)
        self._dt = cfg.dt
        self._alpha_gain = cfg.alpha_gain
        self._obs_noise = cfg.obs_noise
        self._commanded_alpha = cfg.commanded_alpha
        self._obs_buffer = np.zeros(OBS_DIM, dtype=np.float32)
        self.theta = 0.0
        self.theta_dot = 0.0
        self.target = 0.0 if cfg.target is None else cfg.target
        self.alpha = 0.0
        self.time = 0.0
        self._energy_error = 0.0
        self._renderer: Any = None
        self._bind_step()

    def _bind_step(self) -> None:
        """Choose the compute path once: :meth:`step` runs :func:`~lorentz_gym.task.transition` on
        floats; with ``backend="numba"`` the instance's ``step`` is the compiled one instead."""
        if self.backend == "numba":
            self._step_flat = fast.single_step_kernel(self._consts.substeps)  # compiles once per process (~10 s)
            self.step = self._step_compiled  # type: ignore[method-assign]

    # -- convenience views of the configuration -----------------------------------
    @property
    def params(self):  # noqa: ANN201 - SatelliteParams
        """The nominal physical parameters (what policies may know)."""
        return self.config.params

    @property
    def dt(self) -> float:
        """Control period, s."""
        return self.config.dt

    # -- the actuator gain ---------------------------------------------------------------
    @property
    def alpha_gain(self) -> float:
        """The actuator gain the plant applies now (applied alpha = gain * commanded; dimensionless)."""
        return self._alpha_gain

    def set_alpha_gain(self, gain: float) -> None:
        """Set the actuator gain (a finite real) from the next step on; the env starts at ``config.alpha_gain``.

        For training-time randomization (``agents.randomization.ActuatorGainRandomization`` on discrete
        actions over single envs); the vector env's counterpart is ``set_alpha_gains``.
        """
        self._alpha_gain = finite_real("gain", gain)

    # -- gymnasium API -------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        opts = check_reset_options(options)
        rng = self.np_random
        cfg = self.config
        theta = rng.uniform(0.0, 2.0 * math.pi)
        theta_dot = rng.uniform(-2.0 * self.config.omega0, 2.0 * self.config.omega0)
        target = rng.uniform(0.0, 2.0 * math.pi) if cfg.target is None else cfg.target
        state = initial_state(
            opts.get("theta", float(theta)),
            opts.get("theta_dot", float(theta_dot)),
            opts.get("target", float(target)),
            self._consts,
            SCALAR,
        )
        self.theta, self.theta_dot, self.target, self._energy_error, self.alpha = state
        self.time = 0.0
        noise_theta, noise_rate = self._noise()
        res = reset_result(state, self._consts, SCALAR, noise_theta, noise_rate)
        if self.render_mode == "human":
            self.render()
        info = {
            "theta": res.theta_wrapped,
            "theta_dot": state.theta_dot,
            "target": state.target,
            "alpha": 0.0,
            "q_over_m": 0.0,
            "energy": res.energy,
            "distance": res.distance,
            "time": 0.0,
            "is_success": res.is_success,
        }
        return np.array(res.obs, dtype=np.float32), info

    def step(self, action: Any):
        """One control step: :func:`~lorentz_gym.task.transition` on Python floats (the reference path)."""
        alpha = self._alpha_gain * self._commanded_alpha(action)
        noise_theta, noise_rate = self._noise() if self._obs_noise > 0.0 else (0.0, 0.0)
        before = TaskState(self.theta, self.theta_dot, self.target, self._energy_error, self.alpha)
        res = transition(before, alpha, self._consts, SCALAR, noise_theta, noise_rate)
        state = res.state
        self.theta = state.theta
        self.theta_dot = theta_dot = state.theta_dot
        self._energy_error = state.energy_error
        self.alpha = alpha = state.alpha  # applied (the command without a charge lag)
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
        }
        return np.fromiter(res.obs, np.float32, OBS_DIM), res.reward, bool(res.terminated), False, info

    def _step_compiled(self, action: Any):
        """:meth:`step` compiled (:func:`lorentz_gym.fast.single_step_kernel`): the numba path."""
        alpha = self._alpha_gain * self._commanded_alpha(action)
        noise_theta, noise_rate = self._noise() if self._obs_noise > 0.0 else (0.0, 0.0)
        obs = self._obs_buffer
        theta, theta_dot, self._energy_error, alpha, r, terminated, d, success, theta_wrapped, energy, q_over_m = (
            self._step_flat(
                self._consts_array,
                self.theta,
                self.theta_dot,
                self.target,
                self._energy_error,
                self.alpha,
                alpha,
                noise_theta,
                noise_rate,
                obs,
            )
        )
        self.theta = theta
        self.theta_dot = theta_dot
        self.alpha = alpha
        self.time += self._dt
        if self.render_mode == "human":
            self.render()
        info = {  # the same keys and values as step's
            "theta": theta_wrapped,
            "theta_dot": theta_dot,
            "target": self.target,
            "alpha": alpha,
            "q_over_m": q_over_m,
            "energy": energy,
            "distance": d,
            "time": self.time,
            "is_success": bool(success),
        }
        return obs.copy(), r, bool(terminated), False, info

    def _noise(self) -> tuple[float, float]:
        """Observation noise: N(0, obs_noise) on theta (rad) and on theta_dot / omega0 (0.0, 0.0 without)."""
        if self._obs_noise <= 0.0:
            return 0.0, 0.0
        noise = self.np_random.normal(0.0, self._obs_noise, size=2)
        return float(noise[0]), float(noise[1])

    # -- rendering ---------------------------------------------------------------------
    def render(self):
        if self.render_mode is None:
            gym.logger.warn(
                "You are calling render() without specifying render_mode; pass render_mode='rgb_array' "
                "or 'human' to gym.make('LorentzPendulum-v0', ...)."
            )
            return None
        if self._renderer is None:
            from lorentz_gym.render import PhaseRenderer

            self._renderer = PhaseRenderer(self.config, human=self.render_mode == "human")
        if not self._renderer.can_show:  # "human" without a display: warned once, nothing to draw
            return None
        frame = self._renderer.draw(self.theta, self.theta_dot, self.target, self.alpha, self.time)
        return frame if self.render_mode == "rgb_array" else None

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None  # drawing resources are recreated lazily
        for key in ("step", "_step_flat"):  # the compute path is bound again on unpickling
            state.pop(key, None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._bind_step()
