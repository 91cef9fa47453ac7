"""Planar truth model: the rigid charged dumbbell in exact gravity and an aligned, rotating dipole.

An independent reference for the pitch equations of :mod:`lorentz_gym` (eq. 20
of Yamakawa et al. 2012 and :func:`lorentz_gym.orbit.eccentric_pitch_rhs`),
written from Newton's laws, not from those equations. Not imported by
``import lorentz_gym``; needs scipy.

The model. Two point masses ``m = params.end_mass`` on a massless rigid rod of
length ``2a`` move in the Earth's equatorial plane (inertial frame: x toward
the perigee, z the orbit normal = north, prograde orbit). State (SI)::

    x, y, vx, vy   centre of mass position (m) and velocity (m/s)
    phi, phi_dot   inertial angle of the rod direction u = (cos phi, sin phi)
                   (u points at end A), rad and rad/s
    lam            polar angle of the centre of mass, atan2(y, x) made
                   continuous (integrated as lam' = (x vy - y vx) / r^2), rad

End A sits at r + a u, end B at r - a u. On each end (per unit end mass)::

    gravity  -mu r_i / |r_i|^3                      (exact inverse square)
    Lorentz  (q_i/m) (v_i - w_E z x r_i) x B(r_i)   (exact, co-rotating field)
    B(r)   = (B0 / |r|^3) (3 (z.r_hat) r_hat - z) = -(B0 / |r|^3) z   in the plane

with q_A = -q_B. Newton-Euler for the rigid body: 2 m r'' = F_A + F_B and
2 m a^2 phi'' = (a u x F_A - a u x F_B) . z. The pitch angle (from the local
vertical, positive in the direction of motion) is ``theta = phi - lam`` and its
rate relative to the rotating local vertical ``theta_dot = phi_dot - lam'``.

The charge. ``alpha`` means the same charge as in ``LorentzPendulum-v0``:
end B carries ``q/m = params.alpha_to_q_over_m(alpha)`` (eq. 19 with
``params.v_rel``, the paper's 7112 m/s by default), end A the opposite. The
truth model then uses the *actual* relative velocity of each end, so with the
default params it differs from eq. 20 by the factor physical_v_rel / v_rel.

Integration: scipy's DOP853 on the state scaled to O(1) (lengths in r0,
time in 1/n), rtol 1e-12 by default; a piecewise-constant ``alpha`` schedule is
integrated one control interval at a time (no step across a switch).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from lorentz_gym.orbit import check_eccentricity
from lorentz_gym.physics import SatelliteParams

__all__ = [
    "PlanarTruthResult",
    "planar_initial_state",
    "planar_rhs",
    "planar_invariants",
    "simulate_planar",
    "alpha_schedule_segments",
    "end_a_specific_charge",
]


def _check_real(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name} must be a finite real number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def end_a_specific_charge(alpha: float, params: SatelliteParams) -> float:
    """Specific charge q_A/m (C/kg) of end A (the end theta points at) for ``alpha`` (v0's mapping).

    ``-params.alpha_to_q_over_m(alpha)``: positive for alpha > 0 with B0 < 0.
    """
    return -float(params.alpha_to_q_over_m(alpha))


def planar_initial_state(
    params: SatelliteParams,
    theta0: float,
    theta_dot0: float,
    eccentricity: float = 0.0,
    true_anomaly0: float = 0.0,
) -> np.ndarray:
    """SI state (x, y, vx, vy, phi, phi_dot, lam) on the Kepler orbit with perigee radius ``params.r0``.

    ``theta0`` (rad) from the local vertical, ``theta_dot0`` (rad/s) relative to
    the rotating local vertical, ``true_anomaly0`` (rad) of the centre of mass.
    """
    e = check_eccentricity(eccentricity)
    nu = _check_real("true_anomaly0", true_anomaly0)
    th = _check_real("theta0", theta0)
    thd = _check_real("theta_dot0", theta_dot0)
    p = params.r0 * (1.0 + e)
    r = p / (1.0 + e * math.cos(nu))
    vk = math.sqrt(params.mu / p)
    v_r, v_t = vk * e * math.sin(nu), vk * (1.0 + e * math.cos(nu))
    c, s = math.cos(nu), math.sin(nu)
    nu_dot = v_t / r
    return np.array(
        [r * c, r * s, v_r * c - v_t * s, v_r * s + v_t * c, nu + th, nu_dot + thd, nu],
        dtype=float,
    )


def inverse_cube_difference(d2: float, cross: float, a2: float) -> tuple[float, float, float]:
    """1/|r + rho|^3, 1/|r - rho|^3 and their difference without cancellation.

    ``d2 = |r|^2``, ``cross = r . rho``, ``a2 = |rho|^2`` (m^2). The difference
    enters the gravity-gradient torque, ~1e-6 of either term: subtracting the
    two terms would lose 6 of 16 digits (1e-7 rad of pitch over 10 orbits), so
    it is formed exactly from A - B = 4 r . rho (A, B the squared distances).
    """
    big_a = d2 + a2 + 2.0 * cross
    big_b = d2 + a2 - 2.0 * cross
    ra3 = big_a * math.sqrt(big_a)
    rb3 = big_b * math.sqrt(big_b)
    # 1/A^1.5 - 1/B^1.5 = (B^3 - A^3) / ((A B)^1.5 (A^1.5 + B^1.5)), B^3 - A^3 = (B - A)(A^2 + A B + B^2)
    diff = (-4.0 * cross) * (big_a * big_a + big_a * big_b + big_b * big_b) / (ra3 * rb3 * (ra3 + rb3))
    return 1.0 / ra3, 1.0 / rb3, diff


def _lorentz_accel(
    rx: float, ry: float, vx: float, vy: float, qm: float, ir3: float, b0: float, w_e: float
) -> tuple[float, float]:
    """Lorentz acceleration (m/s^2) of a charge qm (C/kg) at (rx, ry) m, velocity (vx, vy) m/s, 1/|r|^3 = ir3."""
    bz = -b0 * ir3  # field of the aligned dipole in the equatorial plane, T (z component)
    # velocity relative to the co-rotating field: v - w_E z x r
    wx = vx + w_e * ry
    wy = vy - w_e * rx
    # (w x bz z) = (wy bz, -wx bz, 0)
    return qm * wy * bz, -qm * wx * bz


def planar_rhs(state: Sequence[float], qm_a: float, params: SatelliteParams) -> list[float]:
    """Time derivative of the SI state (see the module docstring) for end-A specific charge ``qm_a`` (C/kg)."""
    x, y, vx, vy, phi, phi_dot, _lam = state
    a = params.a
    px, py = a * math.cos(phi), a * math.sin(phi)  # end A offset rho; end B at -rho
    mu = params.mu
    d2 = x * x + y * y
    ia3, ib3, dif = inverse_cube_difference(d2, x * px + y * py, a * a)
    # gravity on the ends: -mu (r +- rho) / |r +- rho|^3; centre of mass gets the mean
    sum3 = ia3 + ib3
    acx = -0.5 * mu * (x * sum3 + px * dif)
    acy = -0.5 * mu * (y * sum3 + py * dif)
    # gravity torque per unit end mass: rho x F_A + (-rho) x F_B = -mu (rho x r) (1/rA^3 - 1/rB^3)
    tau = -mu * (px * y - py * x) * dif
    if qm_a != 0.0:
        # velocity of end A relative to the centre of mass: phi_dot z x rho
        dvx, dvy = -phi_dot * py, phi_dot * px
        b0, w_e = params.B0, params.omega_earth
        lax, lay = _lorentz_accel(x + px, y + py, vx + dvx, vy + dvy, qm_a, ia3, b0, w_e)
        lbx, lby = _lorentz_accel(x - px, y - py, vx - dvx, vy - dvy, -qm_a, ib3, b0, w_e)
        acx += 0.5 * (lax + lbx)
        acy += 0.5 * (lay + lby)
        tau += (px * lay - py * lax) - (px * lby - py * lbx)
    return [vx, vy, acx, acy, phi_dot, tau / (2.0 * a * a), (x * vy - y * vx) / d2]


def planar_invariants(state: np.ndarray, params: SatelliteParams) -> tuple[np.ndarray, np.ndarray]:
    """Total energy and angular momentum about the Earth's centre, per unit end mass.

    Energy in J/kg (m^2/s^2): V^2 + a^2 phi'^2 - mu/|r_A| - mu/|r_B| (kinetic of
    both ends plus gravity); angular momentum z component in m^2/s:
    2 (x vy - y vx) + 2 a^2 phi'. Both conserved at zero charge; with charge
    the energy also is when omega_earth = 0 (a magnetic force does no work).
    ``state`` has shape (7,) or (7, N).
    """
    x, y, vx, vy, phi, phi_dot = (np.asarray(state[i], dtype=float) for i in range(6))
    a, mu = params.a, params.mu
    px, py = a * np.cos(phi), a * np.sin(phi)
    ra = np.hypot(x + px, y + py)
    rb = np.hypot(x - px, y - py)
    energy = vx * vx + vy * vy + a * a * phi_dot * phi_dot - mu / ra - mu / rb
    ang = 2.0 * (x * vy - y * vx) + 2.0 * a * a * phi_dot
    return energy, ang


def alpha_schedule_segments(
    alpha: float | Sequence[float], dt: float | None, t_end: float
) -> list[tuple[float, float, float]]:
    """(t_start, t_stop, alpha) intervals covering [0, t_end] s.

    A float ``alpha`` is held over [0, t_end]; a sequence holds ``alpha[k]`` on
    [k dt, (k+1) dt) (``dt`` s required), like an env's control steps; it must
    cover ``t_end``.
    """
    if isinstance(alpha, (int, float, np.floating, np.integer)) and not isinstance(alpha, bool):
        return [(0.0, t_end, _check_real("alpha", alpha))]
    values = [_check_real("alpha[k]", a) for a in np.asarray(alpha, dtype=float).ravel()]
    if not values:
        raise ValueError("alpha schedule must not be empty")
    if dt is None:
        raise ValueError("dt (s, > 0) is required with an alpha schedule")
    dt = _check_real("dt", dt)
    if dt <= 0.0:
        raise ValueError(f"dt must be > 0 s, got {dt!r}")
    if len(values) * dt < t_end * (1.0 - 1e-12):
        raise ValueError(f"alpha schedule covers {len(values) * dt:g} s < the last t_eval {t_end:g} s")
    segs = []
    for k, a in enumerate(values):
        t0 = k * dt
        if t0 >= t_end:
            break
        segs.append((t0, min((k + 1) * dt, t_end), a))
    return segs


def _check_t_eval(t_eval: Any) -> np.ndarray:
    t = np.atleast_1d(np.asarray(t_eval, dtype=float))
    if t.ndim != 1 or t.size == 0 or not np.all(np.isfinite(t)):
        raise ValueError("t_eval must be a non-empty 1-D array of finite times (s)")
    if t[0] < 0.0 or np.any(np.diff(t) < 0.0):
        raise ValueError("t_eval must be >= 0 s and non-decreasing")
    return t


def integrate_segments(
    rhs: Any,
    y0: np.ndarray,
    scale: np.ndarray,
    time_unit: float,
    segments: list[tuple[float, float, float]],
    t_eval: np.ndarray,
    rtol: float,
    atol: float,
) -> tuple[np.ndarray, int]:
    """DOP853 over piecewise-constant segments of the scaled system; SI states at ``t_eval`` (shape (n, N)).

    ``rhs(t_si, y_si, alpha) -> dy/dt`` in SI; the integrator sees y / scale against
    t / time_unit (both O(1)). Returns the states and the number of rhs calls.
    """
    from scipy.integrate import solve_ivp

    out = np.empty((y0.size, t_eval.size))
    y = y0 / scale
    nfev = 0
    for j, (t0, t1, a) in enumerate(segments):

        def f(tau: float, ys: np.ndarray, a: float = a) -> np.ndarray:
            return np.asarray(rhs(tau * time_unit, ys * scale, a)) * (time_unit / scale)

        last = j == len(segments) - 1
        mask = (t_eval >= t0) & ((t_eval <= t1) if last else (t_eval < t1))
        if t1 > t0:
            sol = solve_ivp(
                f,
                (t0 / time_unit, t1 / time_unit),
                y,
                method="DOP853",
                rtol=rtol,
                atol=atol,
                dense_output=bool(mask.any()),
            )
            if not sol.success:
                raise RuntimeError(f"DOP853 failed on [{t0}, {t1}] s: {sol.message}")
            nfev += sol.nfev
            if mask.any():
                out[:, mask] = sol.sol(t_eval[mask] / time_unit) * scale[:, None]
                # the exact end point where requested (dense output is ~rtol there too)
                at_end = mask & (t_eval == t1)
                out[:, at_end] = (sol.y[:, -1] * scale)[:, None]
            y = sol.y[:, -1]
        elif mask.any():
            out[:, mask] = (y * scale)[:, None]
    return out, nfev


@dataclass(frozen=True)
class PlanarTruthResult:
    """Output of :func:`simulate_planar` (arrays over ``t``).

    Attributes:
        t: times, s.
        theta: pitch angle from the local vertical, rad (continuous, not wrapped).
        theta_dot: pitch rate relative to the rotating local vertical, rad/s.
        true_anomaly: polar angle of the centre of mass from the initial perigee, rad (continuous).
        radius: distance of the centre of mass from the Earth's centre, m.
        state: SI states (x, y, vx, vy, phi, phi_dot, lam), shape (7, len(t)).
        energy: total energy per unit end mass, J/kg (see :func:`planar_invariants`).
        angular_momentum: total angular momentum per unit end mass, m^2/s.
        nfev: number of right-hand-side evaluations.
    """

    t: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    true_anomaly: np.ndarray
    radius: np.ndarray
    state: np.ndarray
    energy: np.ndarray
    angular_momentum: np.ndarray
    nfev: int

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (lists of floats)."""
        return {
            "t": self.t.tolist(),
            "theta": self.theta.tolist(),
            "theta_dot": self.theta_dot.tolist(),
            "true_anomaly": self.true_anomaly.tolist(),
            "radius": self.radius.tolist(),
            "energy": self.energy.tolist(),
            "angular_momentum": self.angular_momentum.tolist(),
            "nfev": self.nfev,
        }


