# SLGAIL (the paper's Algorithm 2): RecurrentSAC generator, off-policy discriminator.
#
# Phantom Omni entries: the paper's Table A2 — actor lr 3e-4, critic lr 3e-3 (qf_learning_rate),
# α lr 3e-4 (ent_coef_learning_rate), tau 0.005, buffer 1e6, learning_starts 5000, batch 256,
# LSTM hidden 128, 1 layer, discriminator lr 1e-3.
# The training episodes (500 steps from random reference phases, started near the reference, a quarter
# started as the protocol does), VecNormalize on observations only and gamma 0.98 shape training only:
# evaluation (python -m slgail_paper.evaluate) always uses the paper's protocol. How they were chosen:
# benchmarks/results/recipe/ (this entry is its variant slgail/vecnorm_negdist_short_pstart, the shipped SL-GAIL's).
# The env reward is never learned from here (only logged and used by the learning curves); it is
# RecurrentSAC's (the expert's), so SL-GAIL's and SAC-LSTM's curves share one scale.
#
# demonstrations: a folder written by `python -m slgail_paper.demonstrations` (the paper: rollouts of a
# trained SAC-LSTM), relative to the working directory; override with -params demonstrations:"'path'".
PhantomOmniTracking-v0: &phantom
  n_timesteps: !!float 3e5
  policy: 'MlpLstmPolicy'
  policy_kwargs: "dict(lstm_hidden_size=128, n_lstm_layers=1)"
  demonstrations: 'demos/PhantomOmniTracking-v0'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  env_kwargs:
    reward: negative_distance
    max_episode_steps: 500
  env_wrapper:
    - phantom_omni.wrappers.TrainingStarts:
        random_reference_phase: true
        start_near_reference: true
        initial_noise: 0.05
        protocol_start_probability: 0.25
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
  disc_learning_rate: !!float 1e-3
  disc_batch_size: 256
  n_disc_updates: 1
  disc_train_freq: 1
  # Gradient penalty λ = 10 (WGAN-GP/DAC) on the discriminator: see benchmarks/results/recipe/.
  gradient_penalty: 10.0
  reward_form: 'logit'

PhantomOmniTrackingDisturbed-v0:
  <<: *phantom
  demonstrations: 'demos/PhantomOmniTrackingDisturbed-v0'

# Quick checks; demonstrations e.g. from `python train.py --algo recurrent_sac --env PendulumNoVel-v1` and
# `python -m slgail_paper.demonstrations --agent recurrent_sac:logs/recurrent_sac/PendulumNoVel-v1_1 --env PendulumNoVel-v1 --output demos/PendulumNoVel-v1`.
Pendulum-v1: &pendulum
  n_timesteps: 20000
  policy: 'MlpLstmPolicy'
  policy_kwargs: "dict(net_arch=[256, 256], lstm_hidden_size=128)"
  demonstrations: 'demos/Pendulum-v1'
  learning_rate: !!float 1e-3
  learning_starts: 1000
  batch_size: 256
  sequence_length: 16
  disc_learning_rate: !!float 1e-3
  disc_batch_size: 256

PendulumNoVel-v1:
  <<: *pendulum
  n_timesteps: !!float 5e4
  policy_kwargs: "dict(net_arch=[256, 256], lstm_hidden_size=128, enable_critic_lstm=True)"
  demonstrations: 'demos/PendulumNoVel-v1'
