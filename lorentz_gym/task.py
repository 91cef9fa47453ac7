"""The control task on top of the physics: the one transition, observation, reward and success.

:func:`transition` is THE task step (gymnax's ``step_env``, Gymnasium phys2d's
``transition/reward/terminal``): a pure function from the pitch state and the applied
charge ratio to the next state, the reward, the termination flag, the observation and
the info quantities, NamedTuples in and out. It is written once with an ``xp`` numerics
namespace and runs on Python floats (``xp=SCALAR``: the single env's reference path), on
numpy arrays (``xp=ARRAY``: the vector env's reference path) and compiled by numba
(:mod:`lorentz_gym.fast`: the single and vector envs' ``backend="numba"``). The envs are
thin callers of it; :func:`reset_result` gives the same outputs for a freshly reset state.

The smaller functions (:func:`observation_components`, :func:`reward`, ...) are shared by
the policies that decode observations and by the analysis.
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass, fields
from typing import Any, NamedTuple

import numpy as np

from lorentz_gym.physics import TAYLOR_MAX_OFFSET, TWO_PI, distance, energy_from_sincos, rk4_step_sincos
from lorentz_gym.validate import finite_real

__all__ = [
    "OBS_DIM",
    "OBS_NAMES",
    "Observation",
    "RewardWeights",
    "StepConsts",
    "StepResult",
    "TaskState",
    "WeightValues",
    "advance",
    "decode_observation",
    "equilibrium_alpha",
    "initial_state",
    "observation_bounds",
    "observation_components",
    "observe",
    "outcome",
    "reset_result",
    "reward",
    "stage_offsets_small",
    "target_energy_error",
    "transition",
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

#: The observation entries as a NamedTuple (fields :data:`OBS_NAMES`), float or array each.
Observation = namedtuple("Observation", OBS_NAMES)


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
            low_open = f.name == "distance_scale"
            value = finite_real(f"reward weight {f.name!r}", getattr(self, f.name), low=0.0, low_open=low_open)
            object.__setattr__(self, f.name, value)

    def values(self) -> WeightValues:
        """The weights as the plain NamedTuple that :func:`transition` reads (numba can take it)."""
        return WeightValues(*(getattr(self, name) for name in WeightValues._fields))


#: :class:`RewardWeights`' fields as a NamedTuple (the form the transition and its compiled
#: kernels read; same attribute names).
WeightValues = namedtuple("WeightValues", [f.name for f in fields(RewardWeights)])


def equilibrium_alpha(target: Any, xp: Any = np) -> Any:
    """The charge ratio alpha* = -2 cos(target) for which (target, 0) is an equilibrium."""
    return -2.0 * xp.cos(target)


def target_energy_error(theta: Any, theta_dot: Any, target: Any, R: float, xp: Any = np) -> Any:
    """(J*(theta, theta_dot) - J*(target, 0)) / R, with J* the energy at alpha* of the target.

    Zero on the target's separatrix (for targets that are saddles of alpha*);
    its sign says whether energy must be removed (> 0) or added (< 0).
    """
    return _energy_error(xp.sin(theta), xp.cos(theta), theta_dot, xp.cos(target), xp.sin(target), R)


def _energy_error(s: Any, c: Any, theta_dot: Any, ct: Any, st: Any, R: float) -> Any:
    """:func:`target_energy_error` from the sin/cos of theta (s, c) and of the target (st, ct)."""
    a_star = -2.0 * ct  # equilibrium_alpha(target)
    # J*(target, 0) = potential(target, a_star): the kinetic term is 0
    return (energy_from_sincos(s, c, theta_dot, a_star, R) - R * (st * st + a_star * (1.0 - ct))) / R


def observation_components(
    theta: Any, theta_dot: Any, target: Any, R: float, omega0: float, max_rate: float, xp: Any = np
) -> tuple[Any, ...]:
    """The observation entries (see :data:`OBS_NAMES`) as an :class:`Observation`, float64."""
    s, c, ct, st = xp.sin(theta), xp.cos(theta), xp.cos(target), xp.sin(target)
    e = _energy_error(s, c, theta_dot, ct, st, R)
    return _observation(s, c, ct, st, theta_dot, e, omega0, max_rate, xp)


def _observation(
    s: Any, c: Any, ct: Any, st: Any, theta_dot: Any, energy_error: Any, omega0: float, max_rate: float, xp: Any
) -> Observation:
    """:func:`observation_components` from the sin/cos of theta and of the target and the ``energy_error``."""
    rate = xp.minimum(xp.maximum(theta_dot / omega0, -max_rate), max_rate)
    # sin/cos of (theta - target) from the angle-difference identities
    return Observation(c, s, rate, ct, st, s * ct - c * st, c * ct + s * st, xp.tanh(energy_error))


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


# -- the task step ------------------------------------------------------------------
class TaskState(NamedTuple):
    """The state of one env (floats) or of a batch (arrays of one shape)."""

    theta: Any  #: pitch angle, rad (in [0, 2pi] after a step or a reset)
    theta_dot: Any  #: pitch rate, rad/s
    target: Any  #: target attitude theta*, rad, in [0, 2pi)
    energy_error: Any  #: (J* - J*(theta*, 0)) / R at this state (the shaping potential's argument)
    alpha: Any  #: charge ratio applied at this state (the command itself without a charge lag; 0 at a reset)


class StepConsts(NamedTuple):
    """The constants of a step, from :meth:`lorentz_gym.config.EnvConfig.step_consts`."""

    true_R: float  #: R of the simulated plant, s^-2 (params.R * R_scale)
    R: float  #: nominal R, s^-2 (observations and the energy shaping use it)
    omega0: float  #: nominal rate unit sqrt(R), rad/s
    dt: float  #: control period, s (alpha held over it)
    substeps: int  #: classic RK4 steps per control period
    max_rate: float  #: tumbling limit and observation clip on |theta_dot| / omega0
    alpha_max: float  #: |alpha| at full continuous action (charge-use normalization)
    success_tolerance: float  #: success when the distance d <= this
    alpha_per_q_over_m: float  #: kg/C: alpha = this * q/m (eq. 19)
    obs_noise: float  #: std of the observation noise (0: none; :func:`observe` ignores the noise then)
    charge_time_constant: float  #: s: the applied alpha follows the command with this lag (0: at once)
    weights: WeightValues  #: reward weights


class StepResult(NamedTuple):
    """What one step gives (floats, or arrays for a batch)."""

    state: TaskState  #: the state after the step
    reward: Any  #: the step's reward (tumbling penalty included)
    terminated: Any  #: tumbled: |theta_dot| / omega0 > max_rate after the step
    distance: Any  #: distance d to (theta*, 0) after the step
    is_success: Any  #: d <= success_tolerance
    theta_wrapped: Any  #: theta in [0, 2pi) (``info["theta"]``)
    energy: Any  #: J of eq. 26 at the applied alpha with the plant's R, s^-2 (``info["energy"]``)
    q_over_m: Any  #: specific charge of the applied alpha, C/kg (``info["q_over_m"]``)
    obs: Observation  #: the observation of the new state (with the observation noise)


def initial_state(theta: Any, theta_dot: Any, target: Any, consts: StepConsts, xp: Any = np) -> TaskState:
    """The :class:`TaskState` of a reset: angles reduced to [0, 2pi), the energy error computed."""
    theta = xp.mod_two_pi(theta)
    target = xp.mod_two_pi(target)
    # x % 2pi rounds up to exactly 2pi for tiny negative x
    theta = xp.where(theta >= TWO_PI, 0.0, theta)
    target = xp.where(target >= TWO_PI, 0.0, target)
    energy_error = target_energy_error(theta, theta_dot, target, consts.R, xp)
    return TaskState(theta, theta_dot, target, energy_error, 0.0 * energy_error + 0.0)  # alpha +0.0


def observe(
    theta: Any,
    theta_dot: Any,
    target: Any,
    energy_error: Any,
    noise_theta: Any,
    noise_rate: Any,
    consts: StepConsts,
    xp: Any,
    s: Any,
    c: Any,
    ct: Any,
    st: Any,
) -> Observation:
    """The observation of a state: THE one place observation noise is applied.

    ``energy_error`` is the state's :func:`target_energy_error` and ``s, c, ct, st`` are
    sin and cos of theta and of the target (computed once per step by the caller). With ``consts.obs_noise > 0``,
    ``noise_theta`` (rad) is added to theta and ``noise_rate`` (units of omega0) to
    theta_dot / omega0 before :func:`observation_components` (the energy error is then that of
    the noisy state); without observation noise both are ignored (callers pass 0.0) and the
    result equals :func:`observation_components` of the state.
    """
    if consts.obs_noise > 0.0:
        theta_seen = theta + noise_theta
        theta_dot = theta_dot + noise_rate * consts.omega0
        s, c = xp.sin(theta_seen), xp.cos(theta_seen)
        energy_error = _energy_error(s, c, theta_dot, ct, st, consts.R)
    return _observation(s, c, ct, st, theta_dot, energy_error, consts.omega0, consts.max_rate, xp)


def stage_offsets_small(theta_dot_abs: Any, alpha_abs: Any, consts: StepConsts) -> Any:
    """Whether every RK4 stage offset of a step stays within ``TAYLOR_MAX_OFFSET`` (rad).

    The stage offsets are at most ``h max|theta_dot|`` over the step, ``h = dt / substeps``,
    and ``max|theta_dot| <= |theta_dot| + dt R_true (2 + |alpha|)``. Where this holds, the
    compiled kernels may use the Taylor stage trigonometry
    (:func:`~lorentz_gym.physics.sincos_shift`); the one statement of that bound.
    """
    w_max = theta_dot_abs + consts.dt * consts.true_R * (2.0 + alpha_abs)
    return consts.dt / consts.substeps * w_max <= TAYLOR_MAX_OFFSET


def advance(
    theta: Any, theta_dot: Any, alpha_applied: Any, alpha: Any, consts: StepConsts, xp: Any = np
) -> tuple[Any, Any, Any]:
    """The dynamics of a step: RK4 of eq. (20) over ``consts.dt`` with the plant's R, theta wrapped.

    ``consts.substeps`` classic RK4 steps (stage trigonometry ``xp.sincos_at``) under the
    commanded charge ratio ``alpha``. Without a charge lag (``consts.charge_time_constant`` 0)
    it is applied at once and held; with a time constant tau > 0 the applied value moves from
    ``alpha_applied`` toward the command as ``d alpha_applied / dt = (alpha - alpha_applied) /
    tau`` (the exact exponential, evaluated at the RK4 stage times). Returns (theta [rad, in
    [0, 2pi]], theta_dot [rad/s], the applied alpha at the end of the step).
    """
    tau = consts.charge_time_constant
    lagged = tau > 0.0
    gap_decay = 1.0
    gap_end = 1.0
    if lagged:
        gap_decay = math.exp(-0.5 * consts.dt / (consts.substeps * tau))
        gap_end = math.exp(-consts.dt / tau)
    alpha_gap = alpha_applied - alpha
    th, w, _, _ = rk4_step_sincos(
        theta,
        theta_dot,
        xp.sin(theta),
        xp.cos(theta),
        alpha,
        consts.true_R,
        consts.dt,
        consts.substeps,
        xp,
        xp.sincos_at,
        False,
        alpha_gap,
        gap_decay,
        lagged,
    )
    alpha_end = alpha + alpha_gap * gap_end if lagged else alpha
    return xp.mod_two_pi(th), w, alpha_end


def outcome(
    state: TaskState,
    alpha: Any,
    theta: Any,
    theta_dot: Any,
    consts: StepConsts,
    xp: Any = np,
    noise_theta: Any = 0.0,
    noise_rate: Any = 0.0,
) -> StepResult:
    """Everything a step gives once the dynamics moved ``state`` to ``(theta, theta_dot)``.

    ``alpha`` is the charge ratio applied at the end of the step (:func:`advance`'s third
    value: the command itself without a charge lag); the energy, the charge cost and
    ``q_over_m`` are at it.

    The energy error, the distance, the tumbling test, the reward (:func:`reward`, minus
    ``weights.tumble`` on a tumbling step), the observation of the new state
    (:func:`observe`, with the given noise) and the info quantities.
    """
    target = state.target
    s, c, ct, st = xp.sin(theta), xp.cos(theta), xp.cos(target), xp.sin(target)
    e_new = _energy_error(s, c, theta_dot, ct, st, consts.R)
    d = distance(theta, theta_dot, target, consts.omega0, xp)
    terminated = xp.abs(theta_dot) > consts.max_rate * consts.omega0
    r = reward(d, state.energy_error, e_new, alpha, consts.alpha_max, consts.success_tolerance, consts.weights, xp)
    r = r - consts.weights.tumble * terminated  # minus the tumbling penalty on a tumbling step
    return StepResult(
        TaskState(theta, theta_dot, target, e_new, alpha),
        r,
        terminated,
        d,
        d <= consts.success_tolerance,
        theta - TWO_PI * (theta >= TWO_PI),  # theta in [0, 2pi] (advance) to [0, 2pi)
        energy_from_sincos(s, c, theta_dot, alpha, consts.true_R),
        alpha / consts.alpha_per_q_over_m,
        observe(theta, theta_dot, target, e_new, noise_theta, noise_rate, consts, xp, s, c, ct, st),
    )


def transition(
    state: TaskState, alpha: Any, consts: StepConsts, xp: Any = np, noise_theta: Any = 0.0, noise_rate: Any = 0.0
) -> StepResult:
    """THE task step: hold the applied charge ratio ``alpha`` for ``consts.dt`` seconds.

    :func:`advance` (the dynamics) then :func:`outcome` (energy error, distance, tumbling,
    reward, the observation with the given noise, the info quantities). ``alpha`` is the
    applied value (after the actuator gain); ``state`` and ``alpha`` are floats or arrays of
    one shape. The compiled vector kernel runs the two stages in two loops over the envs
    (one loop of the whole step does not vectorize as well); everything else calls this.
    """
    theta, theta_dot, alpha_applied = advance(state.theta, state.theta_dot, state.alpha, alpha, consts, xp)
    return outcome(state, alpha_applied, theta, theta_dot, consts, xp, noise_theta, noise_rate)


def reset_result(
    state: TaskState, consts: StepConsts, xp: Any = np, noise_theta: Any = 0.0, noise_rate: Any = 0.0
) -> StepResult:
    """The outputs of a freshly reset ``state`` (alpha 0, reward 0, not terminated), as a :class:`StepResult`.

    What ``reset`` returns and what a NEXT_STEP autoreset step gives for the envs it resets.
    """
    theta, theta_dot, target = state.theta, state.theta_dot, state.target
    s, c, ct, st = xp.sin(theta), xp.cos(theta), xp.cos(target), xp.sin(target)
    d = distance(theta, theta_dot, target, consts.omega0, xp)
    zero = 0.0 * d
    return StepResult(
        state,
        zero,
        d < 0.0,  # False (a distance is never negative), as a bool of d's shape
        d,
        d <= consts.success_tolerance,
        xp.where(theta >= TWO_PI, 0.0, theta),
        energy_from_sincos(s, c, theta_dot, zero, consts.true_R),
        zero,
        observe(theta, theta_dot, target, state.energy_error, noise_theta, noise_rate, consts, xp, s, c, ct, st),
    )
