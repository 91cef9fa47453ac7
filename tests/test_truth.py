"""The planar rigid-dumbbell truth model (agents.truth_planar) against eq. (20) and physics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agents.truth_planar import alpha_schedule_segments, end_a_specific_charge, simulate_planar
from agents.truth_report import integrate_eq20
from lorentz_gym.physics import SatelliteParams, rk4_step

P = SatelliteParams()  # the paper's v_rel = 7112 m/s
PP = SatelliteParams.physical()  # v_rel = sqrt(mu/r0) - omega_E r0 = 7097.38 m/s
T = P.orbital_period
W0 = P.omega0

# states (theta rad, theta_dot rad/s, alpha) away from the separatrices, where
# the finite-time growth of perturbations is mild (the paper's start state first)
STATES = [(math.pi, 0.0015, 3.0), (0.5, 0.0, 3.0), (0.5, 0.0, 0.7), (2.0, -0.001, -1.0)]


def eq20(theta0: float, theta_dot0: float, alpha: float, t: np.ndarray, R: float = P.R) -> np.ndarray:
    """Eq. (20) by DOP853 at rtol 1e-13: (theta, theta_dot) at t (the truth report's integrator)."""
    return integrate_eq20(theta0, theta_dot0, alpha, t, R)


def test_physical_preset():
    assert PP.v_rel == pytest.approx(7097.38, abs=0.01)
    assert P.physical_v_rel == PP.v_rel
    assert P.v_rel == 7112.0  # the paper's value stays the default
    assert PP.omega_earth == P.omega_earth == 7.2921159e-5
    assert SatelliteParams.physical(r0=7.0e6).v_rel == pytest.approx(math.sqrt(P.mu / 7.0e6) - P.omega_earth * 7.0e6)
    with pytest.raises(ValueError, match="v_rel"):
        SatelliteParams.physical(v_rel=7000.0)


@pytest.mark.parametrize("value", [-1e-5, float("nan"), float("inf"), "7e-5", True])
def test_omega_earth_validated(value):
    with pytest.raises(ValueError, match="omega_earth"):
        SatelliteParams(omega_earth=value)


def test_sign_convention_positive_end_a_is_restoring():
    # alpha > 0 <=> end A (the end theta points at) positive; eq. (19)'s signed q (B0 < 0) is end B's
    assert end_a_specific_charge(1.0, P) > 0 > P.alpha_to_q_over_m(1.0)
    assert end_a_specific_charge(1.0, P) == pytest.approx(3.15e-5, abs=0.005e-5)
    # small libration about theta = 0 with q_A > 0: the frequency is sqrt(R (2 + alpha)), not sqrt(R (2 - alpha))
    t = np.linspace(0.0, 2000.0, 201)
    alpha_phys = 1.5 * PP.v_rel / P.v_rel
    res = simulate_planar(P, 1e-3, 0.0, t, specific_charge=end_a_specific_charge(1.5, P))
    np.testing.assert_allclose(res.theta, 1e-3 * np.cos(math.sqrt(P.R * (2.0 + alpha_phys)) * t), atol=1e-9)


@pytest.mark.parametrize("theta0,theta_dot0,alpha", STATES)
def test_eq20_with_physical_v_rel_matches_truth_over_ten_orbits(theta0, theta_dot0, alpha):
    # same charge (v0's mapping with the paper's v_rel); eq. (20) with alpha scaled to the physical v_rel
    t = np.linspace(0.0, 10.0 * T, 41)
    truth = simulate_planar(P, theta0, theta_dot0, t, alpha)
    model = eq20(theta0, theta_dot0, alpha * PP.v_rel / P.v_rel, t)
    assert np.max(np.abs(truth.theta - model[0])) <= 1e-8
    assert np.max(np.abs(truth.theta_dot - model[1])) <= 1e-8 * W0
    # the orbit stays circular (the Lorentz force on the charge dipole is ~1e-11 m/s^2)
    assert np.ptp(truth.radius) < 1e-3


def test_project_rk4_matches_truth_over_ten_orbits():
    # lorentz_gym.physics.rk4_step (h = 2 s) with the physical preset (its alpha mapping is then exact)
    th0, thd0, al = (np.array(c, dtype=float) for c in zip(*STATES, strict=True))
    dt = 30.0
    n = int(math.ceil(10.0 * T / dt))
    th, w = th0.copy(), thd0.copy()
    for _ in range(n):
        th, w = rk4_step(th, w, al, PP.R, dt, 15)
    for i in range(len(STATES)):
        truth = simulate_planar(PP, th0[i], thd0[i], [n * dt], al[i])
        assert abs(truth.theta[0] - th[i]) <= 1e-8
        assert abs(truth.theta_dot[0] - w[i]) <= 1e-8 * W0


def test_paper_v_rel_discrepancy():
    # eq. (20) with the paper's 7112 m/s for the charge of alpha = 3, from the paper's start, alpha held
    t = np.linspace(0.0, 10.0 * T, 2001)
    truth = simulate_planar(P, math.pi, 0.0015, t, 3.0)
    model = eq20(math.pi, 0.0015, 3.0, t)
    err = np.abs(truth.theta - model[0])
    assert 0.01 < err[200] < 0.03  # after 1 orbit: measured 0.0173 rad
    assert 0.1 < err.max() < 0.4  # largest over 10 orbits: measured 0.214 rad


@pytest.mark.parametrize("eccentricity,nu0", [(0.0, 0.0), (0.1, 1.0)])
def test_invariants_at_zero_charge(eccentricity, nu0):
    t = np.linspace(0.0, 10.0 * T, 11)
    res = simulate_planar(P, 2.0, 0.002, t, 0.0, eccentricity=eccentricity, true_anomaly0=nu0)
    assert np.max(np.abs(res.energy / res.energy[0] - 1.0)) < 1e-11
    assert np.max(np.abs(res.angular_momentum / res.angular_momentum[0] - 1.0)) < 1e-11


def test_earth_rotation_enters_through_the_relative_velocity():
    # without the Earth's rotation the relative speed is the orbital speed sqrt(mu/r0) = 7600.5 m/s
    t = np.linspace(0.0, 2.0 * T, 9)
    still = SatelliteParams(omega_earth=0.0)
    truth = simulate_planar(still, math.pi, 0.0015, t, 3.0)
    model = eq20(math.pi, 0.0015, 3.0 * math.sqrt(P.mu / P.r0) / P.v_rel, t)
    assert np.max(np.abs(truth.theta - model[0])) <= 1e-8
    # and a magnetic force does no work: the total energy is conserved with charge when omega_earth = 0
    assert np.max(np.abs(truth.energy / truth.energy[0] - 1.0)) < 1e-11


def test_eccentric_orbit_departs_from_the_circular_model():
    t = np.linspace(0.0, T, 11)
    res = simulate_planar(P, math.pi, 0.0015, t, 3.0, eccentricity=0.01)
    model = eq20(math.pi, 0.0015, 3.0, t)
    assert 0.3 < abs(res.theta[-1] - model[0][-1]) < 3.0  # measured 0.92 rad (nu0 = 0)
    # perigee at t = 0, apogee radius r0 (1 + e) / (1 - e)
    assert res.radius[0] == pytest.approx(P.r0, rel=1e-12)
    assert res.radius.max() <= P.r0 * 1.01 / 0.99 * (1 + 1e-9)


def test_schedule_equals_constant_and_switches():
    t = np.arange(0.0, 301.0, 30.0)
    const = simulate_planar(PP, 0.3, 0.0, t, 2.0)
    sched = simulate_planar(PP, 0.3, 0.0, t, [2.0] * 10, dt=30.0)
    np.testing.assert_allclose(sched.theta, const.theta, atol=1e-11)
    # 100 control steps of random alpha: the project's RK4 at the env's dt = 30 s, 4 substeps, to 1e-6 rad
    rng = np.random.default_rng(7)
    alphas = rng.uniform(-3.0, 3.0, 100)
    t = np.arange(101) * 30.0
    truth = simulate_planar(PP, 2.5, 0.001, t, alphas, dt=30.0)
    th, w = 2.5, 0.001
    for k, a in enumerate(alphas):
        th, w = rk4_step(th, w, a, PP.R, 30.0, 4)
        assert abs(truth.theta[k + 1] - th) < 1e-6
        assert abs(truth.theta_dot[k + 1] - w) < 1e-6 * W0


def test_schedule_segments():
    assert alpha_schedule_segments(1.0, None, 10.0) == [(0.0, 10.0, 1.0)]
    assert alpha_schedule_segments([1.0, 2.0, 3.0], 4.0, 10.0) == [(0.0, 4.0, 1.0), (4.0, 8.0, 2.0), (8.0, 10.0, 3.0)]


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"eccentricity": 1.0}, "eccentricity"),
        ({"eccentricity": -0.1}, "eccentricity"),
        ({"eccentricity": float("nan")}, "eccentricity"),
        ({"true_anomaly0": float("inf")}, "true_anomaly0"),
        ({"alpha": [1.0, 2.0]}, "dt"),
        ({"alpha": [1.0, 2.0], "dt": 1.0}, "covers"),
        ({"alpha": float("nan")}, "alpha"),
        ({"theta0": float("nan")}, "theta0"),
        ({"t_eval": [10.0, 5.0]}, "t_eval"),
        ({"t_eval": [-1.0]}, "t_eval"),
    ],
)
def test_bad_input_raises(kwargs, match):
    args = {"theta0": 0.1, "theta_dot0": 0.0, "t_eval": [0.0, 100.0], "alpha": 1.0, **kwargs}
    with pytest.raises(ValueError, match=match):
        simulate_planar(P, **args)


