"""The pitch task on an eccentric equatorial orbit: its configuration and its one transition.

``LorentzPendulumEccentric-v0`` (:mod:`lorentz_gym.eccentric_env`, :mod:`lorentz_gym.eccentric_vector`)
is ``LorentzPendulum-v0`` with the circular-orbit dynamics of eq. (20) replaced by the eccentric pitch
equation of :mod:`lorentz_gym.orbit` (derivation: ``docs/eccentric.md``). Only the dynamics are new:

* :func:`advance_eccentric` is the new ``advance``: classic RK4 of the state (theta, theta', nu) with
  :func:`lorentz_gym.orbit.eccentric_pitch_accel` and :func:`lorentz_gym.orbit.true_anomaly_rate` as
  the right-hand side, the true anomaly nu integrated with the pitch inside the RK4, dt in seconds;
* :func:`eccentric_transition` is :func:`advance_eccentric` then :func:`lorentz_gym.task.outcome`
  (together :func:`eccentric_step`), v0's energy error, distance, tumbling test, reward, observation
  (with its noise) and info quantities, unchanged, with cos nu, sin nu appended to the observation and
  the orbit radius added (:func:`orbit_phase`).

Like :mod:`lorentz_gym.task`, every function is written once with an ``xp`` namespace and runs on
Python floats (``xp=SCALAR``: the single env) and numpy arrays (``xp=ARRAY``: the vector env); the
dynamics (:func:`advance_eccentric` and the steps that call it) take those namespaces with the RK4
stage trigonometry of theta and nu in one call added (:func:`eccentric_namespace`: :data:`ECC_SCALAR`,
:data:`ECC_ARRAY`), and ``advance``, the dynamics the steps run: :func:`advance_eccentric`, on
:data:`ECC_SCALAR` the same function with that call inlined (:mod:`lorentz_gym.eccentric_inline`; the
single env's reference step, ``ECC_SCALAR.step_with_phase``, is :func:`eccentric_step_with_phase` built
the same way).

The orbit: perigee radius ``params.r0``, eccentricity ``eccentricity`` (default 0.05), prograde and
equatorial, aligned dipole, velocity relative to the co-rotating field ``v - omega_E x r`` (radial and
along-track parts). ``alpha`` means the same charge as in ``LorentzPendulum-v0`` with the same
``params`` (eq. 19 with ``params.v_rel``: with the default, paper, params ``alpha = 1`` is
``|q/m| = 3.15e-5 C/kg``); ``info["q_over_m"]`` is that charge. theta' is relative to the rotating
local vertical. The nominal ``R = 3 mu / (2 r0^3)`` (observation rate unit, energy shaping, tumbling
limit) is the perigee's.
"""

from __future__ import annotations

import math
from collections import namedtuple
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from types import SimpleNamespace
from typing import Any, NamedTuple

import numpy as np
from gymnasium import spaces

from lorentz_gym.config import EnvConfig
from lorentz_gym.eccentric_inline import inline_call
from lorentz_gym.orbit import (
    OrbitConstants,
    check_eccentricity,
    orbit_constants,
    pitch_rates_from_sincos,
)
from lorentz_gym.physics import ARRAY, SCALAR, TAYLOR_MAX_OFFSET, TWO_PI
from lorentz_gym.task import (
    OBS_NAMES,
    StepConsts,
    StepResult,
    TaskState,
    initial_state,
    observation_bounds,
    outcome,
    reset_result,
)
from lorentz_gym.validate import finite_real

__all__ = [
    "DEFAULT_ECCENTRICITY",
    "ECC_ARRAY",
    "ECC_SCALAR",
    "EARTH_EQUATORIAL_RADIUS",
    "ECC_OBS_DIM",
    "ECC_OBS_NAMES",
    "ECC_RESET_OPTION_KEYS",
    "MIN_PERIGEE_ALTITUDE",
    "MIN_PERIGEE_RADIUS",
    "EccentricConfig",
    "EccentricConsts",
    "EccentricObservation",
    "EccentricRK4",
    "EccentricRateBounds",
    "EccentricState",
    "EccentricStepResult",
    "advance_eccentric",
    "check_eccentric_reset_options",
    "eccentric_accel",
    "eccentric_initial_state",
    "eccentric_namespace",
    "eccentric_observation_space",
    "eccentric_rate_bounds",
    "eccentric_reset_result",
    "eccentric_rk4_constants",
    "eccentric_step",
    "eccentric_step_with_phase",
    "eccentric_transition",
    "orbit_phase",
    "SHORT_SHIFT_MAX_OFFSET",
    "sincos_pair",
    "sincos_shift_short",
    "stage_offset_bound",
    "stage_offsets_small_eccentric",
]

