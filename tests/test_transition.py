"""The one transition function: every compute path of both envs equals direct calls of it (issue 10)."""

from __future__ import annotations

import numpy as np
import pytest

from lorentz_gym import fast
from lorentz_gym.config import EnvConfig
from lorentz_gym.env import LorentzPendulumEnv
from lorentz_gym.physics import ARRAY, SCALAR
from lorentz_gym.task import StepResult, TaskState, initial_state, reset_result, transition
from lorentz_gym.vector import LorentzPendulumVectorEnv

needs_numba = pytest.mark.skipif(not fast.AVAILABLE, reason="numba not installed (the 'fast' extra)")
BACKENDS = ["reference"] + (["numba"] if fast.AVAILABLE else [])
CONFIGS = [
    {},
    {"action_type": "discrete"},
    {"R_scale": 1.15, "alpha_gain": 0.9, "obs_noise": 0.02},
    {"dt": 60.0, "success_tolerance": 0.1, "max_rate": 4.0},
    {"reward_weights": {"hold": 2.0, "charge": 0.3, "distance_scale": 0.2}, "params": {"r0": 7.1e6}},
    {"charge_time_constant": 45.0, "alpha_gain": 1.1},
    {"charge_time_constant": 400.0, "action_type": "discrete", "obs_noise": 0.01},
]


def _flat(res: StepResult) -> list[float]:
    return [float(x) for x in (*res.state, *res[1:-1], *res.obs)]


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("kwargs", CONFIGS)
def test_single_env_is_a_thin_caller_of_transition(backend, kwargs):
    env = LorentzPendulumEnv(backend=backend, **kwargs)
    cfg: EnvConfig = env.config
    consts = cfg.step_consts()
    rng = np.random.default_rng(3)
    for episode in range(3):
        opts = {
            "theta": rng.uniform(-7, 14),
            "theta_dot": rng.uniform(-3, 3) * cfg.omega0,
            "target": rng.uniform(-7, 7),
        }
        env.reset(seed=episode, options=opts)
        state = initial_state(opts["theta"], opts["theta_dot"], opts["target"], consts, SCALAR)
        noise_rng = np.random.default_rng(episode)  # the env's own stream, replayed
        noise_rng.uniform(), noise_rng.uniform(), noise_rng.uniform()
        if cfg.obs_noise > 0:
            noise_rng.normal(0.0, cfg.obs_noise, size=2)  # the reset observation's noise
        for _ in range(30):
            action = env.action_space.sample()
            alpha = cfg.alpha_gain * cfg.commanded_alpha(action)
            nt, nr = noise_rng.normal(0.0, cfg.obs_noise, size=2) if cfg.obs_noise > 0 else (0.0, 0.0)
            res = transition(state, alpha, consts, SCALAR, float(nt), float(nr))
            obs, reward, terminated, _, info = env.step(action)
            np.testing.assert_allclose(obs, np.array(res.obs, dtype=np.float32), rtol=2**-22, atol=1e-6)
            assert reward == pytest.approx(res.reward, abs=1e-12)
            assert terminated == bool(res.terminated)
            assert info["theta"] == pytest.approx(res.theta_wrapped, abs=1e-12)
            assert info["theta_dot"] == pytest.approx(res.state.theta_dot, abs=1e-12 * cfg.omega0)
            assert info["distance"] == pytest.approx(res.distance, abs=1e-12)
            assert info["energy"] == pytest.approx(res.energy, abs=1e-12 * cfg.R)
            assert info["q_over_m"] == pytest.approx(res.q_over_m, rel=1e-12)
            assert info["is_success"] == bool(res.is_success)
            state = res.state
            if terminated:
                break


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("kwargs", CONFIGS)
def test_vector_env_is_a_thin_caller_of_transition(backend, kwargs):
    n = 16
    venv = LorentzPendulumVectorEnv(n, max_episode_steps=25, backend=backend, **kwargs)
    cfg = venv.config
    consts = cfg.step_consts()
    rng = np.random.default_rng(5)
    opts = {"theta": rng.uniform(0, 6.28, n), "theta_dot": rng.uniform(-2, 2, n) * cfg.omega0}
    venv.reset(seed=1, options=opts)
    venv.action_space.seed(2)
    for _ in range(60):
        before = TaskState(
            venv.theta.copy(), venv.theta_dot.copy(), venv.target.copy(), venv._energy_error.copy(), venv.alpha.copy()
        )
        resetting = venv._autoreset.copy()
        actions = venv.action_space.sample()
        obs, reward, terminated, _, info = venv.step(actions)
        alpha = cfg.alpha_gain * cfg.commanded_alpha_batch(actions, n)
        stepped = ~resetting
        if cfg.obs_noise > 0:
            continue  # the noise draws are per env stream; parity with noise is checked on the single env
        res = transition(before, alpha, consts, ARRAY)
        np.testing.assert_allclose(reward[stepped], res.reward[stepped], atol=1e-12)
        np.testing.assert_array_equal(terminated[stepped], res.terminated[stepped])
        np.testing.assert_allclose(info["distance"][stepped], res.distance[stepped], atol=1e-12)
        np.testing.assert_allclose(obs[stepped], np.stack(res.obs, axis=1)[stepped], rtol=2**-22, atol=1e-6)
        if resetting.any():  # autoreset envs give reset_result of their fresh state
            i = np.flatnonzero(resetting)
            fresh = initial_state(venv.theta[i], venv.theta_dot[i], venv.target[i], consts, ARRAY)
            new = reset_result(fresh, consts, ARRAY)
            np.testing.assert_allclose(obs[i], np.stack(new.obs, axis=1), rtol=2**-22, atol=1e-6)
            assert np.all(reward[i] == 0.0) and not terminated[i].any()


