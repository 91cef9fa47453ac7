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
# Both entries start from the best trial of an Optuna study, one per action type (the exact commands, with
# the hand recipe each study ran first via --enqueue: agents/README.md, "Tuning and seed sweeps"):
#
#   lorentz-gym tune --algo ppo --action-type TYPE --trials 10 --timesteps 1000000 --eval-freq 250000 \
#       --eval-episodes 100 --study ppo-TYPE --enqueue JSON --export runs/tune/ppo-TYPE-best.yml
#
# and change what round 4's 2-seed probes (seeds 100 and 101, 2M steps, agents/README.md "Round-4
# probes": every command and per-seed number) found robust over seeds, because the studies scored one
# seed per trial: gamma 0.995 with GAE lambda 0.97 (a 200-step horizon; the slow captures take 100-150
# steps) and 2M steps (the learning rate decays linearly over the whole run) for both; for continuous
# actions also minibatch 1 024 x 10 epochs at learning rate 1e-3 (probe cF: 80 gradient steps per
# update instead of 12; smooth, monotone curves on seeds 0, 100 and 101, where the 12-step recipe
# stalled or collapsed on one seed in two at 2M steps, with or without an entropy bonus; it costs
# about half the steps/s). The trainer now selects the shipped checkpoint on 300 episodes every 100k
# steps (agents.train.PERIODIC_EVAL_EPISODES), not 100. The regime then: 256 envs on
# lorentz_gym.make_sb3_vec_env x 32 steps = 8 192 samples per update; continuous 8 minibatches x 10
# epochs = 80 gradient steps per update, discrete 4 x 10 = 40 (round 2's 64 x 128 / minibatch 1 024 /
# 10 epochs took 80). Now (round 25): continuous 512 envs x 32 steps = 16 384 samples, 4 minibatches x 3
# epochs = 12 gradient steps per update; discrete as then, 40.

