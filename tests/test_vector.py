"""The native vector env against N single envs (like gymnax's tests against Gymnasium)."""

from __future__ import annotations

import copy
import math
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

import lorentz_gym
from lorentz_gym import fast
from lorentz_gym.physics import SatelliteParams
from lorentz_gym.vector import INFO_KEYS, LorentzPendulumVectorEnv

W0 = SatelliteParams().omega0
R = SatelliteParams().R
BACKENDS = ["reference"] + (["numba"] if fast.AVAILABLE else [])
# info entries compared relative to their scale (rad/s and s^-2 quantities are tiny in SI)
INFO_SCALE = {"theta_dot": W0, "energy": R, "q_over_m": 1e-5, "time": 1.0}


def _random_states(rng: np.random.Generator, n: int) -> dict[str, np.ndarray]:
    """Initial states the tests draw themselves: any angle, rates up to 7 omega0 (some tumble at once)."""
    return {
        "theta": rng.uniform(-2.0 * math.pi, 4.0 * math.pi, n),
        "theta_dot": rng.uniform(-7.0, 7.0, n) * W0,
        "target": rng.uniform(0.0, 2.0 * math.pi, n),
    }


def _assert_obs_close(a: np.ndarray, b: np.ndarray) -> None:
    """float32 observations from float64 values that agree to ~1e-15: equal, or one float32 ulp apart."""
    assert a.dtype == b.dtype == np.float32
    np.testing.assert_allclose(a, b, rtol=2.0**-23, atol=1e-10)


def _assert_info_close(info_v: dict, i: int, info_s: dict, tol: float = 1e-10) -> None:
    for key in INFO_KEYS:
        assert info_v["_" + key][i], key
        if key == "is_success":
            assert bool(info_v[key][i]) == info_s[key]
        else:
            scale = INFO_SCALE.get(key, 1.0)
            assert abs(info_v[key][i] - info_s[key]) <= tol * scale, (key, info_v[key][i], info_s[key])


def _run_parity(backend: str, action_type: str, n: int, steps: int, max_steps: int, seed: int, **kwargs) -> dict:
    """Step a vector env and n single envs (TimeLimit via gym.make) with the same actions; compare everything."""
    rng = np.random.default_rng(seed)
    opts = _random_states(rng, n)
    venv = gym.make_vec(
        "LorentzPendulum-v0",
        num_envs=n,
        max_episode_steps=max_steps,
        backend=backend,
        action_type=action_type,
        **kwargs,
    )
    singles = [
        gym.make("LorentzPendulum-v0", max_episode_steps=max_steps, action_type=action_type, **kwargs) for _ in range(n)
    ]
    obs_v, info_v = venv.reset(seed=seed, options=opts)
    for i, env in enumerate(singles):
        o, info = env.reset(seed=seed + i, options={k: float(v[i]) for k, v in opts.items()})
        _assert_obs_close(obs_v[i], o)
        _assert_info_close(info_v, i, info)
    aspace = batch_space(singles[0].action_space, n)
    aspace.seed(seed)
    done = np.zeros(n, dtype=bool)
    counts = {"terminated": 0, "truncated": 0, "autoreset": 0}
    for _ in range(steps):
        actions = aspace.sample()
        if action_type == "continuous":
            actions = actions * 1.2  # some out of [-1, 1]: clipped by both
        obs_v, rew_v, term_v, trunc_v, info_v = venv.step(actions)
        for i, env in enumerate(singles):
            if done[i]:
                o, info = env.reset()
                r, te, tr = 0.0, False, False
                counts["autoreset"] += 1
            else:
                o, r, te, tr, info = env.step(actions[i])
            _assert_obs_close(obs_v[i], o)
            assert abs(rew_v[i] - r) <= 1e-10, (i, rew_v[i], r)
            assert bool(term_v[i]) == te and bool(trunc_v[i]) == tr
            _assert_info_close(info_v, i, info)
            done[i] = te or tr
        counts["terminated"] += int(term_v.sum())
        counts["truncated"] += int(trunc_v.sum())
    return counts


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("action_type", ["continuous", "discrete"])
def test_parity_with_single_envs(backend, action_type):
    counts = _run_parity(backend, action_type, n=12, steps=130, max_steps=50, seed=1234)
    # the comparison covered terminations, truncations and the autoresets after them
    assert counts["terminated"] > 0 and counts["truncated"] > 0 and counts["autoreset"] > 0


@pytest.mark.parametrize("backend", BACKENDS)
def test_parity_with_model_error_noise_and_fixed_target(backend):
    counts = _run_parity(
        backend,
        "continuous",
        n=6,
        steps=60,
        max_steps=25,
        seed=99,
        R_scale=1.1,
        alpha_gain=0.8,
        obs_noise=0.02,
        target=2.0,
        substeps=3,
    )
    assert counts["truncated"] > 0


@pytest.mark.parametrize("backend", BACKENDS)
def test_parity_with_long_control_period(backend):
    # dt / substeps = 60 s: RK4 stage offsets too large for the Taylor shift, the direct path is used
    _run_parity(backend, "discrete", n=5, steps=30, max_steps=400, seed=7, dt=120.0, substeps=2)


