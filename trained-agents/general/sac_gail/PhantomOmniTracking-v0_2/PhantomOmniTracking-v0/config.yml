!!python/object/apply:collections.OrderedDict
- - - actor_update
    - awac
  - - advantage_temperature
    - 10.0
  - - batch_size
    - 256
  - - buffer_size
    - 1000000
  - - callback
    - - sb3_slgail.callbacks.BehaviorCloningCallback:
          epochs: 100
          fit_log_std: true
          freeze_normalization: true
      - sb3_slgail.callbacks.FreezeParametersCallback:
          modules:
          - actor.latent_pi
      - slgail_paper.protocol_callback.ProtocolEvalCallback:
          eval_freq: 10000
  - - critic_warmup_steps
    - 10000
  - - demonstrations
    - /work/runs/demos/rsacnl_300
  - - disc_batch_size
    - 256
  - - disc_learning_rate
    - 0.001
  - - disc_train_freq
    - 1
  - - ent_coef
    - 0.0
  - - env_kwargs
    - max_episode_steps: 500
      reward: negative_distance
  - - env_reward_weight
    - 0.0
  - - env_wrapper
    - - phantom_omni.wrappers.RandomTasks:
          disturbance_probability: 0.2
          disturbance_share: 0.3
          near_start_share: 0.3
          protocol_share: 0.1
  - - expert_batch_fraction
    - 0.5
  - - gamma
    - 0.98
  - - gradient_penalty
    - 10.0
  - - gradient_steps
    - 1
  - - learning_rate
    - 0.0003
  - - learning_starts
    - 1000
  - - n_disc_updates
    - 1
  - - n_timesteps
    - 1000000.0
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
