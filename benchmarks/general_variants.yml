# Variants of the general tracking controllers (issue 22), swept with benchmarks/recipe.py:
#   python benchmarks/recipe.py --variants-file benchmarks/general_variants.yml \
#     --results benchmarks/results/general/sweep run --algo sac --variants exp --seeds 0 --steps 150000
# Format as benchmarks/recipe_variants.yml; `base: general` starts from sb3_slgail/zoo_configs/general/<algo>.yml
# (the RandomTasks task distribution). The protocol curve scores the paper's protocol only; the
# generalisation suite scores the checkpoints: benchmarks/general_curve.py on the run folders.

sac:
  negdist: {base: general, env_kwargs: {reward: negative_distance}}
  exp: {base: general}

recurrent_sac:
  negdist: {base: general, env_kwargs: {reward: negative_distance}}
  exp: {base: general}

slgail:
  # --demonstrations: computed torque over the task distribution (see zoo_configs/general/slgail.yml)
  negdist: {base: general}

sac_gail:
  # --demonstrations: as slgail's
  negdist: {base: general}