#: Default eccentricity of ``LorentzPendulumEccentric-v0``.
DEFAULT_ECCENTRICITY = 0.05
#: Earth's equatorial radius (WGS 84), m.
EARTH_EQUATORIAL_RADIUS = 6.378137e6
#: Lowest perigee altitude accepted, m (the Karman line; drag is not modelled).
MIN_PERIGEE_ALTITUDE = 100.0e3
#: Lowest perigee radius accepted (``params.r0``), m.
MIN_PERIGEE_RADIUS = EARTH_EQUATORIAL_RADIUS + MIN_PERIGEE_ALTITUDE

#: Observation entries: v0's 8 (:data:`lorentz_gym.task.OBS_NAMES`), then the orbit phase.
ECC_OBS_NAMES = (*OBS_NAMES, "cos_true_anomaly", "sin_true_anomaly")
ECC_OBS_DIM = len(ECC_OBS_NAMES)
#: The observation entries as a NamedTuple (fields :data:`ECC_OBS_NAMES`), float or array each.
EccentricObservation = namedtuple("EccentricObservation", ECC_OBS_NAMES)
#: ``reset(options=...)`` keys: v0's and the true anomaly (rad).
ECC_RESET_OPTION_KEYS = ("theta", "theta_dot", "target", "true_anomaly")
_OPTION_UNITS = {"theta": "rad", "theta_dot": "rad/s", "target": "rad", "true_anomaly": "rad"}


class EccentricState(NamedTuple):
    """The state of one env (floats) or of a batch (arrays of one shape): :class:`TaskState` + nu."""

    theta: Any  #: pitch angle from the local vertical, rad (in [0, 2pi] after a step or a reset)
    theta_dot: Any  #: pitch rate relative to the rotating local vertical, rad/s
    target: Any  #: target attitude theta*, rad, in [0, 2pi)
    energy_error: Any  #: (J* - J*(theta*, 0)) / R at this state (the shaping potential's argument)
    true_anomaly: Any  #: true anomaly nu of the centre of mass, rad, in [0, 2pi)


class EccentricRK4(NamedTuple):
    """The constants of :func:`advance_eccentric`'s RK4, from the others (:func:`eccentric_rk4_constants`).

    With h = dt / substeps, q = mu h^2 / 4, sigma = sqrt(h_orb h / 2) and g_3 = q 3 R_scale / sigma^3,
    the stage rates scaled as in :func:`advance_eccentric`: j = sigma / r = j0 + j1 cos nu,
    m = j^2 = (h/2) nu' and b = (h^2/4) theta'' / g_3 = m (j [sin nu (g_e - g_v alpha cos theta)
    - sin theta (cos theta + g_h alpha j)] + g_w alpha sin theta).
    """

    half: float  #: h / 2, s
    g_3: float  #: q 3 R_scale / sigma^3 (the gravity gradient's coefficient: b's unit, rad)
    two_g_3: float  #: 2 g_3, rad
    theta_w: float  #: 2 g_3 / 3, rad
    rate_w: float  #: 2 g_3 / (3 h), rad/s
    j0: float  #: sigma / p
    j1: float  #: sigma e / p
    g_e: float  #: q 2 e / (sigma^3 g_3) (the rotating vertical's term)
    g_v: float  #: q R_scale k_alpha (mu/h) e / (sigma^3 g_3) per unit alpha (Lorentz, radial velocity)
    g_h: float  #: q R_scale k_alpha h_orb / (sigma^4 g_3) per unit alpha (Lorentz, orbital along-track velocity)
    g_w: float  #: q R_scale k_alpha omega_E / (sigma^2 g_3) per unit alpha (Lorentz, the field's rotation)


def eccentric_rk4_constants(step: StepConsts, orbit: OrbitConstants, R_scale: float) -> EccentricRK4:
    """:class:`EccentricRK4` of a step: computed once per env (and per compiled call), not per step."""
    h = step.dt / step.substeps
    q = 0.25 * h * h * orbit.mu
    sigma = math.sqrt(0.5 * h * orbit.h)
    inv_s2 = 1.0 / (sigma * sigma)
    inv_s3 = inv_s2 / sigma
    g_3 = q * (3.0 * R_scale) * inv_s3
    k_a = q * (R_scale * orbit.k_alpha) / g_3
    return EccentricRK4(
        0.5 * h,
        g_3,
        2.0 * g_3,
        2.0 * g_3 / 3.0,
        2.0 * g_3 / (3.0 * h),
        sigma / orbit.p,
        sigma * orbit.e / orbit.p,
        q * (2.0 * orbit.e) * inv_s3 / g_3,
        k_a * (orbit.mu_over_h * orbit.e) * inv_s3,
        k_a * orbit.h * (inv_s2 * inv_s2),
        k_a * orbit.omega_earth * inv_s2,
    )