def test_seeded_reset_reproduces_single_envs_and_sync_vector_env():
    n = 5
    venv = gym.make_vec("LorentzPendulum-v0", num_envs=n, backend="reference")
    sync = gym.make_vec("LorentzPendulum-v0", num_envs=n, vectorization_mode="sync")
    o1, i1 = venv.reset(seed=42)
    o2, i2 = sync.reset(seed=42)
    np.testing.assert_array_equal(o1, o2)
    for key in INFO_KEYS:
        np.testing.assert_allclose(i1[key], i2[key], rtol=0, atol=1e-15)
        np.testing.assert_array_equal(i1["_" + key], i2["_" + key])
    assert venv.sub_np_random_seed == sync.np_random_seed  # the sub-envs' seeds (issue 10)
    assert isinstance(venv.np_random, np.random.Generator)  # VectorEnv's one generator
    # a second reset without a seed continues each env's own stream
    o1, _ = venv.reset()
    o2, _ = sync.reset()
    np.testing.assert_array_equal(o1, o2)
    # seeds as a list
    o1, _ = venv.reset(seed=[7, None, 9, 10, 11])
    assert venv.sub_np_random_seed[0] == 7 and venv.sub_np_random_seed[2] == 9
    with pytest.raises(ValueError, match="seed"):
        venv.reset(seed=[1, 2])


def test_make_vec_type_spaces_and_metadata():
    venv = gym.make_vec("LorentzPendulum-v0", num_envs=3)
    assert isinstance(venv, LorentzPendulumVectorEnv)
    assert venv.num_envs == 3
    assert venv.max_episode_steps == lorentz_gym.MAX_EPISODE_STEPS
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    single = gym.make("LorentzPendulum-v0")
    assert venv.single_observation_space == single.observation_space
    assert venv.single_action_space == single.action_space
    assert venv.observation_space == batch_space(single.observation_space, 3)
    assert venv.action_space == batch_space(single.action_space, 3)
    obs, info = venv.reset(seed=0)
    assert obs.shape == (3, 8) and obs.dtype == np.float32
    assert venv.observation_space.contains(obs)
    obs, rew, term, trunc, info = venv.step(venv.action_space.sample())
    assert rew.dtype == np.float64 and term.dtype == np.bool_ and trunc.dtype == np.bool_
    assert set(info) == set(INFO_KEYS) | {"_" + k for k in INFO_KEYS}
    assert all(info[k].shape == (3,) for k in info)
    assert venv.theta.dtype == venv.theta_dot.dtype == np.float64
    d = gym.make_vec("LorentzPendulum-v0", num_envs=2, action_type="discrete")
    assert d.single_action_space == gym.spaces.Discrete(7)


def test_own_time_limit_truncates_at_max_episode_steps():
    venv = gym.make_vec("LorentzPendulum-v0", num_envs=4, max_episode_steps=7, action_type="discrete")
    venv.reset(seed=0, options={"theta": 0.0, "theta_dot": 0.0, "target": 0.0})
    action = np.full(4, 3)  # alpha = 0: stays at rest, never tumbles
    for t in range(1, 8):
        _, _, term, trunc, info = venv.step(action)
        assert not term.any()
        assert trunc.all() == (t == 7)
        np.testing.assert_allclose(info["time"], 30.0 * t)
    obs, rew, term, trunc, info = venv.step(action)  # the autoreset step
    np.testing.assert_array_equal(rew, 0.0)
    assert not term.any() and not trunc.any()
    np.testing.assert_array_equal(info["time"], 0.0)
    no_limit = gym.make_vec("LorentzPendulum-v0", num_envs=2, max_episode_steps=None, action_type="discrete")
    no_limit.reset(seed=0, options={"theta": 0.0, "theta_dot": 0.0})
    for _ in range(450):
        _, _, term, trunc, _ = no_limit.step(np.full(2, 3))
        assert not trunc.any()


