"""What an env was made with."""

from __future__ import annotations

from typing import Any


def make_kwargs(env: Any) -> dict[str, Any]:
    """The keyword arguments ``gymnasium.make`` was given for ``env`` (its ``spec.kwargs``, the registered defaults
    merged with the call's).

    :param env: a gym env or SB3 VecEnv (its first env stands for all), or ``None``
    :return: a copy of the kwargs; ``{}`` for ``None`` or an env not made by ``gymnasium.make`` (no spec)
    """
    if env is None:
        return {}
    spec = env.get_attr("spec", indices=[0])[0] if hasattr(env, "get_attr") else getattr(env, "spec", None)
    return dict(getattr(spec, "kwargs", None) or {})
