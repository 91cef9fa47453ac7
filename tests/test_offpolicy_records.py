"""The shipped SAC, TD3 and DQN agents were trained with the committed recipes (agents/hyperparams/*.yml)."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("torch")

from agents.learned import trained_paths  # noqa: E402
from agents.learned_hparams import load_hyperparams  # noqa: E402

OFF_POLICY = [("sac", "continuous"), ("td3", "continuous"), ("dqn", "discrete")]


@pytest.mark.parametrize(("algo", "action_type"), OFF_POLICY)
def test_shipped_off_policy_agent_matches_its_yaml(algo, action_type):
    """A YAML edited without retraining (or an agent trained with other overrides) fails here."""
    manifest = json.loads(trained_paths(algo, action_type)["manifest"].read_text())
    recipe = load_hyperparams(algo, action_type)
    # the budget: the YAML's n_timesteps, or the same number given as --timesteps
    assert manifest["timesteps_requested"] == int(recipe["n_timesteps"])
    trained = manifest["hyperparams"]
    for key, value in recipe.items():
        if key != "n_timesteps":
            assert trained.get(key) == value, key
    # replay ratio = gradient steps per env step = gradient_steps / (train_freq * n_envs)
    ratio = recipe["gradient_steps"] / (recipe["train_freq"] * recipe["n_envs"])
    assert manifest["n_envs"] == recipe["n_envs"]
    assert manifest["replay_ratio"] == pytest.approx(ratio)
    # scored on the trainer's 200 held-out episodes; the shipped checkpoint is one it evaluated
    assert manifest["final_eval"]["n_episodes"] == 200
    assert manifest["best_checkpoint"]["timesteps"] in [row["timesteps"] for row in manifest["periodic_eval"]]
    assert manifest["timesteps_trained"] >= manifest["best_checkpoint"]["timesteps"]
