"""agents.activations.FastTanh: tanh by numpy's kernel, its gradient, and its use in a recipe."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")

from agents.activations import FastTanh, fast_tanh  # noqa: E402
from agents.learned_hparams import activation_name, prepare_hyperparams  # noqa: E402


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_values_match_torch_tanh_to_an_ulp(dtype):
    x = torch.cat([torch.linspace(-30, 30, 100_001, dtype=dtype), torch.tensor([0.0, -0.0, 1e-30, -1e-8], dtype=dtype)])
    got, want = fast_tanh(x), torch.tanh(x)
    assert got.dtype == dtype and got.shape == x.shape
    ulp = torch.finfo(dtype).eps
    assert torch.all((got - want).abs() <= 2 * ulp * want.abs().clamp(min=torch.finfo(dtype).tiny))
    special = fast_tanh(torch.tensor([float("inf"), -float("inf"), float("nan")], dtype=dtype))
    assert special[0] == 1 and special[1] == -1 and torch.isnan(special[2])


def test_strided_and_other_dtypes():
    x = torch.randn(64, 33)[:, ::2].T  # not contiguous
    assert torch.allclose(fast_tanh(x), torch.tanh(x), rtol=0, atol=2e-7)
    assert fast_tanh(torch.tensor(0.5)).shape == () and fast_tanh(torch.empty(0, 3)).shape == (0, 3)
    h = torch.randn(16, dtype=torch.bfloat16)  # not a numpy dtype: torch's own tanh
    assert torch.equal(fast_tanh(h), torch.tanh(h))


def test_gradient():
    x = torch.randn(7, 5, dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(fast_tanh, (x,))
    y = torch.randn(9, 4, requires_grad=True)
    (FastTanh()(y) * torch.arange(4.0)).sum().backward()
    assert torch.allclose(y.grad, (1 - torch.tanh(y.detach()) ** 2) * torch.arange(4.0), atol=1e-6)


def test_recipe_scope_and_manifest_activation(tmp_path):
    """``activation_fn=FastTanh`` is in a ``policy_kwargs`` string's scope; the trained agent's manifest
    says ``tanh`` and the numpy actor of :mod:`agents.learned` reproduces SB3's actions."""
    from agents.cli import main
    from agents.learned import trained_paths
    from agents.policies import make_policy

    text = "dict(activation_fn=FastTanh, net_arch=dict(pi=[16], vf=[16]))"
    _, kwargs = prepare_hyperparams({"n_timesteps": 10, "policy": "MlpPolicy", "policy_kwargs": text}, "ppo")
    assert kwargs["policy_kwargs"]["activation_fn"] is FastTanh
    assert activation_name(kwargs["policy_kwargs"], "ppo") == "tanh"
    out = tmp_path / "out"
    argv = ["train", "--algo", "ppo", "--action-type", "continuous", "--seed", "1", "--out", str(out)]
    argv += ["--timesteps", "1024", "--n-envs", "4", "--eval-freq", "1024", "--eval-episodes", "2"]
    argv += ["--final-episodes", "3", "--no-progress-bar", "--log-dir", str(out / "logs")]
    argv += ["--hp", "n_steps=128", "--hp", "batch_size=256", "--hp", "n_epochs=1", "--hp", f"policy_kwargs={text}"]
    argv += ["--hp", "imitation=null"]  # no DP demonstrations: this test is about the activation
    assert main(argv) == 0
    manifest = json.loads(trained_paths("ppo", "continuous", out)["manifest"].read_text())
    assert manifest["activation"] == "tanh"
    assert manifest["numpy_vs_sb3_action_difference"] <= 1e-4
    env = gym.make("LorentzPendulum-v0")
    action, _ = make_policy("ppo", env, directory=out).predict(env.reset(seed=0)[0])
    assert env.action_space.contains(np.asarray(action, dtype=env.action_space.dtype))


def test_activation_speed_script(tmp_path, capsys):
    """``benchmarks/activation_speed.py``: one round writes both files; a bad count is one line, exit 2."""
    from _benchmark_scripts import load_benchmark

    script = load_benchmark("activation_speed")
    assert script.main(["--rounds", "0", "--out", str(tmp_path)]) == 2
    assert "--rounds must be in [1, 100], got 0" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())
    assert script.main(["--rounds", "1", "--out", str(tmp_path)]) == 0
    doc = json.loads((tmp_path / "activation-speed.json").read_text())
    assert set(doc["shapes"]) == {"1024x64", "2048x32"}
    assert doc["max_abs_difference"] < 1e-6
    assert all(row["median_us"] > 0 for rows in doc["shapes"].values() for row in rows.values())
    assert "torch.tanh / fast_tanh" in (tmp_path / "activation-speed.md").read_text()


def test_a_manifest_without_its_activation_reads_fasttanh_as_tanh():
    """Older manifests carry no ``activation``: the loader reads it from ``policy_kwargs``, FastTanh as tanh."""
    from agents.learned import _activation_of

    assert _activation_of({"hyperparams": {"policy_kwargs": "dict(activation_fn=FastTanh)"}}, "ppo") == "tanh"
    assert _activation_of({"hyperparams": {"policy_kwargs": "dict(activation_fn=nn.ReLU)"}}, "ppo") == "relu"
