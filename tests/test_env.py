"""LorentzPendulum-v0: API conformance, determinism, options, info, validation, pickling, rendering."""

from __future__ import annotations

import math
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest

import lorentz_gym
from lorentz_gym import LorentzPendulumEnv, SatelliteParams, fast
from lorentz_gym.physics import distance, energy, rk4_step
from lorentz_gym.render import FRAME_SHAPE

ACTION_TYPES = ["continuous", "discrete"]
P = SatelliteParams()
W0 = P.omega0


def make(action_type="continuous", **kw):
    return gym.make("LorentzPendulum-v0", action_type=action_type, **kw)


@pytest.mark.parametrize("action_type", ACTION_TYPES)
@pytest.mark.parametrize("target", [None, 1.0])
def test_gymnasium_check_env(action_type, target):
    from gymnasium.utils.env_checker import check_env

    env = LorentzPendulumEnv(action_type=action_type, target=target)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, skip_render_check=True)


@pytest.mark.parametrize("action_type", ACTION_TYPES)
def test_gymnasium_check_env_with_rendering(action_type):
    from gymnasium.utils.env_checker import check_env

    env = make(action_type, render_mode="rgb_array").unwrapped  # has a spec: render modes are re-created
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env)


@pytest.mark.parametrize("action_type", ACTION_TYPES)
def test_sb3_check_env(action_type):
    from stable_baselines3.common.env_checker import check_env

    env = LorentzPendulumEnv(action_type=action_type)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, warn=True)


def test_registration_idempotent_and_module_form():
    lorentz_gym._register()
    lorentz_gym._register()
    spec = gym.spec("LorentzPendulum-v0")
    assert spec.max_episode_steps == 400
    env = gym.make("lorentz_gym:LorentzPendulum-v0")
    assert isinstance(env.unwrapped, LorentzPendulumEnv)


