"""The first-order charge lag (``charge_time_constant``, issue 14): exact at 0, an independent ODE at tau > 0."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import lorentz_gym  # noqa: F401 - registers the env ids
from lorentz_gym import fast
from lorentz_gym.config import EnvConfig
from lorentz_gym.physics import TWO_PI, rk4_step

BACKENDS = ["reference"] + (["numba"] if fast.AVAILABLE else [])


def _actions(n: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1.0, 1.0, (n, 1)).astype(np.float32)


@pytest.mark.parametrize("backend", BACKENDS)
def test_time_constant_zero_is_the_held_alpha_rk4_bit_for_bit(backend):
    """tau = 0: every step is physics.rk4_step at the commanded alpha, wrapped (the env before the option)."""
    env = gym.make("LorentzPendulum-v0", backend=backend, charge_time_constant=0.0).unwrapped
    cfg = env.config
    env.reset(seed=0, options={"theta": 2.0, "theta_dot": 0.8 * cfg.omega0, "target": 1.0})
    theta, theta_dot = 2.0, 0.8 * cfg.omega0
    for a in _actions(60, 1):
        alpha = cfg.alpha_max * float(a[0])
        theta, theta_dot = rk4_step(theta, theta_dot, alpha, cfg.true_R, cfg.dt, cfg.substeps, math)
        theta %= TWO_PI
        _, _, terminated, _, info = env.step(a)
        assert info["theta"] == (0.0 if theta >= TWO_PI else theta) or abs(info["theta"] - theta) < 1e-13
        assert abs(info["theta_dot"] - theta_dot) <= 1e-15 * cfg.omega0
        assert info["alpha"] == pytest.approx(alpha, abs=1e-6)  # the action is float32
        if terminated:
            break


def _augmented_ode(R: float, tau: float, alpha_command: float):
    """theta'' = -R sin(theta) (2 cos(theta) + alpha_a), alpha_a' = (alpha_command - alpha_a) / tau."""

    def f(_t: float, y: np.ndarray) -> list[float]:
        theta, w, a = y
        return [w, -R * math.sin(theta) * (2.0 * math.cos(theta) + a), (alpha_command - a) / tau]

    return f


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("tau", [20.0, 90.0, 600.0])
def test_lag_matches_an_independent_integration_of_the_augmented_ode(backend, tau):
    env = gym.make("LorentzPendulum-v0", backend=backend, charge_time_constant=tau).unwrapped
    cfg = env.config
    y = np.array([0.4, -0.5 * cfg.omega0, 0.0])
    env.reset(seed=0, options={"theta": float(y[0]), "theta_dot": float(y[1]), "target": 3.0})
    worst_theta = worst_alpha = 0.0
    for a in _actions(100, 2):
        command = cfg.alpha_max * float(a[0])
        sol = solve_ivp(
            _augmented_ode(cfg.true_R, tau, command), (0.0, cfg.dt), y, method="DOP853", rtol=1e-12, atol=1e-14
        )
        y = sol.y[:, -1]
        _, _, terminated, _, info = env.step(a)
        err = abs((info["theta"] - y[0] + math.pi) % TWO_PI - math.pi)
        worst_theta = max(worst_theta, err)
        worst_alpha = max(worst_alpha, abs(info["alpha"] - y[2]))
        assert not terminated
    assert worst_theta < 1e-6, worst_theta  # RK4 at h = 7.5 s over 100 steps
    assert worst_alpha < 1e-12 * cfg.alpha_max  # the lag itself is solved exactly


def test_lag_changes_the_motion_and_the_applied_alpha_relaxes_to_the_command():
    cfg = EnvConfig(charge_time_constant=300.0)
    lagged = gym.make("LorentzPendulum-v0", charge_time_constant=cfg.charge_time_constant).unwrapped
    prompt = gym.make("LorentzPendulum-v0").unwrapped
    opts = {"theta": 1.0, "theta_dot": 0.0, "target": 0.0}
    lagged.reset(seed=0, options=opts)
    prompt.reset(seed=0, options=opts)
    a = np.array([1.0], dtype=np.float32)
    _, _, _, _, first = lagged.step(a)
    expected = cfg.alpha_max * (1.0 - math.exp(-cfg.dt / cfg.charge_time_constant))
    assert first["alpha"] == pytest.approx(expected, rel=1e-12)
    _, _, _, _, info_prompt = prompt.step(a)
    assert info_prompt["alpha"] == cfg.alpha_max
    assert abs(first["theta"] - info_prompt["theta"]) > 1e-6
    for _ in range(60):  # 60 dt = 6 tau
        _, _, _, _, info = lagged.step(a)
    assert info["alpha"] == pytest.approx(cfg.alpha_max * (1.0 - math.exp(-61 * cfg.dt / cfg.charge_time_constant)))
    lagged.reset(seed=1)
    assert lagged.alpha == 0.0  # a reset discharges


def test_vector_env_lag_equals_single_env():
    tau = 75.0
    n = 6
    venv = gym.make_vec("LorentzPendulum-v0", num_envs=n, charge_time_constant=tau)
    rng = np.random.default_rng(4)
    opts = {"theta": rng.uniform(0, 6.28, n), "theta_dot": np.zeros(n), "target": rng.uniform(0, 6.28, n)}
    venv.reset(seed=0, options=opts)
    singles = [gym.make("LorentzPendulum-v0", charge_time_constant=tau).unwrapped for _ in range(n)]
    for k, env in enumerate(singles):
        env.reset(seed=0, options={key: float(v[k]) for key, v in opts.items()})
    for a in np.random.default_rng(5).uniform(-1.0, 1.0, (40, n, 1)).astype(np.float32):
        _, _, _, _, info = venv.step(a)
        for k, env in enumerate(singles):
            _, _, _, _, single = env.step(a[k])
            assert info["alpha"][k] == pytest.approx(single["alpha"], abs=1e-12)
            assert info["theta"][k] == pytest.approx(single["theta"], abs=1e-12)
    venv.close()


@pytest.mark.parametrize("bad", [-1.0, math.nan, math.inf, "60"])
def test_bad_time_constant_raises_naming_it(bad):
    with pytest.raises(ValueError, match="charge_time_constant"):
        gym.make("LorentzPendulum-v0", charge_time_constant=bad)


def test_eccentric_env_refuses_a_lag_it_does_not_model():
    with pytest.raises(ValueError, match="charge_time_constant"):
        gym.make("LorentzPendulumEccentric-v0", charge_time_constant=30.0)
