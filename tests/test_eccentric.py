"""LorentzPendulumEccentric-v0: truth model, circular limit, energy, validation, options, API, vector parity."""

from __future__ import annotations

import math
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector.utils import batch_space

import lorentz_gym
from lorentz_gym import SatelliteParams, fast
from lorentz_gym.eccentric import ECC_OBS_DIM, MIN_PERIGEE_RADIUS, EccentricConfig
from lorentz_gym.eccentric_env import LorentzPendulumEccentricEnv
from lorentz_gym.eccentric_vector import ECC_INFO_KEYS, LorentzPendulumEccentricVectorEnv

ENV_ID = "LorentzPendulumEccentric-v0"
P = SatelliteParams()
W0 = P.omega0
R = P.R
ACTION_TYPES = ["continuous", "discrete"]
BACKENDS = ["reference"] + (["numba"] if fast.AVAILABLE else [])
# info entries compared relative to their scale (rad/s and s^-2 quantities are tiny in SI)
INFO_SCALE = {"theta_dot": W0, "energy": R, "q_over_m": 1e-5, "time": 1.0, "radius": P.r0}


def _wrap(x: float) -> float:
    return (x + math.pi) % (2.0 * math.pi) - math.pi


def _assert_obs_close(a: np.ndarray, b: np.ndarray) -> None:
    """float32 observations from float64 values that agree to ~1e-15: equal, or one float32 ulp apart."""
    assert a.dtype == b.dtype == np.float32
    np.testing.assert_allclose(a, b, rtol=2.0**-23, atol=1e-10)


def _assert_info_close(info_a: dict, info_b: dict, keys: tuple[str, ...], tol: float = 1e-10) -> None:
    for key in keys:
        if key == "is_success":
            assert bool(info_a[key]) == bool(info_b[key])
        else:
            scale = INFO_SCALE.get(key, 1.0)
            assert abs(info_a[key] - info_b[key]) <= tol * scale, (key, info_a[key], info_b[key])


# -- against the planar rigid-dumbbell truth model ----------------------------------------------
@pytest.mark.parametrize("eccentricity", [0.0, 0.01, 0.05, 0.1])
def test_pitch_matches_the_rigid_dumbbell_after_100_steps(eccentricity):
    pytest.importorskip("scipy")
    from agents.truth_planar import simulate_planar

    rng = np.random.default_rng(int(eccentricity * 1000) + 15)
    env = gym.make(ENV_ID, eccentricity=eccentricity).unwrapped
    dt = env.dt
    for _ in range(3):
        theta0 = rng.uniform(0.0, 2.0 * math.pi)
        theta_dot0 = rng.uniform(-2.0, 2.0) * W0
        nu0 = rng.uniform(0.0, 2.0 * math.pi)
        action = rng.uniform(-1.0, 1.0)
        alpha = env.config.alpha_max * float(np.float32(action))
        env.reset(seed=0, options={"theta": theta0, "theta_dot": theta_dot0, "true_anomaly": nu0})
        for _ in range(100):
            _, _, terminated, _, info = env.step(np.array([action], dtype=np.float32))
            assert not terminated
        truth = simulate_planar(P, theta0, theta_dot0, [100 * dt], alpha, eccentricity=eccentricity, true_anomaly0=nu0)
        assert abs(_wrap(info["theta"] - truth.theta[-1])) <= 1e-6
        assert abs(info["theta_dot"] - truth.theta_dot[-1]) <= 1e-6 * W0
        assert abs(_wrap(info["true_anomaly"] - truth.true_anomaly[-1])) <= 1e-9
        assert abs(info["radius"] - truth.radius[-1]) <= 1e-9 * P.r0


# -- the circular limit is LorentzPendulum-v0 ------------------------------------------------------
@pytest.mark.parametrize("action_type", ACTION_TYPES)
@pytest.mark.parametrize("extra", [{}, {"R_scale": 1.2, "alpha_gain": 0.9, "target": 1.0}])
def test_circle_with_physical_v_rel_reproduces_v0(action_type, extra):
    params = SatelliteParams.physical()
    ecc = gym.make(ENV_ID, eccentricity=0.0, params=params, action_type=action_type, **extra)
    v0 = gym.make("LorentzPendulum-v0", params=params, action_type=action_type, **extra)
    rng = np.random.default_rng(3)
    ecc.action_space.seed(5)
    for _ in range(3):
        opts = {"theta": rng.uniform(0.0, 2.0 * math.pi), "theta_dot": rng.uniform(-2.5, 2.5) * W0}
        o_e, i_e = ecc.reset(seed=1, options={**opts, "true_anomaly": rng.uniform(0.0, 7.0)})
        o_v, i_v = v0.reset(seed=1, options=opts)
        _assert_obs_close(o_e[:8], o_v)
        _assert_info_close(i_e, i_v, lorentz_gym.vector.INFO_KEYS)
        for _ in range(100):
            action = ecc.action_space.sample()
            o_e, r_e, te_e, _, i_e = ecc.step(action)
            o_v, r_v, te_v, _, i_v = v0.step(action)
            _assert_obs_close(o_e[:8], o_v)
            assert abs(r_e - r_v) <= 1e-10 and te_e == te_v
            _assert_info_close(i_e, i_v, lorentz_gym.vector.INFO_KEYS)
            assert i_e["radius"] == pytest.approx(params.r0, rel=1e-15)
            if te_e:
                break


