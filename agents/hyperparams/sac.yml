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
  ent_coef: 'auto'
  policy_kwargs: "dict(net_arch=[128, 128])"
