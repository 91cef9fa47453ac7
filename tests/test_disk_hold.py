"""Holding a small tolerance disk with discrete levels: the rate-jump criterion and the lookahead hold (issue 14)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import lorentz_gym  # noqa: F401  (registers the env ids)
from agents.policies import make_policy
from agents.policies.disk_hold import SequenceHold, holdable, needs_sequence_hold, rate_jump
from lorentz_gym.config import EnvConfig
from lorentz_gym.task import equilibrium_alpha

TIGHT = {"action_type": "discrete", "success_tolerance": 0.01}


def test_used_only_where_one_level_step_reaches_the_tolerance():
    assert not needs_sequence_hold(EnvConfig.from_kwargs(action_type="discrete"))  # 0.04 < 0.05: default unchanged
    assert not needs_sequence_hold(EnvConfig.from_kwargs(action_type="continuous", success_tolerance=0.01))
    assert needs_sequence_hold(EnvConfig.from_kwargs(**TIGHT))
    # nor at long control periods, where the angle moves too much per step for the rate-walk argument
    for dt in (60.0, 120.0):
        assert not needs_sequence_hold(EnvConfig.from_kwargs(action_type="discrete", dt=dt))
        assert not needs_sequence_hold(EnvConfig.from_kwargs(**TIGHT, dt=dt))
    policy = make_policy("optimal", EnvConfig.from_kwargs(action_type="discrete"))
    assert policy.disk_hold is None and policy.infeasible_reason(5.0 * math.pi / 3.0) == ""


@pytest.mark.parametrize("target", [0.3, 1.0, 2.0, 5.0 * math.pi / 3.0])
def test_rate_jump_is_the_linearized_step(target):
    """a + b = omega0 dt |sin theta*| (alpha_hi - alpha_lo) to first order (omega0 dt = 0.0405)."""
    cfg = EnvConfig.from_kwargs(**TIGHT)
    lo, hi = SequenceHold(cfg, depth=1).bracket(np.array([target]))
    assert lo[0] < equilibrium_alpha(target) < hi[0]
    linear = cfg.omega0 * cfg.dt * abs(math.sin(target)) * (hi[0] - lo[0])
    assert rate_jump(cfg, target) == pytest.approx(linear, rel=2e-3)


@pytest.mark.parametrize(("target", "expected"), [(0.3, True), (2.8, True), (0.75, False), (2.0, False)])
def test_lookahead_hold_agrees_with_the_rate_jump_criterion(target, expected):
    """The constructive nominal test holds exactly where a + b <= 2 tol (|sin theta*| < 0.49 at tol 0.01)."""
    cfg = EnvConfig.from_kwargs(**TIGHT)
    assert (rate_jump(cfg, target) <= 2.0 * cfg.success_tolerance) is expected
    ok, worst = holdable(cfg, target, steps=150, starts=9)
    assert ok is expected
    assert (worst <= cfg.success_tolerance) is expected


def test_optimal_names_the_unholdable_target_and_reports_it_infeasible():
    policy = make_policy("optimal", EnvConfig.from_kwargs(**TIGHT))
    reason = policy.infeasible_reason(5.0 * math.pi / 3.0)
    assert "success_tolerance=0.01" in reason and "alpha levels" in reason and "bracketing alpha*" in reason
    assert policy.min_time(math.pi, 0.0015, 5.0 * math.pi / 3.0) is None  # no DP solve needed for it
    assert policy.infeasible_reason(0.3) == ""


@pytest.mark.parametrize(
    ("target", "plant"), [(0.3, {}), (2.8, {}), (2.8, {"alpha_gain": 0.98}), (0.2, {"alpha_gain": 1.02})]
)
def test_sequence_hold_keeps_the_env_inside_a_001_disk(target, plant):
    """On the env itself, from inside the disk, every step end stays within 0.01.

    Also under a 2 % actuator-gain error the nominal lookahead does not know (it re-plans every step; at 5 %
    it no longer holds: see the policies README).
    """
    env = gym.make("LorentzPendulum-v0", **TIGHT, **plant)
    cfg = env.unwrapped.config
    hold = SequenceHold(EnvConfig.from_kwargs(**TIGHT))
    levels = np.asarray(cfg.alpha_levels)
    _, info = env.reset(options={"theta": target + 0.002, "theta_dot": -0.004 * cfg.omega0, "target": target})
    dist = []
    for _ in range(200):
        a = hold(np.array([info["theta"]]), np.array([info["theta_dot"]]), np.array([target]))[0]
        _, _, terminated, _, info = env.step(int(np.argmin(np.abs(levels - a))))
        dist.append(info["distance"])
        assert not terminated
    assert max(dist) <= 0.01


def test_sequence_hold_refuses_continuous_and_bad_depth():
    with pytest.raises(ValueError, match="action_type"):
        SequenceHold(EnvConfig.from_kwargs(action_type="continuous"))
    with pytest.raises(ValueError, match="depth"):
        SequenceHold(EnvConfig.from_kwargs(**TIGHT), depth=0)


def test_study_clis_refuse_bad_arguments(capsys):
    from agents.policies import capture_study, hold_map

    assert capture_study.main(["--columns", "nope"]) == 2
    assert hold_map.main(["--tolerance", "-1"]) == 2
    assert hold_map.main(["--targets", "0"]) == 2
    err = capsys.readouterr().err
    assert "--columns" in err and "success_tolerance" in err and "--targets" in err


@pytest.mark.usefixtures("module_dp_cache")
@pytest.mark.parametrize("target", [2.8])  # the sliding-mode hold of before: capture at 95 for a value of 71
def test_optimal_captures_and_holds_a_holdable_target_at_001(target):
    """Was 80 % 'success' at 0.01, mostly last steps inside: now held from capture to the end, near the DP's time."""
    env = gym.make("LorentzPendulum-v0", **TIGHT)
    cfg = env.unwrapped.config
    policy = make_policy("optimal", env, n_theta=360, n_v=240)
    theta, rate = 1.0, 0.5
    t = policy.min_time(theta, rate * cfg.omega0, target)
    assert t is not None
    obs, _ = env.reset(options={"theta": theta, "theta_dot": rate * cfg.omega0, "target": target})
    state, start, dist = None, [True], []
    for _ in range(400):
        action, state = policy.predict(obs, state=state, episode_start=start)
        start = [False]
        obs, _, terminated, _, info = env.step(action)
        assert not terminated
        dist.append(info["distance"])
    out = np.nonzero(np.array(dist) > cfg.success_tolerance)[0]
    capture = int(out[-1]) + 2
    assert capture <= 1.2 * t / cfg.dt + 5, (capture, t / cfg.dt)