def test_module_form_in_fresh_interpreter():
    """`gym.make("lorentz_gym:LorentzPendulum-v0")` without importing lorentz_gym first (subprocess workers)."""
    import subprocess
    import sys

    code = (
        "import gymnasium as gym; env = gym.make('lorentz_gym:LorentzPendulum-v0'); "
        "print(type(env.unwrapped).__name__, env.spec.max_episode_steps)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["LorentzPendulumEnv", "400"]


def test_import_is_light():
    import subprocess
    import sys

    code = (
        "import sys, lorentz_gym; "
        "heavy = [m for m in ('torch', 'stable_baselines3', 'matplotlib', 'scipy', 'agents', 'benchmarks') "
        "if m in sys.modules]; print(heavy)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


@pytest.mark.parametrize("action_type", ACTION_TYPES)
def test_spaces(action_type):
    env = make(action_type)
    obs_space = env.observation_space
    assert obs_space.dtype == np.float32 and obs_space.shape == (8,)
    assert np.all(np.isfinite(obs_space.low)) and np.all(np.isfinite(obs_space.high))
    assert np.max(np.abs(obs_space.high)) <= 10
    if action_type == "continuous":
        assert env.action_space == gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
    else:
        assert env.action_space == gym.spaces.Discrete(7)
        assert env.unwrapped.config.alpha_levels == (-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0)


@pytest.mark.parametrize("action_type", ACTION_TYPES)
def test_same_seed_same_trajectory(action_type):
    def rollout(seed):
        env = make(action_type)
        env.action_space.seed(seed)
        obs, _ = env.reset(seed=seed)
        traj = [obs]
        for _ in range(150):
            obs, r, term, trunc, info = env.step(env.action_space.sample())
            traj.append(np.concatenate([obs, [r, term, trunc, info["theta"], info["theta_dot"]]]))
            if term or trunc:
                obs, _ = env.reset()
                traj.append(obs)
        return np.concatenate(traj)

    a, b, c = rollout(7), rollout(7), rollout(8)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_reset_distribution():
    env = make()
    th, w, tg = [], [], []
    for s in range(300):
        _, info = env.reset(seed=s)
        th.append(info["theta"])
        w.append(info["theta_dot"])
        tg.append(info["target"])
    th, w, tg = map(np.array, (th, w, tg))
    assert th.min() >= 0 and th.max() < 2 * np.pi and np.ptp(th) > 5.5
    assert tg.min() >= 0 and tg.max() < 2 * np.pi and np.ptp(tg) > 5.5
    assert np.abs(w).max() <= 2 * W0 and np.abs(w).max() > 1.8 * W0


def test_reset_options_exact():
    env = make()
    opts = {"theta": math.pi, "theta_dot": 0.0015, "target": 5 * math.pi / 3}
    obs, info = env.reset(seed=3, options=opts)
    assert info["theta"] == math.pi and info["theta_dot"] == 0.0015 and info["target"] == 5 * math.pi / 3
    assert info["alpha"] == 0.0 and info["time"] == 0.0
    np.testing.assert_allclose(obs[:5], [-1.0, 0.0, 0.0015 / W0, 0.5, -math.sqrt(3) / 2], atol=1e-6)
    # partial options: others drawn
    _, info = env.reset(seed=3, options={"target": 1.25})
    assert info["target"] == 1.25
    # fixed target kwarg
    env2 = make(target=2.0)
    for s in range(5):
        assert env2.reset(seed=s)[1]["target"] == 2.0


@pytest.mark.parametrize(
    "options,match",
    [
        ({"theta": float("nan")}, "theta"),
        ({"theta_dot": float("inf")}, "theta_dot"),
        ({"target": "1"}, "target"),
        ({"omega": 1.0}, "omega"),
        ([1, 2], "options"),
    ],
)
def test_bad_reset_options(options, match):
    env = make()
    with pytest.raises(ValueError, match=match):
        env.reset(seed=0, options=options)


@pytest.mark.parametrize("action_type", ACTION_TYPES)
def test_info_against_formulas(action_type):
    env = make(action_type)
    rng = np.random.default_rng(5)
    _, info = env.reset(seed=11)
    cfg = env.unwrapped.config
    th, w, tg = info["theta"], info["theta_dot"], info["target"]
    t = 0.0
    for _ in range(60):
        action = env.action_space.sample()
        alpha = (
            cfg.alpha_max * float(np.clip(action[0], -1, 1))
            if action_type == "continuous"
            else cfg.alpha_levels[int(action)]
        )
        obs, r, term, trunc, info = env.step(action)
        th, w = rk4_step(th, w, alpha, P.R, 30.0, 4)
        th = th % (2 * math.pi)
        t += 30.0
        assert set(info) == {
            "theta",
            "theta_dot",
            "target",
            "alpha",
            "q_over_m",
            "energy",
            "distance",
            "time",
            "is_success",
        }
        for k, v in info.items():
            assert type(v) is (bool if k == "is_success" else float), k
        assert info["theta"] == pytest.approx(th, abs=1e-12)
        assert info["theta_dot"] == pytest.approx(w, abs=1e-16)
        assert info["target"] == tg
        assert info["alpha"] == pytest.approx(alpha)
        assert info["q_over_m"] == pytest.approx(alpha * 3 * P.mu * P.a / (2 * P.v_rel * P.B0))
        assert info["energy"] == pytest.approx(
            0.5 * w**2 + P.R / 2 * (1 - math.cos(2 * th)) + alpha * P.R * (1 - math.cos(th)), rel=1e-12, abs=1e-20
        )
        d = math.hypot((th - tg + math.pi) % (2 * math.pi) - math.pi, w / W0)
        assert info["distance"] == pytest.approx(d, abs=1e-12)
        assert info["time"] == pytest.approx(t)
        assert info["is_success"] == (d <= 0.05)
        assert env.observation_space.contains(obs)
        assert isinstance(r, float) and math.isfinite(r)
        if term or trunc:
            break
    del rng


def test_continuous_clipping_and_bad_actions():
    env = make()
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([5.0], dtype=np.float32))
    assert info["alpha"] == 3.0
    _, _, _, _, info = env.step(np.array([-2.0], dtype=np.float32))
    assert info["alpha"] == -3.0
    for bad in (np.array([np.nan], dtype=np.float32), np.array([np.inf], dtype=np.float32)):
        with pytest.raises(ValueError, match="action"):
            env.step(bad)
    denv = make("discrete")
    denv.reset(seed=0)
    for bad in (7, -1, 2.5):
        with pytest.raises(ValueError, match="action"):
            denv.step(bad)


def test_tumbling_terminates_with_penalty():
    env = make(max_rate=1.0)
    env.reset(seed=0, options={"theta": 0.5, "theta_dot": 0.99 * W0, "target": 0.0})
    terminated = False
    for _ in range(50):
        _, r, terminated, truncated, info = env.step(np.array([-1.0], dtype=np.float32))
        if terminated:
            break
    assert terminated and abs(info["theta_dot"]) > W0
    assert r < -env.unwrapped.config.reward_weights.tumble + 3.5


def test_truncation_at_400_steps():
    env = make(target=0.0)
    env.reset(seed=0, options={"theta": 0.0, "theta_dot": 0.0})
    for k in range(400):
        _, _, term, trunc, _ = env.step(np.array([0.0], dtype=np.float32))
        assert not term
        assert trunc == (k == 399)


def test_reward_bounded_and_hold_rewarded():
    env = make(target=0.0)
    env.reset(seed=0, options={"theta": 0.0, "theta_dot": 0.0})
    _, r_hold, _, _, info = env.step(np.array([0.0], dtype=np.float32))
    assert info["is_success"]
    env.reset(seed=0, options={"theta": math.pi, "theta_dot": 0.0})
    _, r_far, _, _, info = env.step(np.array([0.0], dtype=np.float32))
    assert not info["is_success"]
    assert r_hold > r_far + 1.0
    w = env.unwrapped.config.reward_weights
    lo, hi = -w.energy - w.charge - w.tumble, w.distance + w.hold + w.energy
    env = make()
    for s in range(3):
        env.reset(seed=s)
        for _ in range(100):
            _, r, term, trunc, _ = env.step(env.action_space.sample())
            assert lo <= r <= hi
            if term or trunc:
                break


def test_charge_costs():
    env = make(target=0.0)
    env.reset(seed=0, options={"theta": 0.0, "theta_dot": 0.0})
    _, r0, _, _, _ = env.step(np.array([0.0], dtype=np.float32))
    env.reset(seed=0, options={"theta": 0.0, "theta_dot": 0.0})
    _, r1, _, _, _ = env.step(np.array([1.0], dtype=np.float32))  # (0, 0) is an equilibrium for every alpha
    assert r1 == pytest.approx(r0 - env.unwrapped.config.reward_weights.charge)


@pytest.mark.parametrize(
    "kwargs,name",
    [
        ({"action_type": "binary"}, "action_type"),
        ({"alpha_max": 0.0}, "alpha_max"),
        ({"alpha_max": float("nan")}, "alpha_max"),
        ({"alpha_levels": [1.0]}, "alpha_levels"),
        ({"alpha_levels": [1.0, 1.0]}, "alpha_levels"),
        ({"alpha_levels": [1.0, float("inf")]}, "alpha_levels"),
        ({"alpha_levels": "abc"}, "alpha_levels"),
        ({"dt": -30.0}, "dt"),
        ({"dt": 5000.0}, "dt"),
        ({"substeps": 0}, "substeps"),
        ({"substeps": 2.5}, "substeps"),
        ({"target": float("nan")}, "target"),
        ({"params": {"r0": -1.0}}, "r0"),
        ({"params": 3}, "params"),
        ({"reward_weights": {"hold": -1.0}}, "hold"),
        ({"reward_weights": {"bonus": 1.0}}, "reward_weights"),
        ({"success_tolerance": 0.0}, "success_tolerance"),
        ({"max_rate": -1.0}, "max_rate"),
        ({"R_scale": 0.0}, "R_scale"),
        ({"alpha_gain": float("nan")}, "alpha_gain"),
        ({"obs_noise": -0.1}, "obs_noise"),
        ({"render_mode": "ascii"}, "render_mode"),
    ],
)
def test_bad_kwargs(kwargs, name):
    with pytest.raises(ValueError, match=name):
        LorentzPendulumEnv(**kwargs)


@pytest.mark.parametrize("backend", ["torch", "", None, 1])
def test_bad_backend(backend):
    with pytest.raises(ValueError, match="backend.*reference.*numba"):
        LorentzPendulumEnv(backend=backend)
    with pytest.raises(ValueError, match="backend"):
        make(backend=backend)


def test_unknown_kwarg_is_an_error():
    # ValueError (not TypeError) listing the valid arguments (issue 11)
    with pytest.raises(ValueError, match=r"unknown env argument.*alpha_maxx.*valid.*alpha_max"):
        LorentzPendulumEnv(alpha_maxx=3.0)


def test_custom_params_change_dynamics():
    env = make(params={"r0": 7.2e6})
    assert env.unwrapped.config.R == pytest.approx(1.5 * P.mu / 7.2e6**3)


def test_model_error_kwargs():
    """R_scale and alpha_gain change the plant, not what the policy sees as params."""
    base = make(target=1.0)
    pert = make(target=1.0, R_scale=1.1, alpha_gain=0.9)
    opts = {"theta": 2.0, "theta_dot": 0.0}
    base.reset(seed=0, options=opts)
    pert.reset(seed=0, options=opts)
    a = np.array([0.5], dtype=np.float32)
    _, _, _, _, ib = base.step(a)
    _, _, _, _, ip = pert.step(a)
    assert ip["alpha"] == pytest.approx(0.9 * ib["alpha"])
    th, w = rk4_step(2.0, 0.0, 0.9 * 1.5, 1.1 * P.R, 30.0, 4)
    assert ip["theta"] == pytest.approx(th, abs=1e-12) and ip["theta_dot"] == pytest.approx(w, abs=1e-16)
    assert pert.unwrapped.params == base.unwrapped.params
    assert ip["energy"] == pytest.approx(float(energy(th, w, 0.9 * 1.5, 1.1 * P.R)))
    assert ip["distance"] == pytest.approx(float(distance(th, w, 1.0, W0)))


@pytest.mark.parametrize("backend", ["reference", "numba"] if fast.AVAILABLE else ["reference"])
def test_set_alpha_gain_is_the_env_at_that_alpha_gain(backend):
    """set_alpha_gain(g) mid-run: the next steps are the env's at alpha_gain = g (the compiled step too)."""
    a = np.array([0.7], dtype=np.float32)
    opts = {"theta": 2.0, "theta_dot": 0.0}
    env, ref = make(target=1.0, backend=backend), make(target=1.0, backend=backend, alpha_gain=0.6)
    env.reset(seed=0, options=opts)
    ref.reset(seed=0, options=opts)
    assert env.unwrapped.alpha_gain == 1.0
    env.unwrapped.set_alpha_gain(0.6)
    assert env.unwrapped.alpha_gain == 0.6
    for _ in range(5):
        o1, *_ = env.step(a)
        o2, *_ = ref.step(a)
        np.testing.assert_array_equal(o1, o2)
    with pytest.raises(ValueError, match="gain"):
        env.unwrapped.set_alpha_gain(float("nan"))


def test_obs_noise_is_seeded():
    env = make(obs_noise=0.01)
    o1, _ = env.reset(seed=4)
    o2, _ = env.reset(seed=4)
    np.testing.assert_array_equal(o1, o2)
    clean = make()
    oc, _ = clean.reset(seed=4)
    assert not np.array_equal(o1, oc)
    assert np.abs(o1 - oc).max() < 0.1


@pytest.mark.parametrize("action_type", ACTION_TYPES)
def test_pickle_round_trip(action_type):
    env = LorentzPendulumEnv(action_type=action_type, render_mode="rgb_array")
    env.reset(seed=9)
    env.render()
    env.step(env.action_space.sample())
    clone = pickle.loads(pickle.dumps(env))
    a = env.action_space.sample()
    r1 = env.step(a)
    r2 = clone.step(a)
    np.testing.assert_array_equal(r1[0], r2[0])
    assert r1[1:] == r2[1:]


@pytest.mark.parametrize("action_type", ACTION_TYPES)
def test_render_rgb_array(action_type):
    env = make(action_type, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == FRAME_SHAPE and frame.dtype == np.uint8
    env.step(env.action_space.sample())
    frame2 = env.render()
    assert frame2.shape == FRAME_SHAPE
    assert frame.std() > 5  # not blank
    env.close()


def test_render_human_headless():
    env = make(render_mode="human")
    env.reset(seed=0)
    assert env.render() is None
    env.step(env.action_space.sample())
    env.close()


def test_render_without_mode_warns():
    env = LorentzPendulumEnv()
    env.reset(seed=0)
    with pytest.warns(UserWarning):
        assert env.render() is None


def test_human_render_without_a_display_says_so_once_and_stays_fast(monkeypatch, caplog):
    import logging
    import time

    import matplotlib

    monkeypatch.setattr(matplotlib, "get_backend", lambda: "agg")
    with caplog.at_level(logging.WARNING, logger="lorentz_gym"):
        env = LorentzPendulumEnv(render_mode="human")
        env.reset(seed=0)
        t0 = time.perf_counter()
        for _ in range(50):
            env.step(env.action_space.sample())
        elapsed = time.perf_counter() - t0
    messages = [r.getMessage() for r in caplog.records if "interactive matplotlib backend" in r.getMessage()]
    assert len(messages) == 1 and "rgb_array" in messages[0]
    assert elapsed < 5.0  # no drawing, no plt.pause per frame (it used to take ~55 s for 400 steps)
    env.close()


def test_reset_option_target_is_reduced_mod_two_pi():
    env = LorentzPendulumEnv()
    _, info = env.reset(options={"target": 1e15, "theta": -1.0})
    assert 0.0 <= info["target"] < 2 * np.pi and info["target"] == pytest.approx(1e15 % (2 * np.pi))
    assert info["theta"] == pytest.approx(2 * np.pi - 1.0)
    assert 0.0 <= info["distance"] <= np.pi * 1.5


@pytest.mark.parametrize("value", [np.array(1.25), np.float32(1.25)])
def test_zero_d_array_reset_options_are_accepted(value):
    _, info = LorentzPendulumEnv().reset(options={"theta": value})
    assert info["theta"] == pytest.approx(1.25)


@pytest.mark.parametrize(
    "action_type,bad", [("continuous", "0.5"), ("continuous", np.array(["0.5"])), ("discrete", "3")]
)
def test_string_actions_are_rejected(action_type, bad):
    env = LorentzPendulumEnv(action_type=action_type)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(bad)
