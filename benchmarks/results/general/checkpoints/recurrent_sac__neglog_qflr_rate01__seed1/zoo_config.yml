PhantomOmniTracking-v0:
  n_timesteps: 1000000.0
  policy: MlpLstmPolicy
  policy_kwargs: dict(lstm_hidden_size=128, n_lstm_layers=1)
  normalize: '{''norm_obs'': True, ''norm_reward'': False}'
  env_kwargs:
    reward: negative_log
    max_episode_steps: 500
  env_wrapper:
  - phantom_omni.wrappers.RandomTasks:
      protocol_share: 0.1
      near_start_share: 0.3
      disturbance_share: 0.3
      disturbance_probability: 0.2
  - phantom_omni.wrappers.TorqueRatePenalty:
      weight: 0.1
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
  callback:
  - slgail_paper.protocol_callback.ProtocolEvalCallback:
      eval_freq: 10000
