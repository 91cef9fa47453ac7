"""The reference policies: interface, batching, the paper's manoeuvre, energy switching's success rate."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import agents
from agents.policies import POLICY_NAMES, EnergySwitchingPolicy, PaperSwitchingPolicy, make_policy
from lorentz_gym.config import EnvConfig
from lorentz_gym.physics import energy
from lorentz_gym.task import observation_components

PAPER_START = (math.pi, 0.0015)  # (theta rad, theta_dot rad/s), section 5.4
PAPER_TARGET = 5.0 * math.pi / 3.0
ACTION_TYPES = ("continuous", "discrete")

#: fixed scenarios (theta0 rad, theta_dot0 / omega0, target rad): the paper's, rotating/oscillating starts,
#: targets near the poles 0 and pi, a target at pi/2
SCENARIOS = [
    (PAPER_START[0], None, PAPER_TARGET),
    (0.3, 1.5, 2.0),
    (4.0, -0.8, 1.0),
    (1.0, 0.0, math.pi / 2),
    (2.5, 1.2, 0.1),
    (5.0, -1.9, math.pi - 0.15),
    (0.7, 0.4, 3.0 * math.pi / 2 + 0.3),
]


def run_episode(policy, env, theta, theta_dot, target, steps=400):
    """Run one episode; return (success, capture step or None, distances)."""
    obs, _ = env.reset(seed=0, options={"theta": theta, "theta_dot": theta_dot, "target": target})
    state, start, dist = None, True, []
    for _ in range(steps):
        action, state = policy.predict(obs, state=state, episode_start=np.array([start]))
        start = False
        obs, _, terminated, truncated, info = env.step(action)
        dist.append(info["distance"])
        if terminated or truncated:
            break
    dist = np.array(dist)
    tol = env.unwrapped.config.success_tolerance
    if len(dist) < steps or dist[-1] > tol:
        return False, None, dist
    outside = np.nonzero(dist > tol)[0]
    capture = int(outside[-1] + 2) if outside.size else 1  # 1-based step from which d <= tol held
    return True, capture, dist


def test_unknown_name_lists_known():
    env = gym.make("LorentzPendulum-v0")
    with pytest.raises(ValueError, match="energy-switching"):
        make_policy("bogus", env)
    assert set(POLICY_NAMES) == {"paper-switching", "energy-switching", "optimal", "ppo", "a2c", "sac", "td3", "dqn"}
    assert agents.make_policy is make_policy


@pytest.mark.parametrize("name", ["paper-switching", "energy-switching", "optimal"])
def test_make_policy_accepts_env_kinds(name):
    single = gym.make("LorentzPendulum-v0", action_type="discrete")
    vec = gym.make_vec("LorentzPendulum-v0", num_envs=3, action_type="discrete", backend="reference")
    for env in (single, single.unwrapped, vec, single.unwrapped.config):
        policy = make_policy(name, env)
        assert policy.config == single.unwrapped.config
    with pytest.raises(ValueError, match="EnvConfig"):
        make_policy(name, object())


def test_policies_read_config_not_plant():
    """Policies use the nominal model: hidden R_scale / alpha_gain / obs_noise do not change their actions."""
    rng = np.random.default_rng(0)
    th, tg = rng.uniform(0, 2 * np.pi, (2, 64))
    for at in ACTION_TYPES:
        nominal = EnvConfig.from_kwargs(action_type=at)
        hidden = EnvConfig.from_kwargs(action_type=at, R_scale=1.3, alpha_gain=0.8, obs_noise=0.01)
        v = rng.uniform(-2, 2, 64) * nominal.omega0
        obs = np.stack(observation_components(th, v, tg, nominal.R, nominal.omega0, nominal.max_rate), axis=1)
        for name in ("paper-switching", "energy-switching"):
            a0, _ = make_policy(name, nominal).predict(obs)
            a1, _ = make_policy(name, hidden).predict(obs)
            np.testing.assert_array_equal(a0, a1)


@pytest.mark.parametrize("action_type", ACTION_TYPES)
@pytest.mark.parametrize("name", ["paper-switching", "energy-switching"])
def test_batch_equals_rows(name, action_type):
    env = gym.make("LorentzPendulum-v0", action_type=action_type)
    cfg = env.unwrapped.config
    policy = make_policy(name, env)
    rng = np.random.default_rng(1)
    n = 12 if name == "paper-switching" else 40
    th, tg = rng.uniform(0, 2 * np.pi, (2, n))
    v = rng.uniform(-3, 3, n) * cfg.omega0
    obs = np.stack(observation_components(th, v, tg, cfg.R, cfg.omega0, cfg.max_rate), axis=1).astype(np.float32)
    batch, state = policy.predict(obs, episode_start=np.ones(n, bool))
    rows = []
    for i in range(n):
        a, s = policy.predict(obs[i])
        rows.append(a)
        if state is not None:
            np.testing.assert_array_equal(s[0], state[i])
    np.testing.assert_array_equal(batch, np.array(rows))
    assert env.action_space.contains(rows[0])
    # a second call with the returned state (mid-episode) also matches row by row
    batch2, state2 = policy.predict(obs, state=state, episode_start=np.zeros(n, bool))
    for i in range(n):
        a, _ = policy.predict(obs[i], state=None if state is None else state[i : i + 1], episode_start=[False])
        np.testing.assert_array_equal(a, batch2[i])


def test_paper_crossing_formula():
    """The corrected eq. (30): cos theta_1 = 1 - (J_3 - J_-1) / (4R); the printed J_3 + J_-1 gives 5pi/4."""
    cfg = EnvConfig.from_kwargs()
    R = cfg.R
    J3 = energy(PAPER_START[0], PAPER_START[1], 3.0, R)
    Jm1 = energy(PAPER_TARGET, 0.0, -1.0, R)
    assert J3 == pytest.approx(1.20e-5, rel=0.01) and Jm1 == pytest.approx(4.55e-7, rel=0.01)  # paper's numbers
    c = PaperSwitchingPolicy.crossing_cos(J3, Jm1, 3.0, -1.0, R)
    theta1 = 2 * math.pi - math.acos(c)
    assert theta1 / math.pi == pytest.approx(1.298, abs=0.002)
    # both energy curves pass through the crossing with the same rate
    v1 = math.sqrt(2 * (J3 - energy(theta1, 0.0, 3.0, R)))
    assert energy(theta1, v1, -1.0, R) == pytest.approx(Jm1, rel=1e-9)
    assert math.acos(1 - (J3 + Jm1) / (4 * R)) == pytest.approx(2 * math.pi - 1.245 * math.pi, abs=0.01)


@pytest.mark.parametrize("action_type", ACTION_TYPES)
def test_paper_switching_on_paper_scenario(action_type):
    """Plans alpha 3 -> -1 and switches at the control step nearest theta_1; open loop, it does not hold."""
    env = gym.make("LorentzPendulum-v0", action_type=action_type)
    cfg = env.unwrapped.config
    policy = make_policy("paper-switching", env)
    obs, _ = env.reset(options={"theta": PAPER_START[0], "theta_dot": PAPER_START[1], "target": PAPER_TARGET})
    _, state = policy.predict(obs)
    assert state[0, 0] == 3.0 and state[0, 3] == pytest.approx(-1.0, abs=1e-6)
    k_switch = int(state[0, 1])
    theta1 = 2 * math.pi - math.acos(1 - (energy(math.pi, 0.0015, 3.0, cfg.R) - 0.25 * cfg.R) / (4 * cfg.R))
    obs, _ = env.reset(options={"theta": PAPER_START[0], "theta_dot": PAPER_START[1], "target": PAPER_TARGET})
    state, alphas, thetas = None, [], []
    for _ in range(400):
        action, state = policy.predict(obs, state=state)
        obs, _, term, trunc, info = env.step(action)
        alphas.append(info["alpha"])
        thetas.append(info["theta"])
    alphas = np.array(alphas)
    assert np.all(alphas[:k_switch] == 3.0) and np.allclose(alphas[k_switch:], -1.0, atol=1e-6)
    # the switch happens at the sample nearest the crossing
    before = thetas[k_switch - 2] if k_switch >= 2 else PAPER_START[0]
    at = thetas[k_switch - 1]
    after = thetas[k_switch]  # one more step at alpha 3 would have gone about this far (close enough)
    assert abs(at - theta1) <= 0.6 * abs(after - before)
    # it ends up on a neighbouring energy level of the saddle: it does not capture and hold
    success, _, _ = run_episode(policy, env, PAPER_START[0], PAPER_START[1], PAPER_TARGET)
    assert not success


@pytest.mark.parametrize("action_type", ACTION_TYPES)
def test_energy_switching_scenarios(action_type):
    env = gym.make("LorentzPendulum-v0", action_type=action_type)
    omega0 = env.unwrapped.config.omega0
    policy = make_policy("energy-switching", env)
    for theta, rate, target in SCENARIOS:
        theta_dot = PAPER_START[1] if rate is None else rate * omega0
        success, capture, dist = run_episode(policy, env, theta, theta_dot, target)
        assert success, (theta, rate, target, dist.min(), dist[-1])
        assert capture < 350


def _success_rate(action_type: str, n: int, seed: int) -> tuple[float, float]:
    """Fraction of n seeded default-distribution episodes captured and held; median capture step.

    Runs the vector env (gym.make_vec) with one batch predict per step.
    """
    envs = gym.make_vec("LorentzPendulum-v0", num_envs=n, action_type=action_type, backend="reference")
    policy = make_policy("energy-switching", envs)
    obs, _ = envs.reset(seed=seed)
    tol = envs.unwrapped.config.success_tolerance
    alive = np.ones(n, bool)
    last_out = np.zeros(n, int)  # last step with d > tol
    state, start = None, np.ones(n, bool)
    for k in range(1, 401):
        actions, state = policy.predict(obs, state=state, episode_start=start)
        start[:] = False
        obs, _, terminated, _, info = envs.step(actions)
        last_out = np.where(alive & (info["distance"] > tol), k, last_out)
        alive &= ~terminated
    success = alive & (last_out < 400)
    return float(success.mean()), float(np.median(last_out[success] + 1))


@pytest.mark.parametrize(("action_type", "bar"), [("continuous", 0.95), ("discrete", 0.90)])
def test_energy_switching_success_rate(action_type, bar):
    rate, median = _success_rate(action_type, 200, seed=2024)
    assert rate >= bar, (rate, median)


def test_energy_switching_memory():
    """Memory: (integrator bias, in-hold flag) per env; fresh on episode_start; state=None starts fresh."""
    policy = EnergySwitchingPolicy(EnvConfig.from_kwargs())
    target = 2.0
    obs = np.stack(observation_components(target + 0.1, 0.0, target, policy.R, policy.omega0, 6.0)).astype(np.float32)
    action, state = policy.predict(obs)
    assert action.shape == (1,) and action.dtype == np.float32
    assert state.shape == (1, 2) and state[0, 1] == 1.0 and state[0, 0] != 0.0  # in the hold, integrating
    _, again = policy.predict(obs, state=state, episode_start=[False])
    assert abs(again[0, 0]) > abs(state[0, 0])  # the offset keeps integrating
    _, fresh = policy.predict(obs, state=again, episode_start=[True])
    np.testing.assert_array_equal(fresh, state)  # episode_start resets the row


def _arc_sigma(policy, theta, theta_dot, target):
    """sigma of the braking curve (policy's alpha_c) for a state moving toward the target from below."""
    a_star = -2.0 * math.cos(target)
    direction = math.copysign(1.0, theta_dot)
    alpha_b = policy.alpha_max if direction * math.sin(target) > 0 else policy.alpha_min
    alpha_c = a_star + policy.braking_fraction * (policy.braking_gain * alpha_b - a_star)
    return (energy(theta, theta_dot, alpha_c, policy.R) - energy(target, 0.0, alpha_c, policy.R)) / policy.R


def test_braking_arc_lands_on_the_curve_and_rides_it():
    """Continuous: accelerate until the next step would cross the braking curve, land on it, ride it to rest."""
    cfg = EnvConfig.from_kwargs()
    policy = EnergySwitchingPolicy(cfg)
    env = gym.make("LorentzPendulum-v0")
    omega0 = cfg.omega0
    target, theta0, rate0 = 4.874, 3.93, 1.59  # theta* ahead within the half-turn (pi, 2 pi): the zone
    obs, _ = env.reset(options={"theta": theta0, "theta_dot": rate0 * omega0, "target": target})
    state, sig, alphas, dist = None, [], [], []
    for k in range(60):
        action, state = policy.predict(obs, state=state, episode_start=np.array([k == 0]))
        u = env.unwrapped
        sig.append(_arc_sigma(policy, u.theta, u.theta_dot, target))
        alphas.append(float(action[0]) * cfg.alpha_max)
        obs, _, _, _, info = env.step(action)
        dist.append(info["distance"])
    sig, alphas, dist = np.array(sig), np.array(alphas), np.array(dist)
    assert sig[0] < -0.5 and alphas[0] == cfg.alpha_max  # far below the curve: full acceleration
    on = np.nonzero(np.abs(sig) < 1e-2)[0]  # sigma started at -1: 1 % of it
    assert on.size and on[0] <= 8  # it lands on the curve within a few steps (a first-order one-step deadbeat)
    # while riding it the energy level stays on the curve and the state comes to rest on the target
    k0 = on[0]
    k1 = int(np.argmax(dist <= 2 * cfg.success_tolerance))
    assert k1 > k0 + 10 and np.abs(sig[k0:k1]).max() < 1e-2
    assert alphas[k0:k1].min() > -cfg.alpha_max and alphas[k0:k1].max() < 0.0  # braking with authority to spare
    assert (dist[k1:] <= cfg.success_tolerance).sum() > 0 and dist[-1] <= cfg.success_tolerance


@pytest.mark.parametrize("action_type", ACTION_TYPES)
@pytest.mark.parametrize("gain", [0.8, 1.0, 1.2])
def test_braking_arc_is_faster_and_survives_the_actuator_error(action_type, gain):
    """The braking arc captures sooner than riding the separatrix, nominal and with +-20 % actuator gain."""
    env = gym.make("LorentzPendulum-v0", action_type=action_type, alpha_gain=gain)
    nominal = EnvConfig.from_kwargs(action_type=action_type)
    omega0 = nominal.omega0
    for theta, rate, target in [(3.93, 1.59, 4.874), (5.468, -0.853, 3.790), (PAPER_START[0], None, PAPER_TARGET)]:
        theta_dot = PAPER_START[1] if rate is None else rate * omega0
        caps = {}
        for braking in (True, False):
            policy = EnergySwitchingPolicy(nominal, braking=braking)
            success, capture, dist = run_episode(policy, env, theta, theta_dot, target)
            assert success, (braking, theta, rate, target, dist.min(), dist[-1])
            caps[braking] = capture
        assert caps[True] < caps[False], (theta, rate, target, caps)
