!!python/object/apply:collections.OrderedDict
- - - algo
    - recurrent_sac
  - - env
    - PhantomOmniTracking-v0
  - - env_kwargs
    - initial_noise: 0.05
      max_episode_steps: 500
      protocol_start_probability: 0.25
      random_reference_phase: true
      reward: negative_distance
      start_near_reference: true
  - - seed
    - 0
  - - n_timesteps
    - 100000
  - - trained_with
    - benchmarks/recipe.py
