"""A training-only, potential-based reward shaping for the swing-ups from near rest.

Why (agents/README.md, rounds 6-8): every learned agent fails the starts within ~0.01 rad and
0.01 omega0 of rest at theta = 0 or pi with a far target. Near theta = 0 the linearized stiffness
is R (2 + alpha), near pi R (2 - alpha): only a sustained destabilizing charge (alpha < -2 near 0,
> 2 near pi) lets the swing grow, at most at rate omega0 (``alpha_max`` = 3), so from 0.01 rad it
takes ~80 steps of 30 s before the env's reward (closeness, holding bonus, energy shaping: all
flat in the swing amplitude there) shows any of it. The policy gradient at those states is noise,
and no start curriculum taught it (round 8's tiny starts).

:class:`EscapeShaping` adds ``weight * (gamma * Phi(s') - Phi(s))`` to every training reward (Ng,
Harada & Russell 1999: a potential-based term leaves the optimal policies of the discounted task
unchanged) with a potential that is logarithmic in the swing's size near rest::

    a   = (theta_dot / omega0)**2 / 2 + sin(theta)**2        # E0 / R: 0 at rest at theta = 0 or pi
    Phi = g * ln((min(a, cap) + floor) / (cap + floor))      # <= 0; 0 once a >= cap

so every step that grows the swing by a factor earns the same, however small the swing; ``g`` in
[0, 1] is a smoothstep in the distance ``d`` from the target to the pole (0 or pi) nearest theta,
0 for ``d <= near`` and 1 for ``d >= far``: holding a target at (or next to) that pole is not
penalized. ``Phi`` is continuous in the state (``g`` can change only where theta crosses pi/2,
where ``a >= 1 > cap`` and ``Phi = 0`` on both sides), and 0 on tumbling states.

It reads only the observation (cos/sin theta, the rate, cos/sin target: :data:`lorentz_gym.task.OBS_NAMES`,
the raw observation, so it must sit inside ``VecNormalize``), so the env, its reward and every
evaluation (model selection, held-out draws, the benchmarks) are unchanged: only what the learner is
paid during training is. Episode ends use SB3's ``terminal_observation``. Configured as the last
entry of the Zoo's ``vec_env_wrapper`` list (after a start curriculum, whose re-resets it must see)::

    vec_env_wrapper:
      - agents.curriculum.RestStartCurriculum: {fraction: 0.25}
      - agents.shaping.EscapeShaping: {weight: 1.0}

``gamma`` is the algorithm's discount (the trainer passes it; under the Zoo, which does not, the
wrapper cannot be built).

Measured (agents/README.md, "Round 9", probe c9S: the continuous recipe with c8F's curriculum plus this
shaping at weight 1, 5 seeds): it does **not** teach the near-rest class (every seed still fails all four
near-rest starts of the standard suite; the agents hold a charge inside the stable band -2 < alpha < 2,
where no constant charge grows the swing, so a state potential cannot tilt that plateau), and over 5
seeds it scores 94.8 % on the curve draw against the shipped recipe's 97.2 %. No shipped recipe uses it.
"""

from __future__ import annotations

import math

import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvObs, VecEnvStepReturn

from agents.features import swing_size_squared
from lorentz_gym.task import OBS_NAMES
from lorentz_gym.validate import finite_real

__all__ = ["EscapeShaping", "PotentialShaping", "escape_potential"]

_COS, _SIN, _RATE, _COS_T = (OBS_NAMES.index(n) for n in ("cos_theta", "sin_theta", "rate", "cos_target"))


def escape_potential(
    obs: np.ndarray, cap: float = 0.05, floor: float = 1e-6, near: float = 0.1, far: float = 0.3
) -> np.ndarray:
    """The potential ``Phi`` (dimensionless, <= 0) of raw observations, shape ``(N, OBS_DIM)`` -> ``(N,)``.

    ``cap``: the swing size ``a`` (E0 / R, see the module docstring) above which ``Phi = 0``;
    ``floor``: added to ``a`` inside the logarithm (``Phi >= ln(floor / (cap + floor))``);
    ``near`` < ``far`` (rad): the target-to-pole distances between which the weight ``g`` ramps 0 -> 1.
    """
    o = np.asarray(obs, dtype=np.float64)
    c, s, rate = o[:, _COS], o[:, _SIN], o[:, _RATE]
    a = swing_size_squared(s, rate)
    # distance from the target to the pole nearest theta: cos(target - pole) = sign(cos theta) cos(target)
    d = np.arccos(np.clip(np.where(c >= 0.0, o[:, _COS_T], -o[:, _COS_T]), -1.0, 1.0))
    x = np.clip((d - near) / (far - near), 0.0, 1.0)
    g = x * x * (3.0 - 2.0 * x)
    return g * np.log((np.minimum(a, cap) + floor) / (cap + floor))


