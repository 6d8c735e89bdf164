!!python/object/apply:collections.OrderedDict
- - - batch_size
    - 256
  - - buffer_size
    - 1000000
  - - demonstrations
    - trained-agents/slgail/PhantomOmniTracking-v0_3/demonstrations
  - - disc_batch_size
    - 256
  - - disc_learning_rate
    - 0.001
  - - disc_train_freq
    - 1
  - - ent_coef
    - auto
  - - env_kwargs
    - initial_noise: 0.05
      max_episode_steps: 500
      protocol_start_probability: 0.25
      random_reference_phase: true
      reward: negative_distance
      start_near_reference: true
  - - gamma
    - 0.98
  - - gradient_penalty
    - 10.0
  - - gradient_steps
    - 1
  - - learning_rate
    - 0.0003
  - - learning_starts
    - 5000
  - - n_disc_updates
    - 1
  - - n_timesteps
    - 300000.0
  - - normalize
    - '{''norm_obs'': True, ''norm_reward'': False}'
  - - policy
    - MlpPolicy
  - - reward_form
    - logit
  - - tau
    - 0.005
  - - train_freq
    - 1
