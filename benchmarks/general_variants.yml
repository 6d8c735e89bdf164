# Variants of the general tracking controllers (issue 22), swept with benchmarks/recipe.py:
#   python benchmarks/recipe.py --variants-file benchmarks/general_variants.yml \
#     --results benchmarks/results/general/sweep run --algo sac --variants exp --seeds 0 --steps 150000
# Format as benchmarks/recipe_variants.yml; `base: general` starts from sb3_slgail/zoo_configs/general/<algo>.yml
# (the RandomTasks task distribution). The protocol curve scores the paper's protocol only; the
# generalisation suite scores the checkpoints: benchmarks/general_curve.py on the run folders.

sac:
  negdist: {base: general, env_kwargs: {reward: negative_distance}}
  exp: {base: general}
  # 250-step episodes: twice the start transients per training step (the far-start transient was learnt last)
  exp_ep250: {base: general, env_kwargs: {max_episode_steps: 250}}
  # the learning rate decays linearly to 0 over the budget (rl-zoo's lin_ schedule)
  exp_lrlin: {base: general, learning_rate: lin_3e-4}
  # curriculum: every start near the curve and no disturbance at first, the general shares by step 100k
  exp_curriculum:
    base: general
    callback:
      - sb3_slgail.callbacks.DivergenceCallback
      - slgail_paper.curriculum.TaskCurriculumCallback: &curriculum
          steps: 100000
          schedule: {near_start_share: [1.0, 0.3], disturbance_share: [0.0, 0.3]}
  # discount 0.99 (horizon ~100 steps = 1 s, the slowest start transients) instead of 0.98
  exp_gamma99: {base: general, gamma: 0.99}
  # wider networks: 400-300 (TD3/DDPG's) instead of SB3's 256-256
  exp_net400: {base: general, policy_kwargs: "dict(net_arch=[400, 300])"}
  # reward negative_log, the general RecurrentSAC's (its log tail kept the far starts' gradient: no joint-limit wait)
  neglog: {base: general, env_kwargs: {reward: negative_log}}
  # neglog with the reward minus 0.1 x the applied torque's change per step (phantom_omni.wrappers.TorqueRatePenalty):
  # the general SAC chatters (joint 1's torque reverses on 39-55 % of the steps)
  neglog_rate01:
    base: general
    env_kwargs: {reward: negative_log}
    env_wrapper:
      - phantom_omni.wrappers.RandomTasks: {protocol_share: 0.1, near_start_share: 0.3, disturbance_share: 0.3,
                                            disturbance_probability: 0.2}
      - phantom_omni.wrappers.TorqueRatePenalty: {weight: 0.1}
  # the shipped reward exp with the same penalty (neglog_rate01 is smooth but learns fewer cells than exp; which of
  # the two changes costs them): near the curve exp's slope is ς/ϵ · r ≈ 75 per metre, neglog's 100, so 0.1 prices
  # chattering about alike in both
  exp_rate01:
    base: general
    env_wrapper:
      - phantom_omni.wrappers.RandomTasks: {protocol_share: 0.1, near_start_share: 0.3, disturbance_share: 0.3,
                                            disturbance_probability: 0.2}
      - phantom_omni.wrappers.TorqueRatePenalty: {weight: 0.1}
  # exp_rate01 with the penalty off until step 100k (when every exp seed had left the joint limit and tracked the
  # held-out references to ~20 mm), rising linearly to 0.1 by 200k: learn to reach the curve first, then smooth
  exp_rate01_late:
    base: general
    env_wrapper:
      - phantom_omni.wrappers.RandomTasks: {protocol_share: 0.1, near_start_share: 0.3, disturbance_share: 0.3,
                                            disturbance_probability: 0.2}
      - phantom_omni.wrappers.TorqueRatePenalty: {weight: 0.0}
    callback:
      - sb3_slgail.callbacks.DivergenceCallback
      - slgail_paper.curriculum.TorqueRatePenaltyScheduleCallback: {weight: [0.0, 0.1], start: 100000, end: 200000}

