PhantomOmniTracking-v0:
  n_timesteps: 1000000.0
  policy: MlpLstmPolicy
  policy_kwargs: dict(lstm_hidden_size=128, n_lstm_layers=1)
  demonstrations: demos/general
  normalize: '{''norm_obs'': True, ''norm_reward'': False}'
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
  learning_rate: 0.0003
  qf_learning_rate: 0.0003
  ent_coef_learning_rate: 0.0003
  tau: 0.005
  buffer_size: 1000000
  learning_starts: 5000
  batch_size: 256
  sequence_length: 16
  burn_in: 0
  hidden_state_init: stored
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  disc_learning_rate: 0.001
  disc_batch_size: 256
  n_disc_updates: 1
  disc_train_freq: 1
  gradient_penalty: 10.0
  reward_form: logit
  bc_weight: 0.4
  callback:
  - sb3_slgail.callbacks.BehaviorCloningCallback:
      epochs: 100
      fit_log_std: false
      freeze_normalization: false
  - slgail_paper.protocol_callback.ProtocolEvalCallback:
      eval_freq: 10000
