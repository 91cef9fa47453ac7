# DQN hyperparameters for LorentzPendulumDiscrete-v0 (RL Baselines3 Zoo format), discrete actions only.
#
#   lorentz-gym train --algo dqn --action-type discrete
#
# Replay ratio = gradient_steps / (train_freq * n_envs) = 4 / 32 = 1/8 (see sac.yml). SB3
# counts target_update_interval in env steps (it divides by n_envs internally); epsilon decays
# from 1 to 0.02 over the first 20% of the budget (130k of the 650k steps).
#
# Round 9 (probe d9, agents/README.md "Round 9"): the discrete PPO recipe's training curriculum
# (agents.curriculum.RestStartCurriculum as in ppo.yml's discrete entry), gamma 0.995 (a 200-step
# horizon for the 100-150-step captures) and 650k steps, where round 8's 1M-step probe peaked before
# a late collapse (the learning rate is constant). Round 6's recipe (gamma 0.99, no curriculum, 500k)
# scored 81-90 % on the curve draw over 5 seeds (85.2 % mean). The trainer's periodic evaluation for
# the shipped agent and the learning runs: every 50k steps (--eval-freq 50000).
# Round 15 (not taken): a learning rate decaying linearly to 0 (lin_5e-4) at 650k steps scored 89.8 %
# mean over 5 seeds on the curve draw and at 1M steps 93.4 % (this recipe: 93.0 %), with lower success at
# the end of training in both (86.6 and 84.2 %, this recipe 90.4 %); a soft target update (tau 0.005 after
# every batched step) 92.6 %, at the end 85.0 %: agents/README.md, "Round 15".

LorentzPendulumDiscrete-v0:
  n_envs: 32
  n_timesteps: !!float 6.5e5
  vec_env_wrapper:
    - agents.curriculum.RestStartCurriculum:
        fraction: 0.25
        target_fraction: 0.4
        target_window: 0.1
        fast_fraction: 0.15
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  buffer_size: 1000000
  learning_starts: 10000
  batch_size: 512
  train_freq: 1
  gradient_steps: 4
  gamma: 0.995
  learning_rate: !!float 5e-4
  target_update_interval: 10000
  exploration_fraction: 0.2
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.02
  policy_kwargs: "dict(net_arch=[128, 128])"
