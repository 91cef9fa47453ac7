"""Agents for LorentzPendulum-v0: analytic, optimal and learned (PPO) policies, and the CLI.

Imports run one way: ``benchmarks -> agents -> lorentz_gym``.
"""

from agents.policies import make_policy  # noqa: E402  (numpy + lorentz_gym only; no torch/SB3)

__all__ = ["make_policy"]
