"""agents.sb3_speedups: the torch-gathered rollout buffer and the unvalidated distributions train
bit-identically to SB3's own buffer and torch's default checks (PPO and A2C, both action types)."""

from __future__ import annotations

import pytest

pytest.importorskip("stable_baselines3")

import numpy as np  # noqa: E402
import torch  # noqa: E402
from stable_baselines3 import A2C, PPO  # noqa: E402
from stable_baselines3.common.buffers import RolloutBuffer  # noqa: E402

import lorentz_gym  # noqa: E402
from agents.sb3_speedups import TorchIndexedRolloutBuffer, trainer_algo_defaults, unvalidated_distributions  # noqa: E402

SETTINGS = {
    "ppo": {"n_steps": 16, "batch_size": 32, "n_epochs": 2},
    "a2c": {"n_steps": 8},
}


def _train(algo: str, action_type: str, buffer: type, validate: bool) -> tuple[list[torch.Tensor], list[torch.Tensor]]:
    """(initial, trained) parameters of a tiny run: 3 updates of 8 envs."""
    torch.set_num_threads(1)
    venv = lorentz_gym.make_sb3_vec_env(8, seed=3, action_type=action_type)
    cls = PPO if algo == "ppo" else A2C
    model = cls(
        "MlpPolicy",
        venv,
        seed=3,
        device="cpu",
        rollout_buffer_class=buffer,
        policy_kwargs={"net_arch": [16, 16]},
        **SETTINGS[algo],
    )
    initial = [p.detach().clone() for p in model.policy.parameters()]
    if validate:
        model.learn(8 * 16 * 3)
    else:
        with unvalidated_distributions():
            model.learn(8 * 16 * 3)
    return initial, [p.detach().clone() for p in model.policy.parameters()]


@pytest.mark.parametrize("algo", ["ppo", "a2c"])
@pytest.mark.parametrize("action_type", ["continuous", "discrete"])
def test_speedups_train_bit_identically(algo, action_type):
    initial, reference = _train(algo, action_type, RolloutBuffer, validate=True)
    _, fast = _train(algo, action_type, TorchIndexedRolloutBuffer, validate=False)
    assert len(reference) == len(fast)
    for a, b in zip(reference, fast, strict=True):
        assert torch.equal(a, b)
    assert any(not torch.equal(a, b) for a, b in zip(initial, fast, strict=True))  # the runs did train


def test_buffer_minibatches_are_sb3s():
    """The same samples in the same order as SB3's buffer, field by field."""
    import gymnasium as gym

    obs_space = gym.spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)
    for act_space in (gym.spaces.Box(-1.0, 1.0, (1,), dtype=np.float32), gym.spaces.Discrete(7)):
        buffers = [
            cls(4, obs_space, act_space, device="cpu", n_envs=5) for cls in (RolloutBuffer, TorchIndexedRolloutBuffer)
        ]
        rng = np.random.default_rng(0)
        for _ in range(4):
            obs = rng.normal(size=(5, 3)).astype(np.float32)
            act = np.array([act_space.sample() for _ in range(5)])
            rew, start = rng.normal(size=5).astype(np.float32), rng.random(5) < 0.2
            value, logp = torch.tensor(rng.normal(size=(5, 1)), dtype=torch.float32), torch.tensor(rng.normal(size=5))
            for b in buffers:
                b.add(obs, act, rew, start, value, logp)
        for b in buffers:
            b.compute_returns_and_advantage(torch.zeros(5), np.zeros(5, dtype=bool))
        for batch in (None, 6):
            np.random.seed(11)
            ref = list(buffers[0].get(batch))
            np.random.seed(11)
            new = list(buffers[1].get(batch))
            assert len(ref) == len(new)
            for r, n in zip(ref, new, strict=True):
                for field in r._fields:
                    a, b = getattr(r, field), getattr(n, field)
                    assert a.dtype == b.dtype and a.shape == b.shape
                    assert torch.equal(a, b), field


def test_trainer_defaults_only_for_on_policy_algorithms():
    assert trainer_algo_defaults("ppo") == {"rollout_buffer_class": TorchIndexedRolloutBuffer}
    assert trainer_algo_defaults("a2c") == {"rollout_buffer_class": TorchIndexedRolloutBuffer}
    for algo in ("sac", "td3", "dqn"):
        assert trainer_algo_defaults(algo) == {}


def test_unvalidated_distributions_restores_the_setting():
    before = torch.distributions.Distribution._validate_args
    with unvalidated_distributions():
        assert torch.distributions.Distribution._validate_args is False
        torch.distributions.Normal(torch.tensor([float("nan")]), torch.tensor([1.0]))  # no check inside
    assert torch.distributions.Distribution._validate_args == before
    if before:
        with pytest.raises(ValueError):
            torch.distributions.Normal(torch.tensor([float("nan")]), torch.tensor([1.0]))