def test_reset_options_forms_and_reset_mask():
    n = 4
    venv = gym.make_vec("LorentzPendulum-v0", num_envs=n)
    theta = np.array([0.1, 0.2, 0.3, 7.0])
    _, info = venv.reset(seed=1, options={"theta": theta, "theta_dot": 0.0, "target": 1.0})
    np.testing.assert_allclose(info["theta"], theta % (2 * math.pi))
    np.testing.assert_array_equal(info["theta_dot"], 0.0)
    np.testing.assert_array_equal(info["target"], 1.0)
    _, info = venv.reset(options=[{"theta": 1.0}, None, {"target": 2.0, "theta_dot": 1e-4}, {}])
    assert info["theta"][0] == 1.0 and info["target"][2] == 2.0 and info["theta_dot"][2] == 1e-4
    mask = np.array([False, True, False, True])
    obs_before = venv.step(venv.action_space.sample())[0]
    obs, info = venv.reset(options={"reset_mask": mask, "theta": 0.5})
    np.testing.assert_array_equal(info["_theta"], mask)
    np.testing.assert_array_equal(obs[~mask], obs_before[~mask])
    assert np.all(venv.unwrapped.theta[mask] == 0.5)
    np.testing.assert_array_equal(info["time"][mask], 0.0)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"thetaa": 1.0}, "unknown reset option"),
        ({"theta": np.nan}, "finite"),
        ({"theta": np.zeros(3)}, "shape"),
        ({"theta": "a"}, "real number"),
        ({"reset_mask": np.zeros(4, dtype=bool)}, "at least one True"),
        ({"reset_mask": [True] * 4}, "reset_mask"),
        ([{"theta": 1.0}], "4 dicts"),
        ([{"theta": math.inf}, None, None, None], "finite"),
        ("theta", "options must be"),
    ],
)
def test_bad_reset_options(options, match):
    venv = gym.make_vec("LorentzPendulum-v0", num_envs=4)
    with pytest.raises(ValueError, match=match):
        venv.reset(seed=0, options=options)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"dt": -1.0}, "dt"),
        ({"action_type": "binary"}, "action_type"),
        ({"substeps": 0}, "substeps"),
        ({"alpha_max": 0.0}, "alpha_max"),
        ({"num_envs": 0}, "num_envs"),
        ({"max_episode_steps": 0}, "max_episode_steps"),
        ({"render_mode": "human"}, "render_mode"),
        ({"backend": "cuda"}, "backend"),
        ({"obs_noise": -0.1}, "obs_noise"),
    ],
)
def test_bad_kwargs_raise_value_error(kwargs, name):
    kwargs = {"num_envs": 2, **kwargs}
    with pytest.raises(ValueError, match=name):
        gym.make_vec("LorentzPendulum-v0", **kwargs)


def test_unknown_kwarg_and_bad_actions():
    with pytest.raises(ValueError, match="unknown env argument"):
        gym.make_vec("LorentzPendulum-v0", num_envs=2, alpha_maxx=3.0)
    venv = gym.make_vec("LorentzPendulum-v0", num_envs=2)
    with pytest.raises(gym.error.ResetNeeded):
        venv.step(np.zeros((2, 1)))
    venv.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        venv.step(np.array([[0.0], [np.nan]]))
    with pytest.raises(ValueError, match="shape"):
        venv.step(np.zeros((2, 2)))
    d = gym.make_vec("LorentzPendulum-v0", num_envs=2, action_type="discrete")
    d.reset(seed=0)
    with pytest.raises(ValueError, match="integers"):
        d.step(np.array([0, 7]))


@pytest.mark.parametrize("backend", BACKENDS)
def test_per_env_alpha_gains_are_each_env_at_its_alpha_gain(backend):
    """set_alpha_gains: env i steps as the env with alpha_gain = gains[i] (bit for bit), and None goes back."""
    gains = np.array([0.7, 1.0, 1.3])
    rng = np.random.default_rng(7)
    actions = rng.integers(0, 7, size=(40, 3))
    venv = LorentzPendulumVectorEnv(3, backend=backend, action_type="discrete")
    venv.reset(seed=11)
    venv.set_alpha_gains(gains)
    np.testing.assert_array_equal(venv.alpha_gains, gains)
    for i, g in enumerate(gains):
        ref = LorentzPendulumVectorEnv(3, backend=backend, action_type="discrete", alpha_gain=float(g))
        ref.reset(seed=11)
        if i == 0:
            got = [venv.step(a)[0] for a in actions]
        want = [ref.step(a)[0] for a in actions]
        np.testing.assert_array_equal(np.asarray(got)[:, i], np.asarray(want)[:, i])
    venv.set_alpha_gains(None)
    np.testing.assert_array_equal(venv.alpha_gains, np.ones(3))
    venv.set_alpha_gains(0.8)
    np.testing.assert_array_equal(venv.alpha_gains, np.full(3, 0.8))


@pytest.mark.parametrize(
    "gains, match",
    [(np.ones(2), r"shape \(3,\)"), ([1.0, np.nan, 1.0], "finite"), ("high", "real number"), (True, "real numbers")],
)
def test_bad_alpha_gains(gains, match):
    venv = LorentzPendulumVectorEnv(3)
    with pytest.raises(ValueError, match=match):
        venv.set_alpha_gains(gains)


def test_vector_wrappers_pickle_and_render():
    venv = gym.make_vec("LorentzPendulum-v0", num_envs=3, max_episode_steps=5)
    wrapped = gym.wrappers.vector.RecordEpisodeStatistics(venv)
    wrapped.reset(seed=0)
    episodes = 0
    for _ in range(12):
        *_, info = wrapped.step(wrapped.action_space.sample())
        if "episode" in info:
            episodes += int(info["_episode"].sum())
    assert episodes >= 3
    clone = pickle.loads(pickle.dumps(venv))
    a = venv.action_space.sample()
    np.testing.assert_array_equal(copy.deepcopy(venv).step(a)[0], clone.step(a)[0])
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        assert venv.render() is None
    small = gym.make_vec("LorentzPendulum-v0", num_envs=2, render_mode="rgb_array")
    small.reset(seed=0)
    frames = small.render()
    assert len(frames) == 2 and frames[0].ndim == 3 and frames[0].dtype == np.uint8
    small.close()
