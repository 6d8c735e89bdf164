# SACGAIL (SAC-GAIL) on the general task distribution (phantom_omni.wrappers.RandomTasks), the same tasks as
# general/sac.yml and general/recurrent_sac.yml: every episode a new reachable reference, a random start at rest
# (mostly far from the curve), the paper's protocol in 10 % of the episodes and the Eq. 26 disturbance in
# 30 % of them; the held-out reference seeds and starts are never drawn.
#
# The generator starts as a behaviour clone of the demonstrations (BehaviorCloningCallback: 100 epochs, log-std
# set to the cloning error, VecNormalize statistics frozen after the cloning), the critic and discriminator learn
# alone for the first 10000 steps (critic_warmup_steps), and then the actor follows AWAC's advantage-weighted
# likelihood (actor_update: awac, λ = 1) rather than the critic's action gradient. Half of every generator batch is
# demonstration steps (expert_batch_fraction), and the generator's reward is the discriminator's plus the env's
# own (env_reward_weight 1, reward exp: the demonstrations must carry their recorded exp rewards).
#
# demonstrations: a general expert's episodes over the same distribution, recorded with reward exp, e.g. the
# general RecurrentSAC the shipped agents learnt from:
#   python -m slgail_paper.demonstrations \
#       --agent recurrent_sac:benchmarks/results/general/experts/recurrent_sac_exp_qflr/PhantomOmniTracking-v0_1 \
#       --episodes 100 --seed 500 --output demos/general
#   python train.py --algo sac_gail --env PhantomOmniTracking-v0 -conf sb3_slgail/zoo_configs/general/sac_gail.yml \
#       --seed 0 --num-threads 1 --save-freq 10000 -f logs/general
#
# Learning settings otherwise as zoo_configs/sac_gail.yml (the paper's Table A2, VecNormalize on observations,
# gamma 0.98, discriminator lr 1e-3, gradient penalty 10, logit reward). What each of these terms does, and the
# runs without them: benchmarks/results/general/LOG.md.
PhantomOmniTracking-v0: &phantom
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  demonstrations: 'demos/general'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  env_kwargs:
    reward: exp
    max_episode_steps: 500
  env_wrapper:
    - phantom_omni.wrappers.RandomTasks:
        protocol_share: 0.1
        near_start_share: 0.3
        disturbance_share: 0.3
        disturbance_probability: 0.2
  gamma: 0.98
  learning_rate: !!float 3e-4
  tau: 0.005
  buffer_size: 1000000
  learning_starts: 1000
  batch_size: 256
  train_freq: 1
  gradient_steps: 1
  ent_coef: 'auto'
  disc_learning_rate: !!float 1e-3
  disc_batch_size: 256
  n_disc_updates: 1
  disc_train_freq: 1
  gradient_penalty: 10.0
  reward_form: 'logit'
  env_reward_weight: 1.0
  expert_batch_fraction: 0.5
  actor_update: 'awac'
  advantage_temperature: 1.0
  critic_warmup_steps: 10000
  callback:
    - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}

# The wrapper sets the disturbance of every episode, so the disturbed id trains on the same tasks.
PhantomOmniTrackingDisturbed-v0:
  <<: *phantom
