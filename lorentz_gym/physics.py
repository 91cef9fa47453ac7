"""The physics core: parameters, pitch dynamics, RK4, energy and distance.

Everything in the project (the single env, the vector env, the policies, the
analysis and the plots) reads the dynamics from this module and nowhere else.

The model is the pendulum-shaped charged satellite of Yamakawa, Hachiyama &
Bando, *Acta Astronautica* 70 (2012) 77-84, section 5.1: a dumbbell of two
point masses ``m`` on a rigid rod of length ``2a`` whose centre follows a
circular equatorial orbit of radius ``r0``; the end masses carry charges
``+q`` and ``-q``. The pitch angle ``theta`` (rad, measured from the local
vertical) obeys eq. (20)::

    theta'' = -R (sin 2 theta + alpha sin theta),   R = 3 mu / (2 r0^3)

with the charge ratio (eq. 19)::

    alpha = (q/m) * 2 v_rel B0 / (3 mu a)

and the energy integral (eq. 26), conserved at constant ``alpha``::

    J = 1/2 theta'^2 + R/2 (1 - cos 2 theta) + alpha R (1 - cos theta)

All functions are pure and work the same on Python floats and on numpy arrays
of any shape (broadcasting): pass ``xp=SCALAR`` (the ``math`` module's
functions) for the fast scalar path used by the single env, or leave the
default ``xp=np`` for arrays. Both paths run the same lines of code.

Units: theta in rad, theta_dot in rad/s, t and dt in s, R in s^-2, J in s^-2
(energy per unit moment of inertia), q/m in C/kg, q in C.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from types import SimpleNamespace
from typing import Any

import numpy as np

from lorentz_gym.validate import finite_real

__all__ = [
    "ARRAY",
    "SCALAR",
    "TWO_PI",
    "SatelliteParams",
    "angular_acceleration",
    "distance",
    "energy",
    "potential",
    "TAYLOR_MAX_OFFSET",
    "acceleration_from_sincos",
    "rhs",
    "rk4_step",
    "rk4_step_sincos",
    "energy_from_sincos",
    "sincos_direct",
    "sincos_shift",
    "wrap_angle",
    "wrap_to_2pi",
]

TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class SatelliteParams:
    """Physical parameters of the charged dumbbell satellite (SI units).

    Defaults are the values of the paper, section 5.3, plus the Earth's
    rotation rate (which the paper uses only through ``v_rel``).

    Attributes:
        mu: Earth's gravitational parameter, m^3/s^2.
        r0: radius of the circular equatorial orbit, m (the perigee radius
            of an eccentric orbit).
        v_rel: speed of the satellite relative to the co-rotating magnetic
            field, m/s, as it enters eq. (19). The default is the paper's
            7112 m/s; the physical value on the circular orbit of radius
            ``r0`` is :attr:`physical_v_rel` = sqrt(mu / r0) - omega_earth r0
            (7097.4 m/s at the defaults: 7112 m/s is the physical value at
            r0 = 6876.6 km, not 6900 km). Use :meth:`physical` for it.
        a: half-length of the dumbbell rod, m (the end masses sit at +-a).
        B0: dipole strength of the geomagnetic field, Wb*m: mu_0 M / (4 pi)
            with M the Earth's dipole moment, negative because the moment
            points to geographic south (paper, eq. 1). The field in the
            equatorial plane is B = -(B0 / r^3) z_hat (z_hat = north = orbit
            normal): northward, |B0| / r0^3 = 2.43e-5 T at the default orbit.
            This is the field eq. (19) assumes (eqs. 4 and 14-16).
        mass: total mass of the satellite, kg; each end mass is mass / 2.
        omega_earth: rotation rate of the Earth and of its magnetic field,
            rad/s (>= 0; default 7.2921159e-5, the sidereal rate). It enters only
            through :attr:`physical_v_rel` (and the truth models and orbit
            equations built on it); eq. (20) with the default ``v_rel`` does
            not use it.

    Sign convention (derived, and checked numerically against the rigid
    dumbbell of ``agents.truth_planar``, ``tests/test_truth.py``): the orbit
    is prograde and equatorial; the pitch angle theta is the angle from the
    local vertical (up) to the rod direction ``u`` pointing at end A,
    positive in the direction of orbital motion; end A is the upper end at
    theta = 0 (paper, Fig. 4: r_A^2 = r0^2 (1 + 2 a/r0 cos theta + ...)).
    Moving east through the northward field, a positive charge feels
    q v_rel x B pointing up. So with end A positive, A is pulled up and B
    down: the Lorentz torque pulls the rod to theta = 0, which is eq. (20)
    with alpha > 0. Hence::

        alpha > 0  <=>  end A (the end theta points at) carries q_A > 0
        q_A / m = +|alpha| * 3 mu a / (2 v_rel |B0|) * sign(alpha)

    Eq. (19) read with signed q and B0 < 0 gives alpha of the right sign when
    q is the charge of end B (q_B = -q_A): that is the signed value
    :meth:`alpha_to_q_over_m` returns (negative for alpha > 0). The paper
    leaves this sign open (the +- of eqs. 17-18).
    """

    mu: float = 3.986004418e14
    r0: float = 6.9e6
    v_rel: float = 7.112e3
    a: float = 3.0
    B0: float = -8.0e15
    mass: float = 50.0
    omega_earth: float = 7.2921159e-5

    def __post_init__(self) -> None:
        for f in fields(self):
            object.__setattr__(self, f.name, finite_real(f"SatelliteParams.{f.name}", getattr(self, f.name)))
        for name in ("mu", "r0", "v_rel", "a", "mass"):
            if getattr(self, name) <= 0.0:
                raise ValueError(f"SatelliteParams.{name} must be > 0, got {getattr(self, name)!r}")
        if self.omega_earth < 0.0:
            raise ValueError(f"SatelliteParams.omega_earth must be >= 0 rad/s, got {self.omega_earth!r}")
        if self.B0 == 0.0:
            raise ValueError("SatelliteParams.B0 must be non-zero (alpha <-> q/m needs a field), got 0.0")
        if self.a > 1e-3 * self.r0:
            raise ValueError(
                f"SatelliteParams.a must be << r0 (the model expands in a/r0; allowed a <= 1e-3 r0 = "
                f"{1e-3 * self.r0:g} m), got a = {self.a!r} m"
            )

    @classmethod
    def physical(cls, **overrides: float) -> SatelliteParams:
        """Parameters with ``v_rel`` set to the physical relative speed sqrt(mu/r0) - omega_earth r0, m/s.

        ``overrides`` are any fields except ``v_rel`` (e.g. ``r0=7.0e6``); the
        relative speed is computed from the resulting ``mu``, ``r0`` and
        ``omega_earth``. At the defaults: 7097.38 m/s instead of the paper's
        7112 m/s. Use it where the plant is the real circular orbit (the truth
        models, the eccentric and 3-D envs at e = 0 / zero tilt).
        """
        if "v_rel" in overrides:
            raise ValueError("SatelliteParams.physical() computes v_rel; pass the other fields only")
        base = cls(**overrides)
        return cls(**{**{f.name: getattr(base, f.name) for f in fields(base)}, "v_rel": base.physical_v_rel})

    # -- derived quantities -------------------------------------------------
    @property
    def physical_v_rel(self) -> float:
        """Physical speed relative to the co-rotating field on the circular orbit r0, m/s.

        sqrt(mu / r0) - omega_earth r0 (prograde equatorial orbit; 7097.38 m/s
        at the defaults). Compare with :attr:`v_rel`, the value eq. (19) uses.
        """
        return math.sqrt(self.mu / self.r0) - self.omega_earth * self.r0

    @property
    def R(self) -> float:
        """Gravity-gradient coefficient R = 3 mu / (2 r0^3), s^-2 (paper: 1.82e-6)."""
        return 1.5 * self.mu / self.r0**3

    @property
    def mean_motion(self) -> float:
        """Orbit rate n = sqrt(mu / r0^3), rad/s."""
        return math.sqrt(self.mu / self.r0**3)

    @property
    def orbital_period(self) -> float:
        """Orbital period 2 pi / n, s."""
        return TWO_PI / self.mean_motion

    @property
    def omega0(self) -> float:
        """Natural pitch rate scale omega0 = sqrt(R), rad/s."""
        return math.sqrt(self.R)

    @property
    def end_mass(self) -> float:
        """Mass of one end point, kg (the paper's m)."""
        return 0.5 * self.mass

    @property
    def _alpha_per_q_over_m(self) -> float:
        # eq. (19): alpha = (q/m) * 2 v_rel B0 / (3 mu a)
        return 2.0 * self.v_rel * self.B0 / (3.0 * self.mu * self.a)

    # -- conversions (scalars or arrays) -------------------------------------
    def alpha_to_q_over_m(self, alpha: Any) -> Any:
        """Specific charge q/m (C/kg) that gives ``alpha`` by eq. (19), signed.

        The sign is eq. (19)'s with signed q: with the paper's B0 < 0 a
        positive alpha gives q/m < 0. This is the charge of end B (the lower
        end at theta = 0); end A, the end the pitch angle points at, carries
        the opposite charge, q_A > 0 for alpha > 0 (see the class docstring).
        """
        return alpha / self._alpha_per_q_over_m

    def q_over_m_to_alpha(self, q_over_m: Any) -> Any:
        """Charge ratio alpha for a specific charge q/m (C/kg) of end B by eq. (19) (signed as there)."""
        return q_over_m * self._alpha_per_q_over_m

    def alpha_to_charge(self, alpha: Any) -> Any:
        """Charge q (C) on end B that gives ``alpha`` (signed as :meth:`alpha_to_q_over_m`; end A carries -q)."""
        return self.alpha_to_q_over_m(alpha) * self.end_mass

    def charge_to_alpha(self, charge: Any) -> Any:
        """Charge ratio alpha for a charge q (C) on end B (signed as :meth:`alpha_to_q_over_m`)."""
        return self.q_over_m_to_alpha(charge / self.end_mass)


# -- pure dynamics ------------------------------------------------------------
def wrap_angle(x: Any) -> Any:
    """Wrap an angle (rad) to [-pi, pi)."""
    return (x + math.pi) % TWO_PI - math.pi


def wrap_to_2pi(x: Any) -> Any:
    """Wrap an angle (rad) to [0, 2 pi)."""
    y = x % TWO_PI
    # x % 2pi can round up to exactly 2pi for tiny negative x
    if isinstance(y, float):
        return 0.0 if y >= TWO_PI else y
    return np.where(y >= TWO_PI, 0.0, y)


def acceleration_from_sincos(s: Any, c: Any, alpha: Any, R: float) -> Any:
    """theta'' of eq. (20), rad/s^2, from s = sin(theta) and c = cos(theta): -R s (2c + alpha)."""
    return -R * s * (2.0 * c + alpha)


def angular_acceleration(theta: Any, alpha: Any, R: float, xp: Any = np) -> Any:
    """theta'' of eq. (20), rad/s^2: -R (sin 2theta + alpha sin theta)."""
    return acceleration_from_sincos(xp.sin(theta), xp.cos(theta), alpha, R)


def rhs(theta: Any, theta_dot: Any, alpha: Any, R: float, xp: Any = np) -> tuple[Any, Any]:
    """Right-hand side of eq. (20) as a first-order system: (theta', theta'')."""
    return theta_dot, angular_acceleration(theta, alpha, R, xp)


#: Largest |offset| (rad) for which :func:`sincos_shift` is used; below it the
#: truncation error of its polynomials is < 1e-17 (the next terms are
#: 0.25^13 / 13! = 2.4e-18 and 0.25^14 / 14! = 2.8e-20).
TAYLOR_MAX_OFFSET = 0.25

# Taylor coefficients of sin(d)/d and cos(d) in d^2.
_S3, _S5, _S7, _S9, _S11 = -1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362880.0, -1.0 / 39916800.0
_C2, _C4, _C6, _C8, _C10, _C12 = -0.5, 1.0 / 24.0, -1.0 / 720.0, 1.0 / 40320.0, -1.0 / 3628800.0, 1.0 / 479001600.0


def sincos_direct(theta: Any, offset: Any, s: Any, c: Any, xp: Any = np) -> tuple[Any, Any]:
    """(sin, cos) of ``theta + offset`` (rad) evaluated directly; ``s``, ``c`` are unused.

    The reference stage evaluation of :func:`rk4_step_sincos`.
    """
    x = theta + offset
    return xp.sin(x), xp.cos(x)


def sincos_shift(theta: Any, offset: Any, s: Any, c: Any, xp: Any = np) -> tuple[Any, Any]:
    """(sin, cos) of ``theta + offset`` (rad) from ``s = sin(theta)``, ``c = cos(theta)``.

    Uses the angle-addition formulas with Taylor polynomials of sin and cos of
    the offset (through offset^11 and offset^12). Valid, to the rounding of
    float64, for ``|offset| <= TAYLOR_MAX_OFFSET``; callers check that and use
    :func:`sincos_direct` otherwise. ``theta`` and ``xp`` are unused (the same
    signature as :func:`sincos_direct`, so either can be passed to
    :func:`rk4_step_sincos`). Costs a few multiply-adds instead of two
    transcendental calls.
    """
    d2 = offset * offset
    sd = offset * (1.0 + d2 * (_S3 + d2 * (_S5 + d2 * (_S7 + d2 * (_S9 + d2 * _S11)))))
    cd = 1.0 + d2 * (_C2 + d2 * (_C4 + d2 * (_C6 + d2 * (_C8 + d2 * (_C10 + d2 * _C12)))))
    return s * cd + c * sd, c * cd - s * sd


def rk4_step_sincos(
    theta: Any,
    theta_dot: Any,
    s: Any,
    c: Any,
    alpha: Any,
    R: float,
    dt: float,
    substeps: int,
    xp: Any,
    sincos_at: Any,
    final_sincos: bool,
    alpha_gap: Any = 0.0,
    gap_decay: float = 1.0,
    lagged: bool = False,
) -> tuple[Any, Any, Any, Any]:
    """THE RK4 formula: advance eq. (20) by ``dt`` seconds with ``substeps`` classic RK4 steps.

    ``s``, ``c`` are sin and cos of the initial ``theta``. The stage angles'
    sin and cos come from ``sincos_at(theta, offset, s, c, xp)`` (the
    pluggable stage trigonometry: :func:`sincos_direct`, the reference, or
    :func:`sincos_shift`). ``alpha`` is held constant over ``dt``; angles are
    not wrapped. Returns the new (theta [rad], theta_dot [rad/s], sin theta,
    cos theta); the last two only if ``final_sincos`` (else the values at the
    start of the last substep, to skip a useless evaluation).

    With ``lagged``, the applied charge ratio is not held but follows ``alpha``
    (the command) as ``alpha + alpha_gap * exp(-t / tau)`` (a first-order charge
    lag of time constant tau, its exact solution), evaluated at each stage's
    time: ``alpha_gap`` is (applied - command) at the start and ``gap_decay`` is
    ``exp(-h / (2 tau))``, ``h = dt / substeps``, the decay over half a substep.
    """
    h = dt / substeps
    half = 0.5 * h
    sixth = h / 6.0
    # The stage accelerations are acceleration_from_sincos written out (-R s (2c + alpha), bit for bit
    # the same): a Python call per stage costs a fifth of the single env's reference step.
    neg_R = -R
    alpha_start = alpha_mid = alpha_end = alpha
    for k in range(substeps):
        if lagged:  # the applied alpha at the substep's start, middle and end
            alpha_start = alpha + alpha_gap
            alpha_gap = alpha_gap * gap_decay
            alpha_mid = alpha + alpha_gap
            alpha_gap = alpha_gap * gap_decay
            alpha_end = alpha + alpha_gap
        a1 = neg_R * s * (2.0 * c + alpha_start)
        w2 = theta_dot + half * a1
        s2, c2 = sincos_at(theta, half * theta_dot, s, c, xp)
        a2 = neg_R * s2 * (2.0 * c2 + alpha_mid)
        w3 = theta_dot + half * a2
        s3, c3 = sincos_at(theta, half * w2, s, c, xp)
        a3 = neg_R * s3 * (2.0 * c3 + alpha_mid)
        w4 = theta_dot + h * a3
        s4, c4 = sincos_at(theta, h * w3, s, c, xp)
        a4 = neg_R * s4 * (2.0 * c4 + alpha_end)
        step = sixth * (theta_dot + 2.0 * (w2 + w3) + w4)
        if final_sincos or k + 1 < substeps:
            s, c = sincos_at(theta, step, s, c, xp)
        theta = theta + step
        theta_dot = theta_dot + sixth * (a1 + 2.0 * (a2 + a3) + a4)
    return theta, theta_dot, s, c


def rk4_step(
    theta: Any,
    theta_dot: Any,
    alpha: Any,
    R: float,
    dt: float,
    substeps: int = 1,
    xp: Any = np,
) -> tuple[Any, Any]:
    """Advance eq. (20) by ``dt`` seconds with ``substeps`` classic RK4 steps.

    ``alpha`` is held constant over ``dt``. Angles are not wrapped.
    Returns the new (theta [rad], theta_dot [rad/s]). The reference path of
    :func:`rk4_step_sincos` (stage sin/cos evaluated directly).
    """
    theta, theta_dot, _, _ = rk4_step_sincos(
        theta, theta_dot, xp.sin(theta), xp.cos(theta), alpha, R, dt, substeps, xp, sincos_direct, False
    )
    return theta, theta_dot


def potential(theta: Any, alpha: Any, R: float, xp: Any = np) -> Any:
    """Potential part of eq. (26), s^-2: R/2 (1 - cos 2theta) + alpha R (1 - cos theta)."""
    s = xp.sin(theta)
    return R * (s * s + alpha * (1.0 - xp.cos(theta)))


def energy(theta: Any, theta_dot: Any, alpha: Any, R: float, xp: Any = np) -> Any:
    """Energy J of eq. (26), s^-2 (per unit pitch moment of inertia): ½θ'² + :func:`potential`."""
    return energy_from_sincos(xp.sin(theta), xp.cos(theta), theta_dot, alpha, R)


def energy_from_sincos(s: Any, c: Any, theta_dot: Any, alpha: Any, R: float) -> Any:
    """:func:`energy` from s = sin(theta) and c = cos(theta), s^-2 (its one formula)."""
    return 0.5 * theta_dot * theta_dot + R * (s * s + alpha * (1.0 - c))


def distance(theta: Any, theta_dot: Any, target: Any, omega0: float, xp: Any = np) -> Any:
    """Distance to the target state (target, 0): sqrt(wrap(theta - target)^2 + (theta_dot/omega0)^2).

    Dimensionless: the angle error in rad, the rate in units of omega0.
    """
    e = wrap_angle(theta - target)
    w = theta_dot / omega0
    return xp.sqrt(e * e + w * w)


# -- numerics namespaces ----------------------------------------------------------
def _select(condition: Any, if_true: Any, if_false: Any) -> Any:
    return if_true if condition else if_false


def _mod_two_pi(x: Any) -> Any:
    return x % TWO_PI


def _sincos_direct_float(
    theta: float, offset: float, s: float, c: float, xp: Any, _sin: Any = math.sin, _cos: Any = math.cos
) -> tuple[float, float]:
    """:func:`sincos_direct` on Python floats with math.sin/cos bound (no namespace lookups per call:
    the RK4 calls it 15 times per control step)."""
    x = theta + offset
    return _sin(x), _cos(x)


#: Scalar numerics namespace (the ``xp`` argument): the subset of numpy's names the core and
#: the task use, backed by :mod:`math` and builtins, plus three names of our own: ``where``
#: (select), ``mod_two_pi`` (``x % 2pi``) and ``sincos_at`` (the RK4 stage trigonometry,
#: :func:`sincos_direct`). On Python floats it is several times faster than numpy, which pays
#: a fixed cost per call.
SCALAR = SimpleNamespace(
    sin=math.sin,
    cos=math.cos,
    sqrt=math.sqrt,
    tanh=math.tanh,
    log1p=math.log1p,
    abs=abs,
    minimum=min,
    maximum=max,
    where=_select,
    mod_two_pi=_mod_two_pi,
    sincos_at=_sincos_direct_float,
)

#: The same namespace on numpy arrays (elementwise, broadcasting).
ARRAY = SimpleNamespace(
    sin=np.sin,
    cos=np.cos,
    sqrt=np.sqrt,
    tanh=np.tanh,
    log1p=np.log1p,
    abs=np.abs,
    minimum=np.minimum,
    maximum=np.maximum,
    where=np.where,
    mod_two_pi=_mod_two_pi,
    sincos_at=sincos_direct,
)
