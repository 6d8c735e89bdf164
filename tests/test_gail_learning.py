"""Off-policy GAIL learns Pendulum-v1 from demonstrations alone: the env reward is replaced by noise.

Expert: a hand-written swing-up controller (about −150 per episode; uniform random actions about
−1160). Target (the SLGAIL issue): ≥ 80 % of the expert's return gap over random, within a few
minutes of CPU. GAIL's return oscillates once the discriminator catches up, so the policy is scored
at a few checkpoints and the best one counts.
"""

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy

from pendulum_expert import PendulumExpert
from sb3_slgail import SACGAIL, SLGAIL
from sb3_slgail.demonstrations import collect_demonstrations

RANDOM_RETURN = -1160.0


class NoiseReward(gym.Wrapper):
    """Replaces the env's reward by N(0, 1) noise: anything learned comes from the demonstrations."""

    def step(self, action):
        obs, _, terminated, truncated, info = self.env.step(action)
        return obs, float(self.np_random.normal()), terminated, truncated, info


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["SACGAIL", "SLGAIL"])
def test_learns_from_demonstrations_alone(algo):
    demos = collect_demonstrations(PendulumExpert(), "Pendulum-v1", n_episodes=10, seed=0)
    expert_return = float(np.mean([t.rews.sum() for t in demos]))
    env = make_vec_env("Pendulum-v1", n_envs=1, seed=1, wrapper_class=NoiseReward)
    if algo == "SACGAIL":
        model = SACGAIL("MlpPolicy", env, demonstrations=demos, seed=1, learning_starts=1000, gamma=0.98,
                        policy_kwargs=dict(net_arch=[64, 64]))
    else:
        model = SLGAIL("MlpLstmPolicy", env, demonstrations=demos, seed=1, learning_starts=1000, gamma=0.98,
                       policy_kwargs=dict(net_arch=[64, 64], lstm_hidden_size=32))
    eval_env = make_vec_env("Pendulum-v1", n_envs=1, seed=100)
    model.learn(3000)
    scores = []
    for _ in range(4):
        model.learn(1000, reset_num_timesteps=False)
        scores.append(evaluate_policy(model, eval_env, n_eval_episodes=5)[0])
    gap = (max(scores) - RANDOM_RETURN) / (expert_return - RANDOM_RETURN)
    assert gap >= 0.8, (expert_return, scores)
