"""The SB3 VecEnv adapter: same results as DummyVecEnv of single envs, and PPO runs on it."""

from __future__ import annotations

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from gymnasium.vector.utils import batch_space  # noqa: E402
from stable_baselines3 import PPO  # noqa: E402
from stable_baselines3.common.callbacks import EvalCallback  # noqa: E402
from stable_baselines3.common.evaluation import evaluate_policy  # noqa: E402
from stable_baselines3.common.monitor import Monitor  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecMonitor, VecNormalize  # noqa: E402

import lorentz_gym  # noqa: E402
from lorentz_gym.sb3 import LorentzSB3VecEnv  # noqa: E402
from lorentz_gym.vector import INFO_KEYS  # noqa: E402


@pytest.mark.parametrize("action_type", ["continuous", "discrete"])
def test_same_as_dummy_vec_env(action_type):
    n = 6
    kwargs = {"action_type": action_type, "max_episode_steps": 20}
    ours = lorentz_gym.make_sb3_vec_env(n, seed=11, backend="reference", **kwargs)
    dummy = DummyVecEnv([lambda: gym.make("LorentzPendulum-v0", **kwargs) for _ in range(n)])
    dummy.seed(11)
    assert isinstance(ours, VecEnv) and isinstance(ours, LorentzSB3VecEnv)
    assert ours.observation_space == dummy.observation_space
    assert ours.action_space == dummy.action_space
    np.testing.assert_array_equal(ours.reset(), dummy.reset())
    for a, b in zip(ours.reset_infos, dummy.reset_infos, strict=True):
        assert set(a) == set(b)
    space = batch_space(ours.action_space, n)
    space.seed(5)
    dones_seen = 0
    for _ in range(50):
        actions = space.sample()
        obs1, rew1, done1, infos1 = ours.step(actions)
        obs2, rew2, done2, infos2 = dummy.step(actions)
        np.testing.assert_array_equal(obs1, obs2)
        assert rew1.dtype == rew2.dtype == np.float32
        np.testing.assert_allclose(rew1, rew2, rtol=1e-6, atol=1e-6)
        np.testing.assert_array_equal(done1, done2)
        dones_seen += int(done1.sum())
        for i1, i2 in zip(infos1, infos2, strict=True):
            assert set(i1) == set(i2)
            for key, value in i2.items():
                if key == "terminal_observation":
                    np.testing.assert_array_equal(i1[key], value)
                elif key in ("TimeLimit.truncated", "is_success"):
                    assert i1[key] is value
                else:
                    assert type(i1[key]) is float
                    assert i1[key] == pytest.approx(value, rel=1e-10, abs=1e-14)
    assert dones_seen >= n  # every env ended at least once (the time limit is 20)


def test_ppo_trains_with_vec_monitor_and_vec_normalize():
    env = VecNormalize(VecMonitor(lorentz_gym.make_sb3_vec_env(8, seed=0, max_episode_steps=64, backend="reference")))
    model = PPO("MlpPolicy", env, n_steps=128, batch_size=256, n_epochs=2, seed=0, verbose=0, device="cpu")
    model.learn(total_timesteps=2048)
    assert model.num_timesteps >= 2048
    assert len(model.ep_info_buffer) > 0  # VecMonitor saw whole episodes
    assert all(np.isfinite(ep["r"]) and 1 <= ep["l"] <= 64 for ep in model.ep_info_buffer)
    obs = env.reset()
    actions, _ = model.predict(obs, deterministic=True)
    assert actions.shape == (8, 1)


def test_eval_callback_reads_is_success():
    train_env = lorentz_gym.make_sb3_vec_env(
        4, seed=1, action_type="discrete", max_episode_steps=16, backend="reference"
    )
    eval_env = lorentz_gym.make_sb3_vec_env(
        2, seed=2, action_type="discrete", max_episode_steps=16, backend="reference"
    )
    callback = EvalCallback(eval_env, n_eval_episodes=4, eval_freq=64, verbose=0)
    model = PPO("MlpPolicy", train_env, n_steps=64, batch_size=64, n_epochs=1, seed=0, verbose=0, device="cpu")
    model.learn(total_timesteps=256, callback=callback)
    assert len(callback._is_success_buffer) == 4
    assert all(isinstance(s, bool) for s in callback._is_success_buffer)
    # evaluate_policy with a callback reading is_success at episode ends, as EvalCallback does
    successes = []

    def read(locals_, _globals):
        if locals_["done"]:
            successes.append(locals_["info"].get("is_success"))

    rewards, lengths = evaluate_policy(model, eval_env, n_eval_episodes=4, callback=read, return_episode_rewards=True)
    assert len(rewards) == 4 and all(n == 16 for n in lengths)
    assert len(successes) >= 4 and all(isinstance(s, bool) for s in successes)


def test_vec_env_methods():
    env = lorentz_gym.make_sb3_vec_env(3, seed=4, backend="reference")
    obs = env.reset()
    assert obs.shape == (3, 8)
    assert env.get_attr("render_mode") == [None, None, None]
    assert env.get_attr("observation_space", indices=[0])[0] == env.observation_space
    theta = env.get_attr("theta")
    assert all(isinstance(t, float) for t in theta)
    env.set_attr("target", 1.5, indices=[1])
    assert env.get_attr("target")[1] == 1.5
    assert env.env_is_wrapped(Monitor) == [False, False, False]
    before = env.get_attr("theta")
    new = env.env_method("reset", indices=[2], options={"theta": 0.25})
    assert len(new) == 1 and new[0].shape == (8,)
    after = env.get_attr("theta")
    assert after[2] == 0.25 and after[:2] == before[:2]
    assert env.seed(10) == [10, 11, 12]
    o1 = env.reset()
    env.seed(10)
    np.testing.assert_array_equal(env.reset(), o1)
    env.set_options({"theta": 0.0, "theta_dot": 0.0})
    env.reset()
    assert env.get_attr("theta") == [0.0, 0.0, 0.0]
    with pytest.warns(UserWarning):
        assert env.render() is None
    assert env.get_images() == [None, None, None]
    infos = env.step(np.zeros((3, 1), dtype=np.float32))[3]
    assert set(INFO_KEYS) <= set(infos[0])
    env.close()
    with pytest.raises(ValueError, match="n_envs"):
        lorentz_gym.make_sb3_vec_env(0)
    with pytest.raises(ValueError, match="dt"):
        lorentz_gym.make_sb3_vec_env(2, dt=-1.0)


def test_import_lorentz_gym_does_not_import_sb3():
    code = (
        "import sys, lorentz_gym, lorentz_gym.vector, gymnasium as gym;"
        "gym.make_vec('LorentzPendulum-v0', num_envs=2, backend='numpy').reset(seed=0);"
        "bad = [m for m in ('stable_baselines3', 'torch', 'matplotlib', 'scipy') if m in sys.modules];"
        "assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
