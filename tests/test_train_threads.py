"""Torch threads of a training run: the recipe's ``torch_threads`` (capped at the usable cores), an explicit
``--torch-threads``, the checks, the manifest record, and the claim the continuous PPO recipe's two threads rest
on: it trains bit-identically on one thread and on two."""

from __future__ import annotations

import json
import zipfile

import pytest

pytest.importorskip("stable_baselines3")

from agents import train as train_module  # noqa: E402
from agents.learned import trained_paths  # noqa: E402
from agents.learned_hparams import load_hyperparams, prepare_hyperparams  # noqa: E402


@pytest.fixture(autouse=True)
def _restore_torch_threads():
    """train() sets torch's thread count for the process; give later tests the count they had."""
    import torch

    before = torch.get_num_threads()
    yield
    torch.set_num_threads(before)


#: the continuous recipe's DP demonstrations at the cost of a test: a bank of 4 solved targets (in the module's
#: own DP cache) and 16 demonstration steps per env instead of 128 and 400, the recipe's other settings kept
SMALL_DEMOS = "imitation={aux_fraction: 0.8, n_targets: 4, steps: 16}"


def _short_run(tmp_path, threads: int, algo: str = "ppo", action_type: str = "continuous") -> dict:
    """Two PPO updates of the shipped recipe (512 envs x 32 steps each, its wrappers; for continuous PPO its
    demonstrations as :data:`SMALL_DEMOS`)."""
    out = tmp_path / f"{algo}-{action_type}-t{threads}"
    return train_module.train(
        action_type,
        timesteps=32_768,
        seed=7,
        out_dir=out,
        log_dir=out / "logs",
        eval_freq=32_768,
        n_eval_episodes=4,
        n_final_episodes=4,
        progress_bar=False,
        verbose=False,
        algo=algo,
        torch_threads=threads,
        overrides=(SMALL_DEMOS,) if (algo, action_type) == ("ppo", "continuous") else (),
    )


def _members(out, algo: str, action_type: str) -> dict[str, bytes]:
    with zipfile.ZipFile(trained_paths(algo, action_type, out)["model"]) as z:
        return {name: z.read(name) for name in ("policy.pth", "policy.optimizer.pth")}


@pytest.mark.usefixtures("module_dp_cache")
def test_continuous_ppo_recipe_trains_bit_identically_on_one_and_two_threads(tmp_path):
    one = _short_run(tmp_path, 1)
    two = _short_run(tmp_path, 2)
    assert one["imitation"]["settings"]["n_targets"] == 4 and one["imitation"]["cloning_steps"] > 0
    assert one["machine"]["torch_threads"] == 1 and two["machine"]["torch_threads"] == 2
    assert one["timesteps_trained"] == two["timesteps_trained"] == 32_768
    a = _members(tmp_path / "ppo-continuous-t1", "ppo", "continuous")
    b = _members(tmp_path / "ppo-continuous-t2", "ppo", "continuous")
    assert a == b  # parameters and optimizer state, byte for byte
    assert one["final_eval"]["success_rate"] == two["final_eval"]["success_rate"]


def test_recipe_threads_are_capped_at_the_usable_cores(monkeypatch):
    assert prepare_hyperparams(load_hyperparams("ppo", "continuous"), "ppo")[0]["torch_threads"] == 2
    assert prepare_hyperparams(load_hyperparams("ppo", "discrete"), "ppo")[0]["torch_threads"] is None
    monkeypatch.setattr(train_module, "usable_cores", lambda: 1)
    assert train_module.training_torch_threads(None, 2) == 1  # the recipe's 2, on one core
    assert train_module.training_torch_threads(3, 2) == 3  # asked for explicitly: as given
    assert train_module.training_torch_threads(None, None) == 1  # no setting: one thread, as before
    monkeypatch.setattr(train_module, "usable_cores", lambda: 8)
    assert train_module.training_torch_threads(None, 2) == 2


@pytest.mark.parametrize("value", [0, 257, 1.5, True, "2"])
def test_bad_recipe_threads_name_the_setting_and_range(value):
    raw = {"n_timesteps": 10, "policy": "MlpPolicy", "torch_threads": value}
    with pytest.raises(ValueError, match=r"torch_threads \(YAML or --hp\) must be (an integer )?in \[1, 256\]"):
        prepare_hyperparams(raw, "ppo")


def test_bad_torch_threads_fails_before_training(tmp_path):
    with pytest.raises(ValueError, match=r"torch_threads must be in \[1, 256\], got 0"):
        _short_run(tmp_path, 0)
    assert not (tmp_path / "ppo-continuous-t0").exists()


def test_cli_torch_threads_error_is_one_line_exit_2(tmp_path, capsys):
    from agents.cli import main

    argv = ["train", "--action-type", "continuous", "--torch-threads", "0", "--out", str(tmp_path / "o")]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--torch-threads must be in [1, 256], got 0" in err


@pytest.mark.parametrize(
    ("extra", "cores", "expected"),
    [
        (["--torch-threads", "2"], 1, 2),  # the flag, as given
        (["--hp", "torch_threads=2"], 8, 2),  # the recipe's
        (["--hp", "torch_threads=2"], 1, 1),  # the recipe's, capped at the usable cores
        (["--hp", "torch_threads=2", "--torch-threads", "1"], 8, 1),  # the flag over the recipe
        ([], 8, 1),  # neither: one thread
    ],
)
def test_cli_trains_on_and_records_the_threads(tmp_path, monkeypatch, extra, cores, expected):
    from agents.cli import main

    monkeypatch.setattr(train_module, "usable_cores", lambda: cores)
    out = tmp_path / "o"
    fast = ["--timesteps", "1024", "--n-envs", "4", "--eval-freq", "1024", "--eval-episodes", "2"]
    argv = ["train", "--algo", "a2c", "--action-type", "discrete", "--out", str(out), "--log-dir", str(tmp_path / "l")]
    argv.append("--no-progress-bar")
    assert main([*argv, *fast, "--final-episodes", "2", *extra]) == 0
    manifest = json.loads(trained_paths("a2c", "discrete", out)["manifest"].read_text())
    assert manifest["machine"]["torch_threads"] == expected
