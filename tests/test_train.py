"""The training CLI for every algorithm: smoke runs, hyperparameter files, bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from agents.learned import ALGOS, trained_paths  # noqa: E402
from agents.learned_hparams import ENV_IDS, hyperparams_path, load_hyperparams, prepare_hyperparams  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
FAST = ["--timesteps", "1024", "--n-envs", "4", "--eval-freq", "1024", "--eval-episodes", "2", "--final-episodes", "3"]
FAST += ["--no-progress-bar"]
#: per algorithm: overrides that keep a smoke run to a few seconds
SMALL = {
    # the shipped PPO entries' DP demonstrations on a 4-target bank (the full one is 128 DP solves on a cold cache)
    "ppo": ["n_steps=128", "batch_size=256", "n_epochs=1", "imitation={aux_fraction: 0.8, n_targets: 4, steps: 16}"],
    "a2c": ["n_steps=8"],
    "sac": ["learning_starts=256", "gradient_steps=1", "batch_size=64"],
    "td3": ["learning_starts=256", "gradient_steps=1", "batch_size=64"],
    "dqn": ["learning_starts=256", "gradient_steps=1", "batch_size=64"],
}
NET = {"ppo": "dict(net_arch=dict(pi=[16], vf=[16]))", "a2c": "dict(net_arch=dict(pi=[16], vf=[16]))"}
PAIRS = [(algo, t) for algo, types in ALGOS.items() for t in types]


def _smoke_argv(algo: str, action_type: str, out: Path) -> list[str]:
    argv = ["train", "--algo", algo, "--action-type", action_type, "--seed", "3", "--out", str(out)]
    argv += ["--log-dir", str(out / "logs"), *FAST]
    for hp in [*SMALL[algo], f"policy_kwargs={NET.get(algo, 'dict(net_arch=[16])')}"]:
        argv += ["--hp", hp]
    return argv


@pytest.mark.parametrize(("algo", "action_type"), PAIRS)
def test_smoke_training_every_algorithm_through_the_cli(tmp_path, algo, action_type):
    from agents.cli import main
    from agents.policies import make_policy

    out = tmp_path / "out"
    assert main(_smoke_argv(algo, action_type, out)) == 0
    paths = trained_paths(algo, action_type, out)
    assert paths["model"].is_file() and paths["manifest"].is_file() and paths["vecnormalize"].is_file()
    manifest = json.loads(paths["manifest"].read_text())
    assert manifest["algo"] == algo and manifest["action_type"] == action_type and manifest["seed"] == 3
    assert manifest["command"].startswith("lorentz-gym ")
    assert manifest["timesteps_trained"] >= 1024 and manifest["n_envs"] == 4
    assert manifest["vec_env"].startswith("lorentz_gym.make_sb3_vec_env")
    assert manifest["steps_per_second"] > 0 and manifest["final_eval"]["n_episodes"] == 3
    assert [row["timesteps"] for row in manifest["periodic_eval"]][-1] == manifest["timesteps_trained"]
    assert set(manifest["files"]) == {"model", "vecnormalize"}
    # the numpy actor reproduces SB3's deterministic actions
    assert manifest["numpy_vs_sb3_action_difference"] <= (1e-4 if action_type == "continuous" else 0.02)
    if algo in ("sac", "td3", "dqn"):
        assert manifest["replay_ratio"] == pytest.approx(1 / 4)
    if algo == "ppo":  # both shipped PPO entries train with the DP's demonstrations
        assert manifest["imitation"]["settings"]["n_targets"] == 4 and manifest["imitation"]["cloning_steps"] > 0
    env = gym.make("LorentzPendulum-v0", action_type=action_type)
    policy = make_policy(algo, env, directory=out)
    obs, _ = env.reset(seed=0)
    action, state = policy.predict(obs)
    assert state is None and env.action_space.contains(np.asarray(action, dtype=env.action_space.dtype))


def test_model_selection_uses_the_default_episode_count(tmp_path):
    """Without --eval-episodes the periodic (model-selection) evaluations run PERIODIC_EVAL_EPISODES episodes."""
    from agents.cli import main
    from agents.train import PERIODIC_EVAL_EPISODES

    assert PERIODIC_EVAL_EPISODES == 300
    out = tmp_path / "out"
    argv = _smoke_argv("ppo", "discrete", out)
    i = argv.index("--eval-episodes")
    del argv[i : i + 2]
    assert main(argv) == 0
    manifest = json.loads(trained_paths("ppo", "discrete", out)["manifest"].read_text())
    assert manifest["best_checkpoint"]["periodic_eval_episodes"] == PERIODIC_EVAL_EPISODES
    assert {row["n_episodes"] for row in manifest["periodic_eval"]} == {PERIODIC_EVAL_EPISODES}


def test_module_entry_point_and_dummy_vec_env(tmp_path):
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "agents.train", *_smoke_argv("ppo", "discrete", out)[1:], "--vec-env", "dummy"]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "[eval]" in proc.stdout
    manifest = json.loads(trained_paths("ppo", "discrete", out)["manifest"].read_text())
    assert manifest["command"].startswith("python -m agents.train --algo ppo --action-type discrete")
    assert manifest["vec_env"].startswith("stable_baselines3.make_vec_env")


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--algo", "sac", "--action-type", "discrete"], "supports ['continuous']"),
        (["--algo", "td3", "--action-type", "discrete"], "supports ['continuous']"),
        (["--algo", "dqn", "--action-type", "continuous"], "supports ['discrete']"),
        (["--algo", "ppo", "--action-type", "continuous", "--hp", "learning_starts=5"], "not PPO arguments"),
        (["--algo", "ppo", "--action-type", "continuous", "--timesteps", "0"], "timesteps"),
        (["--algo", "ppo", "--action-type", "continuous", "--env-kwargs", "[1]"], "--env-kwargs"),
        (["--algo", "ppo", "--action-type", "discrete", "--hp", "gamma=1.5"], "gamma must be a number in (0, 1]"),
        (["--algo", "ppo", "--action-type", "discrete", "--hp", "batch_size=0"], "batch_size must be an integer"),
    ],
)
def test_bad_input_one_line_exit_2(tmp_path, capsys, argv, message):
    from agents.cli import main

    assert main(["train", *argv, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1 and "Traceback" not in err
    assert not (tmp_path / "o" / "logs").exists()


def test_out_path_under_a_file_fails_before_training(tmp_path, capsys):
    from agents.cli import console

    blocker = tmp_path / "file"
    blocker.write_text("")
    assert console(["train", "--action-type", "continuous", "--out", str(blocker / "sub")]) == 2
    err = capsys.readouterr().err
    assert "--out" in err and "Traceback" not in err


@pytest.mark.parametrize("algo", list(ALGOS))
def test_hyperparams_zoo_format(algo):
    assert hyperparams_path(algo).is_file()
    for action_type in ALGOS[algo]:
        raw = load_hyperparams(algo, action_type)
        for required in ("n_envs", "n_timesteps", "policy", "gamma"):
            assert required in raw, (algo, ENV_IDS[action_type], required)
        settings, kwargs = prepare_hyperparams(raw, algo)
        # PPO: the budget of 3M env steps; the others report what they reach, and the longest
        # recipe (A2C discrete, round 13) takes 6M
        budget = 3_000_000 if algo == "ppo" else 6_000_000
        assert settings["n_timesteps"] <= budget and settings["n_envs"] >= 16
        assert isinstance(kwargs.get("policy_kwargs"), dict)
        if algo in ("sac", "td3", "dqn"):
            # the documented replay ratio: gradient steps per env step
            ratio = kwargs["gradient_steps"] / (kwargs["train_freq"] * settings["n_envs"])
            assert ratio == pytest.approx(1 / 8)
    for action_type in set(ENV_IDS) - set(ALGOS[algo]):
        with pytest.raises(ValueError, match="supported pairs"):
            load_hyperparams(algo, action_type)
    assert gym.spec("LorentzPendulumDiscrete-v0").kwargs["action_type"] == "discrete"


def test_policy_kwargs_scope_has_the_zoo_optimizer_and_nothing_else():
    """``RMSpropTFLike`` is in a ``policy_kwargs`` string's scope (the Zoo's A2C entries use it); builtins
    are not."""
    from stable_baselines3 import A2C
    from stable_baselines3.common.sb2_compat.rmsprop_tf_like import RMSpropTFLike

    raw = {
        "n_timesteps": 10,
        "policy": "MlpPolicy",
        "policy_kwargs": "dict(net_arch=[8], optimizer_class=RMSpropTFLike, optimizer_kwargs=dict(eps=1e-5))",
    }
    _, kwargs = prepare_hyperparams(raw, "a2c")
    assert kwargs["policy_kwargs"]["optimizer_class"] is RMSpropTFLike
    model = A2C("MlpPolicy", "CartPole-v1", device="cpu", **kwargs)
    assert isinstance(model.policy.optimizer, RMSpropTFLike)
    with pytest.raises(ValueError, match="policy_kwargs: cannot evaluate"):
        prepare_hyperparams({**raw, "policy_kwargs": "dict(x=open('f'))"}, "a2c")


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("gamma", 0.0, "gamma must be a number in (0, 1], got 0.0"),
        ("gamma", 1.5, "gamma must be a number in (0, 1], got 1.5"),
        ("gae_lambda", -0.1, "gae_lambda must be a number in [0, 1]"),
        ("batch_size", 1, "batch_size must be an integer in [2, inf), got 1"),
        ("n_epochs", 2.5, "n_epochs must be an integer in [1, inf)"),
        ("n_steps", 0, "n_steps must be an integer"),
        ("ent_coef", float("nan"), "ent_coef must be a number in [0, inf)"),
        ("max_grad_norm", 0, "max_grad_norm must be a number in (0, inf)"),
        ("tau", 1.01, "tau must be a number in (0, 1]"),
        ("exploration_final_eps", 2, "exploration_final_eps must be a number in [0, 1]"),
        ("learning_starts", -1, "learning_starts must be an integer in [0, inf)"),
        ("gradient_steps", 0, "gradient_steps must be an integer >= 1 or -1"),
        ("batch_size", True, "batch_size must be an integer"),
        ("learning_rate", -1e-3, "learning_rate must be positive"),
        ("learning_rate", "lin_0", "learning_rate must be positive"),
        ("clip_range", 0, "clip_range must be positive"),
    ],
)
def test_hyperparameter_ranges_are_checked(key, value, message):
    raw = {"n_timesteps": 10, "policy": "MlpPolicy", key: value}
    with pytest.raises(ValueError) as err:
        prepare_hyperparams(raw, "ppo")
    assert f"hyperparameter {message}" in str(err.value)


def test_hyperparameter_range_edges_are_accepted():
    raw = {"n_timesteps": 10, "gamma": 1.0, "gae_lambda": 0.0, "ent_coef": 0.0, "tau": 1.0, "batch_size": 2}
    raw.update(gradient_steps=-1, learning_starts=0, exploration_final_eps=0.0)
    _, kwargs = prepare_hyperparams({**raw, "learning_rate": "lin_3e-4"}, "sac")
    assert kwargs["gamma"] == 1.0 and kwargs["gradient_steps"] == -1
    assert prepare_hyperparams({"n_timesteps": 10, "ent_coef": "auto_0.1"}, "sac")[1]["ent_coef"] == "auto_0.1"
