"""The physics core against the paper, an independent integrator and its invariants."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lorentz_gym.physics import (
    SCALAR,
    SatelliteParams,
    angular_acceleration,
    distance,
    energy,
    potential,
    rhs,
    rk4_step,
    wrap_angle,
    wrap_to_2pi,
)

P = SatelliteParams()
R = P.R
W0 = P.omega0

angles = st.floats(-20.0, 20.0, allow_nan=False)
rates = st.floats(-4.0, 4.0, allow_nan=False)  # in units of omega0
alphas = st.floats(-3.0, 3.0, allow_nan=False)


def test_paper_values():
    assert R == pytest.approx(1.82e-6, abs=0.005e-6)  # section 5.4
    assert abs(P.alpha_to_q_over_m(1.0)) == pytest.approx(3.15e-5, abs=0.005e-5)  # section 5.3
    assert P.omega0 == pytest.approx(math.sqrt(R))
    assert P.mean_motion == pytest.approx(math.sqrt(P.mu / P.r0**3))
    assert P.orbital_period == pytest.approx(2 * math.pi * math.sqrt(P.r0**3 / P.mu))
    assert 5700 < P.orbital_period < 5710
    # R = 3/2 n^2 for this model
    assert R == pytest.approx(1.5 * P.mean_motion**2)
    # charge per end mass: q/m times 25 kg
    assert P.alpha_to_charge(1.0) == pytest.approx(P.alpha_to_q_over_m(1.0) * 25.0)


def test_alpha_sign_convention():
    # eq. (19): alpha = (q/m) 2 v_rel B0 / (3 mu a); B0 < 0 so positive q/m gives negative alpha
    qm = 1e-5
    assert P.q_over_m_to_alpha(qm) == pytest.approx(qm * 2 * P.v_rel * P.B0 / (3 * P.mu * P.a))
    assert P.q_over_m_to_alpha(qm) < 0


@given(alphas)
def test_alpha_q_over_m_round_trip(alpha):
    assert P.q_over_m_to_alpha(P.alpha_to_q_over_m(alpha)) == pytest.approx(alpha, abs=1e-12)
    assert P.charge_to_alpha(P.alpha_to_charge(alpha)) == pytest.approx(alpha, abs=1e-12)


def test_conversions_on_arrays():
    a = np.linspace(-3, 3, 7)
    np.testing.assert_allclose(P.q_over_m_to_alpha(P.alpha_to_q_over_m(a)), a, atol=1e-12)


@pytest.mark.parametrize(
    "field,value",
    [
        ("mu", 0.0),
        ("mu", -1.0),
        ("r0", -6.9e6),
        ("v_rel", 0.0),
        ("a", 0.0),
        ("a", 1e5),  # not << r0
        ("mass", -50.0),
        ("B0", 0.0),
        ("B0", float("nan")),
        ("r0", float("inf")),
        ("a", "3"),
    ],
)
def test_params_validation_names_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        SatelliteParams(**{field: value})


def test_params_frozen():
    with pytest.raises(AttributeError):
        P.r0 = 1.0  # type: ignore[misc]


def test_rhs_is_eq_20():
    th = np.linspace(0, 2 * np.pi, 13)
    for alpha in (-3.0, -1.0, 0.0, 2.0):
        d1, d2 = rhs(th, 0.1 * W0, alpha, R)
        assert np.all(d1 == 0.1 * W0)
        np.testing.assert_allclose(d2, -R * (np.sin(2 * th) + alpha * np.sin(th)), atol=1e-20)


@given(angles, alphas)
def test_potential_is_eq_26_and_its_gradient_is_the_torque(theta, alpha):
    v = potential(theta, alpha, R, SCALAR)
    assert v == pytest.approx(R / 2 * (1 - math.cos(2 * theta)) + alpha * R * (1 - math.cos(theta)), abs=1e-18)
    h = 1e-6
    dv = (potential(theta + h, alpha, R, SCALAR) - potential(theta - h, alpha, R, SCALAR)) / (2 * h)
    assert -dv == pytest.approx(angular_acceleration(theta, alpha, R, SCALAR), abs=1e-7 * R)


@given(angles, rates, alphas)
def test_scalar_and_array_paths_agree(theta, rate, alpha):
    ts, ws = rk4_step(theta, rate * W0, alpha, R, 30.0, 4, SCALAR)
    ta, wa = rk4_step(np.array([theta]), np.array([rate * W0]), np.array([alpha]), R, 30.0, 4)
    assert ts == pytest.approx(float(ta[0]), abs=1e-13)
    assert ws == pytest.approx(float(wa[0]), abs=1e-17)
    assert energy(theta, rate * W0, alpha, R, SCALAR) == pytest.approx(float(energy(theta, rate * W0, alpha, R)))


def test_batched_step_equals_elementwise():
    rng = np.random.default_rng(1)
    th = rng.uniform(0, 2 * np.pi, 50)
    w = rng.uniform(-3, 3, 50) * W0
    al = rng.uniform(-3, 3, 50)
    tb, wb = rk4_step(th, w, al, R, 30.0, 4)
    for i in range(50):
        ts, ws = rk4_step(float(th[i]), float(w[i]), float(al[i]), R, 30.0, 4, SCALAR)
        assert ts == pytest.approx(tb[i], abs=1e-13)
        assert ws == pytest.approx(wb[i], abs=1e-17)


@settings(max_examples=30, deadline=None, derandomize=True)
@given(angles, rates, alphas)
def test_energy_conserved_at_constant_alpha(theta, rate, alpha):
    """Default physics (dt = 30 s, 4 substeps): drift over one orbit below 1e-7 of max(|J|, R).

    The bound is the project's stated one; hypothesis found |theta'| = 4 omega0, alpha = -3 at
    1.2e-8, so the earlier 1e-8 held only by luck of the draw (and the search is derandomized now).
    """
    th, w = np.array(theta), np.array(rate * W0)
    j0 = energy(th, w, alpha, R)
    for _ in range(190):  # one orbit
        th, w = rk4_step(th, w, alpha, R, 30.0, 4)
    assert abs(energy(th, w, alpha, R) - j0) <= 1e-7 * max(abs(j0), R)


def test_energy_drift_over_ten_orbits_at_defaults():
    """The stated bound: < 1e-7 relative over 10 orbits, default dt and substeps, many random states."""
    rng = np.random.default_rng(12345)
    n = 3000
    th = rng.uniform(0, 2 * np.pi, n)
    w = rng.uniform(-2, 2, n) * W0  # the env's start distribution
    al = rng.uniform(-3, 3, n)  # the default alpha range
    j0 = energy(th, w, al, R)
    steps = math.ceil(10 * P.orbital_period / 30.0)
    for _ in range(steps):
        th, w = rk4_step(th, w, al, R, 30.0, 4)
    rel = np.abs(energy(th, w, al, R) - j0) / np.maximum(np.abs(j0), R)
    assert rel.max() < 1e-7


@settings(max_examples=50, deadline=None)
@given(angles, rates, alphas)
def test_mirror_symmetry(theta, rate, alpha):
    """theta -> -theta, theta_dot -> -theta_dot maps solutions to solutions (eq. 20 is odd in theta)."""
    t1, w1 = rk4_step(theta, rate * W0, alpha, R, 30.0, 4, SCALAR)
    t2, w2 = rk4_step(-theta, -rate * W0, alpha, R, 30.0, 4, SCALAR)
    assert t2 == pytest.approx(-t1, abs=1e-12)
    assert w2 == pytest.approx(-w1, abs=1e-16)
    assert energy(theta, rate * W0, alpha, R, SCALAR) == pytest.approx(energy(-theta, -rate * W0, alpha, R, SCALAR))


def test_against_dop853_from_random_states():
    """100 control steps with a random alpha per step vs scipy DOP853 at tight tolerances."""
    from scipy.integrate import solve_ivp

    rng = np.random.default_rng(2024)
    for _ in range(5):
        theta, theta_dot = rng.uniform(0, 2 * np.pi), rng.uniform(-2, 2) * W0
        alphas_seq = rng.uniform(-3, 3, 100)
        th, w = theta, theta_dot
        y = np.array([theta, theta_dot])
        for alpha in alphas_seq:
            th, w = rk4_step(th, w, float(alpha), R, 30.0, 4, SCALAR)
            sol = solve_ivp(
                lambda t, s, a=float(alpha): [s[1], -R * (math.sin(2 * s[0]) + a * math.sin(s[0]))],
                (0.0, 30.0),
                y,
                method="DOP853",
                rtol=1e-12,
                atol=1e-14,
            )
            y = sol.y[:, -1]
        assert abs(th - y[0]) < 1e-6
        assert abs(w - y[1]) / W0 < 1e-6


def test_distance_and_wrapping():
    assert distance(0.1, 0.0, 2 * np.pi - 0.1, W0, SCALAR) == pytest.approx(0.2)
    assert distance(1.0, 0.3 * W0, 1.0, W0, SCALAR) == pytest.approx(0.3)
    assert distance(3.0, 0.4 * W0, 3.0 + 0.3 + 4 * np.pi, W0, SCALAR) == pytest.approx(0.5)
    x = np.linspace(-30, 30, 1001)
    w = wrap_angle(x)
    assert np.all(w >= -np.pi) and np.all(w < np.pi)
    np.testing.assert_allclose(np.cos(w), np.cos(x), atol=1e-12)
    w2 = wrap_to_2pi(x)
    assert np.all(w2 >= 0) and np.all(w2 < 2 * np.pi)
    assert wrap_to_2pi(-1e-18) == 0.0 or wrap_to_2pi(-1e-18) < 2 * np.pi
