# SLGAIL (SL-GAIL) on the general task distribution (phantom_omni.wrappers.RandomTasks), the same tasks as
# zoo_configs/general/sac.yml and general/recurrent_sac.yml: every episode a new reachable reference, a
# random start at rest (mostly far from the curve), the paper's protocol in 10 % of the episodes and the
# Eq. 26 disturbance in 30 % of them; the held-out reference seeds and starts are never drawn.
#
# demonstrations: a general expert's episodes over the same distribution, e.g. the shipped general SAC's
# (the episodes it trained on; its config.yml names the task distribution):
#   python -m slgail_paper.demonstrations --agent sac:trained-agents/general/sac/PhantomOmniTracking-v0_1 \
#       --episodes 100 --seed 500 --output demos/general
# or computed torque's (which acts on the model, not on the observation a policy sees):
#   python -m slgail_paper.demonstrations --agent computed_torque --env-wrapper '"phantom_omni.wrappers.RandomTasks"' \
#       --env-kwargs '{"max_episode_steps": 500}' --episodes 40 --output demos/general
#   python train.py --algo slgail --env PhantomOmniTracking-v0 -conf sb3_slgail/zoo_configs/general/slgail.yml \
#       --seed 0 --num-threads 1 --save-freq 10000 -f logs/general
#
# Learning settings as zoo_configs/slgail.yml (the paper's Table A2, LSTM hidden 128, VecNormalize on
# observations, gamma 0.98, discriminator lr 1e-3, gradient penalty 10, logit reward). The env reward
# (negative_distance) is only logged. Not tuned yet.
PhantomOmniTracking-v0: &phantom
  n_timesteps: !!float 1e6
  policy: 'MlpLstmPolicy'
  policy_kwargs: "dict(lstm_hidden_size=128, n_lstm_layers=1)"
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
  qf_learning_rate: !!float 3e-3
  ent_coef_learning_rate: !!float 3e-4
  tau: 0.005
  buffer_size: 1000000
  learning_starts: 5000
  batch_size: 256
  sequence_length: 16
  burn_in: 0
  hidden_state_init: 'stored'
  train_freq: 1
  gradient_steps: 1
  ent_coef: 'auto'
  disc_learning_rate: !!float 1e-3
  disc_batch_size: 256
  n_disc_updates: 1
  disc_train_freq: 1
  gradient_penalty: 10.0
  reward_form: 'logit'

# The wrapper sets the disturbance of every episode, so the disturbed id trains on the same tasks.
PhantomOmniTrackingDisturbed-v0:
  <<: *phantom