LorentzPendulum-v0:
  # study ppo-continuous, trial 1 of 10 (97% on the tuner's 100 held-out episodes at 1M steps, 45 s),
  # with gamma 0.995, gae_lambda 0.97, minibatch 1024, 10 epochs, learning rate 1e-3 (round-4 probe cF),
  # and round 6's probe cZ: 512 envs (16 384 samples, 160 gradient steps per update), 3M steps, and the
  # training-start curriculum agents.curriculum.RestStartCurriculum (a quarter of the training episodes
  # start near rest within 0.35 rad of theta = 0 or pi, |theta_dot| <= 0.4 omega0; training only, the
  # env and every evaluation unchanged): the shipped agent never pumped from such starts; and round 6b's
  # probe c6bV: 40 % of the training episodes also get a target within 0.1 rad of theta* = 0 or pi (near a
  # pole the target is an unstable equilibrium held by alpha ~ -2 cos theta* with little authority; under
  # the env's uniform target only ~6 % of episodes are there): >= 95 % on seeds 3, 102, 0 and 100 on the
  # held-out, curve and fresh draws, where cZ had two seeds below (agents/README.md, "Round 6b"); and
  # round 7's probe c7E15: 15 epochs instead of 10 (240 gradient steps per update), which lifted c6bV's
  # slow seed 2 (fresh draw 94.0 -> 96.2 %) and keeps all 5 learning seeds >= 95 % on the curve draw and
  # on two fresh draws of 500 (agents/README.md, "Round 7"); it costs about a quarter of the steps/s
  # (10.4k against 13.6k for round 4's 10-epoch recipe, benchmarks/results/training-throughput.md).
  # Round 8's fast starts (the discrete entry's fast_fraction 0.15) were probed here too and not taken:
  # over 5 seeds they fixed the standard suite's fast spins but left one slow seed in every variant
  # (c8F: seed 1 at 90 % on the curve draw; with lr 1.5e-3, c8L: seed 2 at 81 %; with 20 epochs, c8F20:
  # seed 2 at 72 % after 1.9M steps), where c7E15's 5 seeds are all >= 95 % (agents/README.md, "Round 8").
  # Round 9's escape shaping (c9S: c8F + agents.shaping.EscapeShaping) and gSDE exploration (c9G) were not
  # taken either: neither taught the near-rest starts, and c9S's seeds 3 and 4 fell to 90 and 89 % on the
  # curve draw (agents/README.md, "Round 9").
  # Round 10's probe c10FF (shipped): c8F (round 8's fast starts, fast_fraction 0.15) plus the policy input
  # features agents.features.PolePhaseFeatures (the log swing size and phase about the nearest pole, which a
  # tanh network cannot resolve from sin(theta) and the rate when the swing is 0.01 rad): 5 seeds at
  # 100, 100, 100, 100, 99 % on the curve draw (c7E15: 96-99 %), 99.6-99.8 % on a fresh draw of 500, and
  # 112-115 of the standard suite's 119 (c7E15: 107-111), capture 1.77-2.01x the DP time (c7E15
  # 1.81-2.24x); c7E15 with the features alone (c10F) scored 111-113 (agents/README.md, "Round 10").
  # Round 18's GW (shipped): c10FF with round 11's few passes (probe G: minibatch 2 048 x 4 epochs = 32
  # gradient steps per update instead of 240, learning rate lin_4e-3, 32-32 networks), the numpy tanh
  # kernel agents.activations.FastTanh (the same function, another rounding), and round 17's A2C lesson, a
  # wider start (log_std_init -0.5 instead of -0.844): 5 seeds at 100, 100, 100, 100, 99 % on the curve draw
  # (99.8 % [99.4, 100.0], as c10FF), 99.4-100 % on the fresh 50M draw and 112-114 of the standard suite's
  # 119 (c10FF 99.6-99.8 % and 112-115), captures 1.87-2.37x the DP time (c10FF 1.77-2.01x), at about 10x
  # the pre-issue-12 training throughput (10.2x in the committed side-by-side run, 9.7x in an earlier one; c10FF
  # 1.6x; benchmarks/results/training-throughput.md); on the standard suite's control benchmark 113/119 at 2.01x
  # (c10FF 115/119 at 1.84x), and weaker off the training distribution (actuator gain 0.7: 61 % against 90 %;
  # agents/README.md, "Round 18"). Not taken:
  # GW with fused Adam (99, 100, 99, 100, 100 %: seed 0 below the median) and GW with 3 epochs (96, 99, 100,
  # 97, 100 %; agents/README.md, "Round 18"). Round 19's actuator-gain randomization
  # (agents.randomization.ActuatorGainRandomization, for the weaker actuator) was not taken either: a quarter of
  # the training episodes at gain U[0.7, 1] (GR2i) lifts the standard suite at gain 0.7 from GW's 73-101 to
  # 86-108 of 119 but costs the nominal task (curve draw 98, 100, 98, 100, 100 %; one seed at 93.6 % on the fresh
  # 50M draw); half of them at U[0.6, 1] (GR) 87-99 %, a tenth (GR3) a seed at 95 % on the curve draw
  # (agents/README.md, "Round 19").
  # Round 20's G99 (shipped, then replaced by G99S0 below): GW with a shorter discount, gamma 0.99 and GAE lambda 0.95 (a 100-step horizon
  # instead of 200): 5 seeds at 100 % on the curve draw (GW 100, 100, 100, 100, 99), 99.0-100 % on the fresh
  # 50M draw (GW 99.4-100), 111-113 of the standard suite's 119 (GW 112-114), captures 1.79-1.91x the DP time
  # (GW 1.87-2.37x) and, off the training distribution, 90-107 of 119 at actuator gain 0.7 (GW 73-101, the
  # shipped seed 107 against 73), at GW's speed (the discount costs nothing). Not taken: gamma 0.98 (97-100 %,
  # seeds below 99), gamma 0.99 with lambda 0.97 (98-100 %) and G99 for 6M steps (99-100 %, captures
  # 1.70-1.90x; agents/README.md, "Round 20").
  # Round 20's G99S0 (shipped, replacing G99 the same round): G99 with a wider start still, log_std_init 0 (sigma
  # 1.0 of alpha_max at the start instead of 0.61): 5 seeds at 100, 99, 100, 100, 100 % on the curve draw (G99 100
  # % on all 5), 98.8-100 % on the fresh 50M draw (G99 99.0-100), 112-115 of the standard suite's 119, every seed
  # >= 95 % of its 117 feasible starts (G99 111-113, seed 2 one start below), 106-112 at actuator gain 0.7 (G99
  # 90-107) and captures 1.70-2.02x the DP time, the median seed 1.81x (G99 1.79-1.91x, 1.85x). Not taken: G99
  # with an entropy bonus of 0.003 (98, 99, 100, 100, 100 %: seed 0 below the median)
  # Round 21: G99S0 with 3 epochs (J3, for speed: 99, 99, 94, 99, 99 % on the curve draw, a seed below 97) and with
  # log_std_init 0.7 (LS07: 99.8 %, captures 1.70-1.96x, the median seed 1.88x) not taken either; instead the
  # recipe trains on two torch threads (torch_threads, not a Zoo key: agents.train; at most the usable
  # cores), 0.84-1.49x the speed of one thread on this 2-vCPU host (about 1.1x overall) and bit-identical to one thread for this recipe
  # (tests/test_train_threads.py; the other entries and algorithms train to other last bits on two threads and
  # keep one)
  # Round 22 (agents/README.md, "Round 22"): not taken, each over 5 seeds: a policy output scale of 2
  # (agents.actions.ActionScale; captures 1.72-1.94x), the DP time-to-go shaping (agents.time_to_go; 2.09-2.38x), a
  # closeness weight of 0.3 or an energy shaping weight of 3 in the training reward (1.81-2.04x, 1.64-2.15x); and
  # PPO with the DP's demonstrations (--hp 'imitation={}', agents.imitation, probe IM5: the median seed at 1.44x the
  # DP time, 1.29-1.52x, 99.2 % mean with one seed at 96 %), which meets the 1.5x capture goal but not the shipping
  # rule (every seed >= 97 %, mean >= 99.4 %) and is not pure RL
  # Round 23's IM8 (shipped): PPO with the DP's demonstrations (the imitation key below, agents.imitation; not a
  # Zoo key, and not pure RL: the teacher is the DP), IM5 with the cloning beside PPO fading out over the first
  # 80 % of the run (aux_fraction 0.8: the last 600k steps are PPO's alone) and round 19's actuator-gain
  # randomization (GR2i: a quarter of the training episodes at gain U[0.7, 1]) first in the wrapper list: 5 seeds
  # at 100 % on the curve draw, captures 1.33-1.50x the DP time (the median seed 1.35x; G99S0 1.70-2.02x), 115-117
  # of the standard suite's 119 (G99S0 112-115), 103-114 at actuator gain 0.7 (G99S0 106-112) and 99.6-100 % on
  # the fresh 50M draw (agents/README.md, "Round 23": the probes IM6-IM9 and every command). Pure RL, G99S0, is
  # this entry with --hp imitation=null and without the gain randomization (the same README, "Round 20"; since round
  # 25 also --hp batch_size=2048 --hp n_epochs=4).
  # Round 25's IM11 (shipped): IM8 with minibatch 4 096 x 3 epochs (12 gradient steps per update instead of 32), for
  # the training throughput target: 5 seeds at 100 % on the curve draw, captures 1.29-1.33x the DP time (the median
  # seed 1.31x; IM8 1.33-1.50x, 1.35x), 115-116 of the standard suite's 119 (IM8 115-117), 99-113 at actuator gain
  # 0.7 (mean 107.4; IM8 111.2) and 99.6-100 % on the fresh 50M draw (IM8 99.6-100), at about 1.5x IM8's training
  # speed (agents/README.md, "Round 25"). Not taken: minibatch 4 096 x 4 epochs (IM10: 99, 98, 100, 100, 100 %, seed
  # 0 below the median).
  torch_threads: 2
  n_envs: 512
  n_timesteps: !!float 3e6
  imitation:
    aux_fraction: 0.8
  vec_env_wrapper:
    - agents.randomization.ActuatorGainRandomization:
        fraction: 0.25
        low: 0.7
        high: 1.0
    - agents.curriculum.RestStartCurriculum:
        fraction: 0.25
        target_fraction: 0.4
        target_window: 0.1
        fast_fraction: 0.15
    - agents.features.PolePhaseFeatures
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 32
  batch_size: 4096
  gamma: 0.99
  gae_lambda: 0.95
  n_epochs: 3
  ent_coef: 1.248e-06
  learning_rate: lin_4e-3
  clip_range: 0.2
  max_grad_norm: 0.5
  vf_coef: 0.5
  policy_kwargs: "dict(log_std_init=0.0, ortho_init=True, activation_fn=FastTanh, net_arch=dict(pi=[32, 32], vf=[32, 32]))"