def test_circle_with_paper_v_rel_is_v0_with_alpha_scaled():
    # with the paper's 7112 m/s in eq. 19 the same charge gives alpha_eff = alpha * physical_v_rel / v_rel:
    # the pitch is v0's with that actuator gain (the reward's charge term differs, the motion does not)
    ecc = gym.make(ENV_ID, eccentricity=0.0, action_type="discrete").unwrapped
    v0 = gym.make("LorentzPendulum-v0", action_type="discrete", alpha_gain=P.physical_v_rel / P.v_rel).unwrapped
    opts = {"theta": 1.0, "theta_dot": 0.3 * W0, "target": 2.0}
    ecc.reset(seed=0, options={**opts, "true_anomaly": 4.0})
    v0.reset(seed=0, options=opts)
    for k in range(100):
        i_e = ecc.step(k % 7)[4]
        i_v = v0.step(k % 7)[4]
        assert abs(_wrap(i_e["theta"] - i_v["theta"])) <= 1e-10
        assert abs(i_e["theta_dot"] - i_v["theta_dot"]) <= 1e-10 * W0
        assert i_e["q_over_m"] == pytest.approx(i_v["q_over_m"] * P.v_rel / P.physical_v_rel, rel=1e-12)


# -- energy --------------------------------------------------------------------------------------
def _energy_trace(eccentricity: float, params: SatelliteParams, steps: int = 200) -> np.ndarray:
    env = gym.make(ENV_ID, eccentricity=eccentricity, params=params).unwrapped
    env.reset(seed=0, options={"theta": 2.0, "theta_dot": 0.5 * W0, "true_anomaly": 0.3})
    action = np.array([0.5], dtype=np.float32)
    return np.array([env.step(action)[4]["energy"] for _ in range(steps)])


def test_energy_conserved_on_the_circle_only():
    params = SatelliteParams.physical()
    circle = _energy_trace(0.0, params)
    assert np.ptp(circle) <= 1e-9 * R
    for e in (0.01, 0.05):
        ellipse = _energy_trace(e, params)
        assert np.ptp(ellipse) >= 1e-3 * R, e


# -- validation ---------------------------------------------------------------------------------
@pytest.mark.parametrize("bad", [-0.01, 1.0, 1.5, float("nan"), float("inf"), "0.1", True, None, [0.1]])
def test_bad_eccentricity_raises(bad):
    with pytest.raises(ValueError, match="eccentricity"):
        gym.make(ENV_ID, eccentricity=bad)
    with pytest.raises(ValueError, match="eccentricity"):
        LorentzPendulumEccentricVectorEnv(2, eccentricity=bad)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"params": {"r0": 6.45e6}}, "perigee"),
        ({"params": {"r0": 6.0e6}, "eccentricity": 0.0}, "perigee"),
        ({"params": {"mu": -1.0}}, "mu"),
        ({"dt": 1200.0, "substeps": 1}, "dt / substeps"),
        ({"alpha_max": -1.0}, "alpha_max"),
        ({"orbit": 1}, "unknown env argument"),
        ({"backend": "fast"}, "backend"),
    ],
)
def test_bad_orbit_and_env_arguments_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make(ENV_ID, **kwargs)


def test_rk4_step_check_uses_the_perigee_speed():
    # v0 accepts this step; at e = 0.9 the along-track relative speed at perigee is 1.4 x v_rel
    kwargs = {"dt": 320.0, "substeps": 1, "alpha_max": 3.0}
    lorentz_gym.EnvConfig(**kwargs)
    EccentricConfig.from_kwargs(eccentricity=0.0, **kwargs)
    with pytest.raises(ValueError, match="perigee"):
        EccentricConfig.from_kwargs(eccentricity=0.9, **kwargs)


