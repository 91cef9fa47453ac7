# TD3 hyperparameters for LorentzPendulum-v0 (RL Baselines3 Zoo format), continuous actions only.
#
#   lorentz-gym train --algo td3 --action-type continuous
#
# Replay ratio = gradient_steps / (train_freq * n_envs) = 4 / 32 = 1/8, for the reason given in
# sac.yml (gradient steps dominate the wall time on CPU). Gaussian exploration noise
# sigma = 0.2 of the action range (alpha_max).
#
# Round 6: gamma 0.99 -> 0.995 and 100k -> 150k steps, as in sac.yml (the slow captures take
# 100-150 steps; gamma 0.99 is a 100-step horizon; the 100k curves were still rising and seed 4
# fell from 70% to 58-63% after 50k). 5 seeds (curve draw, benchmarks/learning.py --eval-freq
# 25000 --timesteps 150000 --hp gamma=0.995): 96.4% mean [93.4, 98.8], seeds 97, 91, 97, 97, 100
# (was 85.0% [73.4, 93.0], seeds 96, 91, 89, 86, 63). The same runs' 100k checkpoints: 87.4% mean.
# Control, gamma 0.99 at 150k (--hp gamma=0.99): 95.8% [93.8, 97.8], seeds 93, 95, 94, 98, 99 (its
# 100k checkpoints reproduce round 5's 96, 91, 90, 86, 63 exactly): the budget is what gains; the
# 0.6-point edge of gamma 0.995 is within the noise. gamma 0.995 is kept for its higher mean.

LorentzPendulum-v0:
  n_envs: 32
  n_timesteps: !!float 1.5e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  buffer_size: 1000000
  learning_starts: 10000
  batch_size: 512
  train_freq: 1
  gradient_steps: 4
  gamma: 0.995
  tau: 0.01
  learning_rate: !!float 1e-3
  noise_type: 'normal'
  noise_std: 0.2
  policy_delay: 2
  policy_kwargs: "dict(net_arch=[128, 128])"
