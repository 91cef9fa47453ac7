"""Agents for LorentzPendulum-v0: analytic, optimal and learned (PPO) policies, and the CLI.

Imports run one way: ``benchmarks -> agents -> lorentz_gym``.
"""
