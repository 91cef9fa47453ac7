"""The 3-D rigid-dumbbell truth model (agents.truth_spatial): field, invariants, planar limit, tilt."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agents.truth_planar import simulate_planar
from agents.truth_spatial import dipole_axis, dipole_field, simulate_spatial, spatial_initial_state, spatial_outputs
from lorentz_gym.physics import SatelliteParams

P = SatelliteParams()
T = P.orbital_period
W0 = P.omega0


@pytest.mark.parametrize(
    "r,tilt_deg,lon",
    [((6.9e6, 0.0, 0.0), 0.0, 0.0), ((5e6, -3e6, 2e6), 9.5, 1.0), ((-1e6, 2e6, -7e6), 11.5, 4.0), ((0, 0, 8e6), 30, 2)],
)
def test_field_is_the_dipole_of_eq_1(r, tilt_deg, lon):
    # paper eq. (1): B_r = 2 B0 cos(colat) / r^3, B_colat = B0 sin(colat) / r^3, colatitude from the north axis n
    n = np.array(dipole_axis(0.0, math.radians(tilt_deg), lon, P.omega_earth))
    rv = np.array(r, dtype=float)
    rr = np.linalg.norm(rv)
    e_r = rv / rr
    cos_c = float(np.dot(n, e_r))
    sin_c = math.sqrt(max(0.0, 1.0 - cos_c * cos_c))
    b = np.array(dipole_field(rv, n, P.B0))
    assert np.dot(b, e_r) == pytest.approx(2.0 * P.B0 * cos_c / rr**3, rel=1e-12, abs=1e-20)
    if sin_c > 1e-9:
        e_c = (cos_c * e_r - n) / sin_c  # unit vector of increasing colatitude
        assert np.dot(b, e_c) == pytest.approx(P.B0 * sin_c / rr**3, rel=1e-12)
    # at the aligned dipole's equator the field is northward, |B0|/r^3 (the field eq. 19 assumes)
    if tilt_deg == 0.0:
        np.testing.assert_allclose(b, [0.0, 0.0, -P.B0 / rr**3], atol=1e-20)
        assert b[2] > 0


def test_dipole_rotates_with_the_earth():
    tilt, lon = math.radians(9.5), 0.3
    n0 = np.array(dipole_axis(0.0, tilt, lon, P.omega_earth))
    quarter = np.array(dipole_axis(0.5 * math.pi / P.omega_earth, tilt, lon, P.omega_earth))
    assert n0[2] == pytest.approx(math.cos(tilt))
    # the north axis's meridian is at L from the satellite (x), toward its velocity (y)
    assert math.atan2(n0[1], n0[0]) == pytest.approx(lon)
    assert math.atan2(quarter[1], quarter[0]) == pytest.approx(lon + 0.5 * math.pi)


def test_initial_state_round_trip():
    y0 = spatial_initial_state(P, 2.0, 1e-3, 0.2, -3e-4, eccentricity=0.05, true_anomaly0=1.0)
    th, thd, be, bed = spatial_outputs(0.0, y0, 0.0, P, 0.0, 0.0)
    assert (th, be) == pytest.approx((2.0, 0.2), abs=1e-14)
    assert thd == pytest.approx(1e-3, abs=1e-15)
    assert bed == pytest.approx(-3e-4, abs=1e-15)


@pytest.mark.parametrize("theta0,theta_dot0,alpha", [(math.pi, 0.0015, 3.0), (0.5, 0.0, 0.7), (2.0, -0.001, -1.0)])
def test_zero_tilt_reproduces_the_planar_model(theta0, theta_dot0, alpha):
    t = np.linspace(0.0, 2.0 * T, 21)
    s = simulate_spatial(P, theta0, theta_dot0, t, alpha, dipole_tilt=0.0, dipole_longitude=1.0)
    p = simulate_planar(P, theta0, theta_dot0, t, alpha)
    assert np.max(np.abs(s.theta - p.theta)) <= 3e-9  # measured <= 7.7e-10
    assert np.max(np.abs(s.theta_dot - p.theta_dot)) <= 3e-9 * W0
    assert s.max_abs_out_of_plane <= 1e-9
    assert np.max(np.abs(s.out_of_plane_rate)) <= 1e-9 * W0


def test_invariants_at_zero_charge():
    t = np.linspace(0.0, 5.0 * T, 6)
    kw = {"out_of_plane0": 0.3, "out_of_plane_rate0": 1e-3, "eccentricity": 0.05, "true_anomaly0": 1.0}
    s = simulate_spatial(P, 2.0, 0.002, t, 0.0, dipole_tilt=9.5, **kw)
    assert np.max(np.abs(s.energy / s.energy[0] - 1.0)) < 1e-11
    h0 = s.angular_momentum[:, :1]
    assert np.max(np.abs(s.angular_momentum - h0)) < 1e-11 * np.linalg.norm(h0)
    # the rod stays a unit vector
    np.testing.assert_allclose(np.linalg.norm(s.state[6:9], axis=0), 1.0, atol=1e-11)
    # a static tilted field (omega_earth = 0) does no work on the charges either
    still = SatelliteParams(omega_earth=0.0)
    charged = simulate_spatial(still, 2.0, 0.002, t, 3.0, dipole_tilt=9.5, **kw)
    assert np.max(np.abs(charged.energy / charged.energy[0] - 1.0)) < 1e-11
    assert np.max(np.abs(charged.out_of_plane - s.out_of_plane)) > 0.1  # the field did act


def test_out_of_plane_growth_from_the_paper_start_at_tilt():
    t = np.linspace(0.0, T, 101)
    s = simulate_spatial(P, math.pi, 0.0015, t, 3.0, dipole_tilt=9.4, dipole_longitude=0.0)
    # tens of degrees within one orbit: measured 56.1 deg (the issue reports 56)
    assert 40.0 < math.degrees(s.max_abs_out_of_plane) < 70.0
    # no charge, no out-of-plane motion at any tilt
    s0 = simulate_spatial(P, math.pi, 0.0015, t, 0.0, dipole_tilt=9.4)
    assert s0.max_abs_out_of_plane < 1e-9


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"dipole_tilt": -1.0}, "dipole_tilt"),
        ({"dipole_tilt": 91.0}, "dipole_tilt"),
        ({"dipole_tilt": float("nan")}, "dipole_tilt"),
        ({"dipole_longitude": float("inf")}, "dipole_longitude"),
        ({"out_of_plane0": 2.0}, "out_of_plane0"),
        ({"eccentricity": 1.0}, "eccentricity"),
        ({"grid_step": 0.0}, "grid_step"),
    ],
)
def test_bad_input_raises(kwargs, match):
    with pytest.raises(ValueError, match=match):
        simulate_spatial(P, 0.1, 0.0, [0.0, 10.0], 1.0, **kwargs)
