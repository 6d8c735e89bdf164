"""Legacy env_kwargs and the episodes they give, for tests/test_wrappers.py.

``tests/data/legacy_env_episodes.json`` holds these episodes as the env gave them when the training
curricula were constructor arguments (commit 317d035), recorded with::

    python -c "import json, gymnasium as gym, phantom_omni; from legacy_episodes import *;
               print(json.dumps({'episodes': [legacy_episodes(gym.make(i, **k)) for i, k in LEGACY_CONFIGS]}))"

run in ``tests/`` against that commit's ``envs/``.
"""

import numpy as np

DFENV_ID, DENV_ID = "PhantomOmniTracking-v0", "PhantomOmniTrackingDisturbed-v0"

LEGACY_CONFIGS = [
    (DFENV_ID, {"reward": "negative_distance", "max_episode_steps": 500, "random_reference_phase": True,
                "start_near_reference": True, "initial_noise": 0.05, "protocol_start_probability": 0.25}),
    (DENV_ID, {"reward": "exp", "max_episode_steps": 100, "random_reference_phase": True, "start_near_reference": True,
               "initial_noise": 0.05}),
    (DFENV_ID, {"max_episode_steps": 300, "initial_noise": 0.1, "initial_theta": [0.3, 0.3, -0.8],
                "protocol_start_probability": 0.5, "random_reference_phase": True}),
    (DFENV_ID, {"reference": "random", "random_reference_phase": True, "torque_penalty": 0.0, "observation_scale": "none"}),
]
"""Legacy ``env_kwargs`` (as the shipped agents' config.yml have them, and variations)."""


def legacy_episodes(env) -> list:
    """Three resets (seeded, unseeded, seeded) and 120 steps each: observations every 40 steps, rewards, truncation."""
    rng = np.random.default_rng(0)
    rows = []
    for seed in (0, None, 5):
        obs, _ = env.reset(seed=seed)
        rows.append(obs.tolist())
        for k in range(120):
            obs, reward, _, truncated, _ = env.step(rng.uniform(-1, 1, 3))
            if k % 40 == 39 or truncated:
                rows.append(obs.tolist() + [reward, float(truncated)])
            if truncated:
                break
    return rows


