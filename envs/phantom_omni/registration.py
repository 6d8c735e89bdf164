"""Gymnasium registration of the Phantom Omni environments (``import phantom_omni`` calls it).

Both ids are registered with ``max_episode_steps=3000`` (30 s at dt = 0.01 s, Section 5), so
``gym.make`` wraps the env in gymnasium's ``TimeLimit``; ``gym.make(id, max_episode_steps=n)`` changes
the limit. gymnasium's ``TimeLimit`` rejects a limit that is not a positive integer (naming
``max_episode_steps``); each spec also carries :func:`check_time_limit` as an additional wrapper step,
which returns the env unchanged and refuses what ``TimeLimit`` lets through (a bool).

Kept free of module-level gymnasium imports, so importing the ids costs nothing.
"""

from __future__ import annotations

from typing import Any

DFENV_ID = "PhantomOmniTracking-v0"
DENV_ID = "PhantomOmniTrackingDisturbed-v0"

MAX_EPISODE_STEPS = 3000
"""Registered time limit: the paper's 3000 steps of 0.01 s."""

ENV_KWARGS = {
    DFENV_ID: {},
    DENV_ID: {"disturbance_probability": 0.2, "disturbance_scale": 5.0},
}
"""Registered variants: DFENV (disturbance-free) and DENV (Eq. 26: p = 0.2, scale 5 N·m)."""


def validate_max_episode_steps(value: Any) -> int:
    """``value`` as an int if it is a positive integer, else ``ValueError`` naming ``max_episode_steps``."""
    import numpy as np

    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"max_episode_steps must be a positive integer number of steps, got {value!r}")
    return int(value)


def check_time_limit(env):
    """Additional-wrapper step of the registered specs: check the ``TimeLimit`` ``gym.make`` applied.

    Returns ``env`` itself (no wrapper is added, so stepping costs nothing more).
    """
    steps = env.spec.max_episode_steps if env.spec is not None else None
    if steps is not None:
        validate_max_episode_steps(steps)
    return env


def register_envs() -> None:
    """Register both environments with gymnasium (idempotent)."""
    from gymnasium.envs.registration import WrapperSpec, register, registry

    check = WrapperSpec(name="check_time_limit", entry_point="phantom_omni.registration:check_time_limit", kwargs={})
    for env_id, kwargs in ENV_KWARGS.items():
        if env_id not in registry:
            register(id=env_id, entry_point="phantom_omni.env:PhantomOmniTrackingEnv", kwargs=dict(kwargs),
                     max_episode_steps=MAX_EPISODE_STEPS, additional_wrappers=(check,))