class EccentricConsts(NamedTuple):
    """The constants of an eccentric step, from :meth:`EccentricConfig.consts`."""

    step: StepConsts  #: v0's step constants (nominal R at the perigee, dt, substeps, reward, ...)
    orbit: OrbitConstants  #: the orbit (:func:`lorentz_gym.orbit.orbit_constants`)
    R_scale: float  #: the plant's gravity-gradient and Lorentz torques are scaled by this (model error)
    rk4: EccentricRK4  #: derived: ``eccentric_rk4_constants(step, orbit, R_scale)``


class EccentricStepResult(NamedTuple):
    """What one eccentric step gives: :class:`~lorentz_gym.task.StepResult`'s fields, nu in the state, the radius."""

    state: EccentricState  #: the state after the step
    reward: Any  #: the step's reward (v0's, tumbling penalty included)
    terminated: Any  #: tumbled: |theta_dot| / omega0 > max_rate after the step
    distance: Any  #: distance d to (theta*, 0) after the step
    is_success: Any  #: d <= success_tolerance
    theta_wrapped: Any  #: theta in [0, 2pi) (``info["theta"]``)
    energy: Any  #: J of eq. 26 at the applied alpha with the plant's perigee R, s^-2 (not conserved for e > 0)
    q_over_m: Any  #: specific charge of the applied alpha, C/kg (v0's mapping)
    radius: Any  #: orbit radius of the centre of mass after the step, m (``info["radius"]``)
    obs: EccentricObservation  #: the observation of the new state (with the observation noise)


# -- configuration --------------------------------------------------------------------
@dataclass(frozen=True)
class EccentricConfig:
    """The settings of ``LorentzPendulumEccentric-v0``: v0's :class:`EnvConfig` plus the eccentricity.

    Validation (``ValueError`` naming the parameter and the allowed range): ``eccentricity`` a
    real in [0, 1); ``params.r0``, the perigee radius, at least :data:`MIN_PERIGEE_RADIUS`
    (6478.137 km: the perigee above the atmosphere); and RK4 step small enough at the perigee,
    where the rates are highest: ``dt / substeps * omega0 * sqrt(2 + alpha_max v_t,p / v_rel) <= 1``
    with ``v_t,p`` the along-track relative speed at the perigee (v0's own check is the same with
    ``v_t,p / v_rel = 1``).
    """

    env: EnvConfig = field(default_factory=EnvConfig)
    eccentricity: float = DEFAULT_ECCENTRICITY

    def __post_init__(self) -> None:
        if not isinstance(self.env, EnvConfig):
            raise ValueError(f"env must be an EnvConfig, got {self.env!r}")
        e = check_eccentricity(self.eccentricity)
        object.__setattr__(self, "eccentricity", e)
        if self.env.charge_time_constant != 0.0:
            raise ValueError(
                "charge_time_constant must be 0 (allowed: 0 s) in the eccentric-orbit env: its dynamics "
                f"apply alpha at once; got {self.env.charge_time_constant!r} s"
            )
        params = self.env.params
        if params.r0 < MIN_PERIGEE_RADIUS:
            raise ValueError(
                f"params.r0 (the perigee radius of the eccentric orbit) must be >= {MIN_PERIGEE_RADIUS:.7g} m "
                f"(Earth's equatorial radius {EARTH_EQUATORIAL_RADIUS:.7g} m + {MIN_PERIGEE_ALTITUDE:g} m), "
                f"got {params.r0!r} m"
            )
        orbit = orbit_constants(params, e)
        v_tp = orbit.h / params.r0 - params.omega_earth * params.r0
        alpha_big = max(self.env.alpha_max, *map(abs, self.env.alpha_levels))
        h = self.env.dt / self.env.substeps
        h_omega = h * params.omega0 * math.sqrt(2.0 + alpha_big * abs(v_tp) / params.v_rel)
        if h_omega > 1.0:
            raise ValueError(
                f"dt / substeps = {h:g} s is too long for RK4 at the perigee of this orbit (need "
                f"dt/substeps * omega0 * sqrt(2 + alpha_max v_t,p / v_rel) <= 1, got {h_omega:.3g}); "
                "raise substeps or lower dt"
            )

    @classmethod
    def from_kwargs(cls, eccentricity: Any = DEFAULT_ECCENTRICITY, **kwargs: Any) -> EccentricConfig:
        """Validate the env's keyword arguments (v0's plus ``eccentricity``); ``ValueError`` on the first bad one."""
        names = [f.name for f in fields(EnvConfig)]
        unknown = sorted(set(kwargs) - set(names))
        if unknown:
            raise ValueError(f"unknown env argument(s) {unknown}; valid: {[*names, 'eccentricity']}")
        return cls(EnvConfig(**kwargs), eccentricity)

    def consts(self) -> EccentricConsts:
        """The constants :func:`eccentric_transition` reads."""
        step = self.env.step_consts()
        orbit = orbit_constants(self.env.params, self.eccentricity)
        return EccentricConsts(step, orbit, self.env.R_scale, eccentric_rk4_constants(step, orbit, self.env.R_scale))

    def to_kwargs(self) -> dict[str, Any]:
        """Plain-Python keyword arguments that rebuild this configuration (JSON-friendly)."""
        return {**self.env.to_kwargs(), "eccentricity": self.eccentricity}