def test_lowest_perigee_is_accepted():
    env = gym.make(ENV_ID, params={"r0": MIN_PERIGEE_RADIUS}, eccentricity=0.1)
    env.reset(seed=0)
    env.step(env.action_space.sample())


# -- the true_anomaly reset option ------------------------------------------------------------------
def test_true_anomaly_option_sets_the_phase():
    env = gym.make(ENV_ID, eccentricity=0.1)
    obs, info = env.reset(seed=0, options={"true_anomaly": 7.0})
    nu = 7.0 - 2.0 * math.pi
    assert info["true_anomaly"] == pytest.approx(nu, abs=1e-15)
    assert info["radius"] == pytest.approx(P.r0 * 1.1 / (1.0 + 0.1 * math.cos(nu)), rel=1e-14)
    np.testing.assert_allclose(obs[8:], np.float32([math.cos(nu), math.sin(nu)]))
    _, info = env.reset(seed=0, options={"true_anomaly": -1e-300})
    assert info["true_anomaly"] == 0.0
    # drawn U[0, 2pi) when absent, from the seed
    draws = np.array([env.reset(seed=s)[1]["true_anomaly"] for s in range(200)])
    assert draws.min() >= 0.0 and draws.max() < 2.0 * math.pi and np.ptp(draws) > 5.0
    assert env.reset(seed=3)[1]["true_anomaly"] == env.reset(seed=3)[1]["true_anomaly"]


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), "1.0", True, [1.0], None, 1j])
def test_bad_true_anomaly_option_raises(bad):
    env = gym.make(ENV_ID)
    with pytest.raises(ValueError, match="true_anomaly"):
        env.reset(options={"true_anomaly": bad})
    venv = gym.make_vec(ENV_ID, num_envs=2)
    with pytest.raises(ValueError, match="true_anomaly"):
        venv.reset(options=[{"true_anomaly": bad}, None])
    if not isinstance(bad, list):
        with pytest.raises(ValueError, match="true_anomaly"):
            venv.reset(options={"true_anomaly": bad})


def test_unknown_option_and_bad_vector_shapes_raise():
    with pytest.raises(ValueError, match="unknown reset option"):
        gym.make(ENV_ID).reset(options={"nu": 1.0})
    venv = gym.make_vec(ENV_ID, num_envs=3)
    with pytest.raises(ValueError, match="true_anomaly"):
        venv.reset(options={"true_anomaly": [1.0, 2.0]})
    with pytest.raises(ValueError, match="true_anomaly"):
        venv.reset(options={"true_anomaly": [1.0, np.nan, 2.0]})


def test_vector_true_anomaly_option_forms():
    venv = gym.make_vec(ENV_ID, num_envs=3)
    _, info = venv.reset(seed=0, options={"true_anomaly": 1.5})
    np.testing.assert_array_equal(info["true_anomaly"], [1.5, 1.5, 1.5])
    _, info = venv.reset(seed=0, options={"true_anomaly": np.array([0.5, 7.0, 2.0]), "theta": 1.0})
    np.testing.assert_allclose(info["true_anomaly"], [0.5, 7.0 - 2.0 * math.pi, 2.0], atol=1e-15)
    _, info = venv.reset(seed=0, options=[{"true_anomaly": 0.25}, None, {"theta": 1.0}])
    assert info["true_anomaly"][0] == 0.25
    drawn = gym.make(ENV_ID).reset(seed=1)[1]["true_anomaly"]
    assert info["true_anomaly"][1] == drawn  # sub-env 1 seeded with 0 + 1, drawn as the single env does
    mask = np.array([False, True, False])
    before = venv.unwrapped.true_anomaly.copy()
    _, info = venv.reset(options={"true_anomaly": 3.0, "reset_mask": mask})
    assert info["true_anomaly"][1] == 3.0 and venv.unwrapped.true_anomaly[1] == 3.0
    np.testing.assert_array_equal(venv.unwrapped.true_anomaly[~mask], before[~mask])


# -- API conformance ----------------------------------------------------------------------------
@pytest.mark.parametrize("action_type", ACTION_TYPES)
def test_gymnasium_check_env(action_type):
    from gymnasium.utils.env_checker import check_env

    env = gym.make(ENV_ID, action_type=action_type, render_mode="rgb_array").unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env)


@pytest.mark.parametrize("action_type", ACTION_TYPES)
def test_sb3_check_env(action_type):
    from stable_baselines3.common.env_checker import check_env

    env = LorentzPendulumEccentricEnv(action_type=action_type, eccentricity=0.1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, warn=True)


