"""PPO baselines: the training CLI (smoke run), the shipped agents and their loader."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from agents.ppo import PPOPolicy, load_ppo_policy, load_ppo_policy_from_files, trained_paths  # noqa: E402
from agents.train import (  # noqa: E402
    DISCRETE_ENV_ID,
    ENV_IDS,
    artifact_paths,
    evaluate_policy_success,
    load_hyperparams,
    prepare_hyperparams,
)

ROOT = Path(__file__).resolve().parent.parent
SMOKE_ARGS = [
    "--timesteps",
    "2048",
    "--n-envs",
    "2",
    "--eval-freq",
    "2048",
    "--eval-episodes",
    "2",
    "--final-episodes",
    "3",
    "--hp",
    "n_steps=512",
    "--hp",
    "batch_size=256",
    "--hp",
    "n_epochs=2",
    "--no-progress-bar",
]


def _check_run(out: Path, action_type: str, command_prefix: str) -> dict:
    paths = artifact_paths(out, action_type)
    assert paths["model"].is_file() and paths["vecnormalize"].is_file() and paths["manifest"].is_file()
    manifest = json.loads(paths["manifest"].read_text())
    assert manifest["command"].startswith(command_prefix)
    assert manifest["action_type"] == action_type and manifest["seed"] == 3
    assert manifest["timesteps_trained"] >= 2048 and manifest["n_envs"] == 2
    assert manifest["train_wall_time_s"] > 0
    fe = manifest["final_eval"]
    assert fe["n_episodes"] == 3 and 0.0 <= fe["success_rate"] <= 1.0
    for key in ("stable_baselines3", "torch", "gymnasium", "numpy", "lorentz_gym", "python"):
        assert manifest["versions"][key]
    assert manifest["hyperparams"]["n_steps"] == 512
    policy = load_ppo_policy_from_files(paths["model"], paths["vecnormalize"], paths["manifest"])
    env = gym.make("LorentzPendulum-v0", action_type=action_type)
    obs, _ = env.reset(seed=0)
    action, state = policy.predict(obs)
    assert state is None and env.action_space.contains(np.asarray(action, dtype=env.action_space.dtype))
    return manifest


def test_smoke_training_module_cli(tmp_path):
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "agents.train", "--action-type", "discrete", "--seed", "3", "--out", str(out)]
    cmd += ["--log-dir", str(tmp_path / "logs"), "--vec-env", "dummy", *SMOKE_ARGS]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "[eval]" in proc.stdout
    _check_run(out, "discrete", "python -m agents.train --action-type discrete --seed 3")


def test_smoke_training_lorentz_gym_verb(tmp_path):
    from agents.cli import main

    out = tmp_path / "out"
    argv = ["train", "--action-type", "continuous", "--seed", "3", "--out", str(out)]
    argv += ["--log-dir", str(tmp_path / "logs"), *SMOKE_ARGS]
    pytest.importorskip("lorentz_gym.sb3")
    argv += ["--vec-env", "native-numpy"]  # the batched adapter (its numpy backend: no compile time)
    assert main(argv) == 0
    manifest = _check_run(out, "continuous", "lorentz-gym ")
    assert manifest["vec_env"].startswith("lorentz_gym.make_sb3_vec_env")


def test_hyperparams_zoo_format():
    for action_type, key in ENV_IDS.items():
        raw = load_hyperparams(action_type)
        for required in ("n_envs", "n_timesteps", "policy", "normalize", "gamma"):
            assert required in raw, (key, required)
        settings, ppo_kwargs = prepare_hyperparams(raw)
        assert settings["n_timesteps"] <= 3_000_000
        assert settings["normalize"]["norm_obs"] is True
        assert callable(ppo_kwargs["learning_rate"])
        assert isinstance(ppo_kwargs["policy_kwargs"], dict)
    assert gym.spec(DISCRETE_ENV_ID).kwargs["action_type"] == "discrete"
    with pytest.raises(ValueError, match="action_type"):
        load_hyperparams("binary")


@pytest.mark.parametrize("action_type", ["continuous", "discrete"])
def test_shipped_agent_files_small_with_manifest(action_type):
    paths = trained_paths(action_type)
    for p in paths.values():
        assert p.is_file(), p
    assert paths["model"].stat().st_size < 5 * 1024 * 1024
    manifest = json.loads(paths["manifest"].read_text())
    assert manifest["command"].startswith("python -m agents.train")
    assert manifest["timesteps_trained"] <= 3_100_000
    assert manifest["final_eval"]["n_episodes"] == 200
    assert manifest["final_eval"]["success_rate"] >= 0.9


def _random_policy(action_space, seed):
    space = gym.spaces.Box(-1, 1, (1,), np.float32) if isinstance(action_space, gym.spaces.Box) else action_space
    space.seed(seed)
    return lambda obs: np.stack([space.sample() for _ in range(len(obs))])


@pytest.mark.parametrize("action_type", ["continuous", "discrete"])
def test_shipped_agent_beats_random(action_type):
    env = gym.make("LorentzPendulum-v0", action_type=action_type)
    policy = load_ppo_policy(env)
    seed = 424_242  # not a training, model-selection or final-evaluation seed
    ppo = evaluate_policy_success(lambda o: policy.predict(o)[0], {"action_type": action_type}, 20, seed, batch=20)
    rnd = evaluate_policy_success(_random_policy(env.action_space, 0), {"action_type": action_type}, 20, seed, batch=20)
    assert ppo["success_rate"] >= 0.75
    assert ppo["success_rate"] >= rnd["success_rate"] + 0.5


@pytest.mark.parametrize("action_type", ["continuous", "discrete"])
def test_load_ppo_policy_single_batch_and_vector(action_type):
    env = gym.make("LorentzPendulum-v0", action_type=action_type)
    policy = load_ppo_policy(env)
    assert isinstance(policy, PPOPolicy) and policy.action_type == action_type
    obs, _ = env.reset(seed=5)
    a1, _ = policy.predict(obs)
    assert env.action_space.contains(np.asarray(a1, dtype=env.action_space.dtype))
    batch = np.stack([env.reset(seed=s)[0] for s in range(4)])
    ab, _ = policy.predict(batch)
    assert len(ab) == 4
    # a batch gives the row-by-row actions, and the unwrapped env works too
    for i in range(4):
        np.testing.assert_allclose(np.asarray(policy.predict(batch[i])[0]), np.asarray(ab[i]), atol=1e-6)
    assert load_ppo_policy(env.unwrapped).action_type == action_type
    # deterministic: the same observation gives the same action
    np.testing.assert_array_equal(np.asarray(policy(obs)), np.asarray(policy(obs)))
    # the normalization is the training one, applied by hand
    assert policy.obs_mean is not None and policy.obs_mean.shape == obs.shape
    # an SB3 VecEnv (not wrapped in VecNormalize) is accepted too
    from stable_baselines3.common.env_util import make_vec_env

    venv = make_vec_env("LorentzPendulum-v0", n_envs=2, seed=0, env_kwargs={"action_type": action_type})
    assert load_ppo_policy(venv).action_type == action_type
    vobs = venv.reset()
    venv.step(policy.predict(vobs)[0])
    venv.close()


def test_load_ppo_policy_native_vector_env():
    pytest.importorskip("lorentz_gym.vector")
    # numpy backend: no numba compile time in the test
    venv = gym.make_vec("LorentzPendulum-v0", num_envs=3, vectorization_mode="vector_entry_point", backend="numpy")
    policy = load_ppo_policy(venv)
    assert policy.action_type == "continuous"
    obs, _ = venv.reset(seed=0)
    actions, _ = policy.predict(obs)
    assert actions.shape == (3, 1)
    venv.step(actions)
    venv.close()
    from lorentz_gym import make_sb3_vec_env

    sb3_venv = make_sb3_vec_env(2, seed=0, action_type="discrete", backend="numpy")
    assert load_ppo_policy(sb3_venv).action_type == "discrete"
    sb3_venv.close()


def test_load_ppo_policy_rejects_other_envs():
    with pytest.raises(ValueError, match="LorentzPendulum"):
        load_ppo_policy(gym.make("CartPole-v1"))
    env = gym.make("LorentzPendulum-v0", action_type="discrete", alpha_levels=[-1.0, 1.0])
    with pytest.raises(ValueError, match="alpha_levels"):
        load_ppo_policy(env)


@pytest.mark.parametrize("action_type", ["continuous", "discrete"])
def test_make_policy_ppo(action_type):
    from agents.policies import make_policy

    env = gym.make("LorentzPendulum-v0", action_type=action_type)
    policy = make_policy("ppo", env)
    assert isinstance(policy, PPOPolicy) and policy.action_type == action_type
    assert make_policy("ppo", env.unwrapped.config).action_type == action_type
    obs, _ = env.reset(seed=11)
    for _ in range(5):
        action, state = policy.predict(obs, deterministic=True)
        assert state is None
        obs, _, terminated, truncated, _ = env.step(action)
        assert not (terminated or truncated)
