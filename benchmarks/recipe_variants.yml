# The training-recipe variants swept by benchmarks/recipe.py, as changes to the packaged zoo configs.
#
# <algo>: {<variant>: {<key>: <value>, ...}}: the variant is the PhantomOmniTracking-v0 entry of
# sb3_slgail/zoo_configs/<algo>.yml with these keys replaced. Mappings (env_kwargs, the options of a
# wrapper under `training_starts`) are merged key by key, and a null value removes the key:
#   env_kwargs         gym.make's keyword arguments (reward, max_episode_steps, disturbance_probability)
#   training_starts    the TrainingStarts wrapper's options; `training_starts: null` trains on the
#                      protocol's own episodes (no wrapper)
#   anything else      a zoo/algorithm hyperparameter (gamma, gradient_steps, normalize, ...)
# `python benchmarks/recipe.py config <algo> <variant>` prints the whole zoo config a variant trains with.
#
# Variant names: <observations>_<reward>_<episodes>[_<change>]: vecnorm = VecNormalize on observations,
# raw = none; exp / negdist / reciprocal = the env's reward readings; short = 500-step episodes from random
# reference phases started near the reference, full = the protocol's 3000-step episodes; pstart = a
# quarter of the short episodes start as the protocol does; dist = Eq. 26's disturbance in training
# (p = 0.2); flip3 = training and evaluation from θ(0) = (0.3, 0.3, -0.8), the other reading of the
# printed start; g0xx = gamma; utd2 = 2 gradient steps per env step; tf4 = 4 env steps, then 4 updates.
# Runs of variants whose options were since removed from the env (observation scalings, torque
# penalty, squared-exponential reward) keep their results in benchmarks/results/recipe/.

sac:
  vecnorm_exp_short: {}
  spec_raw_full: {normalize: false, gamma: 0.99, env_kwargs: {max_episode_steps: null}, training_starts: null}
  raw_negdist_short: {normalize: false, env_kwargs: {reward: negative_distance}}
  vecnorm_negdist_short: {env_kwargs: {reward: negative_distance}}
  vecnorm_reciprocal_short: {env_kwargs: {reward: reciprocal}}
  vecnorm_negdist_full: {env_kwargs: {reward: negative_distance, max_episode_steps: null}, training_starts: null}
  vecnorm_exp_full: {env_kwargs: {max_episode_steps: null}, training_starts: null}
  vecnorm_exp_short_g099: {gamma: 0.99}
  vecnorm_exp_short_g095: {gamma: 0.95}
  vecnorm_exp_short_utd2: {gradient_steps: 2}
  vecnorm_exp_short_tf4: {train_freq: 4, gradient_steps: 4}
  vecnorm_exp_short_dist: {env_kwargs: {disturbance_probability: 0.2}}
  vecnorm_negdist_short_dist: {env_kwargs: {reward: negative_distance, disturbance_probability: 0.2}}
  vecnorm_exp_short_pstart: {training_starts: {protocol_start_probability: 0.25}}
  vecnorm_negdist_short_pstart: {env_kwargs: {reward: negative_distance}, training_starts: {protocol_start_probability: 0.25}}
  vecnorm_negdist_short_pstart_flip3:
    env_kwargs: {reward: negative_distance}
    training_starts: {protocol_start_probability: 0.25, initial_theta: [0.3, 0.3, -0.8]}

recurrent_sac:
  vecnorm_negdist_short_pstart: {}
  vecnorm_negdist_short: {training_starts: {protocol_start_probability: null}}
  vecnorm_exp_short: {env_kwargs: {reward: exp}, training_starts: {protocol_start_probability: null}}
  vecnorm_negdist_short_pstart_flip3: {training_starts: {initial_theta: [0.3, 0.3, -0.8]}}

sac_gail:
  vecnorm_negdist_short_pstart: {}
  vecnorm_negdist_short: {training_starts: {protocol_start_probability: null}}

slgail:
  vecnorm_negdist_short_pstart: {}
  vecnorm_negdist_short: {training_starts: {protocol_start_probability: null}}
  vecnorm_negdist_full: {env_kwargs: {max_episode_steps: null}, training_starts: null}
  vecnorm_negdist_short_pstart_flip3: {training_starts: {initial_theta: [0.3, 0.3, -0.8]}}