caps_sac:
  # the shipped general SAC config (config: sac) trained by CAPSSAC: SAC whose actor loss also asks for consecutive
  # and nearby-state actions close to each other (CAPS, lambda_T = lambda_S = 1, sigma 0.05 of VecNormalize's units),
  # against the general SAC's chatter without a reward term (the torque-rate penalties cost cells)
  exp_caps1: {base: general, config: sac, temporal_smoothness: 1.0, spatial_smoothness: 1.0, smoothness_noise_std: 0.05}
  # a tenth of the weights: on the shipped general SAC's protocol rollout |dQ/da| is 0.55 (median; 90th percentile 1.2),
  # so lambda 1 outweighs the critic's pull on every chattering step and 0.1 brackets it from below
  exp_caps01: {base: general, config: sac, temporal_smoothness: 0.1, spatial_smoothness: 0.1, smoothness_noise_std: 0.05}

recurrent_sac:
  # zoo_configs/general/recurrent_sac.yml is general SAC's recipe with the LSTM actor and reward negative_log (every
  # learning rate 3e-4: neglog_qflr below); the variants spell out reward and critic rate, so their records stay valid
  # whatever the default.
  exp_qflr: &exp_qflr {base: general, env_kwargs: {reward: exp}, qf_learning_rate: !!float 3e-4}
  # the paper recipe's critic learning rate, 3e-3, ten times SAC's
  exp: &exp {<<: *exp_qflr, qf_learning_rate: !!float 3e-3}
  # reward negative_distance (the paper-curve RecurrentSAC's), with the paper recipe's critic learning rate
  negdist: &negdist {<<: *exp, env_kwargs: {reward: negative_distance}}
  # the recurrent critic Q(h_t, a_t) (its own LSTM) instead of the paper's MLP critic
  negdist_critic_lstm:
    <<: *negdist
    policy_kwargs: "dict(lstm_hidden_size=128, n_lstm_layers=1, enable_critic_lstm=True)"
  # the curriculum of sac/exp_curriculum
  negdist_curriculum:
    <<: *negdist
    callback:
      - slgail_paper.curriculum.TaskCurriculumCallback: *curriculum
  negdist_qflr: {<<: *negdist, qf_learning_rate: !!float 3e-4}
  # reward exp with the curriculum: near starts first, where exp has a gradient
  exp_curriculum:
    <<: *exp
    callback:
      - slgail_paper.curriculum.TaskCurriculumCallback: *curriculum
  negdist_gamma99: {<<: *negdist, gamma: 0.99}
  # reward negative_log, −log(1 + ς d / ϵ): a gradient far from the curve (as negative_distance, where exp is ≈ 0
  # and the arm can sit at a joint limit) and sharp near it (as exp)
  neglog_qflr: {<<: *exp_qflr, env_kwargs: {reward: negative_log}}
  # neglog_qflr (the shipped recipe) with the reward minus 0.1 x the applied torque's change per step, as
  # sac/neglog_rate01 (the general RecurrentSAC expert partly chatters, and its clones with it)
  neglog_qflr_rate01:
    <<: *exp_qflr
    env_kwargs: {reward: negative_log}
    env_wrapper:
      - phantom_omni.wrappers.RandomTasks: {protocol_share: 0.1, near_start_share: 0.3, disturbance_share: 0.3,
                                            disturbance_probability: 0.2}
      - phantom_omni.wrappers.TorqueRatePenalty: {weight: 0.1}
  # the general recipe on shorter windows: 64 windows of 4 steps per 256-transition batch instead of 16 of 16
  exp_qflr_seq4: {<<: *exp_qflr, sequence_length: 4}

  # RL fine-tuning of the behaviour-cloned LSTM actor (`--demonstrations`: the clone's): the control for SL-GAIL's
  # held clone with the env's reward instead of the discriminator's (log-std fitted, statistics frozen, critic
  # warm-up 10000, the clone collecting from step 1000)
  neglog_qflr_bc_warm_frozen_ls1k:
    base: general
    env_kwargs: {reward: negative_log}
    qf_learning_rate: !!float 3e-4
    learning_starts: 1000
    critic_warmup_steps: 10000
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
  # the same with AWAC's actor update (actor_update awac, λ = 1): does an actor that moves only towards its batch's
  # actions keep (or improve on) the clone under the env's own reward?
  neglog_qflr_bc_warm_frozen_ls1k_awac1:
    base: general
    env_kwargs: {reward: negative_log}
    qf_learning_rate: !!float 3e-4
    learning_starts: 1000
    actor_update: awac
    advantage_temperature: 1.0
    critic_warmup_steps: 10000
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}