def test_registration_spaces_and_defaults():
    env = gym.make(ENV_ID)
    assert env.unwrapped.eccentricity == 0.05
    assert env.spec.max_episode_steps == 400
    assert env.observation_space.shape == (ECC_OBS_DIM,) == (10,)
    assert isinstance(gym.make("LorentzPendulumEccentricDiscrete-v0").action_space, gym.spaces.Discrete)
    assert env.unwrapped.eccentric_config.to_kwargs()["eccentricity"] == 0.05
    # alpha = 1 is |q/m| = 3.15e-5 C/kg at the default params, as in v0
    env.reset(seed=0)
    info = gym.make(ENV_ID, action_type="discrete").unwrapped
    info.reset(seed=0)
    q = info.step(4)[4]["q_over_m"]  # level +1
    assert abs(q) == pytest.approx(3.15e-5, rel=2e-3)


@pytest.mark.parametrize("action_type", ACTION_TYPES)
def test_same_seed_same_trajectory_and_pickle(action_type):
    def run(env: gym.Env) -> list:
        env.action_space.seed(0)
        out = [env.reset(seed=11)[0]]
        out += [env.step(env.action_space.sample())[0] for _ in range(20)]
        return out

    env = gym.make(ENV_ID, action_type=action_type, obs_noise=0.01)
    a, b = run(env), run(env)
    np.testing.assert_array_equal(np.array(a), np.array(b))
    raw = env.unwrapped
    raw.reset(seed=2)
    clone = pickle.loads(pickle.dumps(raw))
    action = raw.action_space.sample()
    np.testing.assert_array_equal(clone.step(action)[0], raw.step(action)[0])


# -- vector env and SB3 adapter --------------------------------------------------------------------
@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("action_type", ACTION_TYPES)
@pytest.mark.parametrize("extra", [{}, {"obs_noise": 0.02, "R_scale": 1.1, "target": 2.0, "eccentricity": 0.1}])
def test_vector_parity_with_single_envs(backend, action_type, extra):
    # the vector env (either path) against reference single envs
    n, steps, max_steps, seed = 6, 70, 25, 21
    rng = np.random.default_rng(seed)
    opts = {
        "theta": rng.uniform(-2.0 * math.pi, 4.0 * math.pi, n),
        "theta_dot": rng.uniform(-7.0, 7.0, n) * W0,
        "true_anomaly": rng.uniform(-2.0, 8.0, n),
    }
    venv = gym.make_vec(
        ENV_ID, num_envs=n, max_episode_steps=max_steps, action_type=action_type, backend=backend, **extra
    )
    singles = [gym.make(ENV_ID, max_episode_steps=max_steps, action_type=action_type, **extra) for _ in range(n)]
    obs_v, info_v = venv.reset(seed=seed, options=opts)
    for i, env in enumerate(singles):
        o, info = env.reset(seed=seed + i, options={k: float(v[i]) for k, v in opts.items()})
        _assert_obs_close(obs_v[i], o)
        _assert_info_close({k: info_v[k][i] for k in ECC_INFO_KEYS}, info, ECC_INFO_KEYS)
    aspace = batch_space(singles[0].action_space, n)
    aspace.seed(seed)
    done = np.zeros(n, dtype=bool)
    ends = 0
    for _ in range(steps):
        actions = aspace.sample()
        obs_v, rew_v, term_v, trunc_v, info_v = venv.step(actions)
        for key in ECC_INFO_KEYS:
            assert info_v["_" + key].all()
        for i, env in enumerate(singles):
            if done[i]:
                o, info = env.reset()
                r, te, tr = 0.0, False, False
            else:
                o, r, te, tr, info = env.step(actions[i])
            _assert_obs_close(obs_v[i], o)
            assert abs(rew_v[i] - r) <= 1e-10
            assert bool(term_v[i]) == te and bool(trunc_v[i]) == tr
            _assert_info_close({k: info_v[k][i] for k in ECC_INFO_KEYS}, info, ECC_INFO_KEYS)
            done[i] = te or tr
        ends += int((term_v | trunc_v).sum())
    assert ends > n  # the comparison covered episode ends and the autoresets after them


@pytest.mark.parametrize("backend", BACKENDS)
def test_vector_pickle(backend):
    venv = LorentzPendulumEccentricVectorEnv(3, eccentricity=0.02, backend=backend)
    venv.reset(seed=0)
    clone = pickle.loads(pickle.dumps(venv))
    actions = venv.action_space.sample()
    np.testing.assert_array_equal(clone.step(actions)[0], venv.step(actions)[0])


