# A2C hyperparameters for LorentzPendulum-v0 (RL Baselines3 Zoo format; see ppo.yml for the keys).
#
#   lorentz-gym train --algo a2c --action-type continuous|discrete
#
# Round 12 (recipe a4 of round 11's hand-tuning pass, agents/README.md "Round 11"): the PPO recipes'
# training curriculum (agents.curriculum.RestStartCurriculum: rest starts, pole targets, fast starts)
# and input features (agents.features.PolePhaseFeatures), gamma 0.995 with GAE lambda 0.97 (the
# 200-step horizon the PPO recipes use), 32 envs on the batched adapter x 8 steps = 256 samples per
# update (one gradient step each: A2C has no epochs or minibatches; 64 x 16 = 1024 learned less),
# RMSprop, linear learning-rate decay, 3M steps. 5 seeds on the curve draw: continuous 49.6 %
# [35.6, 61.2], discrete 56.0 % [46.6, 67.8] (the recipe before, 64 x 16 steps, gamma 0.99, no
# wrappers, 1M steps: 17.4 % and 12.8 %). Its curves swing by tens of points between checkpoints
# (one unclipped gradient step per small batch); the trainer ships the best periodic checkpoint.
# Round 13, continuous entry only: normalize_advantage false (SB3's A2C default; round 12's probe a8):
# 5 seeds 99, 79, 85, 50, 38 % on the curve draw, 70.2 % [50.2, 89.4] against a4's 49.6 % [35.6, 61.2]
# (a wider interval, a higher mean). On the discrete env a8 was worse (50, 56, 46, 23, 52 %), and on
# the continuous one 6M steps instead of 3M (round 13's probe a9) collapsed every seed (final 0-24 %).
# Round 13, discrete entry only: 6M steps instead of 3M (probe a10; the linear learning-rate decay
# stretched with it): 5 seeds 53, 77, 62, 73, 59 % on the curve draw, 64.8 % [57.2, 72.6] against a4's
# 56.0 % [46.6, 67.8] at 3M.
# Round 14, discrete entry only: an entropy bonus, ent_coef 0.01 (probe a16, the classic A2C value): 5 seeds
# 67, 86, 68, 61, 82 % on the curve draw, 72.8 % [64.8, 81.4] against a10's 64.8 % [57.2, 72.6]. On the
# continuous env ent_coef 0.002 (probe a15: 61.6 % [46.6, 79.4]) and gSDE (a13, a14: 64.8 % and 59.8 %) were
# below a8 (agents/README.md, "Round 14").
# Round 15, both entries unchanged: SB3's RMSpropTFLike optimizer (epsilon inside the square root, the squared
# gradient average started at one; SB3's advice for a stabler A2C) was below both shipped recipes: continuous
# a8 with it 29.2 % [16.6, 42.2] (a17), with learning rate 3e-3 33.4 % [22.8, 42.8] (a19); discrete a16 with it
# 57.2 % [47.4, 70.2] (a18) (agents/README.md, "Round 15").
# Round 16: the Optuna study with 3 seeds per trial (lorentz-gym tune --algo a2c
# --seeds-per-trial 3) found, for the continuous entry, n_steps 16, gamma 0.98, gae_lambda 0.95, learning rate
# lin_1.32e-3, ent_coef 2e-7, log_std_init -0.94 (probe a21): 61, 98, 95, 94, 99 % on the curve draw, 89.4 %
# [75.2, 97.8], its interval still over 10 points, and its seed 0 (the shipped seed) the weak one; not shipped
# yet (agents/README.md, "Round 16"). Its four settings that the continuous search found (n_steps 16, gamma
# 0.98, gae_lambda 0.95, learning rate lin_1.32e-3) on the discrete entry, a16's other settings kept (probe a23):
# 97, 99, 63, 96, 98 % on the curve draw, 90.6 % [76.8, 98.2] against a16's 72.8 % [64.8, 81.4]: by round 13's
# rule (the higher 5-seed mean ships; the shipped agent is seed 0) the discrete entry now.
# Round 17, continuous entry: a21 with log_std_init -0.5 instead of -0.94 (probe a30). a27's weak seed (a21 with
# ent_coef 0.001) stalls because the Gaussian's mean runs past the action bound (mean 2-5 in action units with sigma
# 0.27, so every sample clips to alpha_max and the gradient has nothing to compare), and a21's weak seed runs its
# charge into the bound or settles off the target; the wider start keeps the samples on both sides of the bound. 5 seeds 98, 96, 99, 95, 99 % on the curve draw, 97.4 % [96.0, 98.8] (a8: 70.2 %
# [49.8, 89.4]); 97.2-98.6 % on a fresh draw of 500; 110-113 of the standard suite's 119 (agents/README.md,
# "Round 17").
# Round 17, discrete entry: a23 with ent_coef 0.05 instead of 0.01 (probe a28): 5 seeds 99, 99, 94, 100, 100 % on the
# curve draw, 98.4 % [96.2, 99.8] against a23's 90.6 % [76.8, 98.2], captures 1.48-1.66x the DP time (a23:
# 1.83-2.22x). With 0.03 (probe a24) 92.0 % [85.4, 96.2], one seed at 79 %. Round 17's shipping rule, declared before
# its 5-seed runs finished: the higher 5-seed mean on the curve draw ships, provided its seed 0 (the seed the CLI
# trains by default and the project ships) is not below the recipe's median seed (a28: seed 0 at 99 %, the median).

LorentzPendulum-v0:
  n_envs: 32
  n_timesteps: !!float 3e6
  vec_env_wrapper:
    - agents.curriculum.RestStartCurriculum:
        fraction: 0.25
        target_fraction: 0.4
        target_window: 0.1
        fast_fraction: 0.15
    - agents.features.PolePhaseFeatures
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 16
  gamma: 0.98
  gae_lambda: 0.95
  ent_coef: 2.062406964028802e-07
  vf_coef: 0.5
  max_grad_norm: 0.5
  learning_rate: lin_0.00132
  use_rms_prop: true
  normalize_advantage: false
  policy_kwargs: "dict(log_std_init=-0.5,ortho_init=True,activation_fn=nn.Tanh,net_arch=dict(pi=[64,64],vf=[64,64]))"

LorentzPendulumDiscrete-v0:
  n_envs: 32
  n_timesteps: !!float 6e6
  vec_env_wrapper:
    - agents.curriculum.RestStartCurriculum:
        fraction: 0.25
        target_fraction: 0.4
        target_window: 0.1
        fast_fraction: 0.15
    - agents.features.PolePhaseFeatures
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 16
  gamma: 0.98
  gae_lambda: 0.95
  ent_coef: 0.05
  vf_coef: 0.5
  max_grad_norm: 0.5
  learning_rate: lin_1.32e-3
  use_rms_prop: true
  normalize_advantage: true
  policy_kwargs: "dict(ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
