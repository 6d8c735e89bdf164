!!python/object/apply:collections.OrderedDict
- - - algo
    - sac
  - - env
    - PhantomOmniTracking-v0
  - - env_kwargs
    - initial_noise: 0.05
      max_episode_steps: 500
      random_reference_phase: true
      reward: exp
      start_near_reference: true
  - - seed
    - 1
  - - n_timesteps
    - 50000
  - - trained_with
    - benchmarks/recipe.py