LorentzPendulumDiscrete-v0:
  # study ppo-discrete, trial 8 of 10 (99% on the tuner's 100 held-out episodes at 1M steps, 105 s),
  # with gamma 0.995, gae_lambda 0.97 and 2M steps (round-4 probe dA), and round 7's probe d7C: the
  # continuous entry's training curriculum (rest starts 0.25, pole targets 0.4 within 0.1 rad): this
  # round's seed 3 failed a class of targets next to theta* = 0 (92.2 % on a fresh draw of 500; with
  # the curriculum 98.6 %), at the price of slower captures (agents/README.md, "Round 7"); and round 8's
  # probe d8F: fast starts (fast_fraction 0.15: of the episodes without a rest start, 15 % start spinning
  # at 2-5.5 omega0, above the env's own +-2 omega0 draw; the standard suite's fast spins start at
  # 3.5-5.5): 5 seeds at 110-115 of 119 on the standard suite (d7C 108-113) and 98.2-99.2 % on a fresh
  # draw of 500 (d7C 97.8-99.2), with faster captures (agents/README.md, "Round 8"). Round 10's input
  # features (the continuous entry's agents.features.PolePhaseFeatures) were probed here too and not taken
  # (d10: standard suite 112-115, but 96.0-99.0 % on the fresh draw where d8F has 98.2-99.2 %, and slower
  # captures, 2.06-2.90x the DP time; agents/README.md, "Round 10"); and round 11's probe d11 (shipped):
  # d8F trained for 3M steps instead of 2M (the linear learning-rate decay stretched with it): 5 seeds at
  # 112-114 of the standard suite's 119 (d8F 110-115; every seed >= 95 % of the 117 feasible starts),
  # 98.8-99.8 % on the fresh 50M draw (d8F 98.2-99.2) and faster captures, 1.61-1.87x the DP time on the
  # curve draw (d8F 1.85-1.95x; agents/README.md, "Round 11").
  # Round 20's DG99 (d11 with gamma 0.99 and GAE lambda 0.95, as the continuous entry's G99) was shipped and then
  # not taken: 5 seeds at 100, 100, 100, 99, 100 % on the curve draw, 114-115 of the standard suite's 119 (d11
  # 112-114) and captures 1.54-1.78x the DP time (d11 1.61-1.87x), but weaker off the training distribution: at
  # actuator gain 0.7 its seeds hold 89, 97, 99, 105 and 89 of the suite's 119, d11's shipped seed 113 (the
  # robustness benchmark's discrete PPO row 75 % against 95 %). DGF, the continuous entry's few passes on discrete
  # actions (512 envs, minibatch 2 048 x 4 epochs, lin_4e-3, 32-32 FastTanh networks) at gamma 0.99: 100, 100,
  # 100, 98, 99 % and captures 1.99-2.22x (agents/README.md, "Round 20")
  # Round 23's DI (d11 with the DP's demonstrations, imitation {aux_fraction: 0.8}) not taken: captures 1.44-1.61x
  # (the median seed 1.44x) but 80-104 of 119 at actuator gain 0.7 (mean 92.8).
  # Round 24's DIG (shipped): DI with the continuous entry's actuator-gain randomization first in the wrapper list
  # (a quarter of the training episodes at gain U[0.7, 1]; on discrete actions the wrapper sets the env's per-env
  # gains): 5 seeds at 100 % on the curve draw, captures 1.45-1.61x the DP time (the median seed 1.51x; d11
  # 1.61-1.87x, 1.66x), 112-115 of the standard suite's 119 (d11 112-114), 109-114 at actuator gain 0.7 (mean
  # 111.6; DI 92.8, d11's shipped seed 113) and 99.2-99.6 % on the fresh 50M draw (agents/README.md, "Round 24").
  # Not pure RL (the teacher is the DP): pure-RL d11 was that entry with --hp imitation=null and without the gain
  # randomization. Round 25, not taken (agents/README.md, "Round 25"): DIG with 5 epochs (captures 1.70-1.89x) and
  # with imitation {aux_fraction: 0.9} (1.38-1.54x, the median seed 1.53x) and with the gain randomization's fraction
  # 0.15 (1.46-1.63x, the median seed 1.51x, as DIG).
  # Round 26's DIG99 (shipped): DIG with gamma 0.99 and GAE lambda 0.95 (a 100-step horizon instead of 200; round 20's
  # DG99 change, which sped up pure-RL d11 but cost it at actuator gain 0.7, now with the gain randomization): 5 seeds
  # at 100, 100, 99, 99, 100 % on the curve draw, captures 1.31-1.41x the DP time (the median seed 1.37x; DIG
  # 1.45-1.61x, 1.51x), 112-116 of the standard suite's 119 (mean 114.6; DIG 113.4), 112-115 at actuator gain 0.7
  # (mean 113.2; DIG 111.6) and 99.6-99.8 % on the fresh 50M draw (DIG 99.2-99.6). Not taken: DIG with 15 epochs
  # (DIG-E15: 100 % x 5, captures 1.37-1.55x, the median seed 1.46x, at about three quarters of the speed;
  # agents/README.md, "Round 26"). Pure-RL d11 is now this entry with --hp imitation=null --hp gamma=0.995
  # --hp gae_lambda=0.97 and without the gain randomization.
  # Round 27, not taken (agents/README.md, "Round 27"): four cheaper updates of DIG99, each over 5 seeds, all slower
  # to capture: 32-32 FastTanh networks (DW32: captures 1.62-1.74x the DP time), the same with 512 envs and minibatch
  # 4 096 (DW32B: 1.67-1.84x), and the continuous entry's few passes with 32-32 networks at 512 envs, lin_4e-3 and
  # minibatch 2 048 x 4 (DF4: 1.79-1.89x) or 4 096 x 3 epochs (DF3: 88-91 % on the curve draw).
  n_envs: 256
  n_timesteps: !!float 3e6
  imitation:
    aux_fraction: 0.8
  vec_env_wrapper:
    - agents.randomization.ActuatorGainRandomization:
        fraction: 0.25
        low: 0.7
        high: 1.0
    - agents.curriculum.RestStartCurriculum:
        fraction: 0.25
        target_fraction: 0.4
        target_window: 0.1
        fast_fraction: 0.15
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 32
  batch_size: 2048
  gamma: 0.99
  gae_lambda: 0.95
  n_epochs: 10
  ent_coef: 1.517e-06
  learning_rate: lin_2.84e-3
  clip_range: 0.1
  max_grad_norm: 0.5
  vf_coef: 0.5
  policy_kwargs: "dict(ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[64, 64], vf=[64, 64]))"

