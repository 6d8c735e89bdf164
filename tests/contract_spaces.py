"""Tiny envs, demonstrations and models for the SB3 contract tests (tests/test_contract*.py).

One env class over any observation and action space (episodes of 10 steps, random observations), registered
under one id per space so that ``collect_demonstrations`` (which takes a gym id) records on it, and a random
expert. Models are as small as SB3's own tests make them: nets of 8 units, budgets of tens of steps.
"""

from __future__ import annotations

import functools
from typing import Any, Dict, Optional, Tuple, Type

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from stable_baselines3 import SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.env_util import make_vec_env

from sb3_slgail import CAPSSAC, SACGAIL, SLGAIL, RecurrentSAC
from sb3_slgail.demonstrations import collect_demonstrations

EPISODE_LENGTH = 10
IMAGE = spaces.Box(0, 255, (36, 36, 1), np.uint8)  # NatureCNN needs at least 36 × 36
VECTOR_ACTIONS = spaces.Box(-2.0, 2.0, (2,), np.float32)

SPACES: Dict[str, Tuple[spaces.Space, spaces.Box]] = {
    "box": (spaces.Box(-1.0, 1.0, (3,), np.float32), VECTOR_ACTIONS),
    "box_2x3": (spaces.Box(-1.0, 1.0, (2, 3), np.float32), VECTOR_ACTIONS),
    "actions_2x2": (spaces.Box(-1.0, 1.0, (3,), np.float32), spaces.Box(-2.0, 2.0, (2, 2), np.float32)),
    "image": (IMAGE, VECTOR_ACTIONS),
    "dict": (spaces.Dict({"vector": spaces.Box(-1.0, 1.0, (3,), np.float32), "image": IMAGE}), VECTOR_ACTIONS),
}

ALGORITHMS = [RecurrentSAC, SLGAIL, SACGAIL, CAPSSAC, SAC]
RECURRENT = (RecurrentSAC, SLGAIL)
ADVERSARIAL = (SLGAIL, SACGAIL)


class SpaceEnv(gym.Env):
    """Random observations of ``observation_space``, reward −‖a‖², episodes of ``EPISODE_LENGTH`` steps
    (terminated on even episodes' ends, truncated on odd ones', so both kinds of ends are stored)."""

    def __init__(self, space_name: str):
        self.observation_space, self.action_space = SPACES[space_name]
        self.observation_space = _copy(self.observation_space)
        self.action_space = _copy(self.action_space)
        self._steps = 0
        self._episodes = 0

    def reset(self, *, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None):
        super().reset(seed=seed)
        if seed is not None:
            self.observation_space.seed(seed)
        self._steps = 0
        self._episodes += 1
        return self.observation_space.sample(), {}

    def step(self, action):
        self._steps += 1
        end = self._steps >= EPISODE_LENGTH
        reward = -float(np.sum(np.square(action)))
        return self.observation_space.sample(), reward, end and self._episodes % 2 == 0, end and self._episodes % 2 == 1, {}


def _copy(space: spaces.Space) -> spaces.Space:
    """A fresh space (own RNG), so that envs do not share one sampler."""
    if isinstance(space, spaces.Dict):
        return spaces.Dict({key: _copy(sub) for key, sub in space.spaces.items()})
    return spaces.Box(space.low, space.high, space.shape, space.dtype)


def env_id(space_name: str) -> str:
    name = f"ContractSpace-{space_name.replace('_', '')}-v0"
    if name not in gym.registry:
        gym.register(name, entry_point=functools.partial(SpaceEnv, space_name))
    return name


class RandomExpert:
    """An "expert" with SB3's ``predict`` that acts uniformly at random (seeded)."""

    def __init__(self, action_space: spaces.Box, seed: int = 0):
        self.action_space = _copy(action_space)
        self.action_space.seed(seed)

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        n_envs = len(next(iter(observation.values()))) if isinstance(observation, dict) else len(observation)
        return np.stack([self.action_space.sample() for _ in range(n_envs)]), state


@functools.lru_cache(maxsize=None)
def demonstrations(space_name: str) -> tuple:
    """Two random episodes recorded on the space's env as it is passed in (images channel-last)."""
    return tuple(collect_demonstrations(RandomExpert(SPACES[space_name][1]), env_id(space_name), n_episodes=2, seed=0))


def policy_name(algorithm: Type[BaseAlgorithm], space_name: str) -> str:
    kind = {"image": "Cnn", "dict": "MultiInput"}.get(space_name, "Mlp")
    return f"{kind}LstmPolicy" if algorithm in RECURRENT else f"{kind}Policy"


def make_env(space_name: str, n_envs: int = 1, seed: int = 0):
    return make_vec_env(env_id(space_name), n_envs=n_envs, seed=seed)


def make_model(algorithm: Type[BaseAlgorithm], space_name: str, env: Any = None, n_envs: int = 1, **kwargs: Any):
    """A tiny model of ``algorithm`` for the space (its env by default): learning starts after 10 steps."""
    policy_kwargs: Dict[str, Any] = {"net_arch": [8]}
    if space_name == "image":
        policy_kwargs["features_extractor_kwargs"] = {"features_dim": 8}
    if space_name == "dict":
        policy_kwargs["features_extractor_kwargs"] = {"cnn_output_dim": 8}
    arguments: Dict[str, Any] = dict(learning_starts=10, batch_size=8, buffer_size=500, seed=0, device="cpu")
    if algorithm in RECURRENT:
        policy_kwargs["lstm_hidden_size"] = 8
        arguments["sequence_length"] = 4
    if algorithm in ADVERSARIAL:
        arguments.update(demonstrations=demonstrations(space_name), disc_batch_size=8, gradient_penalty=1.0,
                         reward_net_kwargs={"hid_sizes": (8,)})
    arguments["policy_kwargs"] = {**policy_kwargs, **kwargs.pop("policy_kwargs", {})}
    arguments.update(kwargs)
    return algorithm(policy_name(algorithm, space_name), make_env(space_name, n_envs) if env is None else env, **arguments)


def supported(algorithm: Type[BaseAlgorithm], space_name: str) -> bool:
    """Every pair but GAIL on Dict observations (imitation's reward nets take Box observations)."""
    return not (algorithm in ADVERSARIAL and space_name == "dict")
