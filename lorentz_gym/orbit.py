"""Pitch dynamics of the charged dumbbell on an eccentric equatorial orbit (pure numpy/math).

The generalisation of eq. (20) of Yamakawa et al. (2012) to a Kepler orbit of
eccentricity ``e`` with perigee radius ``params.r0``, the physical velocity
relative to the co-rotating field and an aligned dipole. Derivation:
``docs/eccentric.md``. With time ``t`` (s) as the independent variable and the
true anomaly ``nu`` (rad) carried as a state::

    r      = p / (1 + e cos nu),      p = r0 (1 + e),   h = sqrt(mu p)
    nu'    = h / r^2
    theta'' = (mu / r^3) [ 2 e sin nu                               (-nu'', the rotating vertical)
                           - 3/2 sin 2 theta                       (gravity gradient)
                           - k alpha ((h/r - w_E r) sin theta       (Lorentz, along-track v_rel)
                                      + (mu e / h) sin nu cos theta) ] (Lorentz, radial velocity)

with ``k = 3 / (2 params.v_rel)``: ``alpha`` means the same charge as in
``LorentzPendulum-v0`` (eq. 19 evaluated with ``params.v_rel``, the paper's
7112 m/s by default), so on the circle (e = 0) this is eq. (20) with alpha
scaled by physical_v_rel / v_rel, and exactly eq. (20) with
``SatelliteParams.physical()``. theta is measured from the local vertical,
positive in the direction of orbital motion (the last term is odd in that
sign); theta' is relative to the rotating local vertical.

Like :mod:`lorentz_gym.physics`, every function works on floats (``xp=SCALAR``)
and on numpy arrays (``xp=np``, broadcasting).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from lorentz_gym.physics import SatelliteParams

__all__ = [
    "OrbitConstants",
    "check_eccentricity",
    "orbit_constants",
    "orbit_radius",
    "true_anomaly_rate",
    "radial_velocity",
    "relative_velocity",
    "eccentric_pitch_accel",
    "eccentric_pitch_rhs",
    "pitch_rates_from_sincos",
]


class OrbitConstants(NamedTuple):
    """Constants of the eccentric pitch equation (SI), from :func:`orbit_constants`.

    Attributes:
        mu: gravitational parameter, m^3/s^2.
        e: eccentricity.
        p: semi-latus rectum r0 (1 + e), m.
        h: specific angular momentum sqrt(mu p), m^2/s.
        mu_over_h: mu / h, m/s (the radial velocity is mu/h e sin nu).
        omega_earth: Earth's rotation rate, rad/s.
        k_alpha: 3 / (2 v_rel), s/m: Lorentz coefficient per unit alpha (v0's charge mapping).
    """

    mu: float
    e: float
    p: float
    h: float
    mu_over_h: float
    omega_earth: float
    k_alpha: float


def check_eccentricity(eccentricity: Any) -> float:
    """``eccentricity`` as a float in [0, 1); ``ValueError`` naming it and the range otherwise."""
    if isinstance(eccentricity, bool) or not isinstance(eccentricity, (int, float, np.floating, np.integer)):
        raise ValueError(f"eccentricity must be a real number in [0, 1), got {eccentricity!r}")
    e = float(eccentricity)
    if not (math.isfinite(e) and 0.0 <= e < 1.0):
        raise ValueError(f"eccentricity must be in [0, 1), got {eccentricity!r}")
    return e


def orbit_constants(params: SatelliteParams, eccentricity: float) -> OrbitConstants:
    """:class:`OrbitConstants` of the orbit with perigee radius ``params.r0`` and ``eccentricity``."""
    e = check_eccentricity(eccentricity)
    p = params.r0 * (1.0 + e)
    h = math.sqrt(params.mu * p)
    return OrbitConstants(
        mu=params.mu,
        e=e,
        p=p,
        h=h,
        mu_over_h=params.mu / h,
        omega_earth=params.omega_earth,
        k_alpha=1.5 / params.v_rel,
    )


def orbit_radius(nu: Any, c: OrbitConstants, xp: Any = np) -> Any:
    """Orbit radius r(nu) = p / (1 + e cos nu), m."""
    return c.p / (1.0 + c.e * xp.cos(nu))


def true_anomaly_rate(nu: Any, c: OrbitConstants, xp: Any = np) -> Any:
    """nu' = h / r^2, rad/s."""
    r = orbit_radius(nu, c, xp)
    return c.h / (r * r)


def radial_velocity(nu: Any, c: OrbitConstants, xp: Any = np) -> Any:
    """r' = (mu / h) e sin nu, m/s."""
    return c.mu_over_h * c.e * xp.sin(nu)


def relative_velocity(nu: Any, c: OrbitConstants, xp: Any = np) -> tuple[Any, Any]:
    """(radial, along-track) velocity relative to the co-rotating field, m/s: (r', h/r - omega_earth r)."""
    r = orbit_radius(nu, c, xp)
    return radial_velocity(nu, c, xp), c.h / r - c.omega_earth * r


def pitch_rates_from_sincos(
    s: Any, co: Any, sin_nu: Any, cos_nu: Any, alpha: Any, c: OrbitConstants, torque_scale: Any = 1.0
) -> tuple[Any, Any]:
    """(theta'' [rad/s^2], nu' [rad/s]) of the eccentric pitch equation from the sines and cosines.

    ``s``, ``co`` are sin and cos of theta, ``sin_nu``, ``cos_nu`` of the true anomaly nu. The
    one statement of the right-hand side (module docstring): no trigonometry, one division, so
    that the RK4 of :func:`lorentz_gym.eccentric.advance_eccentric` can get the stage sines and
    cosines as it likes (directly, or by angle addition). Arranged for few operations: with
    ``1/r = 1/p + (e/p) cos nu`` and ``k = torque_scale``, ``k_a = k k_alpha alpha``,
    ``theta'' = (mu/r^2) ((1/r) [2 e sin nu - (3 k sin theta + k_a (mu e/h) sin nu) cos theta
    - k_a (h/r) sin theta] + k_a omega_E sin theta)`` (the module docstring's equation, expanded;
    no division, which matters in the vectorized kernels).
    ``torque_scale`` multiplies the
    gravity-gradient and Lorentz torques, not the kinematic term ``2 e sin nu`` of the rotating
    vertical (the plant's model error ``R_scale``; 1 is the nominal plant).
    """
    # the per-call constants first (the RK4 of lorentz_gym.eccentric.advance_eccentric folds them
    # with its weights, once per env: lorentz_gym.eccentric.EccentricRK4; equal to rounding)
    k_a = torque_scale * (c.k_alpha * alpha)
    inv_r = 1.0 / c.p + c.e / c.p * cos_nu
    inv_r2 = inv_r * inv_r
    along = (3.0 * torque_scale * s + k_a * (c.mu_over_h * c.e) * sin_nu) * co
    inner = inv_r * (2.0 * c.e * sin_nu - along - k_a * c.h * inv_r * s) + k_a * c.omega_earth * s
    return c.mu * inv_r2 * inner, c.h * inv_r2


def eccentric_pitch_accel(theta: Any, nu: Any, alpha: Any, c: OrbitConstants, xp: Any = np) -> Any:
    """theta'' (rad/s^2) on the eccentric orbit (module docstring), with theta relative to the rotating vertical."""
    accel, _ = pitch_rates_from_sincos(xp.sin(theta), xp.cos(theta), xp.sin(nu), xp.cos(nu), alpha, c)
    return accel


def eccentric_pitch_rhs(
    theta: Any,
    theta_dot: Any,
    nu: Any,
    alpha: Any,
    params: SatelliteParams,
    eccentricity: float,
    xp: Any = np,
) -> tuple[Any, Any, Any]:
    """Right-hand side (theta', theta'', nu') of the eccentric pitch equation, (rad/s, rad/s^2, rad/s).

    ``theta`` (rad) from the local vertical, ``theta_dot`` (rad/s) relative to
    the rotating local vertical, ``nu`` the true anomaly (rad), ``alpha`` the
    charge ratio in v0's mapping (eq. 19 with ``params.v_rel``). Orbit: perigee
    radius ``params.r0``, ``eccentricity`` in [0, 1). For repeated calls build
    the constants once with :func:`orbit_constants` and call
    :func:`eccentric_pitch_accel` and :func:`true_anomaly_rate`.
    """
    c = orbit_constants(params, eccentricity)
    return theta_dot, eccentric_pitch_accel(theta, nu, alpha, c, xp), true_anomaly_rate(nu, c, xp)
