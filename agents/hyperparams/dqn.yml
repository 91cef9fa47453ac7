# DQN hyperparameters for LorentzPendulumDiscrete-v0 (RL Baselines3 Zoo format), discrete actions only.
#
#   lorentz-gym train --algo dqn --action-type discrete
#
# Replay ratio = gradient_steps / (train_freq * n_envs) = 4 / 32 = 1/8 (see sac.yml). SB3
# counts target_update_interval in env steps (it divides by n_envs internally); epsilon decays
# from 1 to 0.02 over the first 20% of the budget (100k of the 500k steps).

LorentzPendulumDiscrete-v0:
  n_envs: 32
  n_timesteps: !!float 5e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  buffer_size: 1000000
  learning_starts: 10000
  batch_size: 512
  train_freq: 1
  gradient_steps: 4
  gamma: 0.99
  learning_rate: !!float 5e-4
  target_update_interval: 10000
  exploration_fraction: 0.2
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.02
  policy_kwargs: "dict(net_arch=[128, 128])"
