# SAC hyperparameters for LorentzPendulum-v0 (RL Baselines3 Zoo format), continuous actions only.
#
#   lorentz-gym train --algo sac --action-type continuous
#
# Replay ratio (gradient steps per env step) = gradient_steps / (train_freq * n_envs)
# = 4 / (1 * 32) = 1/8. Each call to train() after one step of all 32 envs does 4 gradient
# steps on minibatches of 512, so every transition is drawn about 512/8 = 64 times while it is
# in the buffer (SB3's single-env default, 1 step per step with 256, draws it ~256 times).
# Why not 1: on 2 CPU cores a gradient step (actor + twin critics) costs ~1-3 ms while a
# batched env step of 32 envs costs ~0.1 ms, so replay ratio 1 would be ~30x slower per env
# step; the 400-step episodes with a dense reward and 32 decorrelated envs make the
# cheaper ratio learn (agents/README.md reports what it reaches).
#
# Round 6: 100k -> 150k steps (gamma stays 0.99). The 100k curves were still rising and seed 2
# dropped 86 -> 76% at its last checkpoint. 5 seeds (curve draw, benchmarks/learning.py
# --eval-freq 25000 --timesteps 150000 --hp gamma=0.99): 95.4% mean [93.8, 97.0], seeds 94, 95,
# 93, 98, 97 (was 90.0% [82.6, 95.2], seeds 94, 96, 76, 95, 89; the 150k runs' 100k checkpoints
# reproduce those five numbers exactly). gamma 0.995 at 150k (the change that made PPO
# seed-robust) was measured too: 94.4% [91.4, 97.0], seeds 99, 89, 94, 94, 96, with slower
# captures (1.78-2.00x the DP time against 1.68-1.97x): the budget is what gains, not gamma.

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
  gamma: 0.99
  tau: 0.01
  learning_rate: !!float 1e-3
  ent_coef: 'auto'
  policy_kwargs: "dict(net_arch=[128, 128])"
