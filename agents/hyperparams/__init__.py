"""Hyperparameters of the learned baselines: Zoo-format YAML per algorithm and the Optuna search spaces."""