def test_backend_vocabulary():
    assert gym.make(ENV_ID).unwrapped.backend == "reference"
    assert gym.make(ENV_ID, backend="auto").unwrapped.backend == "reference"
    assert gym.make_vec(ENV_ID, num_envs=2).unwrapped.backend == "reference"
    with pytest.warns(DeprecationWarning):
        assert gym.make(ENV_ID, backend="python").unwrapped.backend == "reference"
    for bad in ("fast", None, 1):
        with pytest.raises(ValueError, match="backend"):
            LorentzPendulumEccentricVectorEnv(2, backend=bad)


@pytest.mark.skipif(not fast.AVAILABLE, reason="needs numba (the fast extra)")
@pytest.mark.parametrize("action_type", ACTION_TYPES)
def test_single_numba_backend_matches_reference(action_type):
    envs = [gym.make(ENV_ID, action_type=action_type, eccentricity=0.1, backend=b) for b in ("reference", "numba")]
    envs[0].action_space.seed(8)
    obs = [env.reset(seed=8, options={"theta_dot": 2.5 * W0})[0] for env in envs]
    _assert_obs_close(obs[1], obs[0])
    for _ in range(150):
        action = envs[0].action_space.sample()
        (o_r, r_r, te_r, tr_r, i_r), (o_n, r_n, te_n, tr_n, i_n) = (env.step(action) for env in envs)
        _assert_obs_close(o_n, o_r)
        assert abs(r_n - r_r) <= 1e-12 and (te_n, tr_n) == (te_r, tr_r)
        _assert_info_close(i_n, i_r, ECC_INFO_KEYS, tol=1e-12)
        assert type(i_n["theta"]) is float and type(i_n["is_success"]) is bool
        if te_r or tr_r:
            obs = [env.reset()[0] for env in envs]
            _assert_obs_close(obs[1], obs[0])


def test_sb3_adapter():
    pytest.importorskip("stable_baselines3")
    env = lorentz_gym.make_sb3_eccentric_vec_env(3, seed=4, max_episode_steps=5, eccentricity=0.1)
    obs = env.reset()
    assert obs.shape == (3, ECC_OBS_DIM)
    assert "true_anomaly" in env.reset_infos[0]
    for _ in range(5):
        obs, rewards, dones, infos = env.step(np.zeros((3, 1), dtype=np.float32))
    assert dones.all() and all(info["TimeLimit.truncated"] for info in infos)
    assert all(info["terminal_observation"].shape == (ECC_OBS_DIM,) for info in infos)
    assert all(0.0 <= info["true_anomaly"] < 2.0 * math.pi and info["radius"] > P.r0 * 0.99 for info in infos)
    nus = env.get_attr("true_anomaly")
    assert len(nus) == 3 and nus[0] == float(env.venv.true_anomaly[0])
    env.set_attr("true_anomaly", 1.0, indices=[1])
    assert env.get_attr("true_anomaly", indices=[1]) == [1.0]
    with pytest.raises(ValueError, match="LorentzPendulumEccentricVectorEnv"):
        from lorentz_gym.eccentric_sb3 import LorentzEccentricSB3VecEnv

        LorentzEccentricSB3VecEnv(gym.make_vec("LorentzPendulum-v0", num_envs=2))


# -- the right-hand side from sines and cosines, its bounds, the compiled stage trigonometry ------------
def _rhs_written_out(theta, nu, alpha, params, e, r_scale=1.0):
    """The eccentric pitch equation as docs/eccentric.md writes it (independent of lorentz_gym.orbit's algebra)."""
    p = params.r0 * (1.0 + e)
    h = math.sqrt(params.mu * p)
    r = p / (1.0 + e * math.cos(nu))
    mu_r3 = params.mu / r**3
    v_t = h / r - params.omega_earth * r
    v_r = params.mu / h * e * math.sin(nu)
    torques = -1.5 * math.sin(2.0 * theta) - 1.5 / params.v_rel * alpha * (
        v_t * math.sin(theta) + v_r * math.cos(theta)
    )
    return mu_r3 * (2.0 * e * math.sin(nu) + r_scale * torques), h / r**2