def eccentric_observation_space(max_rate: float) -> spaces.Box:
    """The single-env observation space: v0's 8 bounds, then [-1, 1] for cos nu and sin nu (float32)."""
    low8, high8 = observation_bounds(max_rate)
    ones = np.ones(2, dtype=np.float32)
    return spaces.Box(np.concatenate([low8, -ones]), np.concatenate([high8, ones]), dtype=np.float32)


def check_eccentric_reset_options(options: dict[str, Any] | None) -> dict[str, float]:
    """Validate single-env reset ``options``: ``theta``, ``target``, ``true_anomaly`` (rad), ``theta_dot`` (rad/s).

    Each a finite real (:func:`lorentz_gym.validate.finite_real`); other keys raise ``ValueError``.
    """
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise ValueError(f"options must be a dict with keys from {ECC_RESET_OPTION_KEYS}, got {options!r}")
    unknown = set(options) - set(ECC_RESET_OPTION_KEYS)
    if unknown:
        raise ValueError(f"unknown reset option(s) {sorted(unknown)}; allowed: {list(ECC_RESET_OPTION_KEYS)}")
    return {key: finite_real(f"reset option {key!r}", value, unit=_OPTION_UNITS[key]) for key, value in options.items()}


# -- the dynamics ------------------------------------------------------------------------
def eccentric_accel(theta: Any, nu: Any, alpha: Any, consts: EccentricConsts, xp: Any = ARRAY) -> Any:
    """theta'' (rad/s^2) of the plant: :func:`lorentz_gym.orbit.eccentric_pitch_accel`, torques times R_scale.

    With ``R_scale != 1`` the gravity-gradient and Lorentz terms are scaled (as v0 scales R),
    the kinematic term ``2 mu e sin nu / r^3`` of the rotating vertical is not.
    """
    accel, _ = pitch_rates_from_sincos(
        xp.sin(theta), xp.cos(theta), xp.sin(nu), xp.cos(nu), alpha, consts.orbit, consts.R_scale
    )
    return accel


def _wrap(x: Any, xp: Any) -> Any:
    """x in [0, 2pi) (``x % 2pi`` rounds up to exactly 2pi for tiny negative x)."""
    y = xp.mod_two_pi(x)
    return xp.where(y >= TWO_PI, 0.0, y)


def sincos_pair(
    theta: Any, d_theta: Any, s: Any, c: Any, nu: Any, d_nu: Any, sn: Any, cn: Any, xp: Any
) -> tuple[Any, Any, Any, Any]:
    """(sin, cos) of ``theta + d_theta`` and of ``nu + d_nu`` (rad): ``xp.sincos_at`` of each.

    ``s, c`` are sin and cos of theta, ``sn, cn`` of nu (for the angle-addition stage
    trigonometries). The RK4 stage trigonometry of :func:`advance_eccentric` (one call for both
    angles); ``xp.sincos_pair`` of :func:`eccentric_namespace`'s namespaces.
    """
    s2, c2 = xp.sincos_at(theta, d_theta, s, c, xp)
    sn2, cn2 = xp.sincos_at(nu, d_nu, sn, cn, xp)
    return s2, c2, sn2, cn2


def _sincos_pair_direct_float(
    theta: float,
    d_theta: float,
    s: float,
    c: float,
    nu: float,
    d_nu: float,
    sn: float,
    cn: float,
    xp: Any,
    _sin: Any = math.sin,
    _cos: Any = math.cos,
) -> tuple[float, float, float, float]:
    """:func:`sincos_pair` with SCALAR's direct stage trigonometry, on Python floats with math.sin/cos
    bound (one Python call where the generic one makes three; the RK4 calls it 15 times per step)."""
    x = theta + d_theta
    y = nu + d_nu
    return _sin(x), _cos(x), _sin(y), _cos(y)


