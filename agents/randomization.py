"""Actuator-gain randomization of the training episodes (domain randomization, TRAINING only).

Why (round 18, agents/README.md): the few-pass continuous PPO recipe GW holds the env's own distribution as
well as the recipe it replaced, but a weaker actuator than the nominal one costs it far more. On the standard
suite at ``alpha_gain`` 0.7 (the plant applies 0.7 x the commanded charge ratio) its five seeds hold 73-101
of 119 starts, where the earlier recipe c10FF's shipped seed holds 107. Nothing in training ever showed the
agent a plant that answers less than commanded.

:class:`ActuatorGainRandomization` is an SB3 ``VecEnvWrapper`` over the training env: at the start of
every training episode, with probability ``fraction``, it draws that env's actuator gain ``g`` uniform in
[``low``, ``high``] (else ``g`` = 1) and keeps it for the episode. On continuous actions, each step it sends
the env the action ``g * clip(a, -1, 1)``. The env maps an action ``a`` to the commanded charge ratio
``alpha_max * clip(a, -1, 1)`` and applies ``alpha_gain`` times that, so a training episode with gain ``g`` is
an episode of the env with ``alpha_gain = g``, up to the rounding of one float64 product, for ``g`` <= 1 (which
keeps the scaled action in [-1, 1]; hence ``high`` <= 1). On discrete actions (a level index cannot be
scaled) it sets the gains in the env itself: :meth:`lorentz_gym.vector.LorentzPendulumVectorEnv.set_alpha_gains`
under :func:`lorentz_gym.make_sb3_vec_env`'s VecEnv, ``LorentzPendulumEnv.set_alpha_gain`` per env under a VecEnv
of single envs (``--vec-env dummy``), ``g`` times the env's own ``alpha_gain`` as on continuous actions; the
episode is exactly the env's at ``alpha_gain = g`` (for an env at the default gain 1). ``high`` <= 1 there too,
one range for both action types.
The agent is not told ``g``: it sees the env's observation only. The env, its defaults and every evaluation
(model selection, held-out, learning curves, benchmarks) are unchanged; only the training episodes' plants
vary. Gains above 1 are not drawn (the shipped agents lose little there: ``benchmarks/robustness.py``).

Configured in a Zoo-format YAML entry's ``vec_env_wrapper`` list::

    vec_env_wrapper:
      - agents.randomization.ActuatorGainRandomization:
          fraction: 0.5   # of the training episodes
          low: 0.6        # gain range, 0 < low <= high <= 1
          high: 1.0
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvObs, VecEnvStepReturn

from lorentz_gym.sb3 import LorentzSB3VecEnv
from lorentz_gym.validate import finite_real
from lorentz_gym.vector import LorentzPendulumVectorEnv

__all__ = ["ActuatorGainRandomization"]

#: the second word of the wrapper's seed, ``default_rng([seed, _STREAM])``: "gain" in ASCII
_STREAM = 0x6761696E


class ActuatorGainRandomization(VecEnvWrapper):
    """Per-episode actuator gains of the training envs (see the module docstring).

    ``fraction``: probability that a new episode gets a gain drawn uniform in [``low``, ``high``] (else 1);
    ``seed``: the wrapper's own generator, ``numpy.random.default_rng([seed, 0x6761696E])`` (the trainer passes
    the training seed; the second word keeps its draws independent of the training curriculum's, which is seeded
    with the same training seed). ``gains`` holds each env's gain for its current episode; ``n_randomized``
    counts the episodes that drew one.
    """

    def __init__(
        self,
        venv: VecEnv,
        fraction: float = 0.5,
        low: float = 0.6,
        high: float = 1.0,
        seed: int | None = None,
    ) -> None:
        space = venv.action_space
        self._plant: LorentzPendulumVectorEnv | None = None  # discrete actions on the batched adapter
        self._single_envs: VecEnv | None = None  # discrete actions on a VecEnv of single envs (DummyVecEnv, ...)
        self._env_gains = np.ones(venv.num_envs)  # discrete: each env's own alpha_gain, which g multiplies
        if isinstance(space, spaces.Discrete):
            base = venv.unwrapped
            if isinstance(base, LorentzSB3VecEnv):
                self._plant = base.venv
                self._env_gains = self._plant.alpha_gains
            else:
                try:
                    env_gains = base.get_attr("alpha_gain")
                except AttributeError:
                    env_gains = None
                if env_gains is None or len(env_gains) != venv.num_envs:
                    raise ValueError(
                        "ActuatorGainRandomization on discrete actions sets the env's own gain: it needs "
                        "lorentz_gym.make_sb3_vec_env's VecEnv or a VecEnv of LorentzPendulum-v0 envs "
                        f"(with set_alpha_gain) underneath, got {type(base).__name__}"
                    ) from None
                self._single_envs = base
                self._env_gains = np.asarray(env_gains, dtype=np.float64)
        elif not isinstance(space, spaces.Box):
            raise ValueError(
                "ActuatorGainRandomization needs a Box (continuous) or Discrete action space, "
                f"got {type(space).__name__}"
            )
        elif not (np.all(space.low == -1.0) and np.all(space.high == 1.0)):
            raise ValueError(
                f"ActuatorGainRandomization needs the env's action bounds [-1, 1], got [{space.low}, {space.high}]"
            )
        super().__init__(venv)
        self.fraction = finite_real("fraction", fraction, low=0.0, high=1.0)
        self.high = finite_real("high", high, low=0.0, high=1.0, low_open=True)
        self.low = finite_real("low", low, low=0.0, high=self.high, low_open=True)
        # a stream of its own: with the bare training seed its draws would repeat the training curriculum's
        # (the same seed, the same first call, rng.random(n) < fraction), i.e. pick the same envs
        self.rng = np.random.default_rng(None if seed is None else [int(seed), _STREAM])
        self.gains = np.ones(self.num_envs)
        self.n_randomized = 0

    def _draw(self, new_episode: np.ndarray) -> None:
        """New gains for the envs in ``new_episode`` (bool per env)."""
        idx = np.flatnonzero(new_episode)
        if idx.size == 0:
            return
        drawn = self.rng.random(idx.size) < self.fraction
        self.gains[idx] = np.where(drawn, self.rng.uniform(self.low, self.high, idx.size), 1.0)
        self.n_randomized += int(drawn.sum())
        if self._plant is not None:
            self._plant.set_alpha_gains(self._env_gains * self.gains)
        elif self._single_envs is not None:
            for i in idx.tolist():
                self._single_envs.env_method("set_alpha_gain", float(self._env_gains[i] * self.gains[i]), indices=i)

    def reset(self) -> VecEnvObs:
        """Reset every env; every env starts an episode, with a new gain."""
        obs = self.venv.reset()
        self._draw(np.ones(self.num_envs, dtype=bool))
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        """Continuous: send ``gain * clip(action, -1, 1)`` per env (float64: no rounding to the action's float32).

        Discrete: send the level indices as they are (the env applies each env's gain, set at its episode's start).
        """
        if self._plant is not None or self._single_envs is not None:
            self.venv.step_async(actions)
            return
        a = np.clip(np.asarray(actions, dtype=np.float64), -1.0, 1.0)
        self.venv.step_async(a * self.gains.reshape((-1,) + (1,) * (a.ndim - 1)))

    def step_wait(self) -> VecEnvStepReturn:
        """Step; the envs that ended (and were auto-reset) draw the gain of their next episode."""
        obs, rewards, dones, infos = self.venv.step_wait()
        self._draw(np.asarray(dones, dtype=bool))
        return obs, rewards, dones, infos
