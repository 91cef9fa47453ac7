"""The policy output scale (agents.actions): the env action, the training wrapper, bad settings, and an agent
trained with it (manifest, loading, the numpy policy against SB3's)."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from _cli_smoke import tiny_train_argv  # noqa: E402
from _vec_rollout import rollout_observations  # noqa: E402

import lorentz_gym  # noqa: E402
from agents.actions import MAX_ACTION_SCALE, ActionScale, check_action_scale, scaled_action  # noqa: E402
from agents.curriculum import action_scale, apply_wrapper, wrapper_specs  # noqa: E402

SCALE = "agents.actions.ActionScale"
CURRICULUM = "agents.curriculum.RestStartCurriculum"


def test_scaled_action_is_the_clipped_multiple():
    a = np.array([-2.0, -1.0, -0.4, -0.25, 0.0, 0.1, 0.25, 0.5, 3.0], dtype=np.float32)
    np.testing.assert_array_equal(scaled_action(a, 4.0), np.array([-1, -1, -1, -1, 0, 0.4, 1, 1, 1], dtype=np.float32))
    np.testing.assert_array_equal(scaled_action(a, None), np.clip(a, -1, 1))
    np.testing.assert_array_equal(scaled_action(a, 1.0), np.clip(a, -1, 1))
    assert scaled_action(a, 2.5).dtype == np.float32


def test_the_wrapper_drives_the_env_with_the_scaled_actions():
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.5, 1.5, size=(40, 3, 1)).astype(np.float32)
    wrapped = ActionScale(lorentz_gym.make_sb3_vec_env(3), scale=3.0)
    plain = lorentz_gym.make_sb3_vec_env(3)
    np.testing.assert_array_equal(
        rollout_observations(wrapped, actions), rollout_observations(plain, scaled_action(actions, 3.0))
    )
    assert (
        np.abs(
            rollout_observations(wrapped, actions) - rollout_observations(lorentz_gym.make_sb3_vec_env(3), actions)
        ).max()
        > 1e-3
    )


@pytest.mark.parametrize("bad", [0.5, 0.0, -2.0, MAX_ACTION_SCALE + 1, float("nan"), float("inf"), "2"])
def test_bad_scales_raise_naming_the_setting(bad):
    with pytest.raises(ValueError, match="ActionScale scale"):
        ActionScale(lorentz_gym.make_sb3_vec_env(2), scale=bad)
    with pytest.raises(ValueError, match="action_scale"):
        check_action_scale(bad)


def test_discrete_actions_are_refused():
    with pytest.raises(ValueError, match="continuous actions"):
        ActionScale(lorentz_gym.make_sb3_vec_env(2, action_type="discrete"))


def test_specs_give_the_scale_and_allow_one_entry():
    specs = wrapper_specs([{CURRICULUM: {"fraction": 0.5}}, {SCALE: {"scale": 2.5}}])
    assert action_scale(specs) == 2.5
    assert action_scale(wrapper_specs([SCALE])) == 2.0  # the wrapper's default
    assert action_scale(wrapper_specs([CURRICULUM])) is None and action_scale(None) is None
    venv, described = apply_wrapper(lorentz_gym.make_sb3_vec_env(2), specs, seed=0)
    assert isinstance(venv, ActionScale) and venv.scale == 2.5 and described.endswith(f"{SCALE}(scale=2.5)")
    with pytest.raises(ValueError, match="at most once"):
        action_scale(wrapper_specs([SCALE, SCALE]))
    with pytest.raises(ValueError, match="ActionScale scale"):
        action_scale(wrapper_specs([{SCALE: {"scale": 20}}]))
    with pytest.raises(ValueError, match="unknown argument"):
        wrapper_specs([{SCALE: {"gain": 2}}])


def test_an_agent_trained_with_a_scale_loads_and_acts_as_sb3_does(tmp_path):
    import gymnasium as gym
    from stable_baselines3 import PPO

    from agents import make_policy
    from agents.cli import main
    from agents.learned import load_learned_policy_from_files

    out = tmp_path / "out"
    # log sigma 1: the tiny model's actions reach past 1/scale, so the scale shows in them
    hp = ("policy_kwargs=dict(net_arch=[16], log_std_init=1.0)",)
    assert main(tiny_train_argv(out, "continuous", f"[{{{SCALE}: {{scale: 3.0}}}}]", hp)) == 0
    manifest_path = out / "ppo-continuous.manifest.json"
    manifest = json.loads(manifest_path.read_text())
    assert manifest["action_scale"] == 3.0 and manifest["numpy_vs_sb3_action_difference"] <= 1e-5
    env = gym.make("LorentzPendulum-v0")
    policy = make_policy("ppo", env, directory=out)
    assert policy.action_scale == 3.0
    batch = np.random.default_rng(2).uniform(-1, 1, size=(64, 8)).astype(np.float32)
    model = PPO.load(out / "ppo-continuous.zip", device="cpu")
    theirs, _ = model.predict(policy.normalize(batch), deterministic=True)
    np.testing.assert_allclose(policy(batch), scaled_action(theirs, 3.0), rtol=0, atol=1e-5)
    # the stochastic actions are scaled too: with sigma e^1 most of them saturate at 3x
    policy.seed(0)
    sampled = policy.predict(batch, deterministic=False)[0]
    assert np.mean(np.abs(sampled) == 1.0) > 0.5
    with pytest.raises(ValueError, match="action_scale"):
        load_learned_policy_from_files(
            out / "ppo-continuous.zip", out / "ppo-continuous.vecnormalize.npz", manifest_path, action_scale=2.0
        )
    # without the manifest the scale must be given, and only a continuous policy takes one
    bare = load_learned_policy_from_files(
        out / "ppo-continuous.zip", out / "ppo-continuous.vecnormalize.npz", algo="ppo", action_scale=3.0
    )
    np.testing.assert_array_equal(bare(batch), policy(batch))
    with pytest.raises(ValueError, match="continuous actions only"):
        load_learned_policy_from_files(
            out / "ppo-continuous.zip", algo="ppo", action_type="discrete", n_levels=1, action_scale=2.0
        )