def _advance_generic(theta: Any, theta_dot: Any, nu: Any, alpha: Any, consts: Any, xp: Any) -> tuple[Any, Any, Any]:
    """:func:`advance_eccentric` itself: the ``advance`` of the namespaces :func:`eccentric_namespace` makes."""
    return advance_eccentric(theta, theta_dot, nu, alpha, consts, xp)


def eccentric_namespace(xp: Any, pair: Any = sincos_pair) -> SimpleNamespace:
    """A numerics namespace of :mod:`lorentz_gym.physics` (``SCALAR``, ``ARRAY`` or one like them) with
    ``sincos_pair``, the RK4 stage trigonometry of theta and nu in one call, added (default
    :func:`sincos_pair`, from ``xp.sincos_at``), and ``advance``, the dynamics :func:`eccentric_step`
    runs (:func:`advance_eccentric`; on :data:`ECC_SCALAR` the same function with its ``sincos_pair``
    inlined): the ``xp`` that :func:`advance_eccentric`, :func:`eccentric_step` and
    :func:`eccentric_transition` take (:data:`ECC_SCALAR`, :data:`ECC_ARRAY`)."""
    return SimpleNamespace(**{**vars(xp), "sincos_pair": pair, "advance": _advance_generic})


#: SCALAR (Python floats, the single env's reference path) with ``sincos_pair``, float-specialised, and
#: ``mod_two_pi`` as float's own ``x % 2pi`` (the bound ``TWO_PI.__rmod__``: the same values, no Python frame).
ECC_SCALAR = SimpleNamespace(
    **{**vars(eccentric_namespace(SCALAR, _sincos_pair_direct_float)), "mod_two_pi": TWO_PI.__rmod__}
)
#: ARRAY (numpy arrays, the vector env's reference path) with ``sincos_pair``.
ECC_ARRAY = eccentric_namespace(ARRAY)


def advance_eccentric(
    theta: Any, theta_dot: Any, nu: Any, alpha: Any, consts: EccentricConsts, xp: Any = ECC_ARRAY
) -> tuple[Any, Any, Any]:
    """The dynamics of an eccentric step: RK4 of (theta, theta', nu) over ``dt`` seconds, alpha held.

    ``consts.step.substeps`` classic RK4 steps of ``(theta', theta'', nu') = (theta_dot,
    eccentric_accel(theta, nu, alpha), h / r(nu)^2)``, the right-hand side
    :func:`lorentz_gym.orbit.pitch_rates_from_sincos` written out once per stage for both rates,
    its constants folded with the RK4 weights (the same sums, rounded differently: to ~1e-16;
    tests/test_eccentric.py holds it to the textbook RK4 of that function). The
    stage angles' sin and cos come from ``xp.sincos_pair`` (:func:`eccentric_namespace`: ``xp`` is
    ECC_SCALAR, ECC_ARRAY or another namespace with it), theta's and nu's in one call, each as
    ``xp.sincos_at`` gives it in v0's :func:`~lorentz_gym.physics.rk4_step_sincos`: evaluated
    directly (the reference, ECC_SCALAR and ECC_ARRAY) or by angle addition from the substep's
    start (the vector env and the compiled kernels, where :func:`stage_offsets_small_eccentric`
    allows). ``nu`` must be in [0, 2pi) (a reset and a step keep it there). :func:`eccentric_step`
    runs it as ``xp.advance``: this function, or on :data:`ECC_SCALAR` (the single env's reference
    step) this function with ``ECC_SCALAR.sincos_pair`` inlined (no Python call per stage; the same
    values bit for bit).
    Returns (theta [rad, in [0, 2pi]], theta_dot [rad/s], nu [rad, in [0, 2pi)]).
    """
    n_sub = consts.step.substeps
    half, g_3, two_g_3, theta_w, rate_w, j0, j1, g_e, g_v, g_h, g_w = consts.rk4
    pair = xp.sincos_pair
    # With b = (h^2 / 4) theta'' / g_3 and m = (h / 2) nu' per stage, the classic RK4 of a substep is
    #   theta stage offsets h/2 theta', h/2 theta' + g_3 b1, h theta' + 2 g_3 b2;  nu stage offsets m1, m2, 2 m3;
    #   d theta = h theta' + 2 g_3/3 (b1 + b2 + b3),  d theta' = 2 g_3/(3h) (b1 + 2 (b2 + b3) + b4),
    #   d nu = 1/3 (m1 + 2 (m2 + m3) + m4)
    # (the textbook weights multiplied out), and b, m are pitch_rates_from_sincos's
    #   theta'' = (mu/r^2) ((1/r) [2 e sin nu - (3 k sin theta + k_a (mu e/h) sin nu) cos theta
    #             - k_a (h/r) sin theta] + k_a omega_E sin theta),   nu' = h / r^2
    # in j = sigma / r (sigma^2 = h_orb h / 2, so m = j^2), their constants folded (EccentricRK4,
    # computed once per env; the gravity gradient's coefficient g_3 taken out of b saves a product per stage).
    # Written out per stage: on arrays each operation saved is an array operation, and on floats
    # (ECC_SCALAR.advance: this function with xp.sincos_pair inlined) each is ~1 % of the step.
    g_v = g_v * alpha
    g_h = g_h * alpha
    g_w = g_w * alpha
    third = 1.0 / 3.0
    s, c = xp.sin(theta), xp.cos(theta)
    sn, cn = xp.sin(nu), xp.cos(nu)
    for left in range(n_sub - 1, -1, -1):  # left: the substeps after this one
        j = j0 + j1 * cn
        m1 = j * j
        b1 = m1 * (j * (sn * (g_e - g_v * c) - s * (c + g_h * j)) + g_w * s)
        ht = half * theta_dot
        s2, c2, sn2, cn2 = pair(theta, ht, s, c, nu, m1, sn, cn, xp)
        j = j0 + j1 * cn2
        m2 = j * j
        b2 = m2 * (j * (sn2 * (g_e - g_v * c2) - s2 * (c2 + g_h * j)) + g_w * s2)
        s3, c3, sn3, cn3 = pair(theta, ht + g_3 * b1, s, c, nu, m2, sn, cn, xp)
        j = j0 + j1 * cn3
        m3 = j * j
        b3 = m3 * (j * (sn3 * (g_e - g_v * c3) - s3 * (c3 + g_h * j)) + g_w * s3)
        ht = ht + ht  # h theta'
        s4, c4, sn4, cn4 = pair(theta, ht + two_g_3 * b2, s, c, nu, m3 + m3, sn, cn, xp)
        j = j0 + j1 * cn4
        m4 = j * j
        b4 = m4 * (j * (sn4 * (g_e - g_v * c4) - s4 * (c4 + g_h * j)) + g_w * s4)
        b23 = b2 + b3
        b123 = b1 + b23
        d_theta = ht + theta_w * b123
        d_nu = third * (m1 + 2.0 * (m2 + m3) + m4)
        if left:
            s, c, sn, cn = pair(theta, d_theta, s, c, nu, d_nu, sn, cn, xp)
        theta = theta + d_theta
        theta_dot = theta_dot + rate_w * (b123 + b23 + b4)
        nu = nu + d_nu
    # nu' > 0, so nu > 0 here and x % 2pi is in [0, 2pi) (no rounding up to 2pi as _wrap guards against)
    return xp.mod_two_pi(theta), theta_dot, xp.mod_two_pi(nu)


