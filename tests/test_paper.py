"""Tests for lorentz_gym.paper: equilibria, Table 1 and the section 5.3-5.4 numbers.

Reference values are the paper's (Yamakawa, Hachiyama & Bando 2012), compared at the
precision they are printed at; equilibria are checked numerically against the physics core.
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lorentz_gym import paper
from lorentz_gym.paper import (
    PAPER_TABLE1,
    PAPER_VALUES,
    STABLE,
    TABLE1_ALPHAS,
    UNSTABLE,
    charge_table,
    compare_printed_values,
    compare_table1,
    equilibria,
    linear_coefficients,
    potential_derivative,
    section54,
    stability,
    table1,
)
from lorentz_gym.physics import SCALAR, TWO_PI, SatelliteParams, angular_acceleration, energy, potential

P = SatelliteParams()
R = P.R


# -- helpers: independent numerical checks from the core ------------------------
def fd_stiffness(theta: float, alpha: float, h: float = 1e-5) -> float:
    """d theta'' / d theta at theta by central differences of the core (the Jacobian's (2,1) entry)."""
    return (angular_acceleration(theta + h, alpha, R, SCALAR) - angular_acceleration(theta - h, alpha, R, SCALAR)) / (
        2 * h
    )


def check_equilibria(alpha: float) -> None:
    eqs = equilibria(alpha)
    thetas = [t for t, _ in eqs]
    assert thetas == sorted(thetas)
    assert all(0.0 <= t < TWO_PI for t in thetas)
    assert len(set(thetas)) == len(thetas)
    assert all(k in (STABLE, UNSTABLE) for _, k in eqs)
    assert len(eqs) == (4 if abs(alpha) < 2 else 2)
    scale = R * (2.0 + abs(alpha))
    for theta, kind in eqs:
        # the right-hand side of eq. (20) vanishes
        assert abs(angular_acceleration(theta, alpha, R, SCALAR)) <= 1e-14 * scale
        # the Jacobian [[0, 1], [k, 0]] agrees with the kind wherever its eigenvalues are clearly non-zero
        k = fd_stiffness(theta, alpha)
        if abs(k) > 1e-8 * R * (8.0 + abs(alpha)):
            ev = np.linalg.eigvals(np.array([[0.0, 1.0], [k, 0.0]]))
            if kind == STABLE:
                assert np.all(np.abs(ev.real) < 1e-12 * np.abs(ev.imag)), (alpha, theta, ev)
            else:
                assert np.max(ev.real) > 0.0, (alpha, theta, ev)
            # and the potential has the matching local extremum (core potential, not the linearization)
            gaps = [abs(wrap(theta - t2)) for t2 in thetas if t2 != theta]
            delta = min([0.1] + [0.25 * g for g in gaps])
            # (skipped where V itself overflows: 2 |alpha| R > max float)
            if abs(k) * delta * delta > 1e-9 * scale and abs(alpha) < 1e300:
                v0 = potential(theta, alpha, R, SCALAR)
                dv = [potential(theta + s * delta, alpha, R, SCALAR) - v0 for s in (-1.0, 1.0)]
                assert (min(dv) > 0) == (kind == STABLE), (alpha, theta, dv)


def wrap(x: float) -> float:
    return (x + math.pi) % TWO_PI - math.pi


BORDERLINE = [2.0, -2.0, 0.0, -0.0]
for sign in (1.0, -1.0):
    for k in range(1, 16):
        BORDERLINE += [sign * (2.0 - 10.0**-k), sign * (2.0 + 10.0**-k)]
    BORDERLINE += [float(np.nextafter(2.0 * sign, 0.0)), float(np.nextafter(2.0 * sign, 10.0 * sign))]
BORDERLINE += [1e-300, -1e-300, 1e6, -1e6, 1e300, -1e300, 1.999999, 4.0, -4.0, 8.0, -8.0, 6.0, -6.0]


@pytest.mark.parametrize("alpha", BORDERLINE)
def test_equilibria_borderline_and_extreme_alphas(alpha: float) -> None:
    check_equilibria(alpha)


def test_equilibria_many_random_alphas() -> None:
    rng = np.random.default_rng(20120101)
    alphas = np.concatenate(
        [rng.uniform(-5, 5, 300), rng.normal(0, 50, 50), 2.0 + rng.normal(0, 1e-6, 50), -2.0 + rng.normal(0, 1e-6, 50)]
    )
    for a in alphas:
        check_equilibria(float(a))


@settings(max_examples=200, deadline=None)
@given(st.floats(allow_nan=False, allow_infinity=False))
def test_equilibria_any_real_alpha(alpha: float) -> None:
    check_equilibria(alpha)


@pytest.mark.parametrize("alpha", [-3.7, -1.3, -0.2, 0.4, 1.6, 2.9])
def test_no_equilibrium_is_missed(alpha: float) -> None:
    """Sign changes of theta'' on a fine grid (no grid point on an equilibrium) match the list."""
    th = np.linspace(0.0, TWO_PI, 20001)[:-1] + 1.2345e-5
    acc = angular_acceleration(th, alpha, R)
    changes = np.count_nonzero(np.sign(acc) != np.sign(np.roll(acc, -1)))
    assert changes == len(equilibria(alpha))


def test_known_theta_a_from_the_text() -> None:
    """Cases (iii) and (v): theta_a = 2pi/3, 4pi/3 at alpha = 1 and pi/3, 5pi/3 at alpha = -1; pi/2, 3pi/2 at 0."""
    for alpha, expect in ((1.0, (2 / 3, 4 / 3)), (-1.0, (1 / 3, 5 / 3)), (0.0, (0.5, 1.5))):
        ta = [t / math.pi for t, k in equilibria(alpha) if t not in (0.0, math.pi)]
        assert ta == pytest.approx(expect, abs=1e-14)
        assert all(k == UNSTABLE for t, k in equilibria(alpha) if t not in (0.0, math.pi))


def test_degenerate_cases_decided_by_the_nonlinear_potential() -> None:
    assert equilibria(2.0) == [(0.0, STABLE), (math.pi, UNSTABLE)]
    assert equilibria(-2.0) == [(0.0, UNSTABLE), (math.pi, STABLE)]
    for alpha, theta in ((2.0, math.pi), (-2.0, 0.0)):
        # the linearization is degenerate (zero eigenvalue) ...
        assert abs(fd_stiffness(theta, alpha)) < 1e-9 * R
        assert potential_derivative(theta, alpha, R, 2, SCALAR) == pytest.approx(0.0, abs=1e-20)
        # ... the potential has a quartic maximum: V(theta +- d) - V(theta) = -R d^4 / 4 + O(d^6)
        for d in (1e-1, 1e-2):
            for s in (-1.0, 1.0):
                dv = potential(theta + s * d, alpha, R, SCALAR) - potential(theta, alpha, R, SCALAR)
                assert dv < 0.0
                assert dv == pytest.approx(-R * d**4 / 4, rel=0.01)


def test_degenerate_point_is_unstable_in_simulation() -> None:
    """At alpha = 2 a 1e-2 rad offset from pi runs away; at alpha = 1.9 (a centre at pi) it stays small."""
    from scipy.integrate import solve_ivp

    def run(alpha: float) -> float:
        sol = solve_ivp(
            lambda _t, y: [y[1], angular_acceleration(y[0], alpha, R, SCALAR)],
            (0.0, 2.0e5),
            [math.pi + 1e-2, 0.0],
            method="DOP853",
            rtol=1e-10,
            atol=1e-14,
        )
        return float(np.max(np.abs(sol.y[0] - math.pi)))

    assert run(2.0) > 1.0
    assert run(1.9) < 2e-2


def test_near_degenerate_alphas() -> None:
    eqs = equilibria(2.0 - 1e-9)
    assert [k for _, k in eqs] == [STABLE, UNSTABLE, STABLE, UNSTABLE]
    ta = [t for t, _ in eqs if t not in (0.0, math.pi)]
    assert ta == pytest.approx([math.pi - math.sqrt(1e-9), math.pi + math.sqrt(1e-9)], rel=1e-6)
    assert equilibria(2.0 + 1e-9) == [(0.0, STABLE), (math.pi, UNSTABLE)]
    eqs = equilibria(-2.0 + 1e-12)
    assert eqs[0] == (0.0, STABLE) and len(eqs) == 4
    assert eqs[1][1] == UNSTABLE and 0.0 < eqs[1][0] < 1e-5
    assert eqs[-1][1] == UNSTABLE and TWO_PI - 1e-5 < eqs[-1][0] < TWO_PI
    assert equilibria(-2.0 - 1e-12) == [(0.0, UNSTABLE), (math.pi, STABLE)]


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf"), "1", None, True, 1j, [1.0]])
def test_equilibria_rejects_bad_alpha(bad: object) -> None:
    with pytest.raises(ValueError, match="alpha"):
        equilibria(bad)  # type: ignore[arg-type]


def test_equilibria_rejects_bad_params_and_accepts_numpy() -> None:
    with pytest.raises(ValueError, match="params"):
        equilibria(1.0, params={"r0": 7e6})  # type: ignore[arg-type]
    assert equilibria(np.float32(1.0)) == equilibria(1.0)
    assert equilibria(np.int64(-3)) == equilibria(-3)
    assert equilibria(1.0, SatelliteParams(r0=7.5e6)) == equilibria(1.0)


def test_potential_derivative_matches_the_core() -> None:
    rng = np.random.default_rng(1)
    th = rng.uniform(-7, 7, 50)
    al = rng.uniform(-4, 4, 50)
    np.testing.assert_allclose(potential_derivative(th, al, R, 0), potential(th, al, R))
    np.testing.assert_allclose(potential_derivative(th, al, R, 1), -angular_acceleration(th, al, R), atol=1e-20)
    h = 1e-4
    for k in range(2, 7):
        fd = (potential_derivative(th + h, al, R, k - 1) - potential_derivative(th - h, al, R, k - 1)) / (2 * h)
        np.testing.assert_allclose(potential_derivative(th, al, R, k), fd, rtol=1e-6, atol=1e-9 * R * 2**k)
    with pytest.raises(ValueError, match="order"):
        potential_derivative(0.0, 1.0, R, -1)


# -- Table 1 ----------------------------------------------------------------------
@pytest.mark.parametrize("row", PAPER_TABLE1, ids=[r["case"] for r in PAPER_TABLE1])
def test_table1_rows(row: dict) -> None:
    computed = table1([row["alpha"]])[0]
    for col in ("2npi", "(2n+1)pi", "theta_a"):
        assert computed[col] == row[col], (row["case"], col)
    cmp = next(c for c in compare_table1() if c["case"] == row["case"])
    assert cmp["agree"] and all(cmp["match"].values())


def test_table1_comparison_detects_a_disagreement(monkeypatch: pytest.MonkeyPatch) -> None:
    flipped = [dict(r) for r in PAPER_TABLE1]
    flipped[1]["(2n+1)pi"] = STABLE  # what the linear test alone would not decide at alpha = 2
    monkeypatch.setattr(paper, "PAPER_TABLE1", tuple(flipped))
    rows = compare_table1()
    assert [r["agree"] for r in rows] == [True, False, True, True, True, True, True]


def test_eq25_printed_coefficient_vanishes_and_the_correct_one_is_the_potential_curvature() -> None:
    for alpha in (1.5, 1.0, 0.3, 0.0, -0.7, -1.0, -1.9):
        for row in linear_coefficients(alpha):
            assert row["k"] == pytest.approx(-fd_stiffness(row["theta"], alpha), rel=1e-6, abs=1e-12 * R)
            if "k_eq25_printed" in row:
                assert abs(row["k_eq25_printed"]) < 1e-14 * R
                assert row["k"] == pytest.approx(R * (alpha**2 / 2 - 2), rel=1e-12)
                assert row["k"] < 0 and row["kind"] == UNSTABLE
    # eqs. (23) and (24) are right: R (2 + alpha) at 0, R (2 - alpha) at pi
    rows = {r["theta"]: r["k"] for r in linear_coefficients(1.0)}
    assert rows[0.0] == pytest.approx(3 * R) and rows[math.pi] == pytest.approx(R)


# -- section 5.3 / 5.4 numbers --------------------------------------------------------
def printed(x: float) -> str:
    return f"{x:.2e}"


def test_paper_numbers_at_printed_precision() -> None:
    s = section54()
    assert printed(s["R"]) == "1.82e-06"
    assert printed(s["J3"]) == "1.20e-05"
    assert printed(s["J_minus1"]) == "4.55e-07"
    q1, q3 = charge_table((1.0, 3.0))
    assert printed(q1["abs_q_over_m"]) == "3.15e-05"
    assert q3["q_over_m"] == pytest.approx(3 * q1["q_over_m"])
    assert q1["charge_per_end_mass_C"] == pytest.approx(q1["q_over_m"] * P.mass / 2)
    assert q1["q_over_m"] < 0  # B0 < 0 in the paper's convention
    assert P.q_over_m_to_alpha(q1["q_over_m"]) == pytest.approx(1.0)


def test_theta1_derivation() -> None:
    s = section54()
    J3 = energy(math.pi, 0.0015, 3.0, R, SCALAR)
    Jm1 = energy(5 * math.pi / 3, 0.0, -1.0, R, SCALAR)
    assert s["J3"] == J3 and s["J_minus1"] == Jm1
    assert Jm1 == pytest.approx(R / 4, rel=1e-14)  # V_-1(5pi/3) = R (3/4 - 1/2)
    assert J3 == pytest.approx(0.5 * 0.0015**2 + 6 * R, rel=1e-14)
    # eq. (29) solved: cos theta1 = 1 - (J3 - J-1) / (4R), on the branch pi < theta1 < 5pi/3
    assert s["theta1"] == pytest.approx(TWO_PI - math.acos(1 - (J3 - Jm1) / (4 * R)), rel=1e-14)
    assert math.pi < s["theta1"] < 5 * math.pi / 3
    assert s["theta1"] == pytest.approx(s["theta1_numeric"], abs=1e-12)
    assert abs(s["eq29_residual"]) < 1e-12 * R
    assert s["rate_at_theta1"] == pytest.approx(s["rate_at_theta1_curve2"], rel=1e-9)  # the curves meet there
    assert s["theta1_over_pi"] == pytest.approx(1.2983, abs=1e-4)
    # the printed eq. (30) (J3 + J-1) gives the printed theta1 ~ 5pi/4; the derived one does not
    assert s["theta1_paper"] == pytest.approx(TWO_PI - math.acos(1 - (J3 + Jm1) / (4 * R)), rel=1e-14)
    assert abs(s["theta1_paper"] - 1.25 * math.pi) < 0.01 * math.pi
    assert abs(s["theta1"] - 1.25 * math.pi) > 0.04 * math.pi


def test_printed_values_agree_at_printed_precision() -> None:
    checks = {c["quantity"]: c for c in compare_printed_values()}
    assert set(checks) == {"R", "J3", "J_minus1", "q_over_m_alpha1"}
    s = section54()
    for key in ("R", "J3", "J_minus1"):
        assert checks[key]["reproduced"] == s[key]
    assert checks["q_over_m_alpha1"]["reproduced"] == charge_table((1.0,))[0]["abs_q_over_m"]
    for key, c in checks.items():
        assert c["agrees_at_printed_precision"], key
        assert c["paper"] == PAPER_VALUES[key]["value"]
        assert c["relative_difference"] == pytest.approx((c["reproduced"] - c["paper"]) / c["paper"])
        assert abs(c["relative_difference"]) < 5e-3


def test_printed_precision_comparison_can_fail(monkeypatch: pytest.MonkeyPatch) -> None:
    wrong = {k: dict(v) for k, v in PAPER_VALUES.items()}
    wrong["J3"]["value"] = 1.21e-5
    monkeypatch.setattr(paper, "PAPER_VALUES", wrong)
    checks = {c["quantity"]: c["agrees_at_printed_precision"] for c in compare_printed_values()}
    assert checks == {"R": True, "J3": False, "J_minus1": True, "q_over_m_alpha1": True}


def test_stability_is_equilibria_as_data() -> None:
    st_ = stability()
    assert list(st_) == ["3", "2", "1", "0", "-1", "-2", "-3"]
    for a in TABLE1_ALPHAS:
        assert [(r["theta"], r["kind"]) for r in st_[f"{a:g}"]] == equilibria(a)
        assert all(r["theta_over_pi"] == r["theta"] / math.pi for r in st_[f"{a:g}"])


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), "1", None, True, 1j])
def test_every_alpha_argument_is_validated(bad: object) -> None:
    for fn in (
        lambda: table1([bad]),
        lambda: linear_coefficients(bad),
        lambda: charge_table([bad]),
        lambda: stability([bad]),
    ):
        with pytest.raises(ValueError, match=r"alpha must be a finite real number in \(-inf, inf\)"):
            fn()


@pytest.mark.parametrize("bad", [-1, 1.5, True, "2", None])
def test_potential_derivative_rejects_bad_order(bad: object) -> None:
    with pytest.raises(ValueError, match=r"order must be an integer in \[0, inf\)"):
        potential_derivative(0.0, 1.0, R, bad)  # type: ignore[arg-type]


def test_import_stays_light() -> None:
    """``import lorentz_gym.paper`` (and ``import lorentz_gym``) load no scipy, matplotlib, torch or agents."""
    code = (
        "import sys, lorentz_gym.paper\n"
        "bad = [m for m in ('matplotlib', 'scipy', 'torch', 'stable_baselines3', 'agents') if m in sys.modules]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
