!!python/object/apply:collections.OrderedDict
- - - batch_size
    - 256
  - - buffer_size
    - 1000000
  - - burn_in
    - 0
  - - callback
    - - slgail_paper.protocol_callback.ProtocolEvalCallback:
          eval_freq: 10000
  - - ent_coef
    - auto
  - - ent_coef_learning_rate
    - 0.0003
  - - env_kwargs
    - max_episode_steps: 500
      reward: negative_log
  - - env_wrapper
    - - phantom_omni.wrappers.RandomTasks:
          disturbance_probability: 0.2
          disturbance_share: 0.3
          near_start_share: 0.3
          protocol_share: 0.1
      - phantom_omni.wrappers.TorqueRatePenalty:
          weight: 0.1
  - - gamma
    - 0.98
  - - gradient_steps
    - 1
  - - hidden_state_init
    - stored
  - - learning_rate
    - 0.0003
  - - learning_starts
    - 5000
  - - n_timesteps
    - 1000000.0
  - - normalize
    - '{''norm_obs'': True, ''norm_reward'': False}'
  - - policy
    - MlpLstmPolicy
  - - policy_kwargs
    - dict(lstm_hidden_size=128, n_lstm_layers=1)
  - - qf_learning_rate
    - 0.0003
  - - sequence_length
    - 16
  - - tau
    - 0.005
  - - train_freq
    - 1