def _advance_for_floats() -> Any:
    """:func:`advance_eccentric` with ECC_SCALAR's ``sincos_pair`` inlined
    (:func:`lorentz_gym.eccentric_inline.inline_call`): the same operations without 15 Python calls per
    step; the generic function where the source is not available (the same values, slower)."""
    try:
        return inline_call(advance_eccentric, {"pair": _sincos_pair_direct_float}, bind=("xp", ECC_SCALAR))
    except OSError:  # pragma: no cover - an install without the .py sources
        return advance_eccentric


# ``xp.advance``: the dynamics that eccentric_step runs, advance_eccentric specialised to the namespace
ECC_ARRAY.advance = advance_eccentric
ECC_SCALAR.advance = _advance_for_floats()


class EccentricRateBounds(NamedTuple):
    """Bounds of the rates over an orbit, for the compiled kernels' validity checks (:func:`eccentric_rate_bounds`)."""

    accel_0: float  #: |theta''| <= accel_0 + accel_1 |alpha|, rad/s^2
    accel_1: float  #: rad/s^2 per unit |alpha|
    nu_dot_max: float  #: max nu' (at the perigee), rad/s


def eccentric_rate_bounds(consts: EccentricConsts) -> EccentricRateBounds:
    """Upper bounds of |theta''| (affine in |alpha|) and of nu' anywhere on the orbit.

    From :func:`lorentz_gym.orbit.pitch_rates_from_sincos`: mu/r^3 <= mu/r_p^3, |3 s c| <= 3/2,
    |v_t s + v_r c| <= max|v_t| + max|v_r| (|v_t| largest at the perigee or the apogee,
    |v_r| <= mu e / h), the kinematic term <= 2 e mu / r_p^3.
    """
    o = consts.orbit
    r_p = o.p / (1.0 + o.e)
    r_a = o.p / (1.0 - o.e)
    mu_rp3 = o.mu / r_p**3
    v_t = max(abs(o.h / r_p - o.omega_earth * r_p), abs(o.h / r_a - o.omega_earth * r_a))
    k = abs(consts.R_scale)
    return EccentricRateBounds(
        mu_rp3 * (2.0 * o.e + k * 1.5),
        mu_rp3 * k * o.k_alpha * (v_t + o.mu_over_h * o.e),
        o.h / (r_p * r_p),
    )


