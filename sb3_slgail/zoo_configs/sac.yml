# SB3's SAC (the paper's SAC baseline). rl_zoo3's own sac.yml is used for every env not listed here.
#
# Phantom Omni entries: the paper's Table A2 — lr 3e-4 for actor, critic and α (SB3's SAC has a single
# learning rate; RecurrentSAC has separate ones), tau 0.005, buffer 1e6, learning_starts 5000, batch 256.
# The training episodes (500 steps from random reference phases, started near the reference), the
# reward reading, VecNormalize on observations only and gamma 0.98 shape training only: evaluation
# (python -m slgail_paper.evaluate) always uses the paper's protocol. How they were chosen:
# benchmarks/results/recipe/ (this entry is its variant sac/vecnorm_exp_short, the shipped SAC's).
# DivergenceCallback stops training at the first NaN/inf (observation, action, reward or loss), naming
# the step; our own algorithms check that themselves.
PhantomOmniTracking-v0: &phantom
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
  callback:
    - sb3_slgail.callbacks.DivergenceCallback
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  env_kwargs:
    reward: exp
    max_episode_steps: 500
  env_wrapper:
    - phantom_omni.wrappers.TrainingStarts:
        random_reference_phase: true
        start_near_reference: true
        initial_noise: 0.05
  gamma: 0.98
  learning_rate: !!float 3e-4
  tau: 0.005
  buffer_size: 1000000
  learning_starts: 5000
  batch_size: 256
  train_freq: 1
  gradient_steps: 1
  ent_coef: 'auto'

PhantomOmniTrackingDisturbed-v0:
  <<: *phantom

# Quick checks (rl_zoo3's Pendulum values).
Pendulum-v1:
  n_timesteps: 20000
  policy: 'MlpPolicy'
  learning_rate: !!float 1e-3

# Pendulum without the angular velocity (registered by rl_zoo3.import_envs): SAC's memoryless baseline.
PendulumNoVel-v1:
  n_timesteps: !!float 5e4
  policy: 'MlpPolicy'
  learning_rate: !!float 1e-3
  learning_starts: 1000
  batch_size: 256
