"""agents.sb3_speedups: the torch-gathered rollout buffer, the unvalidated distributions and the done-only
episode statistics train bit-identically to SB3's own buffer, torch's default checks and SB3's info loop
(PPO and A2C, both action types), and leave the logged episode statistics and the saved model the same."""

from __future__ import annotations

import contextlib
import json

import pytest

pytest.importorskip("stable_baselines3")

import numpy as np  # noqa: E402
import torch  # noqa: E402
from stable_baselines3 import A2C, PPO  # noqa: E402
from stable_baselines3.common.buffers import RolloutBuffer  # noqa: E402

import lorentz_gym  # noqa: E402
from agents.sb3_speedups import (  # noqa: E402
    TorchIndexedRolloutBuffer,
    done_only_info_buffer,
    learning_speedups,
    trainer_algo_defaults,
    unvalidated_distributions,
)

SETTINGS = {
    "ppo": {"n_steps": 16, "batch_size": 32, "n_epochs": 2},
    "a2c": {"n_steps": 8},
}


def _model(algo: str, action_type: str, buffer: type) -> PPO | A2C:
    torch.set_num_threads(1)
    from stable_baselines3.common.vec_env import VecMonitor

    venv = VecMonitor(lorentz_gym.make_sb3_vec_env(8, seed=3, action_type=action_type, max_episode_steps=20))
    cls = PPO if algo == "ppo" else A2C
    return cls(
        "MlpPolicy",
        venv,
        seed=3,
        device="cpu",
        rollout_buffer_class=buffer,
        policy_kwargs={"net_arch": [16, 16]},
        **SETTINGS[algo],
    )


def _train(algo: str, action_type: str, fast: bool) -> tuple[list[torch.Tensor], list[torch.Tensor], PPO | A2C]:
    """(initial, trained) parameters and the model of a tiny run: 3 updates of 8 envs (episodes of 20 steps,
    so the monitor reports some)."""
    model = _model(algo, action_type, TorchIndexedRolloutBuffer if fast else RolloutBuffer)
    initial = [p.detach().clone() for p in model.policy.parameters()]
    with learning_speedups(model) if fast else contextlib.nullcontext():
        model.learn(8 * 16 * 3)
    return initial, [p.detach().clone() for p in model.policy.parameters()], model


@pytest.mark.parametrize("algo", ["ppo", "a2c"])
@pytest.mark.parametrize("action_type", ["continuous", "discrete"])
def test_speedups_train_bit_identically(algo, action_type, tmp_path):
    initial, reference, ref_model = _train(algo, action_type, fast=False)
    _, fast, fast_model = _train(algo, action_type, fast=True)
    assert len(reference) == len(fast)
    for a, b in zip(reference, fast, strict=True):
        assert torch.equal(a, b)
    assert any(not torch.equal(a, b) for a, b in zip(initial, fast, strict=True))  # the runs did train
    # the episode statistics SB3 logs: the same entries in the same order, and some of them
    assert len(ref_model.ep_info_buffer) > 0 and len(ref_model.ep_success_buffer) > 0

    def returns_and_lengths(model):  # "t", the monitor's wall clock, differs between any two runs
        return [(e["r"], e["l"]) for e in model.ep_info_buffer]

    assert returns_and_lengths(ref_model) == returns_and_lengths(fast_model)
    assert list(ref_model.ep_success_buffer) == list(fast_model.ep_success_buffer)
    assert "_update_info_buffer" not in type(fast_model).__dict__  # the class is restored


def test_model_saved_inside_the_block_is_the_same_file(tmp_path):
    """A checkpoint saved inside ``learning_speedups`` (as the eval callback does) holds no trace of it: the same
    members, the same parameters and optimizer bytes, the same data but the creation time."""
    import zipfile

    paths = []
    for fast in (False, True):
        model = _model("ppo", "continuous", TorchIndexedRolloutBuffer)
        path = tmp_path / f"model-{fast}.zip"
        with learning_speedups(model) if fast else contextlib.nullcontext():
            model.save(path)
        paths.append(path)
    with zipfile.ZipFile(paths[0]) as a, zipfile.ZipFile(paths[1]) as b:
        assert a.namelist() == b.namelist()
        for name in ("policy.pth", "policy.optimizer.pth", "pytorch_variables.pth"):
            assert a.read(name) == b.read(name), name
        data_a, data_b = (json.loads(z.read("data")) for z in (a, b))
    assert "_update_info_buffer" not in data_b
    assert data_a.keys() == data_b.keys()

    def described(value):  # a space's pickle carries its generator's state; its description is what counts
        return {k: v for k, v in value.items() if k != ":serialized:"} if isinstance(value, dict) else value

    differ = sorted(k for k in data_a if described(data_a[k]) != described(data_b[k]))
    assert set(differ) <= {"start_time"}, differ  # SB3's wall-clock stamp of the model


def test_overlapping_blocks_restore_the_class():
    """Blocks that overlap without nesting (threads) leave the class as it was once the last one closes."""
    first, second = (_model("ppo", "continuous", TorchIndexedRolloutBuffer) for _ in range(2))
    a, b = done_only_info_buffer(first), done_only_info_buffer(second)
    a.__enter__()
    b.__enter__()
    a.__exit__(None, None, None)
    assert "_update_info_buffer" in PPO.__dict__  # b is still open
    b.__exit__(None, None, None)
    assert "_update_info_buffer" not in PPO.__dict__
    with pytest.raises(RuntimeError), done_only_info_buffer(first):  # and after an exception
        raise RuntimeError("inside")
    assert "_update_info_buffer" not in PPO.__dict__


def test_a_class_with_its_own_statistics_update_keeps_it():
    class Logged(PPO):
        def _update_info_buffer(self, infos, dones=None):
            self.calls = getattr(self, "calls", 0) + 1
            super()._update_info_buffer(infos, dones)

    own = Logged.__dict__["_update_info_buffer"]
    venv = lorentz_gym.make_sb3_vec_env(2, seed=0)
    model = Logged("MlpPolicy", venv, n_steps=8, batch_size=16, seed=0, device="cpu")
    with done_only_info_buffer(model):
        assert Logged.__dict__["_update_info_buffer"] is own
        model.learn(16)
    assert model.calls == 8


def test_done_only_info_buffer_reads_every_info_without_dones():
    """Without done flags SB3 reads every info's "episode"; so does the done-only version."""
    model = _model("ppo", "continuous", RolloutBuffer)
    model._setup_learn(16)
    infos = [{"episode": {"r": 1.0, "l": 3}}, {}, {"episode": {"r": 2.0, "l": 4}, "is_success": True}]
    with done_only_info_buffer(model):
        model._update_info_buffer(infos, None)
        model._update_info_buffer(infos, np.array([False, False, True]))
    assert list(model.ep_info_buffer) == [infos[0]["episode"], infos[2]["episode"], infos[2]["episode"]]
    assert list(model.ep_success_buffer) == [True]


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
