# RecurrentSAC (SAC-LSTM) on the general task distribution (phantom_omni.wrappers.RandomTasks), the same
# tasks as zoo_configs/general/sac.yml: every episode a new reachable reference (sums of sinusoids and
# figure-eights of random size, centre, frequency content and speed, up to 2.5x the paper curve's peak
# speed), a random start at rest (mostly far from the curve), the paper's protocol in 10 % of the episodes
# and the Eq. 26 disturbance in 30 % of them. The held-out reference seeds and starts of phantom_omni.tasks
# are never drawn. The observation is the paper's (Eq. 20), so the trained policy runs on any task; the LSTM
# actor can carry what one observation does not show (the disturbance's phase, the reference's curvature).
#
#   python train.py --algo recurrent_sac --env PhantomOmniTracking-v0 -conf zoo_configs/general/recurrent_sac.yml \
#       --seed 0 --num-threads 1 --save-freq 10000 -f logs/general
#
# Learning settings as zoo_configs/general/sac.yml (the paper's Table A2, VecNormalize on observations, gamma
# 0.98, every learning rate 3e-4) with the LSTM actor (hidden 128) trained on 16-step windows, and the reward
# negative_log, -log(1 + sensitivity * d / threshold): a gradient everywhere, also far from every curve, where exp
# is ~0 and the arm can sit at a joint limit for tens of thousands of steps first, and sharp near the curve.
# RecurrentSAC's learn adds the divergence check itself (no DivergenceCallback entry). What it reaches, and the
# recipes it was chosen over: benchmarks/results/general/.
PhantomOmniTracking-v0: &phantom
  n_timesteps: !!float 1e6
  policy: 'MlpLstmPolicy'
  policy_kwargs: "dict(lstm_hidden_size=128, n_lstm_layers=1)"
  normalize: "{'norm_obs': True, 'norm_reward': False}"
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
  learning_rate: !!float 3e-4
  qf_learning_rate: !!float 3e-4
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

# The wrapper sets the disturbance of every episode, so the disturbed id trains on the same tasks.
PhantomOmniTrackingDisturbed-v0:
  <<: *phantom
