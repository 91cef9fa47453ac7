# PPO hyperparameters for LorentzPendulum-v0, in RL Baselines3 Zoo's format (one entry per env id).
#
#   python -m agents.train --action-type continuous      # reads "LorentzPendulum-v0"
#   python -m agents.train --action-type discrete        # reads "LorentzPendulumDiscrete-v0"
#
# "LorentzPendulumDiscrete-v0" is LorentzPendulum-v0 with action_type="discrete"; importing
# lorentz_gym registers both ids, so the Zoo uses them with --gym-packages lorentz_gym:
#
#   python -m rl_zoo3.train --algo ppo --env LorentzPendulum-v0 --gym-packages lorentz_gym \
#       --conf-file agents/hyperparams/ppo.yml
#   python -m rl_zoo3.train --algo ppo --env LorentzPendulumDiscrete-v0 --gym-packages lorentz_gym \
#       --conf-file agents/hyperparams/ppo.yml
#
# See agents/README.md for the ablations behind these values.

LorentzPendulum-v0:
  n_envs: 16
  n_timesteps: !!float 6e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 512
  batch_size: 512
  gamma: 0.99
  gae_lambda: 0.95
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: lin_5e-4
  clip_range: 0.2
  max_grad_norm: 0.5
  vf_coef: 0.5
  policy_kwargs: "dict(log_std_init=-1.0, ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[64, 64], vf=[64, 64]))"

LorentzPendulumDiscrete-v0:
  n_envs: 16
  n_timesteps: !!float 3e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 512
  batch_size: 512
  gamma: 0.99
  gae_lambda: 0.95
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: lin_5e-4
  clip_range: 0.2
  max_grad_norm: 0.5
  vf_coef: 0.5
  policy_kwargs: "dict(ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
