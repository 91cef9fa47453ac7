"""The measured numbers of ``docs/truth-model.md``: the pitch models against the truth models.

:func:`measure` runs every comparison (seeded; a few tens of seconds) and
returns a JSON-ready dict; :func:`format_report` renders it as markdown.
``lorentz-gym truth report`` calls both. The reference integrations of the
*models* (eq. 20 and the eccentric pitch equation of :mod:`lorentz_gym.orbit`)
use DOP853 at rtol 1e-13; the truth models are :mod:`agents.truth_planar` and
:mod:`agents.truth_spatial` at rtol 1e-12.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from agents.truth_planar import simulate_planar
from agents.truth_spatial import simulate_spatial
from lorentz_gym import charge, orbit
from lorentz_gym.physics import SCALAR, SatelliteParams

__all__ = ["integrate_eq20", "integrate_eccentric", "measure", "format_report"]

#: the paper's start state (section 5.4): theta = pi rad, theta_dot = 0.0015 rad/s, alpha = 3
PAPER_START = (math.pi, 0.0015, 3.0)
#: states (theta rad, theta_dot rad/s, alpha) for the 10-orbit comparisons (away from separatrices)
CIRCLE_STATES = ((math.pi, 0.0015, 3.0), (0.5, 0.0, 3.0), (0.5, 0.0, 0.7), (2.0, -0.001, -1.0))


def integrate_eq20(theta0: float, theta_dot0: float, alpha: float, t: np.ndarray, R: float) -> np.ndarray:
    """Eq. (20) by DOP853 (rtol 1e-13) from (theta0 rad, theta_dot0 rad/s): (theta, theta_dot) at ``t`` (s)."""
    from scipy.integrate import solve_ivp

    sol = solve_ivp(
        lambda _t, y: [y[1], -R * (math.sin(2.0 * y[0]) + alpha * math.sin(y[0]))],
        (0.0, float(t[-1])),
        [theta0, theta_dot0],
        method="DOP853",
        rtol=1e-13,
        atol=1e-16,
        t_eval=t,
    )
    if not sol.success:
        raise RuntimeError(f"DOP853 failed: {sol.message}")
    return sol.y


def integrate_eccentric(
    params: SatelliteParams, theta0: float, theta_dot0: float, nu0: float, alpha: float, e: float, t: np.ndarray
) -> np.ndarray:
    """The eccentric pitch equation (:mod:`lorentz_gym.orbit`) by DOP853 (rtol 1e-13): (theta, theta_dot, nu)."""
    from scipy.integrate import solve_ivp

    c = orbit.orbit_constants(params, e)

    def f(_t: float, y: list[float]) -> list[float]:
        return [
            y[1],
            orbit.eccentric_pitch_accel(y[0], y[2], alpha, c, SCALAR),
            orbit.true_anomaly_rate(y[2], c, SCALAR),
        ]

    sol = solve_ivp(
        f,
        (0.0, float(t[-1])),
        [theta0, theta_dot0, nu0],
        method="DOP853",
        rtol=1e-13,
        atol=[1e-14, 1e-17, 1e-14],
        t_eval=t,
    )
    if not sol.success:
        raise RuntimeError(f"DOP853 failed: {sol.message}")
    return sol.y


def measure(seed: int = 0, n_random: int = 20) -> dict[str, Any]:
    """Every comparison of ``docs/truth-model.md`` (angles in rad unless the key says deg)."""
    p = SatelliteParams()
    pp = SatelliteParams.physical()
    period = p.orbital_period
    out: dict[str, Any] = {
        "seed": seed,
        "params": {"paper_v_rel": p.v_rel, "physical_v_rel": p.physical_v_rel, "omega_earth": p.omega_earth},
    }

    # 1. eq. (20) vs the planar rigid dumbbell over 10 orbits, alpha held (same charge: v0's mapping)
    t10 = np.linspace(0.0, 10.0 * period, 2001)
    rows = []
    for th0, thd0, a in CIRCLE_STATES:
        truth = simulate_planar(p, th0, thd0, t10, a)
        phys = integrate_eq20(th0, thd0, a * pp.v_rel / p.v_rel, t10, p.R)
        paper = integrate_eq20(th0, thd0, a, t10, p.R)
        e_phys = np.abs(truth.theta - phys[0])
        e_paper = np.abs(truth.theta - paper[0])
        rows.append(
            {
                "theta0": th0,
                "theta_dot0": thd0,
                "alpha": a,
                "physical_v_rel_max_err_10_orbits": float(e_phys.max()),
                "paper_v_rel_err_1_orbit": float(e_paper[200]),
                "paper_v_rel_max_err_10_orbits": float(e_paper.max()),
            }
        )
    out["circle"] = rows

    # 2. eccentric orbits from the paper's start: circular model vs truth, eccentric equation vs truth
    t1 = np.linspace(0.0, period, 201)
    th0, thd0, a = PAPER_START
    circ = integrate_eq20(th0, thd0, a * pp.v_rel / p.v_rel, t1, p.R)
    rows = []
    for e in (0.01, 0.05, 0.1):
        for nu0 in (0.0, 0.5 * math.pi, math.pi, 1.5 * math.pi):
            truth = simulate_planar(p, th0, thd0, t1, a, eccentricity=e, true_anomaly0=nu0)
            ecc = integrate_eccentric(p, th0, thd0, nu0, a, e, t1)
            rows.append(
                {
                    "eccentricity": e,
                    "true_anomaly0": nu0,
                    "circular_model_err_1_orbit": float(abs(truth.theta[-1] - circ[0][-1])),
                    "circular_model_max_err_1_orbit": float(np.max(np.abs(truth.theta - circ[0]))),
                    "eccentric_model_max_err_1_orbit": float(np.max(np.abs(truth.theta - ecc[0]))),
                }
            )
    out["eccentric_paper_start"] = rows

    # 3. eccentric equation vs truth over 100 control steps (3000 s) from random states, phases, alphas
    rng = np.random.default_rng(seed)
    t100 = np.linspace(0.0, 3000.0, 101)
    rows = []
    for e in (0.0, 0.01, 0.05, 0.1):
        errs, rate_errs = [], []
        for _ in range(n_random):
            th0r = float(rng.uniform(-math.pi, math.pi))
            thd0r = float(rng.uniform(-2.0, 2.0)) * p.omega0
            nu0r = float(rng.uniform(0.0, 2.0 * math.pi))
            ar = float(rng.uniform(-3.0, 3.0))
            truth = simulate_planar(p, th0r, thd0r, t100, ar, eccentricity=e, true_anomaly0=nu0r)
            ecc = integrate_eccentric(p, th0r, thd0r, nu0r, ar, e, t100)
            errs.append(float(np.max(np.abs(truth.theta - ecc[0]))))
            rate_errs.append(float(np.max(np.abs(truth.theta_dot - ecc[1])) / p.omega0))
        rows.append(
            {
                "eccentricity": e,
                "n": n_random,
                "max_err": max(errs),
                "median_err": float(np.median(errs)),
                "max_rate_err_omega0": max(rate_errs),
            }
        )
    out["eccentric_random_100_steps"] = rows

    # 4. 3-D: zero tilt vs planar (2 orbits); out-of-plane growth from the paper's start within one orbit
    t2 = np.linspace(0.0, 2.0 * period, 201)
    th0, thd0, a = PAPER_START
    s = simulate_spatial(p, th0, thd0, t2, a, dipole_tilt=0.0, dipole_longitude=1.0)
    pl = simulate_planar(p, th0, thd0, t2, a)
    out["spatial_zero_tilt"] = {
        "max_theta_err": float(np.max(np.abs(s.theta - pl.theta))),
        "max_abs_out_of_plane": s.max_abs_out_of_plane,
    }
    rows = []
    for psi in (0.1, 2.0, 9.4, 9.5, 11.5):
        for lon in (0.0, 0.5 * math.pi, math.pi, 1.5 * math.pi):
            s = simulate_spatial(p, th0, thd0, t1, a, dipole_tilt=psi, dipole_longitude=lon)
            rows.append(
                {
                    "dipole_tilt_deg": psi,
                    "dipole_longitude": lon,
                    "max_out_of_plane_deg": math.degrees(s.max_abs_out_of_plane),
                }
            )
    out["spatial_paper_start_1_orbit"] = rows
    rows = []
    t3 = np.linspace(0.0, 3.0 * period, 31)
    for lon in (0.0, 0.5 * math.pi, math.pi, 1.5 * math.pi):
        s = simulate_spatial(p, 0.0, 0.0, t3, 3.0, dipole_tilt=9.4, dipole_longitude=lon)
        rows.append({"dipole_longitude": lon, "max_out_of_plane_deg": math.degrees(s.max_abs_out_of_plane)})
    out["spatial_libration_theta0_3_orbits"] = rows

    # 5. charge realism
    out["charge_table"] = charge.charge_table()
    return out


def format_report(m: dict[str, Any]) -> str:
    """Markdown rendering of :func:`measure`'s dict."""
    v = m["params"]
    lines = [
        f"Relative speed: paper {v['paper_v_rel']:.1f} m/s, physical {v['physical_v_rel']:.2f} m/s.",
        "",
        "**Circular orbit, alpha held, 10 orbits** (|theta_truth - theta_model|, rad):",
        "",
        "| theta0 | theta_dot0 (rad/s) | alpha | eq. 20, physical v_rel: max | paper v_rel: after 1 orbit | "
        "paper v_rel: max over 10 |",
        "|---|---|---|---|---|---|",
    ]
    for r in m["circle"]:
        lines.append(
            f"| {r['theta0']:.4g} | {r['theta_dot0']:g} | {r['alpha']:g} | {r['physical_v_rel_max_err_10_orbits']:.1e} "
            f"| {r['paper_v_rel_err_1_orbit']:.3g} | {r['paper_v_rel_max_err_10_orbits']:.3g} |"
        )
    lines += [
        "",
        "**Eccentric orbit, paper's start (pi, 0.0015 rad/s), alpha = 3, one orbit** (rad):",
        "",
        "| e | nu0 | circular model (physical v_rel): after 1 orbit | max | eccentric equation: max |",
        "|---|---|---|---|---|",
    ]
    for r in m["eccentric_paper_start"]:
        lines.append(
            f"| {r['eccentricity']:g} | {r['true_anomaly0']:.3g} | {r['circular_model_err_1_orbit']:.3g} "
            f"| {r['circular_model_max_err_1_orbit']:.3g} | {r['eccentric_model_max_err_1_orbit']:.1e} |"
        )
    n = m["eccentric_random_100_steps"][0]["n"]
    lines += [
        "",
        f"**Eccentric equation vs truth, 100 control steps (3000 s), {n} random states, phases and alphas "
        f"(seed {m['seed']})**:",
        "",
        "| e | max error (rad) | median (rad) | max rate error (omega0) |",
        "|---|---|---|---|",
    ]
    for r in m["eccentric_random_100_steps"]:
        lines.append(
            f"| {r['eccentricity']:g} | {r['max_err']:.1e} | {r['median_err']:.1e} | {r['max_rate_err_omega0']:.1e} |"
        )
    z = m["spatial_zero_tilt"]
    lines += [
        "",
        f"**3-D, zero tilt vs planar, 2 orbits**: max |dtheta| = {z['max_theta_err']:.1e} rad, "
        f"max |out of plane| = {z['max_abs_out_of_plane']:.1e} rad.",
        "",
        "**3-D, paper's start, alpha = 3, largest out-of-plane angle within one orbit** (deg):",
        "",
        "| tilt (deg) | L = 0 | L = pi/2 | L = pi | L = 3pi/2 |",
        "|---|---|---|---|---|",
    ]
    by_tilt: dict[float, list[float]] = {}
    for r in m["spatial_paper_start_1_orbit"]:
        by_tilt.setdefault(r["dipole_tilt_deg"], []).append(r["max_out_of_plane_deg"])
    for psi, vals in by_tilt.items():
        lines.append(f"| {psi:g} | " + " | ".join(f"{x:.1f}" for x in vals) + " |")
    lib = ", ".join(f"{r['max_out_of_plane_deg']:.1f}" for r in m["spatial_libration_theta0_3_orbits"])
    lines += [
        "",
        f"**3-D, from rest at theta = 0, alpha = 3, tilt 9.4 deg, 3 orbits**: largest out-of-plane angle "
        f"{lib} deg for L = 0, pi/2, pi, 3pi/2.",
        "",
        "**Charge realism** (0.5 m sphere, 30 s):",
        "",
        charge.format_charge_table(m["charge_table"]),
    ]
    return "\n".join(lines)