@pytest.mark.parametrize("e", [0.0, 0.05, 0.3])
@pytest.mark.parametrize("r_scale", [1.0, 0.8])
def test_rates_from_sincos_are_the_documented_equation(e, r_scale):
    from lorentz_gym.eccentric import eccentric_accel
    from lorentz_gym.orbit import orbit_constants, pitch_rates_from_sincos, true_anomaly_rate
    from lorentz_gym.physics import SCALAR

    rng = np.random.default_rng(3)
    consts = EccentricConfig.from_kwargs(eccentricity=e, R_scale=r_scale).consts()
    c = orbit_constants(P, e)
    for theta, nu, alpha in rng.uniform([-7, -7, -3], [7, 7, 3], (50, 3)):
        want_a, want_n = _rhs_written_out(theta, nu, alpha, P, e, r_scale)
        a, n = pitch_rates_from_sincos(math.sin(theta), math.cos(theta), math.sin(nu), math.cos(nu), alpha, c, r_scale)
        assert abs(a - want_a) <= 1e-14 * R and abs(n - want_n) <= 1e-14 * W0
        assert abs(eccentric_accel(theta, nu, alpha, consts, SCALAR) - want_a) <= 1e-14 * R
        assert abs(true_anomaly_rate(nu, c, SCALAR) - want_n) <= 1e-14 * W0


def _rk4_with_the_rates_function(theta, theta_dot, nu, alpha, consts, xp):
    """Classic RK4 of (theta, theta', nu) with pitch_rates_from_sincos called per stage (direct stage trig)."""
    from lorentz_gym.orbit import pitch_rates_from_sincos

    def rates(th, n):
        return pitch_rates_from_sincos(
            xp.sin(th), xp.cos(th), xp.sin(n), xp.cos(n), alpha, consts.orbit, consts.R_scale
        )

    h = consts.step.dt / consts.step.substeps
    half, sixth = 0.5 * h, h / 6.0
    for _ in range(consts.step.substeps):
        a1, n1 = rates(theta, nu)
        w2 = theta_dot + half * a1
        a2, n2 = rates(theta + half * theta_dot, nu + half * n1)
        w3 = theta_dot + half * a2
        a3, n3 = rates(theta + half * w2, nu + half * n2)
        w4 = theta_dot + h * a3
        a4, n4 = rates(theta + h * w3, nu + h * n3)
        theta = theta + sixth * (theta_dot + 2.0 * (w2 + w3) + w4)
        theta_dot = theta_dot + sixth * (a1 + 2.0 * (a2 + a3) + a4)
        nu = nu + sixth * (n1 + 2.0 * (n2 + n3) + n4)
    return theta, theta_dot, nu


@pytest.mark.parametrize("e", [0.0, 0.05, 0.3])
@pytest.mark.parametrize("r_scale", [1.0, 0.8])
def test_advance_is_the_textbook_rk4_of_the_rates_function(e, r_scale):
    # advance_eccentric has pitch_rates_from_sincos written out, its constants folded with the RK4
    # weights (for speed): it must give the textbook RK4 of that function to rounding (a wrong
    # weight or stage offset is off by > 1e-9), on floats and arrays alike (bit for bit)
    from lorentz_gym.eccentric import ECC_ARRAY, ECC_SCALAR, advance_eccentric

    consts = EccentricConfig.from_kwargs(eccentricity=e, R_scale=r_scale, substeps=3).consts()
    rng = np.random.default_rng(11)
    th, w, nu, alpha = rng.uniform([0, -2 * W0, 0, -3], [2 * math.pi, 2 * W0, 2 * math.pi, 3], (40, 4)).T
    want_th, want_w, want_nu = _rk4_with_the_rates_function(th, w, nu, alpha, consts, np)
    got = advance_eccentric(th, w, nu, alpha, consts, ECC_ARRAY)
    assert np.all((got[0] >= 0.0) & (got[0] <= 2 * math.pi)) and np.all((got[2] >= 0.0) & (got[2] < 2 * math.pi))
    np.testing.assert_allclose(got[0], np.mod(want_th, 2 * math.pi), rtol=0, atol=1e-14)
    np.testing.assert_allclose(got[1], want_w, rtol=0, atol=1e-15 * W0)
    np.testing.assert_allclose(got[2], np.mod(want_nu, 2 * math.pi), rtol=0, atol=1e-14)
    for i in range(len(th)):
        one = advance_eccentric(float(th[i]), float(w[i]), float(nu[i]), float(alpha[i]), consts, ECC_SCALAR)
        assert one == (got[0][i], got[1][i], got[2][i])


