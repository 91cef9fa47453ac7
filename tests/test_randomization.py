"""agents.randomization.ActuatorGainRandomization: a training episode with gain g is the env at alpha_gain = g;
gains are drawn per episode (on discrete actions, into the env itself); bad settings raise ValueError."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from _vec_rollout import rollout_observations  # noqa: E402

import lorentz_gym  # noqa: E402
from agents.curriculum import apply_wrapper, wrapper_specs  # noqa: E402
from agents.randomization import ActuatorGainRandomization  # noqa: E402


def test_gain_episode_is_the_env_at_that_alpha_gain():
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.5, 1.5, size=(60, 4, 1)).astype(np.float32)  # beyond the bounds too: clipped first
    wrapped = ActuatorGainRandomization(lorentz_gym.make_sb3_vec_env(4), fraction=1.0, low=0.7, high=0.7, seed=1)
    plant = lorentz_gym.make_sb3_vec_env(4, alpha_gain=0.7)
    nominal = lorentz_gym.make_sb3_vec_env(4)
    a, b, c = (
        rollout_observations(wrapped, actions),
        rollout_observations(plant, actions),
        rollout_observations(nominal, actions),
    )
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-5)  # float32 observations of the same trajectory
    assert np.abs(a - c).max() > 1e-2  # and not the nominal plant's


def _multi_discrete_env():
    import gymnasium as gym

    class MultiDiscreteEnv(gym.Env):
        observation_space = gym.spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)
        action_space = gym.spaces.MultiDiscrete([2, 2])

        def reset(self, *, seed=None, options=None):
            return np.zeros(1, dtype=np.float32), {}

        def step(self, action):
            return np.zeros(1, dtype=np.float32), 0.0, True, False, {}

    return MultiDiscreteEnv()


def test_discrete_gain_episode_is_the_env_at_that_alpha_gain():
    """Discrete actions: the wrapper sets the env's own per-env gains, so the episode is the env's at alpha_gain
    = g exactly (the same float64 product), and the level indices pass through unchanged."""
    rng = np.random.default_rng(2)
    actions = rng.integers(0, 7, size=(60, 4))
    wrapped = ActuatorGainRandomization(
        lorentz_gym.make_sb3_vec_env(4, action_type="discrete"), fraction=1.0, low=0.7, high=0.7, seed=1
    )
    plant = lorentz_gym.make_sb3_vec_env(4, action_type="discrete", alpha_gain=0.7)
    nominal = lorentz_gym.make_sb3_vec_env(4, action_type="discrete")
    a, b, c = (
        rollout_observations(wrapped, actions),
        rollout_observations(plant, actions),
        rollout_observations(nominal, actions),
    )
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c).max() > 1e-2
    np.testing.assert_array_equal(wrapped.unwrapped.venv.alpha_gains, np.full(4, 0.7))


def test_discrete_gains_over_single_envs():
    """Over a DummyVecEnv of single envs (``--vec-env dummy``) the wrapper sets each env's gain
    (``set_alpha_gain``): the episode is the env's at alpha_gain = g, bit for bit."""

    def envs(**kwargs):
        return _dummy(3, **kwargs)

    actions = np.random.default_rng(3).integers(0, 7, size=(40, 3))
    wrapped = ActuatorGainRandomization(envs(), fraction=1.0, low=0.8, high=0.8, seed=0)
    np.testing.assert_array_equal(
        rollout_observations(wrapped, actions), rollout_observations(envs(alpha_gain=0.8), actions)
    )
    assert wrapped.get_attr("alpha_gain") == [0.8, 0.8, 0.8]
    assert np.abs(rollout_observations(envs(), actions) - rollout_observations(wrapped, actions)).max() > 1e-2


def test_discrete_gain_multiplies_the_envs_own_gain():
    """As on continuous actions (the scaled action times the env's alpha_gain), g multiplies the env's own gain."""
    actions = np.random.default_rng(4).integers(0, 7, size=(30, 2))
    for make in (
        lambda g: lorentz_gym.make_sb3_vec_env(2, action_type="discrete", alpha_gain=g),
        lambda g: _dummy(2, alpha_gain=g),
    ):
        wrapped = ActuatorGainRandomization(make(0.9), fraction=1.0, low=0.8, high=0.8, seed=0)
        np.testing.assert_array_equal(
            rollout_observations(wrapped, actions), rollout_observations(make(0.9 * 0.8), actions)
        )


def _dummy(n, **kwargs):
    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv

    return DummyVecEnv([lambda: gym.make("LorentzPendulumDiscrete-v0", **kwargs)] * n)


