"""The fast paths against the reference: Taylor stage trigonometry, polynomial sin/cos/tanh/log1p, numba kernels."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

from lorentz_gym import fast
from lorentz_gym.backends import resolve_backend
from lorentz_gym.physics import (
    TAYLOR_MAX_OFFSET,
    SatelliteParams,
    rk4_step,
    rk4_step_sincos,
    sincos_direct,
    sincos_shift,
)
from lorentz_gym.vector import INFO_KEYS

P = SatelliteParams()
W0 = P.omega0
needs_numba = pytest.mark.skipif(not fast.AVAILABLE, reason="numba not installed (the 'fast' extra)")


def _states(seed: int, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.uniform(0, 2 * math.pi, n), rng.uniform(-6, 6, n) * W0, rng.uniform(-3, 3, n)


def test_sincos_shift_matches_direct_over_its_range():
    rng = np.random.default_rng(0)
    theta = rng.uniform(-10, 10, 20000)
    d = rng.uniform(-TAYLOR_MAX_OFFSET, TAYLOR_MAX_OFFSET, theta.size)
    s, c = np.sin(theta), np.cos(theta)
    s1, c1 = sincos_shift(theta, d, s, c)
    s2, c2 = sincos_direct(theta, d, s, c)
    # the direct path rounds theta + d (half an ulp of 10 is 9e-16); the shift does not
    assert np.abs(s1 - s2).max() < 1.5e-15 and np.abs(c1 - c2).max() < 1.5e-15


@pytest.mark.parametrize("substeps", [1, 3, 4])
def test_taylor_rk4_equals_reference_over_100_steps(substeps):
    theta, w, alpha = _states(1, 500)
    t1, w1 = theta.copy(), w.copy()
    t2, w2, s, c = theta.copy(), w.copy(), np.sin(theta), np.cos(theta)
    for _ in range(100):
        t1, w1 = rk4_step(t1, w1, alpha, P.R, 30.0, substeps)
        t2, w2, s, c = rk4_step_sincos(t2, w2, s, c, alpha, P.R, 30.0, substeps, np, sincos_shift, True)
    assert np.abs(t1 - t2).max() <= 1e-12
    assert np.abs(w1 - w2).max() <= 1e-12 * W0
    assert np.abs(s - np.sin(t2)).max() < 1e-13  # the carried sin/cos stay on the angle


def test_polynomial_elementary_functions_against_math():
    rng = np.random.default_rng(2)
    xs = np.concatenate([rng.uniform(-8, 8, 3000), rng.uniform(-1e5, 1e5, 300), [0.0, -0.0, math.pi / 4, math.pi]])
    assert max(abs(fast.fast_sin(x) - math.sin(x)) for x in xs) <= 3e-16
    assert max(abs(fast.fast_cos(x) - math.cos(x)) for x in xs) <= 3e-16
    ts = np.concatenate([rng.uniform(-4, 4, 3000), rng.uniform(-50, 50, 300), [0.0, 1e-300, 19.9, 20.1, -1e300]])
    assert max(abs(fast.fast_tanh(x) - math.tanh(x)) for x in ts) <= 5e-16
    ls = np.concatenate([rng.uniform(0, 70, 3000), rng.uniform(-0.999, 1, 300), 10 ** rng.uniform(-300, 300, 300)])
    assert max(abs(fast.fast_log1p(x) - math.log1p(x)) / max(abs(math.log1p(x)), 1e-300) for x in ls) <= 1e-15


def test_backend_names(monkeypatch):
    assert resolve_backend("reference") == "reference"
    with pytest.raises(ValueError, match="backend"):
        resolve_backend("torch")
    monkeypatch.setattr(fast, "AVAILABLE", False)
    assert resolve_backend("auto") == "reference"
    with pytest.raises(ValueError, match="numba"):
        resolve_backend("numba")
    with pytest.raises(RuntimeError, match="numba"):
        fast.vector_step_kernel(4, True)
    venv = gym.make_vec("LorentzPendulum-v0", num_envs=2)  # clean fallback without numba
    assert venv.backend == "reference"
    venv.reset(seed=0)
    venv.step(venv.action_space.sample())


@needs_numba
@pytest.mark.parametrize("taylor", [True, False])
def test_numba_rk4_equals_reference_over_100_steps(taylor):
    theta, w, alpha = _states(3, 300)
    kernel = fast.rk4_batch_kernel(4, taylor)
    t1, w1, t2, w2 = theta, w, theta, w
    for _ in range(100):
        t1, w1 = rk4_step(t1, w1, alpha, P.R, 30.0, 4)
        t2, w2 = kernel(t2, w2, alpha, P.R, 30.0)
    assert np.abs(t1 - t2).max() <= 1e-12
    assert np.abs(w1 - w2).max() <= 1e-12 * W0


@needs_numba
@pytest.mark.parametrize("action_type", ["continuous", "discrete"])
def test_numba_vector_env_equals_numpy_vector_env(action_type):
    n = 64
    kw = {"num_envs": n, "max_episode_steps": 40, "action_type": action_type}
    a = gym.make_vec("LorentzPendulum-v0", backend="numba", **kw)
    b = gym.make_vec("LorentzPendulum-v0", backend="reference", **kw)
    rng = np.random.default_rng(4)
    opts = {"theta": rng.uniform(0, 7, n), "theta_dot": rng.uniform(-6.5, 6.5, n) * W0}
    oa, _ = a.reset(seed=5, options=opts)
    ob, _ = b.reset(seed=5, options=opts)
    np.testing.assert_array_equal(oa, ob)
    a.action_space.seed(6)
    ends = 0
    for _ in range(110):
        act = a.action_space.sample()
        oa, ra, ta, tra, ia = a.step(act)
        ob, rb, tb, trb, ib = b.step(act)
        np.testing.assert_allclose(oa, ob, rtol=2.0**-23, atol=1e-12)
        np.testing.assert_allclose(ra, rb, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(ta, tb)
        np.testing.assert_array_equal(tra, trb)
        ends += int(ta.sum() + tra.sum())
        for key in INFO_KEYS:
            scale = {"theta_dot": W0, "energy": P.R, "q_over_m": 1e-5}.get(key, 1.0)
            np.testing.assert_allclose(ia[key], ib[key], rtol=0, atol=1e-12 * scale, err_msg=key)
    assert ends > 0
    np.testing.assert_allclose(a.unwrapped.theta, b.unwrapped.theta, rtol=0, atol=1e-12)


@needs_numba
def test_numba_falls_back_for_huge_angles():
    kw = {"num_envs": 3, "max_episode_steps": 10}
    a = gym.make_vec("LorentzPendulum-v0", backend="numba", **kw)
    b = gym.make_vec("LorentzPendulum-v0", backend="reference", **kw)
    opts = {"theta": np.array([1.0, 2.5e6, -3.0e7]), "target": np.array([0.0, 1.0, 4.0e6])}
    a.reset(seed=0, options=opts)
    b.reset(seed=0, options=opts)
    act = np.zeros((3, 1))
    for _ in range(3):
        oa, ra, *_ = a.step(act)
        ob, rb, *_ = b.step(act)
        np.testing.assert_array_equal(oa, ob)
        np.testing.assert_allclose(ra, rb, rtol=0, atol=1e-12)


def test_mod_two_pi_near_is_python_modulo_in_range():
    rng = np.random.default_rng(8)
    lo, hi = fast.MOD_RANGE
    xs = np.concatenate([rng.uniform(lo, hi, 100000), [lo, -1e-300, -0.0, 0.0, 2 * math.pi, hi - 1e-15]])
    for x in xs.tolist():
        y, z = fast.mod_two_pi_near(x), x % (2 * math.pi)
        assert y == z and math.copysign(1.0, y) == math.copysign(1.0, z), x


# -- the single env's compiled step (backend="numba") against its Python path ---------------------
INFO_SCALE = {"theta_dot": W0, "energy": P.R, "q_over_m": 1e-5}


def _single_pair(**kw):
    from lorentz_gym.env import LorentzPendulumEnv

    return LorentzPendulumEnv(backend="numba", **kw), LorentzPendulumEnv(backend="reference", **kw)


def _assert_same_step(out_a, out_b):
    oa, ra, ta, tra, ia = out_a
    ob, rb, tb, trb, ib = out_b
    assert oa.dtype == ob.dtype == np.float32 and oa.shape == ob.shape == (8,)
    np.testing.assert_array_max_ulp(oa, ob, maxulp=1)
    assert abs(ra - rb) <= 1e-12
    assert (ta, tra) == (tb, trb)
    assert ia.keys() == ib.keys()
    for key in INFO_KEYS:
        assert type(ia[key]) is type(ib[key]), key
        assert abs(ia[key] - ib[key]) <= 1e-12 * INFO_SCALE.get(key, 1.0), key


@needs_numba
@pytest.mark.parametrize(
    ("action_type", "kw"),
    [
        ("continuous", {}),
        ("discrete", {}),
        # one RK4 step of 300 s: stage offsets > TAYLOR_MAX_OFFSET, the direct stage trigonometry
        ("continuous", {"dt": 300.0, "substeps": 1, "R_scale": 1.3, "alpha_gain": 0.8}),
        ("discrete", {"obs_noise": 0.05, "target": 2.0}),
    ],
)
def test_numba_single_env_equals_python_single_env(action_type, kw):
    a, b = _single_pair(action_type=action_type, **kw)
    rng = np.random.default_rng(11)
    a.action_space.seed(12)
    steps = ends = 0
    for episode in range(6):
        # odd episodes start near the tumbling limit |theta_dot| = 6 omega0
        rate = rng.uniform(5.9, 6.5) * rng.choice([-1.0, 1.0]) if episode % 2 else rng.uniform(-4, 4)
        opts = {"theta": float(rng.uniform(-7, 14)), "theta_dot": float(rate) * W0}
        if "target" not in kw:
            opts["target"] = float(rng.uniform(0, 2 * math.pi))
        oa, ia = a.reset(seed=100 + episode, options=opts)
        ob, ib = b.reset(seed=100 + episode, options=opts)
        np.testing.assert_array_equal(oa, ob)
        assert ia == ib
        for _ in range(30):
            act = a.action_space.sample()
            out_a, out_b = a.step(act), b.step(act)
            _assert_same_step(out_a, out_b)
            steps += 1
            ends += out_a[2]  # (stepping on after a tumble is allowed; both paths go on alike)
        assert abs(a.theta - b.theta) <= 1e-12 and abs(a.theta_dot - b.theta_dot) <= 1e-12 * W0
    assert steps >= 100
    if not kw:
        assert ends > 0  # some episodes tumble (terminated, with the penalty)


@needs_numba
def test_numba_single_env_tumbling_and_fast_spin():
    # |theta_dot| = 30 omega0: the RK4 stage offsets exceed TAYLOR_MAX_OFFSET (the direct stage trigonometry)
    a, b = _single_pair()
    for w in (7.0 * W0, -30.0 * W0):
        a.reset(seed=0, options={"theta": 1.0, "theta_dot": w})
        b.reset(seed=0, options={"theta": 1.0, "theta_dot": w})
        for _ in range(5):
            act = np.array([0.7], dtype=np.float32)
            out_a, out_b = a.step(act), b.step(act)
            _assert_same_step(out_a, out_b)
        assert out_a[2] is True and out_a[1] < -40.0


@needs_numba
def test_numba_single_env_falls_back_for_targets_outside_0_2pi():
    a, b = _single_pair()
    for target in (-1.0, 20.0):
        a.reset(seed=3, options={"target": target})
        b.reset(seed=3, options={"target": target})
        for _ in range(3):
            out_a, out_b = a.step(np.array([0.5])), b.step(np.array([0.5]))
            np.testing.assert_array_equal(out_a[0], out_b[0])  # the Python path: identical
            assert out_a[1:4] == out_b[1:4] and out_a[4] == out_b[4]


@needs_numba
def test_numba_single_env_through_gym_make_and_pickle():
    import pickle

    env = gym.make("LorentzPendulum-v0", backend="numba", action_type="discrete")
    assert env.unwrapped.backend == "numba"
    ref = gym.make("LorentzPendulum-v0", backend="reference", action_type="discrete")
    env.reset(seed=1)
    ref.reset(seed=1)
    clone = pickle.loads(pickle.dumps(env.unwrapped))  # (gym.make's wrappers pickle by re-construction)
    for act in (0, 6, 3):
        out = env.step(act)
        _assert_same_step(out, ref.step(act))
        _assert_same_step(clone.step(act), out)
    assert gym.make("LorentzPendulum-v0", backend="auto").unwrapped.backend == "numba"


@needs_numba
@pytest.mark.parametrize("action_type", ["continuous", "discrete"])
def test_numba_single_env_passes_check_env_and_renders(action_type):
    import warnings

    from gymnasium.utils.env_checker import check_env

    from lorentz_gym.env import LorentzPendulumEnv

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(LorentzPendulumEnv(backend="numba", action_type=action_type), skip_render_check=True)
    env = LorentzPendulumEnv(backend="numba", action_type=action_type, render_mode="human")  # headless (Agg)
    env.reset(seed=0)
    obs, *_ = env.step(env.action_space.sample())
    assert env.observation_space.contains(obs)
    env.close()


def test_single_env_backend_without_numba(monkeypatch):
    from lorentz_gym.env import LorentzPendulumEnv

    monkeypatch.setattr(fast, "AVAILABLE", False)
    with pytest.raises(ValueError, match="backend"):
        LorentzPendulumEnv(backend="numba")
    env = LorentzPendulumEnv(backend="auto")
    assert env.backend == "reference"
    env.reset(seed=0)
    env.step(env.action_space.sample())
    with pytest.raises(RuntimeError, match="numba"):
        fast.single_step_kernel(4)


@pytest.mark.parametrize("old", ["python", "numpy"])
def test_old_backend_spellings_warn_and_still_work(old):
    with pytest.warns(DeprecationWarning, match=f"backend={old!r} is deprecated.*'reference'"):
        env = gym.make("LorentzPendulum-v0", backend=old)
    assert env.unwrapped.backend == "reference"
    env.reset(seed=0)
    env.step(env.action_space.sample())
    with pytest.warns(DeprecationWarning, match="deprecated"):
        venv = gym.make_vec("LorentzPendulum-v0", num_envs=2, backend=old)
    assert venv.backend == "reference"
    venv.reset(seed=0)
    venv.step(venv.action_space.sample())
