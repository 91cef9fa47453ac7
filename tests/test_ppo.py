"""The PPO names kept for compatibility (agents.ppo over agents.learned) and the shipped PPO agents' records."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("torch")

from agents.features import feature_dim  # noqa: E402
from agents.learned import LearnedPolicy  # noqa: E402
from agents.learned_hparams import load_hyperparams  # noqa: E402
from agents.ppo import PPOPolicy, load_ppo_policy, load_ppo_policy_from_files, trained_paths  # noqa: E402


@pytest.mark.parametrize("action_type", ["continuous", "discrete"])
def test_compat_loaders(action_type):
    env = gym.make("LorentzPendulum-v0", action_type=action_type)
    policy = load_ppo_policy(env)
    assert PPOPolicy is LearnedPolicy and isinstance(policy, PPOPolicy) and policy.action_type == action_type
    paths = trained_paths(action_type)
    assert paths["vecnormalize"].suffix == ".npz"
    same = load_ppo_policy_from_files(paths["model"], paths["vecnormalize"], paths["manifest"])
    obs = np.stack([env.reset(seed=s)[0] for s in range(8)])
    np.testing.assert_array_equal(policy.predict(obs)[0], same.predict(obs)[0])
    # without a manifest the action type is read off the network; its input features must be named
    features = PPO_FEATURES[action_type]
    if features is not None:
        with pytest.raises(ValueError, match="observation_features"):
            load_ppo_policy_from_files(paths["model"], paths["vecnormalize"])
    bare = load_ppo_policy_from_files(paths["model"], paths["vecnormalize"], observation_features=features)
    assert bare.action_type == action_type
    np.testing.assert_array_equal(bare.predict(obs)[0], policy.predict(obs)[0])
    # the statistics cover the network's inputs: the env's 8 entries and the policy's input features
    assert policy.obs_mean is not None and policy.obs_mean.shape == (8 + feature_dim(policy.observation_features),)
    # deterministic=False samples (PPO), reproducibly for a seed, within the action space
    policy.seed(1)
    a1 = policy.predict(obs, deterministic=False)[0]
    policy.seed(1)
    np.testing.assert_array_equal(a1, policy.predict(obs, deterministic=False)[0])
    assert all(env.action_space.contains(np.asarray(a, dtype=env.action_space.dtype)) for a in a1)


#: the policy input features of each shipped PPO agent (round 10: continuous only; agents/README.md)
PPO_FEATURES = {"continuous": "pole-phase", "discrete": None}


@pytest.mark.parametrize("action_type", ["continuous", "discrete"])
def test_shipped_ppo_records(action_type):
    manifest = json.loads(trained_paths(action_type)["manifest"].read_text())
    assert manifest["command"].startswith(("lorentz-gym train", "python -m agents.train", "python benchmarks/"))
    assert manifest["timesteps_trained"] <= 3_100_000
    assert manifest["final_eval"]["n_episodes"] == 200
    assert manifest["vec_env"].startswith("lorentz_gym.make_sb3_vec_env")
    # selected on the trainer's default 300 model-selection episodes, with the committed recipe's budget
    assert manifest["best_checkpoint"]["periodic_eval_episodes"] == 300
    assert manifest["timesteps_requested"] == load_hyperparams("ppo", action_type)["n_timesteps"]
    # the shipped agent is the committed recipe, its policy input features included
    assert manifest["hyperparams"] == load_hyperparams("ppo", action_type)
    assert manifest.get("observation_features") == PPO_FEATURES[action_type]


def test_rejects_other_envs_and_level_counts():
    with pytest.raises(ValueError, match="LorentzPendulum"):
        load_ppo_policy(gym.make("CartPole-v1"))
    env = gym.make("LorentzPendulum-v0", action_type="discrete", alpha_levels=[-1.0, 1.0])
    with pytest.raises(ValueError, match="alpha_levels"):
        load_ppo_policy(env)