def stage_offset_bound(theta_dot_abs: Any, alpha_abs: Any, consts: EccentricConsts) -> Any:
    """An upper bound (rad) of every RK4 stage offset of theta and nu in a step from ``|theta'|`` and ``|alpha|``.

    The offsets are at most ``h max|theta'|`` and ``h max nu'`` (``h = dt / substeps``), with
    ``max|theta'| <= |theta'| + dt (accel_0 + accel_1 |alpha|)`` (:func:`eccentric_rate_bounds`):
    the one statement of that bound.
    """
    b = eccentric_rate_bounds(consts)
    dt = consts.step.dt
    h = dt / consts.step.substeps
    w_max = theta_dot_abs + dt * (b.accel_0 + b.accel_1 * alpha_abs)
    return h * max(w_max, b.nu_dot_max)


def stage_offsets_small_eccentric(theta_dot_abs: Any, alpha_abs: Any, consts: EccentricConsts) -> Any:
    """Whether every RK4 stage offset of theta and nu in a step stays within ``TAYLOR_MAX_OFFSET`` (rad).

    The eccentric twin of :func:`lorentz_gym.task.stage_offsets_small`, by :func:`stage_offset_bound`.
    Where it holds, the compiled vector kernel and the vector env's numpy step use the stage
    trigonometry by angle addition.
    """
    return stage_offset_bound(theta_dot_abs, alpha_abs, consts) <= TAYLOR_MAX_OFFSET


#: Largest stage offset (rad) for :func:`sincos_shift_short`: its truncation errors are below
#: 0.04^9 / 9! = 7.2e-19 and 0.04^10 / 10! = 2.9e-21.
SHORT_SHIFT_MAX_OFFSET = 0.04
_S3, _S5, _S7 = -1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0
_C2, _C4, _C6, _C8 = -0.5, 1.0 / 24.0, -1.0 / 720.0, 1.0 / 40320.0


def sincos_shift_short(theta: Any, offset: Any, s: Any, c: Any, xp: Any = None) -> tuple[Any, Any]:
    """(sin, cos) of ``theta + offset`` (rad) from ``s = sin(theta)``, ``c = cos(theta)``, for small offsets.

    :func:`lorentz_gym.physics.sincos_shift` with the Taylor polynomials of sin and cos of the offset
    cut after offset^7 and offset^8: valid, to the rounding of float64, for ``|offset| <=
    SHORT_SHIFT_MAX_OFFSET`` (callers check that). ``theta`` and ``xp`` are unused (the signature of
    ``xp.sincos_at``). On numpy arrays it costs 8 operations fewer than ``sincos_shift``.
    """
    d2 = offset * offset
    sd = offset * (1.0 + d2 * (_S3 + d2 * (_S5 + d2 * _S7)))
    cd = 1.0 + d2 * (_C2 + d2 * (_C4 + d2 * (_C6 + d2 * _C8)))
    return s * cd + c * sd, c * cd - s * sd


def orbit_phase(nu: Any, orbit: OrbitConstants, xp: Any = ARRAY) -> tuple[Any, Any, Any]:
    """(cos nu, sin nu, r(nu) [m]) of true anomalies ``nu`` (rad): the orbit's part of a step's outputs.

    The one place they are computed (:func:`eccentric_transition` and the single env's step); the
    radius is :func:`lorentz_gym.orbit.orbit_radius` with its cos nu shared.
    """
    cn = xp.cos(nu)
    return cn, xp.sin(nu), orbit.p / (1.0 + orbit.e * cn)


def _with_orbit(res: StepResult, nu: Any, consts: EccentricConsts, xp: Any) -> EccentricStepResult:
    """v0's StepResult extended with nu (state, cos/sin in the observation) and the radius."""
    # fields spelled out (no star-unpacking), so that numba compiles it too (lorentz_gym.eccentric_fast)
    s, o = res.state, res.obs
    cn, sn, radius = orbit_phase(nu, consts.orbit, xp)
    return EccentricStepResult(
        EccentricState(s.theta, s.theta_dot, s.target, s.energy_error, nu),
        res.reward,
        res.terminated,
        res.distance,
        res.is_success,
        res.theta_wrapped,
        res.energy,
        res.q_over_m,
        radius,
        EccentricObservation(o[0], o[1], o[2], o[3], o[4], o[5], o[6], o[7], cn, sn),
    )


