"""A training-only, potential-based reward shaping by the DP's minimum time to the target.

Why (agents/README.md, "Round 22"): the learned agents hold the target as often as the DP but arrive 1.6-2x
later; the reward they are trained on pays for the DP's faster captures (``benchmarks/capture_split.py``:
the DP earns more of it), so the gap is an optimization shortfall: the value of arriving a step sooner
reaches the policy only through 100-150 steps of credit assignment, and PPO settles on a soft, slow swing-up.
Rounds 16-21 tried the discount, the charge cost, the holding bonus, the budget, the network, the exploration
and the trust region against it.

:class:`TimeToGoShaping` adds ``gamma * Phi(s') - Phi(s)`` to every training reward (Ng, Harada & Russell
1999: a potential-based term leaves the optimal policies of the discounted task unchanged), times ``weight``,
with::

    Phi(s) = -min(T(s), cap)

``T(s)`` the minimum number of control periods from ``s`` to the target's tolerance disk, the value function
of :func:`agents.policies.optimal.solve` (the DP behind the benchmark's "optimal" policy and its capture /
optimal column), for a bank of ``n_targets`` targets ``2 pi k / n_targets`` solved once (and cached on disk
by the DP's own cache), linear in the target between the two bank targets next to the episode's. The
shaping then pays every step by how much it shortened the DP's time to go, at once, instead of 100 steps
later. ``T`` past ``cap`` (unreachable within the horizon, or far) is ``cap``; a tumbling step ends at
``Phi = -cap``, so tumbling never pays.

It reads the raw observation (cos/sin theta, the rate, cos/sin target; it sits inside ``VecNormalize``) and
the training env's configuration (the DP's model), so the env, its reward and every evaluation (model
selection, held-out draws, the benchmarks) are unchanged: only what the learner is paid in training is.
The learner is told nothing the env does not show; the DP is a teacher of the training reward, so an agent
trained with it is a DP-shaped learner, and its manifest says so (its ``vec_env_wrapper``). Configured as
the last entry of the Zoo's ``vec_env_wrapper`` list (after a start curriculum, whose re-resets it must see)::

    vec_env_wrapper:
      - agents.curriculum.RestStartCurriculum: {fraction: 0.25}
      - agents.time_to_go.TimeToGoShaping: {weight: 1.0}

``gamma`` is the algorithm's discount (the trainer passes it; under the Zoo, which does not, the wrapper
cannot be built).

Measured (agents/README.md, "Round 22", probe T1: the continuous PPO recipe with ``weight`` 1, 5 seeds): 99.2 % on
the curve draw and captures 2.09-2.38x the DP time, slower than the recipe without it (1.70-2.02x); weight 0.1 and
a wider value network were behind the recipe when stopped. The potential only changes what the critic has to learn
(V - Phi), and T has the jumps of the DP's switching curves. No shipped recipe uses it; the DP's demonstrations
(:mod:`agents.imitation`) are what moved the capture time.
"""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.vec_env import VecEnv

from agents.shaping import PotentialShaping
from lorentz_gym.task import OBS_DIM, decode_observation
from lorentz_gym.validate import finite_real

__all__ = ["TimeToGoShaping"]


class TimeToGoShaping(PotentialShaping):
    """Add ``weight * (gamma * Phi(s') - Phi(s))``, ``Phi = -min(T, cap)``, to the training rewards (module docstring).

    ``weight`` >= 0 (reward units per control period); ``cap`` in [1, the DP horizon] control periods;
    ``gamma`` in (0, 1]: the learner's discount; ``n_targets``: the bank of
    :class:`agents.policies.optimal.TimeToGoTable`. ``seed`` is accepted for the trainer's uniform call and
    unused. ``shaping_sum`` accumulates the added reward.
    """

    def __init__(
        self,
        venv: VecEnv,
        gamma: float,
        weight: float = 1.0,
        cap: float = 400.0,
        n_targets: int = 64,
        seed: int | None = None,
    ) -> None:
        del seed
        from agents.learned import env_config
        from agents.policies.optimal import TimeToGoTable

        super().__init__(venv, gamma, weight)
        self.table = TimeToGoTable(env_config(venv), n_targets)  # the default 64: a potential needs no more
        self.cap = finite_real("cap", cap, low=1.0, high=float(self.table.horizon - 1), unit="control periods")

    def potential(self, obs: np.ndarray) -> np.ndarray:
        """``Phi = -min(T, cap)`` (control periods, <= 0) of raw observations, shape ``(N, OBS_DIM)`` -> ``(N,)``."""
        theta, rate, target = decode_observation(np.asarray(obs)[:, :OBS_DIM], 1.0)  # rate: theta_dot / omega0
        return -np.minimum(self.table(theta, rate, target), self.cap)

    def end_potential(self, phi_next: np.ndarray, terminated: np.ndarray) -> None:
        """A terminated episode tumbled (the env ends only so): its last potential is ``-cap``, the worst."""
        phi_next[terminated] = -self.cap
