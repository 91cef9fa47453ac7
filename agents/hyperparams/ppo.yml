# PPO hyperparameters for LorentzPendulum-v0, in RL Baselines3 Zoo's format (one entry per env id).
#
#   lorentz-gym train --algo ppo --action-type continuous    # reads "LorentzPendulum-v0"
#   lorentz-gym train --algo ppo --action-type discrete      # reads "LorentzPendulumDiscrete-v0"
#
# "LorentzPendulumDiscrete-v0" is LorentzPendulum-v0 with action_type="discrete"; importing
# lorentz_gym registers both ids, so the Zoo uses them with --gym-packages lorentz_gym:
#
#   python -m rl_zoo3.train --algo ppo --env LorentzPendulum-v0 --gym-packages lorentz_gym \
#       --conf-file agents/hyperparams/ppo.yml
#
# Both entries are the best trial of an Optuna study (agents/README.md, "Tuning"), run as
#
#   lorentz-gym tune --algo ppo --action-type TYPE --trials 10 --timesteps 1000000 --eval-freq 250000 \
#       --eval-episodes 100 --study ppo-TYPE --enqueue '<round 3 hand recipe>' --export runs/tune/ppo-TYPE-best.yml
#
# with n_timesteps raised from the study's 1M to 3M (the 5-seed sweep's budget). The regime: 256 envs
# on lorentz_gym.make_sb3_vec_env x 32 steps = 8 192 samples per update, few large minibatches, a high
# learning rate: ~12 gradient steps per update, where round 2's 64 x 128 / 1 024 / 10 epochs took 80.

LorentzPendulum-v0:
  # study ppo-continuous, trial 1 of 10: 97% on the tuner's 100 held-out episodes at 1M steps, 45 s
  n_envs: 256
  n_timesteps: !!float 3e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 32
  batch_size: 4096
  gamma: 0.99
  gae_lambda: 0.95
  n_epochs: 6
  ent_coef: 1.248e-06
  learning_rate: lin_1.59e-3
  clip_range: 0.2
  max_grad_norm: 0.5
  vf_coef: 0.5
  policy_kwargs: "dict(log_std_init=-0.844, ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[64, 64], vf=[64, 64]))"

LorentzPendulumDiscrete-v0:
  n_envs: 64
  n_timesteps: !!float 1.5e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 128
  batch_size: 1024
  gamma: 0.99
  gae_lambda: 0.95
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: lin_5e-4
  clip_range: 0.2
  max_grad_norm: 0.5
  vf_coef: 0.5
  policy_kwargs: "dict(ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