@pytest.mark.parametrize("e", [0.0, 0.1, 0.6])
@pytest.mark.parametrize("r_scale", [1.0, 1.3, 0.5])
def test_rate_bounds_hold(e, r_scale):
    from lorentz_gym.eccentric import eccentric_rate_bounds
    from lorentz_gym.orbit import orbit_constants, pitch_rates_from_sincos

    consts = EccentricConfig.from_kwargs(eccentricity=e, R_scale=r_scale).consts()
    b = eccentric_rate_bounds(consts)
    c = orbit_constants(P, e)
    th, nu = np.meshgrid(np.linspace(0, 2 * math.pi, 181), np.linspace(0, 2 * math.pi, 181))
    worst = 0.0
    for alpha in (-3.0, -1.0, 0.0, 2.0, 3.0):
        a, n = pitch_rates_from_sincos(np.sin(th), np.cos(th), np.sin(nu), np.cos(nu), alpha, c, r_scale)
        bound = b.accel_0 + b.accel_1 * abs(alpha)
        assert np.all(np.abs(a) <= bound * (1 + 1e-12))
        assert np.all(n <= b.nu_dot_max * (1 + 1e-12))
        worst = max(worst, float(np.max(np.abs(a)) / bound))
    assert worst > 0.5  # the bound is not vacuous


@pytest.mark.skipif(not fast.AVAILABLE, reason="needs numba (the fast extra)")
@pytest.mark.parametrize("taylor, short", [(True, True), (True, False), (False, False)])
def test_vector_kernel_matches_the_numpy_transition(taylor, short):
    # the compiled vector step (the three stage trigonometries) against eccentric_transition on numpy arrays
    from lorentz_gym import eccentric_fast
    from lorentz_gym.eccentric import (
        ECC_ARRAY,
        SHORT_SHIFT_MAX_OFFSET,
        EccentricState,
        eccentric_initial_state,
        eccentric_transition,
        stage_offset_bound,
        stage_offsets_small_eccentric,
    )
    from lorentz_gym.physics import ARRAY

    n = 64
    rng = np.random.default_rng(11)
    consts = EccentricConfig.from_kwargs(eccentricity=0.1, R_scale=1.1, obs_noise=0.01).consts()
    # in omega0; above ~25 a stage offset can exceed TAYLOR_MAX_OFFSET, above ~3 SHORT_SHIFT_MAX_OFFSET
    w_max = 1.0 if short else 8.0 if taylor else 40.0
    start = eccentric_initial_state(
        rng.uniform(0, 2 * math.pi, n),
        rng.uniform(-w_max, w_max, n) * W0,
        rng.uniform(0, 2 * math.pi, n),
        rng.uniform(0, 2 * math.pi, n),
        consts,
        ARRAY,
    )
    alpha = rng.uniform(-3, 3, n)
    noise = rng.normal(0, 0.01, (2, n))
    assert bool(stage_offsets_small_eccentric(np.abs(start.theta_dot).max(), 3.0, consts)) == taylor
    bound = stage_offset_bound(np.abs(start.theta_dot).max(), 3.0, consts)
    assert bool(bound <= SHORT_SHIFT_MAX_OFFSET) == short
    kernel = eccentric_fast.vector_step_kernel(consts.step.substeps, taylor, short)
    got = kernel(
        eccentric_fast.consts_array(consts), *[np.ascontiguousarray(x) for x in start], alpha, noise[0], noise[1],
        np.zeros(0, dtype=np.int64),
    )  # fmt: skip
    want = eccentric_transition(EccentricState(*start), alpha, consts, ECC_ARRAY, noise[0], noise[1])
    for name in ("theta", "theta_dot", "energy_error", "true_anomaly"):
        np.testing.assert_allclose(getattr(got.state, name), getattr(want.state, name), rtol=1e-12, atol=1e-13 * W0)
    for name in ("reward", "distance", "theta_wrapped", "energy", "q_over_m", "radius"):
        np.testing.assert_allclose(getattr(got, name), getattr(want, name), rtol=1e-11, atol=1e-20)
    assert np.array_equal(got.terminated, want.terminated) and np.array_equal(got.is_success, want.is_success)
    _assert_obs_close(got.obs, np.stack(want.obs, axis=1).astype(np.float32))