class PotentialShaping(VecEnvWrapper):
    """The potential-based reward shaping of a training VecEnv: ``weight * (gamma * Phi(s') - Phi(s))`` added to
    every reward, ``Phi`` a subclass's :meth:`potential` of the raw observation.

    At an episode's end ``s'`` is its ``terminal_observation``; :meth:`end_potential` may replace the potential
    of episodes that terminated (not truncated). ``weight`` >= 0 (reward units per unit of ``Phi``); ``gamma`` in
    (0, 1]: the learner's discount. ``shaping_sum`` accumulates the added reward (diagnostics).
    """

    #: a reward shaping: the last of the ``vec_env_wrapper`` list (agents.curriculum.wrapper_specs)
    reward_shaping = True

    def __init__(self, venv: VecEnv, gamma: float, weight: float) -> None:
        super().__init__(venv)
        self.gamma = finite_real("gamma", gamma, low=0.0, high=1.0, low_open=True)
        self.weight = finite_real("weight", weight, low=0.0)
        self.shaping_sum = 0.0
        self._phi = np.zeros(self.num_envs)

    def potential(self, obs: np.ndarray) -> np.ndarray:
        """``Phi`` of raw observations, shape ``(N, OBS_DIM)`` -> ``(N,)``."""
        raise NotImplementedError

    def end_potential(self, phi_next: np.ndarray, terminated: np.ndarray) -> None:
        """Replace, in place, ``phi_next`` of the envs ``terminated`` (indices; the env ended them, no time limit)."""

    def reset(self) -> VecEnvObs:
        """Reset every env; remember the potential of the first states."""
        obs = self.venv.reset()
        self._phi = self.potential(np.asarray(obs))
        return obs

    def step_wait(self) -> VecEnvStepReturn:
        """Step; add the shaping term (at an episode's end ``s'`` is its ``terminal_observation``)."""
        obs, rewards, dones, infos = self.venv.step_wait()
        obs_arr = np.asarray(obs)
        nxt = np.array(obs_arr, dtype=np.float64, copy=True)
        done = np.flatnonzero(np.asarray(dones, dtype=bool))
        for i in done:
            nxt[i] = infos[i]["terminal_observation"]
        phi_next = self.potential(nxt)
        terminated = np.array([i for i in done if not infos[i].get("TimeLimit.truncated", False)], dtype=np.int64)
        if terminated.size:
            self.end_potential(phi_next, terminated)
        bonus = self.weight * (self.gamma * phi_next - self._phi)
        self.shaping_sum += float(bonus.sum())
        self._phi = self.potential(obs_arr)  # new episodes start from their reset observation
        return obs, np.asarray(rewards) + bonus.astype(np.asarray(rewards).dtype), dones, infos


class EscapeShaping(PotentialShaping):
    """Add ``weight * (gamma * Phi(s') - Phi(s))`` (:func:`escape_potential`) to the training rewards.

    ``weight`` >= 0 (reward units per unit of ``Phi``); ``gamma`` in (0, 1]: the learner's discount;
    ``cap`` in (0, 1) and ``floor`` in (0, cap): see :func:`escape_potential`; ``near`` < ``far`` in
    [0, pi/2] rad. ``seed`` is accepted for the trainer's uniform call and unused (nothing is drawn).
    ``shaping_sum`` accumulates the added reward (diagnostics).
    """

    def __init__(
        self,
        venv: VecEnv,
        gamma: float,
        weight: float = 1.0,
        cap: float = 0.05,
        floor: float = 1e-6,
        near: float = 0.1,
        far: float = 0.3,
        seed: int | None = None,
    ) -> None:
        super().__init__(venv, gamma, weight)
        self.cap = finite_real("cap", cap, low=0.0, high=1.0, low_open=True, high_open=True)
        self.floor = finite_real("floor", floor, low=0.0, high=self.cap, low_open=True, high_open=True)
        self.far = finite_real("far", far, low=0.0, high=math.pi / 2, low_open=True, unit="rad")
        self.near = finite_real("near", near, low=0.0, high=self.far, high_open=True, unit="rad")

    def potential(self, obs: np.ndarray) -> np.ndarray:
        """:func:`escape_potential` with this wrapper's settings."""
        return escape_potential(obs, self.cap, self.floor, self.near, self.far)
