"""``benchmarks/discriminator_sensitivity.py``: consistent tip shifts and the measurement on a trained model."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

import phantom_omni  # noqa: F401  (registers the env)
from phantom_omni.controllers import ComputedTorqueController
from sb3_slgail.demonstrations import collect_demonstrations, save_demonstrations
from sb3_slgail.slgail import SACGAIL

from benchmark_scripts import load_benchmark

ROOT = Path(__file__).resolve().parent.parent
ENV_KWARGS = {"max_episode_steps": 60}


@pytest.fixture(scope="module")
def bench():
    return load_benchmark("discriminator_sensitivity.py", "discriminator_sensitivity")


def test_shift_moves_position_and_error_together(bench):
    env = gym.make("PhantomOmniTracking-v0", **ENV_KWARGS)
    obs = np.stack([env.reset(seed=s)[0] for s in range(3)])
    moved = bench.shifted(obs, 2, 0.004)
    np.testing.assert_allclose(moved[:, 8] - obs[:, 8], 0.004, atol=1e-7)
    np.testing.assert_allclose(moved[:, 6:9] - moved[:, 12:15], moved[:, 18:21], atol=1e-6)  # e = x − x_d still
    np.testing.assert_array_equal(np.delete(moved, [8, 20], axis=1), np.delete(obs, [8, 20], axis=1))


def test_sensitivity_of_a_trained_discriminator(tmp_path, bench):
    expert = ComputedTorqueController.for_env(gym.make("PhantomOmniTracking-v0", **ENV_KWARGS))
    demos = collect_demonstrations(expert, n_episodes=2, seed=0, env_kwargs=ENV_KWARGS)
    save_demonstrations(demos, tmp_path / "demos")
    venv = VecNormalize(DummyVecEnv([lambda: gym.make("PhantomOmniTracking-v0", **ENV_KWARGS)]), norm_reward=False)
    model = SACGAIL("MlpPolicy", venv, demonstrations=demos, learning_starts=60, buffer_size=500,
                    gradient_penalty=1.0, policy_kwargs=dict(net_arch=[16]), seed=0)
    model.learn(200)
    model.save(tmp_path / "model.zip")
    venv.save(tmp_path / "vecnormalize.pkl")
    row = bench.sensitivity(f"sac_gail:{tmp_path / 'model.zip'}", str(tmp_path / "demos"))
    assert row["gradient_penalty"] == 1.0 and row["n_transitions"] == 120
    assert set(row["logit_change"]) == {"X", "Y", "Z"}
    changes = np.array(list(row["logit_change"].values()))
    assert changes.shape == (3, len(bench.SHIFTS_MM)) and np.isfinite(changes).all() and np.abs(changes).max() > 0
    assert len(row["error_std_in_normalisation_mm"]) == 3
    # e's spread in the scale the discriminator saw: the buffer's (VecNormalize).
    expected = venv.obs_rms.var[18:21] ** 0.5 * 1e3
    np.testing.assert_allclose(row["error_std_in_discriminator_input_mm"], expected, rtol=1e-4)


def test_sensitivity_rejects_a_model_without_discriminator(tmp_path, bench):
    from stable_baselines3 import SAC

    SAC("MlpPolicy", gym.make("PhantomOmniTracking-v0", **ENV_KWARGS), policy_kwargs=dict(net_arch=[8])).save(tmp_path / "sac.zip")
    with pytest.raises(ValueError, match="not an adversarial-imitation model"):
        bench.sensitivity(f"sac:{tmp_path / 'sac.zip'}", str(tmp_path))