def simulate_planar(
    params: SatelliteParams,
    theta0: float,
    theta_dot0: float,
    t_eval: Sequence[float] | np.ndarray,
    alpha: float | Sequence[float] = 0.0,
    *,
    dt: float | None = None,
    eccentricity: float = 0.0,
    true_anomaly0: float = 0.0,
    specific_charge: float | None = None,
    rtol: float = 1e-12,
    atol: float = 1e-12,
) -> PlanarTruthResult:
    """Integrate the planar rigid dumbbell from (theta0 rad, theta_dot0 rad/s) and sample it at ``t_eval`` (s).

    Args:
        params: the satellite; ``r0`` is the perigee radius (the circle's radius at e = 0).
        theta0, theta_dot0: pitch (rad, from the local vertical) and its rate
            relative to the rotating local vertical (rad/s) at t = 0.
        t_eval: output times, s (>= 0, non-decreasing).
        alpha: a constant alpha, or a schedule (``alpha[k]`` on [k dt, (k+1) dt)).
            The charge is v0's: q_B/m = ``params.alpha_to_q_over_m(alpha)``, q_A = -q_B.
        dt: control interval of a schedule, s.
        eccentricity: of the centre-of-mass orbit, in [0, 1).
        true_anomaly0: true anomaly at t = 0, rad.
        specific_charge: instead of ``alpha``: q_A/m of end A (C/kg), held constant.
        rtol, atol: DOP853 tolerances on the scaled state.
    """
    t = _check_t_eval(t_eval)
    y0 = planar_initial_state(params, theta0, theta_dot0, eccentricity, true_anomaly0)
    if specific_charge is not None:
        qm_fixed = _check_real("specific_charge", specific_charge)
        segments = [(0.0, float(t[-1]), 0.0)]

        def rhs(_t: float, y: np.ndarray, _a: float) -> list[float]:
            return planar_rhs(y, qm_fixed, params)

    else:
        segments = alpha_schedule_segments(alpha, dt, float(t[-1]))

        def rhs(_t: float, y: np.ndarray, a: float) -> list[float]:
            return planar_rhs(y, end_a_specific_charge(a, params), params)

    n = params.mean_motion
    r0 = params.r0
    scale = np.array([r0, r0, r0 * n, r0 * n, 1.0, n, 1.0])
    states, nfev = integrate_segments(rhs, y0, scale, 1.0 / n, segments, t, rtol, atol)
    x, y, vx, vy, phi, phi_dot, lam = states
    r2 = x * x + y * y
    lam_dot = (x * vy - y * vx) / r2
    energy, ang = planar_invariants(states, params)
    return PlanarTruthResult(
        t=t,
        theta=phi - lam,
        theta_dot=phi_dot - lam_dot,
        true_anomaly=lam,
        radius=np.sqrt(r2),
        state=states,
        energy=energy,
        angular_momentum=ang,
        nfev=nfev,
    )