# LorentzPendulumEccentric-v0 (issue 15), trained at the env's default eccentricity 0.05 by
#   python benchmarks/eccentric_train.py --action-type continuous|discrete
# (lorentz-gym train is LorentzPendulum-v0's trainer; these keys are read by that script).
# Continuous: the fast batched recipe of issue 12 (256 envs on lorentz_gym.make_sb3_eccentric_vec_env x 32
# steps = 8192 samples per update, minibatch 4096, 5 epochs: 10 gradient steps per update), 3M steps.
# Discrete: that recipe plateaus (seeds 0 and 1, 3M steps: 25-26 % on the periodic evaluation, 29.5 % and
# 30.5 % on 200 held-out episodes); the LorentzPendulum-v0 recipe (64 envs x 128 steps, minibatch 1024,
# 10 epochs) reaches 83.5 % held-out in 1.5M steps (seed 0), so the discrete entry is that recipe.
LorentzPendulumEccentric-v0:
  n_envs: 256
  n_timesteps: !!float 3e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 32
  batch_size: 4096
  gamma: 0.99
  gae_lambda: 0.95
  n_epochs: 5
  ent_coef: 0.0
  learning_rate: lin_5e-4
  clip_range: 0.2
  max_grad_norm: 0.5
  vf_coef: 0.5
  policy_kwargs: "dict(log_std_init=-1.0, ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[64, 64], vf=[64, 64]))"

LorentzPendulumEccentricDiscrete-v0:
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
