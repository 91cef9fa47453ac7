# A2C hyperparameters for LorentzPendulum-v0 (RL Baselines3 Zoo format; see ppo.yml for the keys).
#
#   lorentz-gym train --algo a2c --action-type continuous|discrete
#
# 64 envs on the batched adapter x 16 steps = 1024 samples per update (one gradient step each:
# A2C has no epochs or minibatches), RMSprop, linear learning-rate decay.

LorentzPendulum-v0:
  n_envs: 64
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 16
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  learning_rate: lin_1e-3
  use_rms_prop: true
  normalize_advantage: true
  policy_kwargs: "dict(log_std_init=-1.0, ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[64, 64], vf=[64, 64]))"

LorentzPendulumDiscrete-v0:
  n_envs: 64
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 16
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  learning_rate: lin_1e-3
  use_rms_prop: true
  normalize_advantage: true
  policy_kwargs: "dict(ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
