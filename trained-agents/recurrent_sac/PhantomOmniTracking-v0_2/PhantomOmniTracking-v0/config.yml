!!python/object/apply:collections.OrderedDict
- - - batch_size
    - 256
  - - buffer_size
    - 1000000
  - - ent_coef_learning_rate
    - 0.0003
  - - env_kwargs
    - initial_noise: 0.05
      max_episode_steps: 500
      protocol_start_probability: 0.25
      random_reference_phase: true
      reward: negative_distance
      start_near_reference: true
  - - gamma
    - 0.98
  - - gradient_steps
    - 1
  - - learning_rate
    - 0.0003
  - - learning_starts
    - 5000
  - - n_timesteps
    - 100000
  - - policy
    - MlpLstmPolicy
  - - qf_learning_rate
    - 0.003
  - - tau
    - 0.005
  - - train_freq
    - 1
  - - normalize
    - '{''norm_obs'': True, ''norm_reward'': False}'
