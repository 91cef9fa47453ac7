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
* ``"ppo"``: the trained PPO agent, from :func:`agents.ppo.load_ppo_policy` (imported lazily).

This package imports numpy and lorentz_gym only; scipy is imported when a DP is solved,
SB3/torch only for ``"ppo"``.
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

POLICY_NAMES = ("paper-switching", "energy-switching", "optimal", "ppo")


def make_policy(name: str, env: Any, **kwargs: Any) -> Any:
    """A policy for ``env`` (single env, wrapped or not, vector env, or an EnvConfig) by name.

    ``kwargs`` go to the policy's constructor (e.g. the DP grid of ``"optimal"``).
    Unknown names raise ``ValueError`` listing :data:`POLICY_NAMES`.
    """
    if name == "ppo":
        from agents.ppo import load_ppo_policy

        return load_ppo_policy(env, **kwargs)
    classes = {
        "paper-switching": PaperSwitchingPolicy,
        "energy-switching": EnergySwitchingPolicy,
        "optimal": OptimalPolicy,
    }
    if name not in classes:
        raise ValueError(f"unknown policy name {name!r}; known: {list(POLICY_NAMES)}")
    return classes[name](config_of(env), **kwargs)