slgail:
  # --demonstrations: computed torque over the task distribution (see zoo_configs/general/slgail.yml)
  negdist: &slg_scratch
    base: general
    n_timesteps: !!float 1e6
    learning_starts: 5000
    qf_learning_rate: !!float 3e-3
    ent_coef: 'auto'
    expert_batch_fraction: null
    actor_update: null
    advantage_temperature: null
    critic_warmup_steps: null
    callback: null
  # the critic's learning rate of SAC's (3e-4) instead of the paper recipe's 3e-3
  negdist_qflr:
    <<: *slg_scratch
    qf_learning_rate: !!float 3e-4
  # the hybrid reward r_D + w · r_env (env_reward_weight w = 1) with the env's reward exp: the discriminator's reward
  # is nearly flat within a few mm of the expert (benchmarks/results/discriminator_sensitivity.md), exp is sharp
  # there; every learning rate 3e-4, as the general RecurrentSAC's recipe (recurrent_sac/exp_qflr)
  exp_hybrid_qflr:
    <<: *slg_scratch
    env_kwargs: {reward: exp}
    env_reward_weight: 1.0
    qf_learning_rate: !!float 3e-4
  # the generator's LSTM actor first cloned from the same demonstrations (100 epochs of behaviour cloning,
  # sb3_slgail.callbacks.BehaviorCloningCallback), then SL-GAIL proper; critic learning rate 3e-4
  negdist_qflr_bc:
    <<: *slg_scratch
    qf_learning_rate: !!float 3e-4
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: false, freeze_normalization: false}
  # the same warm start, and a behaviour-cloning term in the generator's actor loss (bc_weight 0.4: TD3+BC's α = 2.5)
  # that keeps it near the expert while critic and discriminator learn
  negdist_qflr_bcreg:
    <<: *slg_scratch
    qf_learning_rate: !!float 3e-4
    bc_weight: 0.4
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: false, freeze_normalization: false}
  # a behaviour-cloning term six times as strong (2.5, TD3+BC's α = 0.4): the cloning dominates the actor's loss
  negdist_qflr_bcreg25:
    <<: *slg_scratch
    qf_learning_rate: !!float 3e-4
    bc_weight: 2.5
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: false, freeze_normalization: false}
  # the BC term 0.4 and the critic (and discriminator) trained alone on the clone's episodes for its first 10000
  # gradient steps before the actor and the entropy coefficient move
  negdist_qflr_bcreg_warm:
    <<: *slg_scratch
    qf_learning_rate: !!float 3e-4
    bc_weight: 0.4
    critic_warmup_steps: 10000
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: false, freeze_normalization: false}
  # the warm start as BehaviorCloningCallback does it by default: the clone's log-std head set to its cloning error
  # and the VecNormalize statistics frozen after the cloning (left running, SL-GAIL's first 10k steps rescale the
  # clone's inputs: the unchanged clone then meets the target in 10 cells of 66, not 64); BC term 0.4, critic warm-up
  negdist_qflr_bcreg_warm_frozen:
    <<: *slg_scratch
    qf_learning_rate: !!float 3e-4
    bc_weight: 0.4
    critic_warmup_steps: 10000
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
  # the same without the BC term: SL-GAIL proper from the held clone
  negdist_qflr_bc_warm_frozen:
    <<: *slg_scratch
    qf_learning_rate: !!float 3e-4
    critic_warmup_steps: 10000
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
  # both with the entropy coefficient starting at 0.01 instead of SB3's 1 (the clone's expert ended at 0.03): at 1
  # the entropy term dominates the soft Q targets and the actor's loss while the clone is fine-tuned
  negdist_qflr_bcreg_warm_frozen_ent:
    <<: *slg_scratch
    qf_learning_rate: !!float 3e-4
    bc_weight: 0.4
    critic_warmup_steps: 10000
    ent_coef: 'auto_0.01'
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
  negdist_qflr_bc_warm_frozen_ent:
    <<: *slg_scratch
    qf_learning_rate: !!float 3e-4
    critic_warmup_steps: 10000
    ent_coef: 'auto_0.01'
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
  # the held clone with TD3+BC's term also on the generator's own replay batch (replay_bc_weight): the actor stays
  # among the actions its critic was trained on, off the demonstrations' states too; 0.4 (TD3+BC's α = 2.5) and 2.5
  negdist_qflr_rbc_warm_frozen:
    <<: *slg_scratch
    qf_learning_rate: !!float 3e-4
    bc_weight: 0.4
    replay_bc_weight: 0.4
    critic_warmup_steps: 10000
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
  negdist_qflr_rbc25_warm_frozen:
    <<: *slg_scratch
    qf_learning_rate: !!float 3e-4
    bc_weight: 0.4
    replay_bc_weight: 2.5
    critic_warmup_steps: 10000
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
  # the same with the clone collecting from step 1000 (as sac_gail/negdist_rbc25_warm_frozen_ls1k)
  negdist_qflr_rbc25_warm_frozen_ls1k:
    <<: *slg_scratch
    learning_starts: 1000
    qf_learning_rate: !!float 3e-4
    bc_weight: 0.4
    replay_bc_weight: 2.5
    critic_warmup_steps: 10000
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
  # the hybrid reward r_D + w · r_env (w = 1) with the env's reward exp (the demonstrations' own) on top of
  # negdist_qflr_rbc25_warm_frozen_ls1k: a millimetre-scale gradient beside the discriminator's
  exp_hybrid_qflr_rbc25_warm_frozen_ls1k:
    <<: *slg_scratch
    env_kwargs: {reward: exp}
    env_reward_weight: 1.0
    learning_starts: 1000
    qf_learning_rate: !!float 3e-4
    bc_weight: 0.4
    replay_bc_weight: 2.5
    critic_warmup_steps: 10000
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
  # and half of every generator batch from the demonstrations (expert_batch_fraction 0.5: 8 of the 16 windows,
  # the discriminator rewarding them too), as sac_gail/negdist_rbc25_warm_frozen_ls1k_exp50
  negdist_qflr_rbc25_warm_frozen_ls1k_exp50:
    <<: *slg_scratch
    learning_starts: 1000
    qf_learning_rate: !!float 3e-4
    bc_weight: 0.4
    replay_bc_weight: 2.5
    expert_batch_fraction: 0.5
    critic_warmup_steps: 10000
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
  # and the actor's learning rate 3e-5 instead of 3e-4 (the critic's and α's stay 3e-4): the clone moves ten times
  # slower than its critic learns
  negdist_qflr_rbc25_warm_frozen_ls1k_alr:
    <<: *slg_scratch
    learning_starts: 1000
    learning_rate: !!float 3e-5
    qf_learning_rate: !!float 3e-4
    ent_coef_learning_rate: !!float 3e-4
    bc_weight: 0.4
    replay_bc_weight: 2.5
    critic_warmup_steps: 10000
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
  # and the entropy coefficient starting at 0.01 instead of 1 (SB3's 'auto_0.01'): a cloned actor need not be
  # pushed towards maximum entropy while its critic is untrained
  negdist_qflr_bcreg_ent:
    <<: *slg_scratch
    qf_learning_rate: !!float 3e-4
    bc_weight: 0.4
    ent_coef: 'auto_0.01'
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: false, freeze_normalization: false}
  # AWAC's actor update instead of SAC's (actor_update awac, λ = 1): the clone moves only towards the batch's own
  # actions (half of them the demonstrations'), weighted by exp(advantage / λ), never along ∂Q/∂a; no BC terms
  negdist_qflr_awac1_warm_frozen_ls1k_exp50:
    <<: *slg_scratch
    learning_starts: 1000
    qf_learning_rate: !!float 3e-4
    expert_batch_fraction: 0.5
    actor_update: awac
    advantage_temperature: 1.0
    critic_warmup_steps: 10000
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
  # λ = 5 instead of 1: the critic's advantages on the replay spread over ~6.5 (std at the clone's 10k checkpoint), so
  # λ = 1 imitates a handful of each batch's actions; λ = 5 weighs many
  negdist_qflr_awac5_warm_frozen_ls1k_exp50:
    <<: *slg_scratch
    learning_starts: 1000
    qf_learning_rate: !!float 3e-4
    expert_batch_fraction: 0.5
    actor_update: awac
    advantage_temperature: 5.0
    critic_warmup_steps: 10000
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
  # as negdist_qflr_awac1_warm_frozen_ls1k_exp50 with no entropy term (α = 0, AWAC's own actor loss and a hard
  # critic): the squashed Gaussian's entropy pulls every mean action towards 0, α is 0.15-1 under the clone
  negdist_qflr_awac1_ent0_warm_frozen_ls1k_exp50:
    <<: *slg_scratch
    learning_starts: 1000
    qf_learning_rate: !!float 3e-4
    ent_coef: 0.0
    expert_batch_fraction: 0.5
    actor_update: awac
    advantage_temperature: 1.0
    critic_warmup_steps: 10000
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
  # and with the hybrid reward r_D + r_env (exp), as exp_hybrid_qflr_awac1_warm_frozen_ls1k_exp50
  exp_hybrid_qflr_awac1_ent0_warm_frozen_ls1k_exp50:
    <<: *slg_scratch
    env_kwargs: {reward: exp}
    env_reward_weight: 1.0
    learning_starts: 1000
    qf_learning_rate: !!float 3e-4
    ent_coef: 0.0
    expert_batch_fraction: 0.5
    actor_update: awac
    advantage_temperature: 1.0
    critic_warmup_steps: 10000
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
  # as negdist_qflr_awac1_warm_frozen_ls1k_exp50 with the hybrid reward r_D + r_env (exp, the demonstrations'
  # recorded reward, w = 1): sac_gail/exp_hybrid_awac1_warm_frozen_ls1k_exp50's terms on the LSTM generator
  exp_hybrid_qflr_awac1_warm_frozen_ls1k_exp50:
    <<: *slg_scratch
    env_kwargs: {reward: exp}
    env_reward_weight: 1.0
    learning_starts: 1000
    qf_learning_rate: !!float 3e-4
    expert_batch_fraction: 0.5
    actor_update: awac
    advantage_temperature: 1.0
    critic_warmup_steps: 10000
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
  # AWAC with λ = 1000: every weight ~1, so the actor is behaviour-cloned on its mixed batch (half demonstration
  # windows, half its own replay) and no advantage steers it. If the LSTM clone drifts even so, the drift comes from
  # fitting its own replay windows, not from the critic
  negdist_qflr_awac1000_warm_frozen_ls1k_exp50: &awac1000
    <<: *slg_scratch
    learning_starts: 1000
    qf_learning_rate: !!float 3e-4
    expert_batch_fraction: 0.5
    actor_update: awac
    advantage_temperature: 1000.0
    critic_warmup_steps: 10000
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
  # and without the entropy term (α = 0): the actor then only fits its mixed batch's actions
  negdist_qflr_awac1000_ent0_warm_frozen_ls1k_exp50: &awac1000_ent0
    <<: *awac1000
    ent_coef: 0.0
  # between the two: λ 10 with α = 0, the advantage spread over the batch (not onto a few rows) and no entropy term
  negdist_qflr_awac10_ent0_warm_frozen_ls1k_exp50: &awac10_ent0
    <<: *awac1000_ent0
    advantage_temperature: 10.0
  # and three quarters of every batch from the demonstrations (12 of the 16 windows) instead of half: the actor's
  # likelihood fit is anchored on the expert's actions more than on its own replay's
  negdist_qflr_awac10_ent0_warm_frozen_ls1k_exp75:
    <<: *awac10_ent0
    expert_batch_fraction: 0.75
  # and the actor's learning rate 1e-4 instead of 3e-4 (the critic's stays 3e-4): the clone moves three times slower
  negdist_qflr_awac10_ent0_alr1e4_warm_frozen_ls1k_exp50:
    <<: *awac10_ent0
    learning_rate: !!float 1e-4
  # and the actor's LSTM frozen after the cloning (sb3_slgail.callbacks.FreezeParametersCallback): only its head
  # (the MLP after the LSTM, the mean and log-std) is fine-tuned, and the hidden states stored in the replay buffer
  # stay the ones the current actor computes
  negdist_qflr_awac10_ent0_lstmfrozen_warm_frozen_ls1k_exp50: &awac10_ent0_lstmfrozen
    <<: *awac10_ent0
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
      - sb3_slgail.callbacks.FreezeParametersCallback: {modules: ['actor.lstm']}
  # the same with SAC's entropy term back (α learnt from 1, SB3's 'auto'): what the entropy term does to the head alone
  negdist_qflr_awac10_lstmfrozen_warm_frozen_ls1k_exp50:
    <<: *awac10_ent0_lstmfrozen
    ent_coef: 'auto'
  # the shipped recipe with the hybrid reward r_D + r_env (exp, the reward the exp_qflr expert's demonstrations
  # recorded; w = 1): the env's reward steers the head towards tracking, where the discriminator's alone only pulls
  # it to the expert's actions
  exp_hybrid_qflr_awac10_ent0_lstmfrozen_warm_frozen_ls1k_exp50:
    <<: *awac10_ent0_lstmfrozen
    env_kwargs: {reward: exp}
    env_reward_weight: 1.0
  # as negdist_qflr_awac1_warm_frozen_ls1k_exp50, with every window (replay and demonstration) entered from zeros
  # and warmed by the current actor on up to 16 steps before it (burn-in), not from states stored by older actors
  negdist_qflr_awac1_zeros_burnin16_warm_frozen_ls1k_exp50:
    <<: *slg_scratch
    learning_starts: 1000
    qf_learning_rate: !!float 3e-4
    expert_batch_fraction: 0.5
    actor_update: awac
    advantage_temperature: 1.0
    critic_warmup_steps: 10000
    hidden_state_init: 'zeros'
    burn_in: 16
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}

