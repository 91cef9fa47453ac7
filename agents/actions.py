"""A policy output scale for continuous actions: the policy's action ``a`` drives the env with ``clip(k a, -1, 1)``.

Why (agents/README.md, "Round 22"): the learned continuous agents capture 1.7-2x later than the DP's
minimum time, and the reason is how hard they pump, not how they settle. On the standard suite the
shipped PPO agent's commands before its first entry into the tolerance average 0.49 alpha_max, 5 % of them
at full charge, where the DP sits at full charge 93 % of the time (``benchmarks/capture_split.py``). Its
learned exploration noise is small at the end (sigma ~0.1 of the action range), so the deterministic and the
sampled policy are alike: PPO converged to a soft swing-up, a local optimum of its own return (the DP's
captures earn more of the env's reward than the agent's). A minimum-time swing-up is bang-bang, and a tanh
network with a Gaussian head reaches the bounds only with a mean beyond them.

With the output scale ``k`` > 1 the policy's action ``a`` in [-1, 1] commands ``alpha = alpha_max clip(k a,
-1, 1)``: a mean of ``1/k`` is already full charge, and the whole range of ``a`` still reaches every charge
ratio (at ``k`` times the resolution per unit of ``a``). It is part of the policy, not of the task: the env,
its action space and its contracts are unchanged. :class:`ActionScale` applies it to an SB3 VecEnv in
training (a Zoo ``vec_env_wrapper`` entry); the trainer, every evaluation it runs and
:class:`agents.learned.LearnedPolicy` apply :func:`scaled_action` to the policy's clipped action the same way
(the manifest records ``action_scale``). Configured as::

    vec_env_wrapper:
      - agents.actions.ActionScale:
          scale: 2.0   # in [1, 10]

Measured (agents/README.md, "Round 22", probe K2: the continuous PPO recipe with ``scale`` 2, 5 seeds): 99.4 % on
the curve draw, captures 1.72-1.94x the DP time (the recipe without it: 99.8 %, 1.70-2.02x). More of the approach
is at full charge, and the capture comes no sooner. No shipped recipe uses it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn

from lorentz_gym.validate import finite_real

__all__ = ["MAX_ACTION_SCALE", "ActionScale", "check_action_scale", "scaled_action"]

#: the largest output scale accepted (k = 10 leaves a tenth of the policy's range to the charge ratios)
MAX_ACTION_SCALE = 10.0


def check_action_scale(value: Any, name: str = "action_scale") -> float:
    """``value`` as a float in [1, :data:`MAX_ACTION_SCALE`], or ``ValueError`` naming ``name``."""
    return finite_real(name, value, low=1.0, high=MAX_ACTION_SCALE)


def scaled_action(actions: Any, scale: float | None) -> np.ndarray:
    """The env action ``clip(scale * clip(a, -1, 1), -1, 1)`` of policy actions ``a`` (any shape; float32, the
    action space's dtype); ``scale`` None: ``clip(a, -1, 1)``."""
    a = np.clip(np.asarray(actions, dtype=np.float32), -1.0, 1.0)
    if scale is None:
        return a
    return np.clip(np.float32(scale) * a, -1.0, 1.0)


class ActionScale(VecEnvWrapper):
    """Send the env :func:`scaled_action` of every action (see the module docstring).

    ``scale`` in [1, :data:`MAX_ACTION_SCALE`]; the wrapped env must have continuous actions with bounds
    [-1, 1]. ``seed`` is accepted and unused (the trainer passes its seed to every wrapper).
    """

    def __init__(self, venv: VecEnv, scale: float = 2.0, seed: int | None = None) -> None:
        del seed
        space = venv.action_space
        if not isinstance(space, spaces.Box):
            raise ValueError(f"ActionScale needs continuous actions (a Box action space), got {type(space).__name__}")
        if not (np.all(space.low == -1.0) and np.all(space.high == 1.0)):
            raise ValueError(f"ActionScale needs the env's action bounds [-1, 1], got [{space.low}, {space.high}]")
        super().__init__(venv)
        self.scale = check_action_scale(scale, "ActionScale scale")

    def reset(self) -> Any:
        return self.venv.reset()

    def step_async(self, actions: np.ndarray) -> None:
        self.venv.step_async(scaled_action(actions, self.scale))

    def step_wait(self) -> VecEnvStepReturn:
        return self.venv.step_wait()