def eccentric_step(
    state: EccentricState,
    alpha: Any,
    consts: EccentricConsts,
    xp: Any = ECC_ARRAY,
    noise_theta: Any = 0.0,
    noise_rate: Any = 0.0,
) -> tuple[StepResult, Any]:
    """The eccentric task step before its outputs are packed: ``xp.advance`` (advance_eccentric), then v0's outcome.

    Returns v0's :class:`~lorentz_gym.task.StepResult` of the step (its state's ``alpha`` is the
    applied ``alpha``, its observation v0's 8 entries) and the true anomaly nu (rad, in [0, 2pi))
    after the step. :func:`eccentric_transition` is this and :func:`orbit_phase`, packed as an
    :class:`EccentricStepResult`; the single env's reference step reads the two directly (three
    NamedTuples fewer per step on Python floats).
    """
    theta, theta_dot, nu = xp.advance(state.theta, state.theta_dot, state.true_anomaly, alpha, consts, xp)
    return outcome(state, alpha, theta, theta_dot, consts.step, xp, noise_theta, noise_rate), nu


def eccentric_step_with_phase(
    state: EccentricState,
    alpha: Any,
    consts: EccentricConsts,
    xp: Any = ECC_ARRAY,
    noise_theta: Any = 0.0,
    noise_rate: Any = 0.0,
) -> tuple[StepResult, Any, Any, Any, Any]:
    """:func:`eccentric_step` and the :func:`orbit_phase` of the new nu: (StepResult, nu [rad], cos nu,
    sin nu, radius [m]), :func:`eccentric_transition`'s values unpacked.

    What the single env's reference step reads, as ``ECC_SCALAR.step_with_phase``: this function on
    floats with :func:`eccentric_step` and :func:`orbit_phase` inlined and ECC_SCALAR bound
    (:func:`lorentz_gym.eccentric_inline.inline_call`; the same values, two Python calls fewer).
    """
    res, nu = eccentric_step(state, alpha, consts, xp, noise_theta, noise_rate)
    cos_nu, sin_nu, radius = orbit_phase(nu, consts.orbit, xp)
    return res, nu, cos_nu, sin_nu, radius


def _step_with_phase_for_floats() -> Any:
    """``ECC_SCALAR.step_with_phase`` (:func:`eccentric_step_with_phase`); the generic function where the
    source is not available (the same values, slower)."""
    try:
        return inline_call(
            eccentric_step_with_phase,
            {"eccentric_step": eccentric_step, "orbit_phase": orbit_phase},
            bind=("xp", ECC_SCALAR),
        )
    except OSError:  # pragma: no cover - an install without the .py sources
        return eccentric_step_with_phase


ECC_SCALAR.step_with_phase = _step_with_phase_for_floats()


def eccentric_transition(
    state: EccentricState,
    alpha: Any,
    consts: EccentricConsts,
    xp: Any = ECC_ARRAY,
    noise_theta: Any = 0.0,
    noise_rate: Any = 0.0,
) -> EccentricStepResult:
    """THE eccentric task step: hold ``alpha`` for ``dt`` s; :func:`eccentric_step` (:func:`advance_eccentric`
    then v0's :func:`outcome`) with the orbit's outputs (:func:`orbit_phase`) packed in.

    ``alpha`` is the applied value (after the actuator gain); the observation noise is v0's
    (on theta and theta'; nu is observed exactly).
    """
    res, nu = eccentric_step(state, alpha, consts, xp, noise_theta, noise_rate)
    return _with_orbit(res, nu, consts, xp)


def eccentric_initial_state(
    theta: Any, theta_dot: Any, target: Any, true_anomaly: Any, consts: EccentricConsts, xp: Any = ARRAY
) -> EccentricState:
    """The :class:`EccentricState` of a reset: angles reduced to [0, 2pi), the energy error computed."""
    s = initial_state(theta, theta_dot, target, consts.step, xp)
    return EccentricState(s.theta, s.theta_dot, s.target, s.energy_error, _wrap(true_anomaly, xp))


def eccentric_reset_result(
    state: EccentricState, consts: EccentricConsts, xp: Any = ARRAY, noise_theta: Any = 0.0, noise_rate: Any = 0.0
) -> EccentricStepResult:
    """The outputs of a freshly reset ``state`` (alpha 0, reward 0, not terminated): v0's plus the orbit."""
    task_state = TaskState(state.theta, state.theta_dot, state.target, state.energy_error, 0.0 * state.energy_error)
    res = reset_result(task_state, consts.step, xp, noise_theta, noise_rate)
    return _with_orbit(res, state.true_anomaly, consts, xp)
