# TD3 hyperparameters for LorentzPendulum-v0 (RL Baselines3 Zoo format), continuous actions only.
#
#   lorentz-gym train --algo td3 --action-type continuous
#
# Replay ratio = gradient_steps / (train_freq * n_envs) = 4 / 32 = 1/8, for the reason given in
# sac.yml (gradient steps dominate the wall time on CPU). Gaussian exploration noise
# sigma = 0.2 of the action range (alpha_max).

LorentzPendulum-v0:
  n_envs: 32
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  buffer_size: 1000000
  learning_starts: 10000
  batch_size: 512
  train_freq: 1
  gradient_steps: 4
  gamma: 0.99
  tau: 0.01
  learning_rate: !!float 1e-3
  noise_type: 'normal'
  noise_std: 0.2
  policy_delay: 2
  policy_kwargs: "dict(net_arch=[128, 128])"
