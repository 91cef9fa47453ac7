"""LorentzDumbbell3D-v0 (lorentz_gym.spatial, lorentz_gym.spatial_env): the 3-D plant and its env."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest

import lorentz_gym
from lorentz_gym.physics import SatelliteParams
from lorentz_gym.spatial import (
    SpatialConfig,
    advance_spatial,
    body_initial_state,
    dipole_axis,
    dipole_field,
    invariants,
    project,
)
from lorentz_gym.spatial_env import LorentzDumbbell3DEnv

ENV_ID = lorentz_gym.SPATIAL_ENV_ID
P = SatelliteParams()
PHYS = SatelliteParams.physical()
W0 = P.omega0
T = P.orbital_period
ACTION_TYPES = ("continuous", "discrete")


def _wrap(x: float) -> float:
    return (x + math.pi) % (2.0 * math.pi) - math.pi


# -- zero tilt is the planar model ---------------------------------------------------------------------
@pytest.mark.parametrize("action_type", ACTION_TYPES)
def test_zero_tilt_reproduces_v0_with_the_physical_relative_speed(action_type):
    e3 = gym.make(ENV_ID, params=PHYS, dipole_tilt=0.0, action_type=action_type).unwrapped
    v0 = gym.make("LorentzPendulum-v0", params=PHYS, action_type=action_type).unwrapped
    rng = np.random.default_rng(7)
    e3.action_space.seed(3)
    for _ in range(3):
        opts = {"theta": rng.uniform(0.0, 2 * math.pi), "theta_dot": rng.uniform(-2.0, 2.0) * W0, "target": 1.0}
        o3, i3 = e3.reset(seed=1, options={**opts, "dipole_longitude": rng.uniform(0.0, 7.0)})
        ov, iv = v0.reset(seed=1, options=opts)
        np.testing.assert_allclose(o3, ov, atol=1e-6)
        for _ in range(100):
            action = e3.action_space.sample()
            o3, r3, te3, _, i3 = e3.step(action)
            ov, rv, tev, _, iv = v0.step(action)
            assert abs(i3["out_of_plane"]) <= 1e-9 and abs(i3["out_of_plane_rate"]) <= 1e-9 * W0
            if te3 or tev:
                break
        # after 100 steps: measured <= 1.7e-9 rad (both are RK4 with 4 substeps of 7.5 s)
        assert abs(_wrap(i3["theta"] - iv["theta"])) <= 1e-6
        assert abs(i3["theta_dot"] - iv["theta_dot"]) <= 1e-6 * W0
        assert te3 == tev and i3["is_success"] == iv["is_success"] and i3["in_bounds"]
        assert r3 == pytest.approx(rv, abs=1e-4)
        np.testing.assert_allclose(o3, ov, atol=1e-5)
        assert i3["q_over_m"] == pytest.approx(iv["q_over_m"], rel=1e-12)


# -- the dynamics -----------------------------------------------------------------------------------------
def _consts(**kwargs):
    return SpatialConfig.from_kwargs(**kwargs).consts()


def _jacobi(body, t, c) -> float:
    """The attitude's Jacobi integral in the orbit frame (s^-2): the 3-D form of v0's J at alpha = 0 (+ const).

    ``1/2 (cos^2 beta theta'^2 + beta'^2) - 3/2 n^2 cos^2 beta cos^2 theta - 1/2 n^2 cos^2 beta``; conserved
    at zero charge on a circular orbit up to terms of order (a / r0)^2.
    """
    n2 = c.mu / c.r0**3
    th, thd, be, bed = project(body, t, 0.0, 0.0, c)
    cb2 = math.cos(be) ** 2
    return 0.5 * (thd * thd * cb2 + bed * bed) - 1.5 * n2 * cb2 * math.cos(th) ** 2 - 0.5 * n2 * cb2


def test_gravity_only_conserves_energy_and_angular_momentum():
    c = _consts(dipole_tilt=9.5)
    body = body_initial_state(2.0, 1.5 * W0, 0.3, 0.4 * W0, c)
    e0, h0 = invariants(body, c)
    j0 = _jacobi(body, 0.0, c)
    t = 0.0
    worst_e = worst_h = worst_j = beta_max = 0.0
    for _ in range(400):  # 2.1 orbits
        body, t = advance_spatial(body, t, 0.0, 1.0, c)
        e, h = invariants(body, c)
        worst_e = max(worst_e, abs(e / e0 - 1.0))
        worst_h = max(worst_h, float(np.linalg.norm(np.subtract(h, h0)) / np.linalg.norm(h0)))
        worst_j = max(worst_j, abs(_jacobi(body, t, c) - j0) / P.R)
        beta_max = max(beta_max, abs(project(body, t, 0.0, 0.0, c)[2]))
    # the orbit dominates the total energy and angular momentum (measured 1.4e-11 and 7e-12 relative) ...
    assert worst_e < 1e-10 and worst_h < 1e-10
    # ... so the attitude's own integral is checked too: measured 4.5e-9 R (RK4 at 7.5 s; 2.3e-10 at 3.75 s)
    assert worst_j < 2e-8
    assert beta_max > 0.35  # the rod did swing out of the plane (it starts at 0.3 rad, moving out)
    assert math.sqrt(sum(u * u for u in body[6:9])) == pytest.approx(1.0, abs=1e-14)


def test_attitude_energy_at_zero_charge_and_static_charged_field():
    # a static tilted field (omega_earth = 0) does no work on the charges: the total energy stays,
    # and the rotational part moves (the field acts)
    still = SatelliteParams(omega_earth=0.0)
    c = _consts(dipole_tilt=9.5, params=still)
    body0 = body_initial_state(2.0, 0.5 * W0, 0.1, 0.0, c)
    e0, _ = invariants(body0, c)
    drift, beta = {}, {}
    for alpha in (0.0, 3.0):
        body, t = body0, 0.0
        for _ in range(200):
            body, t = advance_spatial(body, t, alpha, 0.5, c)
        drift[alpha] = invariants(body, c)[0] - e0  # J/kg; the orbit's RK4 drift, 4e-4 J/kg at 7.5 s steps
        beta[alpha] = project(body, t, alpha, 0.5, c)[2]
    # the charged run drifts as the uncharged one (measured within 1e-7 J/kg, the rounding of |e| ~ 6e7 J/kg);
    # a Lorentz force with a part along the velocity would do ~1e2 J/kg of work here
    assert abs(drift[3.0] - drift[0.0]) < 1e-6
    assert abs(beta[3.0] - beta[0.0]) > 0.05  # the field did act


@pytest.mark.parametrize("tilt_deg,lon", [(0.0, 0.0), (9.5, 0.3), (11.5, 4.0), (60.0, 2.0)])
def test_field_is_the_dipole_formula(tilt_deg, lon):
    psi = math.radians(tilt_deg)
    rng = np.random.default_rng(int(tilt_deg * 10))
    mu0_over_4pi = 1e-7
    moment = P.B0 / mu0_over_4pi  # A m^2 (negative: the moment points along -n)
    for t in (0.0, 1234.5):
        axis = dipole_axis(t, math.sin(psi), math.cos(psi), lon, P.omega_earth)
        m = abs(moment) * -np.array(
            [math.sin(psi) * math.cos(lon + P.omega_earth * t), math.sin(psi) * math.sin(lon + P.omega_earth * t),
             math.cos(psi)]
        )  # fmt: skip
        for _ in range(4):
            r = rng.normal(size=3) * 7.0e6
            rn = np.linalg.norm(r)
            rh = r / rn
            expected = mu0_over_4pi * (3.0 * np.dot(m, rh) * rh - m) / rn**3
            np.testing.assert_allclose(dipole_field(*r, axis, P.B0), expected, rtol=1e-12, atol=1e-20)
    # at zero tilt, in the equatorial plane: -(B0 / r^3) z, northward, 2.43e-5 T at r0
    b = dipole_field(P.r0, 0.0, 0.0, (0.0, 0.0, 1.0), P.B0)
    assert b[0] == b[1] == 0.0 and b[2] == pytest.approx(-P.B0 / P.r0**3, rel=1e-15)
    assert b[2] == pytest.approx(2.43e-5, rel=1e-2)


def test_reset_options_set_the_state_exactly():
    env = gym.make(ENV_ID).unwrapped
    opts = {"theta": 2.0, "theta_dot": 0.3 * W0, "target": 1.0, "out_of_plane": 0.2, "out_of_plane_rate": -0.1 * W0}
    _, info = env.reset(seed=0, options={**opts, "dipole_longitude": 1.5})
    assert info["theta"] == 2.0 and info["theta_dot"] == 0.3 * W0 and info["target"] == 1.0
    assert info["out_of_plane"] == 0.2 and info["out_of_plane_rate"] == -0.1 * W0
    assert info["dipole_longitude"] == 1.5
    # the body agrees with the options (its projection)
    th, thd, be, bed = project(env._state.body, 0.0, 0.0, 1.5, env._spatial_consts)
    assert (th, be) == pytest.approx((2.0, 0.2), abs=1e-14)
    assert thd == pytest.approx(0.3 * W0, abs=1e-15) and bed == pytest.approx(-0.1 * W0, abs=1e-15)


def test_out_of_plane_grows_from_the_paper_start_at_tilt():
    env = gym.make(ENV_ID, dipole_tilt=9.4).unwrapped
    env.reset(seed=0, options={"theta": math.pi, "theta_dot": 0.0015, "target": 0.0, "dipole_longitude": 0.0})
    full = np.array([1.0], dtype=np.float32)  # alpha = 3
    betas = [env.step(full)[4]["out_of_plane"] for _ in range(190)]  # one orbit
    # tens of degrees within one orbit (issue 16; the DOP853 truth model gives 56 deg)
    assert 40.0 < math.degrees(max(map(abs, betas))) < 70.0
    env.reset(seed=0, options={"theta": math.pi, "theta_dot": 0.0015, "dipole_longitude": 0.0})
    zero = np.array([0.0], dtype=np.float32)
    assert max(abs(env.step(zero)[4]["out_of_plane"]) for _ in range(190)) < 1e-12  # no charge, no torque


# -- an independent 3-D simulation (scipy DOP853) -------------------------------------------------------------
@pytest.mark.parametrize("tilt", [9.5, 11.5])
def test_matches_the_dop853_truth_model_from_reset_states(tilt):
    truth_spatial = pytest.importorskip("agents.truth_spatial")
    env = gym.make(ENV_ID, dipole_tilt=tilt, action_type="discrete").unwrapped
    opts = {"theta": 2.5, "theta_dot": 0.4 * W0, "target": 1.0, "out_of_plane": 0.15, "out_of_plane_rate": 0.2 * W0}
    _, info = env.reset(seed=0, options={**opts, "dipole_longitude": 2.0})
    rng = np.random.default_rng(11)
    actions = rng.integers(0, 7, size=120)
    rows = [info]
    for a in actions:
        rows.append(env.step(int(a))[4])
        assert not rows[-1]["time"] > 0 or math.isfinite(rows[-1]["theta_dot"])
    alphas = [env.config.alpha_levels[a] for a in actions]
    t = np.array([r["time"] for r in rows])
    s = truth_spatial.simulate_spatial(
        P, 2.5, 0.4 * W0, t, alphas, dt=env.config.dt, dipole_tilt=tilt, dipole_longitude=2.0,
        out_of_plane0=0.15, out_of_plane_rate0=0.2 * W0,
    )  # fmt: skip
    theta = np.array([r["theta"] for r in rows])
    d_theta = np.abs((theta - s.theta + math.pi) % (2 * math.pi) - math.pi)
    beta = np.array([r["out_of_plane"] for r in rows])
    assert np.ptp(s.out_of_plane) > 0.1  # the out-of-plane motion is large, so the check means something
    assert d_theta.max() <= 1e-6  # measured 2.4e-7 rad over one orbit at alpha = 3
    assert np.abs(beta - s.out_of_plane).max() <= 1e-6
    # rates: the truth model takes the rate of a sample at a switch with the next segment's alpha (the
    # frame's tiny Lorentz acceleration); compare away from the ends of segments' effect: loose bound
    rates = np.array([r["theta_dot"] for r in rows])
    assert np.abs(rates - s.theta_dot).max() <= 1e-5 * W0
    b_rates = np.array([r["out_of_plane_rate"] for r in rows])
    assert np.abs(b_rates - s.out_of_plane_rate).max() <= 1e-5 * W0


# -- the env's API ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("action_type", ACTION_TYPES)
def test_gymnasium_check_env(action_type):
    from gymnasium.utils.env_checker import check_env

    env = gym.make(ENV_ID, action_type=action_type, render_mode="rgb_array").unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env)


@pytest.mark.parametrize("action_type", ACTION_TYPES)
def test_sb3_check_env_and_pickle(action_type):
    import pickle

    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    env = LorentzDumbbell3DEnv(action_type=action_type, dipole_tilt=11.5)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_checker.check_env(env, warn=True)
    env.reset(seed=3)
    twin = pickle.loads(pickle.dumps(env))
    a = env.action_space.sample()
    np.testing.assert_array_equal(env.step(a)[0], twin.step(a)[0])


@pytest.mark.parametrize("action_type", ACTION_TYPES)
def test_spaces_are_v0s_and_seeding_is_reproducible(action_type):
    env = gym.make(ENV_ID, action_type=action_type)
    v0 = gym.make("LorentzPendulum-v0", action_type=action_type)
    assert env.observation_space == v0.observation_space and env.action_space == v0.action_space
    assert env.spec.max_episode_steps == 400 and env.unwrapped.dipole_tilt == 9.5
    o1, i1 = env.reset(seed=5)
    o2, i2 = env.reset(seed=5)
    ov, iv = v0.reset(seed=5)
    np.testing.assert_array_equal(o1, o2)
    assert i1["dipole_longitude"] == i2["dipole_longitude"]
    assert (i1["theta"], i1["theta_dot"], i1["target"]) == (iv["theta"], iv["theta_dot"], iv["target"])  # v0's draws
    assert env.reset(seed=6)[1]["dipole_longitude"] != i1["dipole_longitude"]
    assert 0.0 <= i1["dipole_longitude"] < 2.0 * math.pi


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"dipole_tilt": -1.0}, "dipole_tilt"),
        ({"dipole_tilt": 91.0}, "dipole_tilt"),
        ({"dipole_tilt": float("nan")}, "dipole_tilt"),
        ({"dipole_tilt": "9.5"}, "dipole_tilt"),
        ({"out_of_plane_bound": 0.0}, "out_of_plane_bound"),
        ({"out_of_plane_bound": -5.0}, "out_of_plane_bound"),
        ({"out_of_plane_bound": 91.0}, "out_of_plane_bound"),
        ({"out_of_plane_bound": float("inf")}, "out_of_plane_bound"),
        ({"dt": -1.0}, "dt"),
        ({"backend": "numba"}, "backend"),
        ({"eccentricity": 0.1}, "eccentricity"),
        ({"charge_time_constant": 10.0}, "charge_time_constant"),  # no charge lag in the 3-D plant
    ],
)
def test_bad_arguments_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        LorentzDumbbell3DEnv(**kwargs)


@pytest.mark.parametrize(
    "options,match",
    [
        ({"out_of_plane": 2.0}, "out_of_plane"),
        ({"out_of_plane": -math.pi / 2}, "out_of_plane"),
        ({"out_of_plane_rate": float("nan")}, "out_of_plane_rate"),
        ({"dipole_longitude": float("inf")}, "dipole_longitude"),
        ({"theta": "x"}, "theta"),
        ({"true_anomaly": 1.0}, "true_anomaly"),
    ],
)
def test_bad_reset_options_raise(options, match):
    env = LorentzDumbbell3DEnv()
    with pytest.raises(ValueError, match=match):
        env.reset(options=options)


def test_step_before_reset_raises():
    with pytest.raises(gym.error.ResetNeeded):
        LorentzDumbbell3DEnv().step(np.array([0.0], dtype=np.float32))


def test_success_needs_the_out_of_plane_bound():
    opts = {"theta": 1.0, "theta_dot": 0.0, "target": 1.0, "out_of_plane": math.radians(5.0)}
    loose = gym.make(ENV_ID, out_of_plane_bound=10.0).unwrapped
    tight = gym.make(ENV_ID, out_of_plane_bound=4.0).unwrapped
    _, i_loose = loose.reset(seed=0, options=opts)
    _, i_tight = tight.reset(seed=0, options=opts)
    assert i_loose["distance"] == i_tight["distance"] == 0.0
    assert i_loose["in_bounds"] and i_loose["is_success"]
    assert not i_tight["in_bounds"] and not i_tight["is_success"]


# -- policies and the evaluator ---------------------------------------------------------------------------
def _policy_pairs():
    from agents.learned import ALGOS
    from agents.policies import POLICY_NAMES

    for name in POLICY_NAMES:
        for action_type in ACTION_TYPES:
            if name in ALGOS and action_type not in ALGOS[name]:
                continue
            yield name, action_type


@pytest.mark.parametrize("name,action_type", list(_policy_pairs()))
def test_every_policy_steps_the_3d_env(name, action_type):
    from agents.policies import make_policy

    env = gym.make(ENV_ID, action_type=action_type, target=5.0 * math.pi / 3.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # a learned agent may note a setting differs
        policy = make_policy(name, env)
    obs, _ = env.reset(seed=0, options={"theta": math.pi, "theta_dot": 0.0015})
    state, start = None, np.array([True])
    for _ in range(3):
        action, state = policy.predict(obs, state=state, episode_start=start, deterministic=True)
        start = np.array([False])
        obs, _, _, _, info = env.step(action)
        assert env.observation_space.contains(obs)
        assert math.isfinite(info["out_of_plane"])


def test_capture_step_counts_only_steps_in_bounds():
    from agents.scoring import capture_step, is_success

    d = [1.0, 0.01, 0.01, 0.01, 0.01]
    assert capture_step(d, 0.05) == 1
    assert capture_step(d, 0.05, [True, True, False, True, True]) == 3
    assert capture_step(d, 0.05, [True, True, True, True, False]) is None
    assert not is_success(d, False, 0.05, [True] * 4 + [False])
    with pytest.raises(ValueError, match="in_bounds"):
        capture_step(d, 0.05, [True, True])


def test_evaluator_rolls_out_the_3d_env_with_the_bound():
    from agents.evaluate import evaluate
    from agents.scenarios import load_scenarios

    scenarios = load_scenarios("quick")[:4]
    kw = {"dipole_tilt": 9.5}
    doc, eps = evaluate("energy-switching", scenarios, kw, optimal=False, env_id=ENV_ID, keep_trajectories=True)
    doc_loose, eps_loose = evaluate(
        "energy-switching", scenarios, {**kw, "out_of_plane_bound": 90.0}, optimal=False, env_id=ENV_ID
    )
    assert doc["env_id"] == ENV_ID and doc["env_kwargs"] == kw
    for e, loose in zip(eps, eps_loose, strict=True):
        beta = np.abs(e.trajectory["out_of_plane"])
        assert beta.shape == e.trajectory["distance"].shape
        # the same motion; the bound decides only the success
        assert e.final_distance == loose.final_distance
        if e.success:
            assert loose.success and np.all(beta[int(round(e.capture_time_s / 30.0)) :] <= math.radians(10.0))
        if loose.success and beta[-1] > math.radians(10.0):
            assert not e.success
    with pytest.raises(ValueError, match="vector"):
        evaluate("energy-switching", scenarios, kw, optimal=False, env_id=ENV_ID, rollout="vector")


def test_cli_evaluate_on_the_3d_env(tmp_path, capsys):
    import json

    from agents.cli import console

    out = tmp_path / "r.json"
    argv = ["evaluate", "--env", ENV_ID, "--policy", "paper-switching", "--n", "2", "--no-optimal", "--no-progress"]
    assert console([*argv, "--env-kwargs", '{"dipole_tilt": 2.0}', "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["env_id"] == ENV_ID and doc["env_kwargs"]["dipole_tilt"] == 2.0 and len(doc["episodes"]) == 2
    capsys.readouterr()
    assert console([*argv, "--env-kwargs", '{"dipole_tilt": 100}', "--out", str(tmp_path / "x.json")]) == 2
    err = capsys.readouterr().err
    assert "dipole_tilt" in err and "Traceback" not in err
    # v0 does not take the 3-D kwargs
    v0 = ["evaluate", "--policy", "paper-switching", "--n", "1", "--no-progress", "--out", str(tmp_path / "y.json")]
    assert console([*v0, "--env-kwargs", '{"dipole_tilt": 2.0}']) == 2
    assert "dipole_tilt" in capsys.readouterr().err


def test_out_of_plane_period_at_a_hold_equilibrium_is_one_orbit():
    # linearized: beta'' = -(n^2 (1 + 3 cos^2 theta) + alpha R cos theta) beta, = -n^2 beta at alpha* = -2 cos theta*
    env = gym.make(ENV_ID, dipole_tilt=0.0, params=PHYS).unwrapped
    for theta, alpha, period in ((math.pi, 2.0, 1.0), (0.0, 0.0, 0.5)):
        env.reset(seed=0, options={"theta": theta, "theta_dot": 0.0, "target": theta, "out_of_plane": 1e-3})
        t, b = [0.0], [1e-3]
        for _ in range(200):
            info = env.step(np.array([alpha / 3.0], dtype=np.float32))[4]
            t.append(info["time"])
            b.append(info["out_of_plane"])
        t, b = np.array(t), np.array(b)
        i = np.flatnonzero(np.sign(b[1:]) != np.sign(b[:-1]))[:2]
        crossings = t[i] - b[i] * (t[i + 1] - t[i]) / (b[i + 1] - b[i])
        assert 2.0 * np.diff(crossings)[0] / PHYS.orbital_period == pytest.approx(period, rel=2e-3)
        assert np.max(np.abs(b)) == pytest.approx(1e-3, rel=1e-3)  # linear, undamped


def test_sim_to_real_benchmark_writes_its_tables(tmp_path):
    import json

    from _benchmark_scripts import load_benchmark

    from agents.scenarios import load_scenarios, scenarios_to_json

    mod = load_benchmark("sim_to_real")
    suite = tmp_path / "two.json"
    suite.write_text(json.dumps(scenarios_to_json(load_scenarios("quick")[:2])))
    out = tmp_path / "out"
    assert mod.main(["--scenarios", str(suite), "--policies", "energy-switching", "--out-dir", str(out)]) == 0
    doc = json.loads((out / "sim-to-real.json").read_text())
    assert set(doc["plants"]) == {"planar", "3d-0", "3d-2", "3d-9.5", "3d-11.5"}
    runs = doc["runs"]
    assert len(runs) == 2 * 5  # energy-switching continuous and discrete on five plants
    for r in runs.values():
        assert r["summary"]["episodes"] == 2
        assert r["summary"]["successes"] <= r["summary"]["in_plane_successes"]
    assert runs["energy-switching/continuous/planar"]["summary"]["max_abs_out_of_plane_deg"] is None
    assert runs["energy-switching/continuous/3d-0"]["summary"]["max_abs_out_of_plane_deg"] < 1e-6
    assert all(m["measured_period_orbits"] == pytest.approx(m["predicted_period_orbits"], rel=1e-2)
               for m in doc["mode"]["modes"])  # fmt: skip
    text = (out / "sim-to-real.md").read_text()
    assert "| energy-switching | discrete |" in text and (out / "sim-to-real-episode.png").is_file()
    assert mod.main(["--policies", "nope", "--out-dir", str(out)]) == 2