def test_lorentz_gym_does_not_import_the_truth_models_or_scipy():
    import subprocess
    import sys

    code = (
        "import sys, lorentz_gym, lorentz_gym.orbit, lorentz_gym.charge; "
        "bad = [m for m in sys.modules if m.split('.')[0] in ('scipy', 'agents')]; "
        "assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_cli_truth(tmp_path, capsys):
    import json

    from agents.cli import main

    out = tmp_path / "p.json"
    assert main(["truth", "planar", "--alpha", "2", "--t-end", "600", "--n-points", "3", "--out", str(out)]) == 0
    data = json.loads(out.read_text())
    direct = simulate_planar(P, math.pi, 0.0015, [0.0, 300.0, 600.0], 2.0)
    np.testing.assert_allclose(data["result"]["theta"], direct.theta, atol=1e-12)
    assert data["command"].startswith("lorentz-gym truth planar")
    out3 = tmp_path / "s.json"
    args = ["truth", "spatial", "--dipole-tilt", "0", "--t-end", "600", "--n-points", "3", "--out", str(out3)]
    assert main(args) == 0
    assert max(abs(x) for x in json.loads(out3.read_text())["result"]["out_of_plane"]) < 1e-12
    capsys.readouterr()
    assert main(["truth", "planar", "--eccentricity", "1.5", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "eccentricity" in err and err.count("\n") == 1
    assert main(["truth", "spatial", "--params", '{"r0": -1}', "--out", str(out)]) == 2
    capsys.readouterr()
    for bad in ("{r0: 1}", "[1]"):
        assert main(["truth", "spatial", "--params", bad, "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert "--params must be 'paper', 'physical' or a JSON object" in err and err.count("\n") == 1
    assert main(["truth", "charges", "--radius", "-1"]) == 2
