"""What an env was made with."""

from __future__ import annotations

import json
import sys
from typing import Any

import gymnasium as gym

REWARD_CHANGING_ATTRIBUTE = "changes_reward"
"""A wrapper class with this attribute true changes the reward (``gymnasium.RewardWrapper`` subclasses always do)."""


def spec_of(env: Any) -> Any:
    """``env``'s ``gymnasium`` ``EnvSpec`` (a VecEnv's first env's), or ``None`` (no env, or not made by ``gymnasium.make``)."""
    if env is None:
        return None
    return env.get_attr("spec", indices=[0])[0] if hasattr(env, "get_attr") else getattr(env, "spec", None)


def make_kwargs(env: Any) -> dict[str, Any]:
    """The keyword arguments ``gymnasium.make`` was given for ``env`` (its ``spec.kwargs``, the registered defaults
    merged with the call's).

    :param env: a gym env or SB3 VecEnv (its first env stands for all), or ``None``
    :return: a copy of the kwargs; ``{}`` for ``None`` or an env not made by ``gymnasium.make`` (no spec)
    """
    return dict(getattr(spec_of(env), "kwargs", None) or {})


def reward_wrappers(env: Any) -> list[dict[str, Any]]:
    """The wrappers around ``env`` that change its reward, innermost first, as ``{"entry_point", "kwargs"}``
    in JSON form (what a demonstration set's metadata records).

    The wrappers are those of ``env.spec.additional_wrappers`` (gymnasium records every wrapper applied after
    ``gymnasium.make``, with its constructor arguments when it is a ``gymnasium.utils.RecordConstructorArgs``).
    A wrapper changes the reward when its class is a ``gymnasium.RewardWrapper`` or has a true
    ``changes_reward`` attribute. Classes are looked up only among the modules already imported (nothing is
    imported to decide), so a wrapper whose module is not loaded in this process is not counted.

    :param env: a gym env or SB3 VecEnv (its first env stands for all), or ``None``
    :return: ``[]`` for ``None``, an env without spec, or one without reward-changing wrappers
    """
    spec = spec_of(env)
    found = []
    for wrapper in getattr(spec, "additional_wrappers", None) or ():
        module_name, _, class_name = str(wrapper.entry_point).partition(":")
        cls = getattr(sys.modules.get(module_name), class_name, None)
        if isinstance(cls, type) and (issubclass(cls, gym.RewardWrapper) or getattr(cls, REWARD_CHANGING_ATTRIBUTE, False)):
            kwargs = json.loads(json.dumps(wrapper.kwargs, default=str)) if wrapper.kwargs is not None else None
            found.append({"entry_point": wrapper.entry_point, "kwargs": kwargs})
    return found