@pytest.mark.parametrize("extra", [{}, {"eccentricity": 0.1, "R_scale": 1.2}, {"dt": 120.0, "substeps": 8}])
def test_vector_numpy_step_with_angle_addition_matches_the_direct_transition(extra):
    # the vector env's numpy step uses the stage trigonometry by angle addition (short or full
    # polynomials) where every env's stage offsets allow, else direct: each way it is
    # eccentric_transition on ARRAY to ~1e-15
    from lorentz_gym.eccentric import (
        ECC_ARRAY,
        SHORT_SHIFT_MAX_OFFSET,
        EccentricState,
        eccentric_transition,
        stage_offset_bound,
    )
    from lorentz_gym.physics import TAYLOR_MAX_OFFSET

    n = 64
    venv = LorentzPendulumEccentricVectorEnv(n, backend="reference", **extra)
    venv.reset(seed=5)
    consts = venv._ecc_consts
    rng = np.random.default_rng(5)
    alpha = rng.uniform(-1.0, 1.0, n)
    tolerances = {"theta": 1e-14, "theta_dot": 1e-14 * W0, "true_anomaly": 1e-14, "energy_error": 1e-13}
    tiers = set()
    for rate in (0.5, 3.5, 6.0, 30.0):  # stage offsets from small to > 0.25 rad
        venv.theta_dot[:] = rng.uniform(-rate, rate, n) * W0
        venv.theta_dot[0] = rate * W0
        state = venv._state()
        bound = stage_offset_bound(rate * W0, float(np.abs(alpha).max()), consts)
        tiers.add(int(bound > SHORT_SHIFT_MAX_OFFSET) + int(bound > TAYLOR_MAX_OFFSET))
        got = venv._transition(state, alpha, 0.0, 0.0)
        want = eccentric_transition(EccentricState(*state), alpha, consts, ECC_ARRAY, 0.0, 0.0)
        for name, tol in tolerances.items():
            np.testing.assert_allclose(getattr(got.state, name), getattr(want.state, name), rtol=0, atol=tol)
        np.testing.assert_allclose(got.reward, want.reward, rtol=0, atol=1e-12)
    assert tiers == {0, 1, 2} or extra  # the default settings cover the three stage trigonometries


def test_short_angle_addition_is_sin_and_cos_to_rounding():
    from lorentz_gym.eccentric import SHORT_SHIFT_MAX_OFFSET, sincos_shift_short
    from lorentz_gym.physics import sincos_shift

    rng = np.random.default_rng(2)
    theta = rng.uniform(-7.0, 7.0, 2000)
    offset = rng.uniform(-1.0, 1.0, 2000) * SHORT_SHIFT_MAX_OFFSET
    s, c = sincos_shift_short(theta, offset, np.sin(theta), np.cos(theta))
    s_full, c_full = sincos_shift(theta, offset, np.sin(theta), np.cos(theta))  # the polynomials to offset^12
    assert np.max(np.abs(s - s_full)) <= 2.3e-16 and np.max(np.abs(c - c_full)) <= 2.3e-16
    assert np.max(np.abs(s - np.sin(theta + offset))) <= 7e-16
    assert np.max(np.abs(c - np.cos(theta + offset))) <= 7e-16
    s, c = sincos_shift_short(theta, 3.0 * offset, np.sin(theta), np.cos(theta))  # beyond its range: not exact
    assert np.max(np.abs(s - np.sin(theta + 3.0 * offset))) > 1e-15


@pytest.mark.parametrize("extra", [{}, {"eccentricity": 0.1, "R_scale": 1.2, "obs_noise": 0.02}])
def test_single_reference_step_is_the_transition(extra):
    # the single env's reference step reads eccentric_step and orbit_phase directly (no packing into
    # an EccentricStepResult): its outputs are eccentric_transition's, bit for bit
    from lorentz_gym.eccentric import ECC_SCALAR, EccentricState, eccentric_transition

    env = gym.make(ENV_ID, **extra).unwrapped
    env.reset(seed=4)
    probe = gym.make(ENV_ID, **extra).unwrapped  # its generator gives the observation noise env draws
    probe.reset(seed=4)
    rng = np.random.default_rng(4)
    for _ in range(60):
        action = rng.uniform(-1.0, 1.0, 1).astype(np.float32)
        before = EccentricState(env.theta, env.theta_dot, env.target, env._energy_error, env.true_anomaly)
        alpha = env.config.alpha_gain * env.config.commanded_alpha(action)
        noise = probe._noise()
        obs, reward, terminated, truncated, info = env.step(action)
        want = eccentric_transition(before, alpha, env._ecc_consts, ECC_SCALAR, *noise)
        np.testing.assert_array_equal(obs, np.array(want.obs, dtype=np.float32))
        assert (reward, terminated, truncated) == (want.reward, bool(want.terminated), False)
        assert tuple(want.state) == (env.theta, env.theta_dot, env.target, env._energy_error, env.true_anomaly)
        assert info["true_anomaly"] == want.state.true_anomaly and info["radius"] == want.radius == env.radius
        assert (info["theta"], info["energy"], info["distance"]) == (want.theta_wrapped, want.energy, want.distance)
        assert info["q_over_m"] == want.q_over_m and info["is_success"] == bool(want.is_success)
        if terminated:
            env.reset(seed=5)
            probe.reset(seed=5)