@needs_numba
@pytest.mark.parametrize("charge_time_constant", [0.0, 60.0])
@pytest.mark.parametrize("taylor", [True, False])
def test_numba_vector_kernel_equals_transition(taylor, charge_time_constant):
    cfg = EnvConfig(R_scale=0.9, obs_noise=0.01, charge_time_constant=charge_time_constant)
    consts = cfg.step_consts()
    n = 257
    rng = np.random.default_rng(9)
    state = initial_state(
        rng.uniform(0, 6.3, n), rng.uniform(-2, 2, n) * cfg.omega0, rng.uniform(0, 6.3, n), consts, ARRAY
    )._replace(alpha=rng.uniform(-3, 3, n))
    alpha, nt, nr = rng.uniform(-3, 3, n), rng.normal(0, 0.01, n), rng.normal(0, 0.01, n)
    reset_idx = np.array([0, 17, 256], dtype=np.int64)
    out = fast.vector_step_kernel(cfg.substeps, taylor)(fast.consts_array(consts), *state, alpha, nt, nr, reset_idx)
    ref = transition(state, alpha, consts, ARRAY, nt, nr)
    fresh = reset_result(state._replace(alpha=0.0 * state.alpha), consts, ARRAY, nt, nr)  # a reset has alpha 0
    for k in range(n):
        want = fresh if k in reset_idx else ref
        np.testing.assert_allclose(
            _flat(
                out._replace(obs=out.obs[k])
                ._replace(state=TaskState(*(a[k] for a in out.state)))
                ._replace(**{f: getattr(out, f)[k] for f in StepResult._fields[1:-1]})
            ),
            [float(x[k]) for x in (*want.state, *want[1:-1], *want.obs)],
            rtol=1e-6,
            atol=1e-12,
        )


def test_consts_array_round_trips_through_the_generated_unpacker():
    consts = EnvConfig(dt=45.0, substeps=6, reward_weights={"tumble": 7.0}).step_consts()
    unpack = fast._consts_unpacker(consts.substeps)
    assert unpack(fast.consts_array(consts)) == consts
