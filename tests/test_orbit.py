"""The eccentric pitch equation (lorentz_gym.orbit) against eq. (20), the literature and the truth model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agents.truth_planar import simulate_planar
from agents.truth_report import integrate_eccentric
from lorentz_gym import orbit
from lorentz_gym.physics import SCALAR, SatelliteParams, angular_acceleration, energy

P = SatelliteParams()
PP = SatelliteParams.physical()
T = P.orbital_period
W0 = P.omega0


def integrate(theta0, theta_dot0, nu0, alpha, e, t, params=P):
    """The eccentric pitch equation by DOP853 at rtol 1e-13 (the truth report's integrator): (theta, theta_dot, nu)."""
    return integrate_eccentric(params, theta0, theta_dot0, nu0, alpha, e, t)


def test_circular_limit_is_eq20_with_physical_v_rel():
    rng = np.random.default_rng(1)
    th = rng.uniform(-7, 7, 50)
    nu = rng.uniform(0, 2 * math.pi, 50)
    al = rng.uniform(-3, 3, 50)
    d1, d2, d3 = orbit.eccentric_pitch_rhs(th, 0.3 * W0, nu, al, PP, 0.0)
    assert np.all(d1 == 0.3 * W0)
    np.testing.assert_allclose(d2, angular_acceleration(th, al, PP.R), rtol=0, atol=1e-15 * PP.R)
    np.testing.assert_allclose(d3, PP.mean_motion, rtol=1e-15)
    # with the paper's params the same charge gives alpha * physical_v_rel / v_rel
    _, d2p, _ = orbit.eccentric_pitch_rhs(th, 0.0, nu, al, P, 0.0)
    np.testing.assert_allclose(d2p, angular_acceleration(th, al * P.physical_v_rel / P.v_rel, P.R), atol=1e-15 * P.R)


def test_scalar_and_array_paths_agree():
    c = orbit.orbit_constants(P, 0.07)
    th, nu, al = np.array([0.3, -2.0, 5.0]), np.array([0.1, 2.0, 4.0]), np.array([1.0, -3.0, 0.5])
    arr = orbit.eccentric_pitch_accel(th, nu, al, c)
    sca = [
        orbit.eccentric_pitch_accel(float(a), float(b), float(d), c, SCALAR) for a, b, d in zip(th, nu, al, strict=True)
    ]
    np.testing.assert_allclose(arr, sca, rtol=1e-15)


@pytest.mark.parametrize("e", [0.01, 0.1, 0.5])
def test_uncharged_case_is_the_classic_eccentric_pitch_equation(e):
    # (1 + e cos nu) theta_nu_nu - 2 e sin nu (theta_nu + 1) + 3 sin theta cos theta = 0 (nu the independent variable)
    c = orbit.orbit_constants(P, e)
    rng = np.random.default_rng(2)
    th, nu, thd = rng.uniform(-3, 3, 20), rng.uniform(0, 2 * math.pi, 20), rng.uniform(-2, 2, 20) * W0
    nud = orbit.true_anomaly_rate(nu, c)
    nudd = -2.0 * orbit.radial_velocity(nu, c) * nud / orbit.orbit_radius(nu, c)
    acc = orbit.eccentric_pitch_accel(th, nu, 0.0, c)
    th_nu = thd / nud
    th_nunu = (acc - th_nu * nudd) / nud**2
    resid = (1 + e * np.cos(nu)) * th_nunu - 2 * e * np.sin(nu) * (th_nu + 1) + 3 * np.sin(th) * np.cos(th)
    np.testing.assert_allclose(resid, 0.0, atol=1e-12)


def test_lorentz_radial_velocity_term_forces_theta_zero():
    # at theta = 0 the radial velocity gives a torque, so the equilibrium becomes a forced orbit
    c = orbit.orbit_constants(PP, 0.05)
    nu = math.pi / 2
    r = orbit.orbit_radius(nu, c)
    got = orbit.eccentric_pitch_accel(0.0, nu, 1.0, c)
    v_r, _ = orbit.relative_velocity(nu, c)
    assert v_r == pytest.approx(math.sqrt(PP.mu / (PP.r0 * 1.05)) * 0.05)
    assert got == pytest.approx(PP.mu / r**3 * (2 * 0.05 - 1.5 / PP.v_rel * v_r))
    assert orbit.eccentric_pitch_accel(0.0, nu, 0.0, c) != 0.0


@pytest.mark.parametrize(
    "e,theta0,theta_dot0,nu0,alpha",
    [
        (0.0, math.pi, 0.0015, 0.0, 3.0),
        (0.01, math.pi, 0.0015, 0.0, 3.0),
        (0.01, 0.4, 0.0, 2.0, 1.0),
        (0.05, 1.0, -0.5e-3, 4.0, -1.0),
        (0.1, math.pi, 0.0015, 0.0, 3.0),
        (0.1, 0.2, 0.3e-3, 1.0, 2.5),
    ],
)
def test_matches_truth(e, theta0, theta_dot0, nu0, alpha):
    t = np.linspace(0.0, T, 21)
    truth = simulate_planar(P, theta0, theta_dot0, t, alpha, eccentricity=e, true_anomaly0=nu0)
    y = integrate(theta0, theta_dot0, nu0, alpha, e, t)
    assert np.max(np.abs(truth.theta - y[0])) <= 1e-8
    assert np.max(np.abs(truth.theta_dot - y[1])) <= 1e-8 * W0
    assert np.max(np.abs(truth.true_anomaly - y[2])) <= 1e-9


def test_energy_conserved_on_the_circle_only():
    t = np.linspace(0.0, 3 * T, 7)
    y = integrate(0.5, 0.0, 0.0, 2.0, 0.0, t, PP)
    j = energy(y[0], y[1], 2.0, PP.R)
    assert np.max(np.abs(j / j[0] - 1.0)) < 1e-9
    y = integrate(0.5, 0.0, 0.0, 2.0, 0.05, t, PP)
    j = energy(y[0], y[1], 2.0, PP.R)
    assert np.max(np.abs(j / j[0] - 1.0)) > 1e-2


@pytest.mark.parametrize("e", [-0.01, 1.0, 1.5, float("nan"), float("inf"), True, "0.1", None])
def test_bad_eccentricity(e):
    with pytest.raises(ValueError, match="eccentricity"):
        orbit.orbit_constants(P, e)