def test_discrete_gains_follow_the_episodes():
    venv = ActuatorGainRandomization(
        lorentz_gym.make_sb3_vec_env(64, max_episode_steps=3, action_type="discrete"),
        fraction=0.5,
        low=0.6,
        high=0.9,
        seed=4,
    )
    venv.reset()
    plant = venv.unwrapped.venv
    first = venv.gains.copy()
    np.testing.assert_array_equal(plant.alpha_gains, first)
    assert 10 < (first != 1.0).sum() < 54
    for _ in range(3):
        venv.step(np.full(64, 6))
    assert not np.array_equal(venv.gains, first)
    np.testing.assert_array_equal(plant.alpha_gains, venv.gains)  # the next episodes' gains are in the env


def test_fraction_zero_is_the_nominal_env():
    rng = np.random.default_rng(1)
    actions = rng.uniform(-1, 1, size=(30, 3, 1)).astype(np.float32)
    wrapped = ActuatorGainRandomization(lorentz_gym.make_sb3_vec_env(3), fraction=0.0, seed=1)
    np.testing.assert_array_equal(
        rollout_observations(wrapped, actions), rollout_observations(lorentz_gym.make_sb3_vec_env(3), actions)
    )
    assert wrapped.n_randomized == 0 and np.all(wrapped.gains == 1.0)


def test_gains_are_drawn_per_episode_within_the_range():
    venv = ActuatorGainRandomization(
        lorentz_gym.make_sb3_vec_env(64, max_episode_steps=5), fraction=0.5, low=0.6, high=0.9, seed=3
    )
    venv.reset()
    first = venv.gains.copy()
    drawn = first != 1.0
    assert 10 < drawn.sum() < 54  # about half of 64
    assert np.all((first[drawn] >= 0.6) & (first[drawn] <= 0.9))
    for _ in range(4):
        venv.step(np.zeros((64, 1), dtype=np.float32))
        np.testing.assert_array_equal(venv.gains, first)  # kept within the episode
    _, _, dones, _ = venv.step(np.zeros((64, 1), dtype=np.float32))  # every episode ends at step 5
    assert dones.all()
    assert not np.array_equal(venv.gains, first)
    assert venv.n_randomized > drawn.sum()


def test_draws_are_independent_of_the_curriculum_with_the_same_seed():
    """The trainer seeds every wrapper with the training seed; the gain wrapper's first draw over the envs must not
    be the training curriculum's (``default_rng(seed).random(n) < fraction``, its first call)."""
    for seed in (0, 1, 2):
        venv = ActuatorGainRandomization(lorentz_gym.make_sb3_vec_env(512), fraction=0.25, seed=seed)
        venv.reset()
        curriculum_first = np.random.default_rng(seed).random(512) < 0.25
        gained = venv.gains != 1.0
        assert not np.array_equal(gained, curriculum_first)
        assert (gained & curriculum_first).sum() < 0.5 * curriculum_first.sum()  # about a quarter, not all


def test_yaml_spec_and_errors():
    (spec,) = wrapper_specs([{"agents.randomization.ActuatorGainRandomization": {"fraction": 0.5, "low": 0.6}}])
    venv, described = apply_wrapper(lorentz_gym.make_sb3_vec_env(2), spec, seed=0)
    assert isinstance(venv, ActuatorGainRandomization) and "ActuatorGainRandomization" in described
    with pytest.raises(ValueError, match="unknown argument"):
        wrapper_specs([{"agents.randomization.ActuatorGainRandomization": {"gain": 0.5}}])
    for kwargs, name in (({"high": 1.2}, "high"), ({"low": 0.0}, "low"), ({"low": 0.9, "high": 0.8}, "low")):
        with pytest.raises(ValueError, match=name):
            ActuatorGainRandomization(lorentz_gym.make_sb3_vec_env(2), **kwargs)
    with pytest.raises(ValueError, match="fraction"):
        ActuatorGainRandomization(lorentz_gym.make_sb3_vec_env(2), fraction=1.5)
    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv, VecEnvWrapper

    with pytest.raises(ValueError, match="set_alpha_gain"):  # discrete: the gains go into the env itself
        ActuatorGainRandomization(DummyVecEnv([lambda: gym.make("CartPole-v1")]))
    with pytest.raises(ValueError, match="Box .* or Discrete"):
        ActuatorGainRandomization(DummyVecEnv([_multi_discrete_env]))

    class Wide(VecEnvWrapper):
        def __init__(self, venv):
            super().__init__(venv, action_space=gym.spaces.Box(-2.0, 2.0, (1,), dtype=np.float32))

        def reset(self):
            return self.venv.reset()

        def step_wait(self):
            return self.venv.step_wait()

    with pytest.raises(ValueError, match=r"action bounds \[-1, 1\]"):
        ActuatorGainRandomization(Wide(lorentz_gym.make_sb3_vec_env(2)))
