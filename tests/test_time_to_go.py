"""agents.time_to_go: the DP time-to-go table (its bank targets are the DP's own values, linear between them) and
the potential-based shaping (the added reward is weight (gamma Phi(s') - Phi(s)), a tumble ends at Phi = -cap, the env's
reward is unchanged at weight 0); bad settings raise ValueError naming them."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3.common.vec_env import VecMonitor  # noqa: E402

import lorentz_gym  # noqa: E402
from agents.curriculum import wrapper_specs  # noqa: E402
from agents.policies.optimal import TimeToGoTable, solve  # noqa: E402
from agents.time_to_go import TimeToGoShaping  # noqa: E402
from lorentz_gym.config import EnvConfig  # noqa: E402

N_TARGETS = 4  # four DP solves: targets 0, pi/2, pi, 3 pi/2


pytestmark = pytest.mark.usefixtures("module_dp_cache")


@pytest.fixture(scope="module")
def table(module_dp_cache):
    return TimeToGoTable(EnvConfig.from_kwargs(), N_TARGETS)


def _venv(n: int, seed: int = 0, **kwargs):
    return VecMonitor(lorentz_gym.make_sb3_vec_env(n, seed=seed, **kwargs))


def test_bank_targets_are_the_dp_values_and_between_them_linear(table):
    cfg = EnvConfig.from_kwargs()
    rng = np.random.default_rng(0)
    theta, v = rng.uniform(0, 2 * np.pi, 50), rng.uniform(-3, 3, 50)
    for target in table.targets:
        dp = solve(cfg, float(target)).interpolate(theta, v)
        np.testing.assert_allclose(table(theta, v, np.full(50, target)), dp, rtol=0, atol=1e-9)
    a, b = solve(cfg, 0.0).interpolate(theta, v), solve(cfg, np.pi / 2).interpolate(theta, v)
    np.testing.assert_allclose(table(theta, v, np.full(50, np.pi / 8)), 0.75 * a + 0.25 * b, atol=1e-9)
    # periodic in the target: between 3 pi/2 and 2 pi = 0
    c = solve(cfg, 1.5 * np.pi).interpolate(theta, v)
    np.testing.assert_allclose(table(theta, v, np.full(50, 1.75 * np.pi)), 0.5 * c + 0.5 * a, atol=1e-9)
    np.testing.assert_allclose(table(theta, v, np.full(50, -0.25 * np.pi)), 0.5 * c + 0.5 * a, atol=1e-9)
    # inside the target disk the time to go is 0
    assert table(np.array([np.pi / 2]), np.array([0.001]), np.array([np.pi / 2]))[0] == 0.0


def test_the_added_reward_is_the_potential_difference():
    gamma, weight = 0.99, 0.5
    shaped = TimeToGoShaping(_venv(6), gamma=gamma, weight=weight, n_targets=N_TARGETS)
    plain = _venv(6)
    shaped.seed(3)
    plain.seed(3)
    obs, obs_plain = shaped.reset(), plain.reset()
    np.testing.assert_array_equal(obs, obs_plain)
    rng = np.random.default_rng(1)
    for _ in range(30):
        a = rng.uniform(-1, 1, (6, 1)).astype(np.float32)
        phi = shaped.potential(obs)
        obs, r, done, _ = shaped.step(a)
        obs_plain, r_plain, _, _ = plain.step(a)
        assert not done.any()
        want = r_plain + (weight * (gamma * shaped.potential(obs) - phi)).astype(np.float32)
        np.testing.assert_allclose(r, want, rtol=0, atol=1e-4)
    assert np.all(shaped.potential(obs) <= 0) and np.all(shaped.potential(obs) >= -shaped.cap)


def test_weight_zero_leaves_the_rewards_and_a_tumble_ends_at_the_cap():
    rng = np.random.default_rng(2)
    actions = rng.uniform(-1, 1, (20, 3, 1)).astype(np.float32)
    zero, plain = TimeToGoShaping(_venv(3), gamma=0.99, weight=0.0, n_targets=N_TARGETS), _venv(3)
    zero.seed(4)
    plain.seed(4)
    zero.reset(), plain.reset()
    for a in actions:
        np.testing.assert_array_equal(zero.step(a)[1], plain.step(a)[1])
    # spin up at full charge past a low tumbling limit: the tumbling step ends at Phi = -cap
    shaped = TimeToGoShaping(_venv(1, max_rate=1.5), gamma=0.9, weight=1.0, cap=300, n_targets=N_TARGETS)
    plain = _venv(1, max_rate=1.5)
    shaped.seed(0)
    plain.seed(0)
    obs = shaped.reset()
    plain.reset()
    for _ in range(400):
        phi = shaped.potential(obs)
        a = np.sign(obs[:, 2:3] * obs[:, 1:2] + 1e-9).astype(np.float32)  # pump: alpha with sign(rate * sin)
        obs, r, done, info = shaped.step(-a)
        _, r_plain, _, _ = plain.step(-a)
        if done[0]:
            assert not info[0].get("TimeLimit.truncated", False)
            np.testing.assert_allclose(r[0], r_plain[0] + 0.9 * (-300.0) - phi[0], rtol=1e-6)
            break
    else:
        pytest.fail("the spin-up did not tumble")


def test_bad_settings_raise_naming_them(table):
    del table  # the bank is solved (and cached) once
    cfg = EnvConfig.from_kwargs()
    for bad in (3, 721, 4.0, True):
        with pytest.raises(ValueError, match="n_targets"):
            TimeToGoTable(cfg, bad)
    for kwargs, name in (({"weight": -1}, "weight"), ({"cap": 0.5}, "cap"), ({"cap": 1e6}, "cap")):
        with pytest.raises(ValueError, match=name):
            TimeToGoShaping(_venv(2), gamma=0.99, n_targets=N_TARGETS, **kwargs)
    with pytest.raises(ValueError, match="gamma"):
        TimeToGoShaping(_venv(2), gamma=1.5, n_targets=N_TARGETS)
    with pytest.raises(ValueError, match="one uniform DP grid"):
        TimeToGoTable(EnvConfig.from_kwargs(success_tolerance=0.02), N_TARGETS)


def test_a_shaping_must_be_the_last_wrapper():
    shaping, curriculum = "agents.time_to_go.TimeToGoShaping", "agents.curriculum.RestStartCurriculum"
    assert wrapper_specs([curriculum, {shaping: {"weight": 2.0}}])[-1] == (shaping, {"weight": 2.0})
    with pytest.raises(ValueError, match="must be the last"):
        wrapper_specs([shaping, curriculum])
    with pytest.raises(ValueError, match="must be the last"):
        wrapper_specs([shaping, "agents.shaping.EscapeShaping"])
    with pytest.raises(ValueError, match="unknown argument"):
        wrapper_specs([{shaping: {"gamma": 0.9}}])
