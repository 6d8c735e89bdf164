# SACGAIL (SAC-GAIL) on the general task distribution (phantom_omni.wrappers.RandomTasks), the same tasks as
# general/sac.yml and general/recurrent_sac.yml: every episode a new reachable reference, a random start at rest
# (mostly far from the curve), the paper's protocol in 10 % of the episodes and the Eq. 26 disturbance in
# 30 % of them; the held-out reference seeds and starts are never drawn.
#
# The generator starts as a behaviour clone of the demonstrations (BehaviorCloningCallback: 100 epochs, log-std
# set to the cloning error, VecNormalize statistics frozen after the cloning), and the clone's trunk (the actor's
# MLP before its mean and log-std layers) is then held as cloned (FreezeParametersCallback): SAC-GAIL fine-tunes
# the mean and log-std layers only. The critic and discriminator learn alone for the first 10000 steps
# (critic_warmup_steps); the actor then follows AWAC's advantage-weighted likelihood (actor_update: awac, λ = 10)
# rather than the critic's action gradient, with no entropy term (ent_coef 0), and half of every generator batch
# is demonstration steps (expert_batch_fraction). The reward is the discriminator's alone (the env's
# negative_distance is logged). These are the terms of general/slgail.yml on the MLP generator.
#
# demonstrations: a general expert's episodes over the same distribution, e.g. those of the general RecurrentSAC
# (SAC-LSTM) the shipped agents learnt from, trained-agents/general/recurrent_sac's seed 1:
#   python -m slgail_paper.demonstrations \
#       --agent recurrent_sac:trained-agents/general/recurrent_sac/PhantomOmniTracking-v0_2 \
#       --episodes 300 --seed 500 --output demos/general
#   python train.py --algo sac_gail --env PhantomOmniTracking-v0 -conf sb3_slgail/zoo_configs/general/sac_gail.yml \
#       --seed 0 --num-threads 1 --save-freq 10000 -f logs/general
#
# Learning settings otherwise as zoo_configs/sac_gail.yml (the paper's Table A2, VecNormalize on observations,
# gamma 0.98, discriminator lr 1e-3, gradient penalty 10, logit reward). What each of these terms does, and the
# runs without them: benchmarks/results/general/LOG.md.
PhantomOmniTracking-v0: &phantom
  n_timesteps: !!float 6e4
  policy: 'MlpPolicy'
  demonstrations: 'demos/general'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  env_kwargs:
    reward: negative_distance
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
  ent_coef: 0.0
  disc_learning_rate: !!float 1e-3
  disc_batch_size: 256
  n_disc_updates: 1
  disc_train_freq: 1
  gradient_penalty: 10.0
  reward_form: 'logit'
  expert_batch_fraction: 0.5
  actor_update: 'awac'
  advantage_temperature: 10.0
  critic_warmup_steps: 10000
  callback:
    - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100, fit_log_std: true, freeze_normalization: true}
    - sb3_slgail.callbacks.FreezeParametersCallback: {modules: ['actor.latent_pi']}

# The wrapper sets the disturbance of every episode, so the disturbed id trains on the same tasks.
PhantomOmniTrackingDisturbed-v0:
  <<: *phantom
