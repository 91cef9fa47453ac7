"""Energy-switching's braking arc for targets near 0 / pi and across the pole ahead (issue 14)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import lorentz_gym  # noqa: F401  (registers the env ids)
from agents.policies.switching import EnergySwitchingPolicy

#: the approach of before: the pole law for targets near 0 / pi, the arc only within the target's half-turn
BEFORE = {"pole_arc": False, "arc_across": "none"}
#: (theta [rad], v = theta_dot / omega0, target [rad]) and the capture step the old approach needed (measured)
CASES = {
    "near 0, from the far side": (4.0, -0.5, 0.05),
    "near 0, across 0": (-0.5, 0.3, 0.14),
    "near pi, across pi": (2.0, 0.0, math.pi + 0.15),
    "saddle, across 0": (-0.6, 0.5, 1.0),
}


def _capture_step(start, kwargs, plant, action_type="continuous"):
    """1-based step from which d <= tolerance holds to the end of the 400-step episode (None: not captured)."""
    theta, v, target = start
    env = gym.make("LorentzPendulum-v0", action_type=action_type, **plant)
    cfg = env.unwrapped.config
    policy = EnergySwitchingPolicy(cfg, **kwargs)
    obs, _ = env.reset(options={"theta": theta % (2 * math.pi), "theta_dot": v * cfg.omega0, "target": target})
    state, start_flag, dist = None, [True], []
    for _ in range(400):
        action, state = policy.predict(obs, state=state, episode_start=start_flag)
        start_flag = [False]
        obs, _, terminated, _, info = env.step(action)
        dist.append(info["distance"])
        if terminated:
            return None
    out = np.nonzero(np.array(dist) > cfg.success_tolerance)[0]
    if out.size and out[-1] == 399:
        return None
    return int(out[-1]) + 2 if out.size else 1


@pytest.mark.parametrize("action_type", ["continuous", "discrete"])
@pytest.mark.parametrize("case", list(CASES))
def test_arc_captures_much_sooner_than_before(case, action_type):
    before = _capture_step(CASES[case], BEFORE, {}, action_type)
    now = _capture_step(CASES[case], {}, {}, action_type)
    assert before is not None and now is not None
    assert now <= 0.8 * before, (now, before)


@pytest.mark.parametrize("plant", [{"alpha_gain": 0.8}, {"alpha_gain": 1.2}, {"R_scale": 0.9}, {"R_scale": 1.1}])
@pytest.mark.parametrize("case", ["near 0, across 0", "near pi, across pi", "saddle, across 0"])
def test_arc_across_the_pole_survives_the_plant_it_does_not_know(case, plant):
    """The second piece uses only the braking a 20 % weaker actuator delivers, as the first does."""
    nominal = _capture_step(CASES[case], {}, {})
    perturbed = _capture_step(CASES[case], {}, plant)
    assert perturbed is not None
    assert perturbed <= 1.3 * nominal


def test_arc_across_is_validated():
    from lorentz_gym.config import EnvConfig

    with pytest.raises(ValueError, match="arc_across"):
        EnergySwitchingPolicy(EnvConfig(), arc_across="everywhere")
