PhantomOmniTracking-v0:
  n_timesteps: 1000000.0
  policy: MlpPolicy
  callback:
  - sb3_slgail.callbacks.DivergenceCallback
  - slgail_paper.protocol_callback.ProtocolEvalCallback:
      eval_freq: 10000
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
  gamma: 0.98
  learning_rate: 0.0003
  tau: 0.005
  buffer_size: 1000000
  learning_starts: 5000
  batch_size: 256
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
