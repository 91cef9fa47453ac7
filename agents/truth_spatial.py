"""3-D truth model: the rigid charged dumbbell in exact gravity and the Earth's tilted, rotating dipole.

The reference for issue 16 (``LorentzDumbbell3D-v0``), written from Newton's
laws, independent of the pitch equations. Not imported by ``import
lorentz_gym``; needs scipy.

Frame (inertial, SI): x toward the satellite at t = 0, y along its velocity,
z the orbit normal = the Earth's rotation axis (prograde equatorial orbit). The
centre of mass starts at the true anomaly ``true_anomaly0`` of a Kepler orbit
with perigee radius ``params.r0`` (circular by default).

The field. A dipole tilted by ``psi`` from z, rotating with the Earth at
``params.omega_earth``; at t = 0 the meridian of the geomagnetic north pole is
at the angle ``L`` (``dipole_longitude``) from x toward y, i.e. the physical
dipole moment points along ``-(sin psi cos L, sin psi sin L, cos psi)``::

    n(t) = (sin psi cos(L + w_E t), sin psi sin(L + w_E t), cos psi)   geomagnetic north axis
    B(r) = (B0 / |r|^3) (3 (n . r_hat) r_hat - n)                       B0 < 0 (paper, eq. 1)

At psi = 0 this is the planar model's field, -(B0/r^3) z in the equatorial plane.

The body. Two point masses ``m`` at r +- a u, ``u`` a unit vector toward end
A, angular velocity ``w`` perpendicular to u (a dumbbell has no spin about its
axis). State: r (3), v (3), u (3), w (3). On each end: gravity -mu r_i/|r_i|^3
and the Lorentz force (q_i/m) (v_i - w_E z x r_i) x B(r_i), q_A = -q_B.
Newton-Euler: 2 m r'' = F_A + F_B, 2 m a^2 w' = a u x (F_A - F_B), u' = w x u.

Outputs, in the osculating orbit frame (e_r = r/|r|, e_n along r x v, e_t =
e_n x e_r): the in-plane pitch ``theta`` = atan2(u . e_t, u . e_r) (the angle of
the rod's projection on the orbit plane from the local vertical), its rate
relative to the rotating local vertical, the out-of-plane angle ``beta`` =
asin(u . e_n) (signed; |beta| is the angle between the rod and the orbit plane)
and its rate.

The charge: as in :mod:`agents.truth_planar`, ``alpha`` is v0's (end B carries
``params.alpha_to_q_over_m(alpha)``, end A the opposite).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from agents.truth_planar import (
    _check_real,
    _check_t_eval,
    alpha_schedule_segments,
    end_a_specific_charge,
    integrate_segments,
    inverse_cube_difference,
)
from lorentz_gym.orbit import check_eccentricity
from lorentz_gym.physics import SatelliteParams

__all__ = [
    "SpatialTruthResult",
    "check_dipole_tilt",
    "dipole_axis",
    "dipole_field",
    "spatial_initial_state",
    "spatial_rhs",
    "spatial_invariants",
    "spatial_outputs",
    "simulate_spatial",
]


def check_dipole_tilt(dipole_tilt: Any) -> float:
    """``dipole_tilt`` (deg) as a float in [0, 90]; ``ValueError`` naming it otherwise."""
    psi = _check_real("dipole_tilt", dipole_tilt)
    if not 0.0 <= psi <= 90.0:
        raise ValueError(f"dipole_tilt must be in [0, 90] deg, got {dipole_tilt!r}")
    return psi


def dipole_axis(t: float, tilt_rad: float, longitude: float, omega_earth: float) -> tuple[float, float, float]:
    """Unit vector of the geomagnetic north axis at time ``t`` (s); tilt and longitude in rad."""
    lon = longitude + omega_earth * t
    s = math.sin(tilt_rad)
    return s * math.cos(lon), s * math.sin(lon), math.cos(tilt_rad)


def dipole_field(r: Sequence[float], axis: Sequence[float], b0: float) -> tuple[float, float, float]:
    """Dipole field (T) at ``r`` (m): (B0/|r|^3) (3 (n . r_hat) r_hat - n), ``axis`` = n, ``b0`` in Wb*m."""
    x, y, z = r
    nx, ny, nz = axis
    r2 = x * x + y * y + z * z
    rr = math.sqrt(r2)
    k = b0 / (r2 * rr)
    nr = (nx * x + ny * y + nz * z) / r2  # (n . r_hat) / |r|
    return k * (3.0 * nr * x - nx), k * (3.0 * nr * y - ny), k * (3.0 * nr * z - nz)


def _lorentz(
    r: tuple[float, float, float], v: tuple[float, float, float], qm: float, axis: Any, b0: float, w_e: float
) -> tuple[float, float, float]:
    bx, by, bz = dipole_field(r, axis, b0)
    # velocity relative to the co-rotating field: v - w_E z x r = (vx + w_E y, vy - w_E x, vz)
    wx, wy, wz = v[0] + w_e * r[1], v[1] - w_e * r[0], v[2]
    return qm * (wy * bz - wz * by), qm * (wz * bx - wx * bz), qm * (wx * by - wy * bx)


def spatial_rhs(
    t: float, state: Sequence[float], qm_a: float, params: SatelliteParams, tilt_rad: float, longitude: float
) -> list[float]:
    """Time derivative of the SI state (r, v, u, w) at time ``t`` (s) for end-A specific charge ``qm_a`` (C/kg)."""
    x, y, z, vx, vy, vz, ux, uy, uz, wx, wy, wz = state
    a, mu = params.a, params.mu
    inv = 1.0 / math.sqrt(ux * ux + uy * uy + uz * uz)
    ux, uy, uz = ux * inv, uy * inv, uz * inv
    px, py, pz = a * ux, a * uy, a * uz  # end A offset rho
    d2 = x * x + y * y + z * z
    ia3, ib3, dif = inverse_cube_difference(d2, x * px + y * py + z * pz, a * a)
    sum3 = ia3 + ib3
    ax = -0.5 * mu * (x * sum3 + px * dif)
    ay = -0.5 * mu * (y * sum3 + py * dif)
    az = -0.5 * mu * (z * sum3 + pz * dif)
    # gravity torque per unit end mass: -mu (rho x r) (1/rA^3 - 1/rB^3)
    k = -mu * dif
    tx = k * (py * z - pz * y)
    ty = k * (pz * x - px * z)
    tz = k * (px * y - py * x)
    # u' = w x u
    dux, duy, duz = wy * uz - wz * uy, wz * ux - wx * uz, wx * uy - wy * ux
    if qm_a != 0.0:
        axis = dipole_axis(t, tilt_rad, longitude, params.omega_earth)
        dvx, dvy, dvz = a * dux, a * duy, a * duz  # velocity of end A relative to the centre of mass
        b0, w_e = params.B0, params.omega_earth
        la = _lorentz((x + px, y + py, z + pz), (vx + dvx, vy + dvy, vz + dvz), qm_a, axis, b0, w_e)
        lb = _lorentz((x - px, y - py, z - pz), (vx - dvx, vy - dvy, vz - dvz), -qm_a, axis, b0, w_e)
        ax += 0.5 * (la[0] + lb[0])
        ay += 0.5 * (la[1] + lb[1])
        az += 0.5 * (la[2] + lb[2])
        fx, fy, fz = la[0] - lb[0], la[1] - lb[1], la[2] - lb[2]
        tx += py * fz - pz * fy
        ty += pz * fx - px * fz
        tz += px * fy - py * fx
    i2 = 1.0 / (2.0 * a * a)
    return [vx, vy, vz, ax, ay, az, dux, duy, duz, tx * i2, ty * i2, tz * i2]


def spatial_initial_state(
    params: SatelliteParams,
    theta0: float,
    theta_dot0: float,
    out_of_plane0: float = 0.0,
    out_of_plane_rate0: float = 0.0,
    eccentricity: float = 0.0,
    true_anomaly0: float = 0.0,
) -> np.ndarray:
    """SI state (r, v, u, w) at t = 0: satellite on the x axis, velocity in the x-y plane.

    ``theta0`` (rad) and ``theta_dot0`` (rad/s, relative to the rotating local
    vertical) of the rod's in-plane projection, ``out_of_plane0`` (rad, in
    (-pi/2, pi/2)) and ``out_of_plane_rate0`` (rad/s); orbit of perigee radius
    ``params.r0``, ``eccentricity``, at true anomaly ``true_anomaly0`` (rad).
    """
    e = check_eccentricity(eccentricity)
    nu = _check_real("true_anomaly0", true_anomaly0)
    th = _check_real("theta0", theta0)
    thd = _check_real("theta_dot0", theta_dot0)
    be = _check_real("out_of_plane0", out_of_plane0)
    bed = _check_real("out_of_plane_rate0", out_of_plane_rate0)
    if not abs(be) < 0.5 * math.pi:
        raise ValueError(f"out_of_plane0 must be in (-pi/2, pi/2) rad, got {out_of_plane0!r}")
    p = params.r0 * (1.0 + e)
    r = p / (1.0 + e * math.cos(nu))
    vk = math.sqrt(params.mu / p)
    v_r, v_t = vk * e * math.sin(nu), vk * (1.0 + e * math.cos(nu))
    nu_dot = v_t / r
    cb, sb, ct, st = math.cos(be), math.sin(be), math.cos(th), math.sin(th)
    u = np.array([cb * ct, cb * st, sb])
    du = np.array(
        [
            -bed * sb * ct - cb * (thd + nu_dot) * st,
            -bed * sb * st + cb * (thd + nu_dot) * ct,
            bed * cb,
        ]
    )
    w = np.cross(u, du)
    return np.concatenate([[r, 0.0, 0.0, v_r, v_t, 0.0], u, w])


def spatial_invariants(states: np.ndarray, params: SatelliteParams) -> tuple[np.ndarray, np.ndarray]:
    """Total energy (J/kg) and angular momentum vector (m^2/s, shape (3, N)) per unit end mass.

    Energy |v|^2 + a^2 |w|^2 - mu/|r_A| - mu/|r_B|; angular momentum
    2 r x v + 2 a^2 w. Conserved at zero charge.
    """
    s = np.asarray(states, dtype=float).reshape(12, -1)
    r, v, u, w = s[0:3], s[3:6], s[6:9], s[9:12]
    u = u / np.linalg.norm(u, axis=0)
    a, mu = params.a, params.mu
    ra = np.linalg.norm(r + a * u, axis=0)
    rb = np.linalg.norm(r - a * u, axis=0)
    w_perp = w - np.sum(w * u, axis=0) * u
    energy = np.sum(v * v, axis=0) + a * a * np.sum(w_perp * w_perp, axis=0) - mu / ra - mu / rb
    ang = 2.0 * np.cross(r, v, axis=0) + 2.0 * a * a * w_perp
    return energy, ang


def spatial_outputs(
    t: float, state: np.ndarray, qm_a: float, params: SatelliteParams, tilt_rad: float, longitude: float
) -> tuple[float, float, float, float]:
    """(theta rad wrapped to (-pi, pi], theta_dot rad/s, beta rad, beta_dot rad/s) in the osculating orbit frame."""
    d = np.asarray(spatial_rhs(t, state, qm_a, params, tilt_rad, longitude))
    r, v, u = state[0:3], state[3:6], state[6:9] / np.linalg.norm(state[6:9])
    acc, du = d[3:6], d[6:9]
    rn = np.linalg.norm(r)
    e_r = r / rn
    de_r = (v - np.dot(v, e_r) * e_r) / rn
    h = np.cross(r, v)
    hn = np.linalg.norm(h)
    e_n = h / hn
    dh = np.cross(r, acc)
    de_n = (dh - np.dot(dh, e_n) * e_n) / hn
    e_t = np.cross(e_n, e_r)
    de_t = np.cross(de_n, e_r) + np.cross(e_n, de_r)
    ur, ut, un = np.dot(u, e_r), np.dot(u, e_t), np.dot(u, e_n)
    dur = np.dot(du, e_r) + np.dot(u, de_r)
    dut = np.dot(du, e_t) + np.dot(u, de_t)
    dun = np.dot(du, e_n) + np.dot(u, de_n)
    q2 = ur * ur + ut * ut
    theta = math.atan2(ut, ur)
    theta_dot = (ur * dut - ut * dur) / q2
    beta = math.asin(max(-1.0, min(1.0, un)))
    beta_dot = dun / math.sqrt(q2)
    return theta, theta_dot, beta, beta_dot


@dataclass(frozen=True)
class SpatialTruthResult:
    """Output of :func:`simulate_spatial` (arrays over ``t``).

    Attributes:
        t: times, s.
        theta: in-plane pitch (projection of the rod on the orbit plane, from the
            local vertical), rad, continuous (unwrapped on an internal grid).
        theta_dot: its rate relative to the rotating local vertical, rad/s.
        out_of_plane: signed angle between the rod and the orbit plane, rad.
        out_of_plane_rate: its rate, rad/s.
        max_abs_out_of_plane: largest |out_of_plane| on the internal grid (and t), rad.
        state: SI states (r, v, u, w), shape (12, len(t)).
        energy: total energy per unit end mass, J/kg.
        angular_momentum: total angular momentum per unit end mass, m^2/s, shape (3, len(t)).
        nfev: number of right-hand-side evaluations.
    """

    t: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    out_of_plane: np.ndarray
    out_of_plane_rate: np.ndarray
    max_abs_out_of_plane: float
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
            "out_of_plane": self.out_of_plane.tolist(),
            "out_of_plane_rate": self.out_of_plane_rate.tolist(),
            "max_abs_out_of_plane": self.max_abs_out_of_plane,
            "energy": self.energy.tolist(),
            "angular_momentum": self.angular_momentum.T.tolist(),
            "nfev": self.nfev,
        }


def simulate_spatial(
    params: SatelliteParams,
    theta0: float,
    theta_dot0: float,
    t_eval: Sequence[float] | np.ndarray,
    alpha: float | Sequence[float] = 0.0,
    *,
    dt: float | None = None,
    dipole_tilt: float = 9.5,
    dipole_longitude: float = 0.0,
    out_of_plane0: float = 0.0,
    out_of_plane_rate0: float = 0.0,
    eccentricity: float = 0.0,
    true_anomaly0: float = 0.0,
    rtol: float = 1e-12,
    atol: float = 1e-12,
    grid_step: float = 10.0,
) -> SpatialTruthResult:
    """Integrate the 3-D rigid dumbbell and sample it at ``t_eval`` (s).

    Args:
        params: the satellite (``r0`` the perigee radius, ``omega_earth`` the field's rotation).
        theta0, theta_dot0: in-plane pitch (rad) and its rate relative to the
            rotating local vertical (rad/s) at t = 0.
        t_eval: output times, s (>= 0, non-decreasing).
        alpha: a constant alpha or a schedule (``alpha[k]`` on [k dt, (k+1) dt)), v0's charge mapping.
        dt: control interval of a schedule, s.
        dipole_tilt: psi, deg in [0, 90].
        dipole_longitude: L, rad (see the module docstring).
        out_of_plane0, out_of_plane_rate0: beta (rad) and beta' (rad/s) at t = 0.
        eccentricity, true_anomaly0: the centre of mass's orbit (perigee radius ``params.r0``).
        rtol, atol: DOP853 tolerances on the scaled state.
        grid_step: spacing (s) of the internal grid on which theta is unwrapped
            and max |beta| is taken; theta must change by < pi per step.
    """
    t = _check_t_eval(t_eval)
    tilt = math.radians(check_dipole_tilt(dipole_tilt))
    lon = _check_real("dipole_longitude", dipole_longitude)
    step = _check_real("grid_step", grid_step)
    if step <= 0.0:
        raise ValueError(f"grid_step must be > 0 s, got {grid_step!r}")
    y0 = spatial_initial_state(
        params, theta0, theta_dot0, out_of_plane0, out_of_plane_rate0, eccentricity, true_anomaly0
    )
    segments = alpha_schedule_segments(alpha, dt, float(t[-1]))
    grid = np.arange(0.0, float(t[-1]), step)
    t_all, inverse = np.unique(np.concatenate([t, grid]), return_inverse=True)
    idx = inverse[: t.size]
    # piecewise-constant alpha: the segment of each sample, for the rates' right-hand side
    starts = np.array([s[0] for s in segments])
    seg_alpha = np.array([s[2] for s in segments])

    n = params.mean_motion
    r0 = params.r0
    scale = np.array([r0, r0, r0, r0 * n, r0 * n, r0 * n, 1, 1, 1, n, n, n], dtype=float)
    time_unit = 1.0 / n

    def rhs(t_si: float, y: np.ndarray, a: float) -> list[float]:
        return spatial_rhs(t_si, y, end_a_specific_charge(a, params), params, tilt, lon)

    states, nfev = integrate_segments(rhs, y0, scale, time_unit, segments, t_all, rtol, atol)
    out = np.empty((4, t_all.size))
    seg_of = np.clip(np.searchsorted(starts, t_all, side="right") - 1, 0, len(segments) - 1)
    for j in range(t_all.size):
        qm = end_a_specific_charge(float(seg_alpha[seg_of[j]]), params)
        out[:, j] = spatial_outputs(float(t_all[j]), states[:, j], qm, params, tilt, lon)
    theta = np.unwrap(out[0])
    energy, ang = spatial_invariants(states[:, idx], params)
    return SpatialTruthResult(
        t=t,
        theta=theta[idx],
        theta_dot=out[1, idx],
        out_of_plane=out[2, idx],
        out_of_plane_rate=out[3, idx],
        max_abs_out_of_plane=float(np.max(np.abs(out[2]))),
        state=states[:, idx],
        energy=energy,
        angular_momentum=ang,
        nfev=nfev,
    )