sac_gail:
  # --demonstrations: as slgail's. zoo_configs/general/sac_gail.yml is negdist_awac10_ent0_trunkfrozen_warm_frozen_ls1k_exp50
  # below (60k steps; before it, exp_hybrid_awac1_warm_frozen_ls1k_exp50 at 100k); every variant starts from the
  # from-scratch recipe it had before (negdist: the keys the shipped config adds or changes, reset), so their records
  # stay valid.
  negdist: &scratch
    base: general
    n_timesteps: !!float 1e6
    env_kwargs: {reward: negative_distance}
    env_reward_weight: null
    ent_coef: 'auto'
    learning_starts: 5000
    expert_batch_fraction: null
    actor_update: null
    advantage_temperature: null
    critic_warmup_steps: null
    callback: null
  # SAC-GAIL from the held clone, as slgail/negdist_qflr_bcreg_warm_frozen: the MLP actor cloned (log-std fitted,
  # statistics frozen), BC term 0.4, critic warm-up 10000
  negdist_bcreg_warm_frozen:
    <<: *scratch
    bc_weight: 0.4
    critic_warmup_steps: 10000
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
  # and with TD3+BC's term on the replay batch at 2.5 (slgail/negdist_qflr_rbc25_warm_frozen's terms)
  negdist_rbc25_warm_frozen:
    <<: *scratch
    bc_weight: 0.4
    replay_bc_weight: 2.5
    critic_warmup_steps: 10000
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
  # the same with the clone collecting from the start: learning_starts 1000 instead of 5000 (SB3 acts uniformly at
  # random before learning_starts: a quarter of the replay BC term's targets at 20k were uniform noise)
  negdist_rbc25_warm_frozen_ls1k:
    <<: *scratch
    learning_starts: 1000
    bc_weight: 0.4
    replay_bc_weight: 2.5
    critic_warmup_steps: 10000
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
  # and half of every generator batch from the demonstrations (expert_batch_fraction 0.5: RLPD's symmetric
  # sampling, the discriminator rewarding those rows too), so the critic learns the expert's actions' values
  negdist_rbc25_warm_frozen_ls1k_exp50:
    <<: *scratch
    learning_starts: 1000
    bc_weight: 0.4
    replay_bc_weight: 2.5
    expert_batch_fraction: 0.5
    critic_warmup_steps: 10000
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
  # the demonstrations in the batch alone: no behaviour-cloning term on the actor
  negdist_warm_frozen_ls1k_exp50:
    <<: *scratch
    learning_starts: 1000
    expert_batch_fraction: 0.5
    critic_warmup_steps: 10000
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
  # and LayerNorm critics (policy_kwargs layer_norm: RLPD's critic beside its symmetric sampling)
  negdist_rbc25_warm_frozen_ls1k_exp50_ln:
    <<: *scratch
    policy_kwargs: "dict(layer_norm=True)"
    learning_starts: 1000
    bc_weight: 0.4
    replay_bc_weight: 2.5
    expert_batch_fraction: 0.5
    critic_warmup_steps: 10000
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
  # the hybrid reward r_D + w · r_env (w = 1) with the env's reward exp, the reward the demonstrations were recorded
  # with (their rows add their recorded rewards), on top of negdist_rbc25_warm_frozen_ls1k_exp50: a millimetre-scale
  # gradient beside the discriminator's, which is nearly flat near the expert
  exp_hybrid_rbc25_warm_frozen_ls1k_exp50:
    <<: *scratch
    env_kwargs: {reward: exp}
    env_reward_weight: 1.0
    learning_starts: 1000
    bc_weight: 0.4
    replay_bc_weight: 2.5
    expert_batch_fraction: 0.5
    critic_warmup_steps: 10000
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
  # AWAC's actor update instead of SAC's (actor_update awac, λ = 1), as slgail/negdist_qflr_awac1_warm_frozen_ls1k_exp50
  negdist_awac1_warm_frozen_ls1k_exp50:
    <<: *scratch
    learning_starts: 1000
    expert_batch_fraction: 0.5
    actor_update: awac
    advantage_temperature: 1.0
    critic_warmup_steps: 10000
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
  # and the hybrid reward r_D + r_env (exp, the demonstrations' recorded reward, w = 1): the env's reward can take the
  # generator past its expert, the AWAC update keeps it among the batch's actions
  exp_hybrid_awac1_warm_frozen_ls1k_exp50: &sg_exp_hybrid_awac1
    <<: *scratch
    env_kwargs: {reward: exp}
    env_reward_weight: 1.0
    learning_starts: 1000
    expert_batch_fraction: 0.5
    actor_update: awac
    advantage_temperature: 1.0
    critic_warmup_steps: 10000
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
  # the same with the env reward negative_log: the hybrid reward for demonstrations the negative_log SAC-LSTM
  # recorded (trained-agents/general/recurrent_sac), whose rows carry that reward
  neglog_hybrid_awac1_warm_frozen_ls1k_exp50:
    <<: *sg_exp_hybrid_awac1
    env_kwargs: {reward: negative_log}
  # the shipped SL-GAIL's terms on the MLP generator: the clone's trunk (actor.latent_pi) frozen and only the mean
  # and log-std layers fine-tuned, AWAC λ 10, α = 0, the discriminator's reward alone
  negdist_awac10_ent0_trunkfrozen_warm_frozen_ls1k_exp50:
    <<: *sg_exp_hybrid_awac1
    env_kwargs: {reward: negative_distance}
    env_reward_weight: 0.0
    ent_coef: 0.0
    advantage_temperature: 10.0
    callback:
      - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
      - sb3_slgail.callbacks.FreezeParametersCallback: {modules: ['actor.latent_pi']}
