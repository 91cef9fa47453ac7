"""Reference policies for LorentzPendulum-v0 behind one SB3-style interface.

``make_policy(name, env)`` returns a policy with
``predict(observation, state=None, episode_start=None, deterministic=True) -> (action, state)``
(see :mod:`agents.policies.base`). Names:

* ``"paper-switching"``: the open-loop manoeuvre of the paper's section 5.4, generalized
  (:class:`~agents.policies.switching.PaperSwitchingPolicy`).
* ``"energy-switching"``: closed-loop energy switching plus feedback hold
  (:class:`~agents.policies.switching.EnergySwitchingPolicy`).
* ``"optimal"``: minimum-time dynamic programming plus the same hold
  (:class:`~agents.policies.optimal.OptimalPolicy`; exposes ``min_time``).
* ``"ppo"``, ``"a2c"``, ``"sac"``, ``"td3"``, ``"dqn"``: the trained SB3 agents, from
  :func:`agents.learned.load_learned_policy` (imported lazily; ``directory=DIR`` loads what
  ``lorentz-gym train --algo NAME --out DIR`` wrote).

This package imports numpy and lorentz_gym only; scipy is imported when a DP is solved,
torch only for the learned agents.
"""

from __future__ import annotations

from typing import Any

from agents.policies.base import Policy, config_of
from agents.policies.optimal import OptimalPolicy
from agents.policies.switching import EnergySwitchingPolicy, HoldController, PaperSwitchingPolicy

__all__ = [
    "POLICY_NAMES",
    "EnergySwitchingPolicy",
    "HoldController",
    "OptimalPolicy",
    "PaperSwitchingPolicy",
    "Policy",
    "make_policy",
]

LEARNED_POLICY_NAMES = ("ppo", "a2c", "sac", "td3", "dqn")
POLICY_NAMES = ("paper-switching", "energy-switching", "optimal", *LEARNED_POLICY_NAMES)


def make_policy(name: str, env: Any, **kwargs: Any) -> Any:
    """A policy for ``env`` (single env, wrapped or not, vector env, or an EnvConfig) by name.

    ``kwargs`` go to the policy's constructor (e.g. the DP grid of ``"optimal"``).
    Unknown names raise ``ValueError`` listing :data:`POLICY_NAMES`.
    """
    if name in LEARNED_POLICY_NAMES:
        from agents.learned import load_learned_policy

        return load_learned_policy(name, env, **kwargs)
    classes = {
        "paper-switching": PaperSwitchingPolicy,
        "energy-switching": EnergySwitchingPolicy,
        "optimal": OptimalPolicy,
    }
    if name not in classes:
        raise ValueError(f"unknown policy name {name!r}; known: {list(POLICY_NAMES)}")
    return classes[name](config_of(env), **kwargs)
