# RecurrentSAC (SAC-LSTM, the paper's Algorithm 1).
#
# Phantom Omni entries: the paper's Table A2 — actor lr 3e-4, critic lr 3e-3 (qf_learning_rate),
# α lr 3e-4 (ent_coef_learning_rate), tau 0.005, buffer 1e6, learning_starts 5000, batch 256
# (transitions: 256 / sequence_length windows), LSTM hidden 128, 1 layer.
# The env settings (env_kwargs, env_wrapper, VecNormalize on observations only, gamma 0.98) come from the
# training-recipe ablation (benchmarks/results/recipe/, config vecnorm_negdist_short); they shape
# training only: evaluation (python -m slgail_paper.evaluate) always uses the paper protocol.
# RecurrentSAC keeps reward negative_distance (DFENV AAE 5.3/4.8/3.1 mm at 100k, one seed): with SB3 SAC's
# winner, reward exp, it started tracking only between 40k and 50k steps (50k: 13.1/20.0/10.9 mm vs
# 9.0/7.4/3.3 mm with negative_distance, one seed each).
PhantomOmniTracking-v0: &phantom
  n_timesteps: !!float 3e5
  policy: 'MlpLstmPolicy'
  policy_kwargs: "dict(lstm_hidden_size=128, n_lstm_layers=1)"
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  env_kwargs:
    reward: negative_distance
    max_episode_steps: 500
  env_wrapper:
    - phantom_omni.wrappers.TrainingStarts:
        random_reference_phase: true
        start_near_reference: true
        initial_noise: 0.05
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

PhantomOmniTrackingDisturbed-v0:
  <<: *phantom

# Quick checks (as benchmarks/pendulum_novel.py).
Pendulum-v1: &pendulum
  n_timesteps: 20000
  policy: 'MlpLstmPolicy'
  policy_kwargs: "dict(net_arch=[256, 256], lstm_hidden_size=128)"
  learning_rate: !!float 1e-3
  learning_starts: 1000
  batch_size: 256
  sequence_length: 16

# The critic needs the velocity too: a recurrent critic.
PendulumNoVel-v1:
  <<: *pendulum
  n_timesteps: !!float 5e4
  policy_kwargs: "dict(net_arch=[256, 256], lstm_hidden_size=128, enable_critic_lstm=True)"
