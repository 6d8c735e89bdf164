"""The one list of algorithms known by name: rl-zoo's names for SB3 and sb3-contrib, plus ours.

Every place that maps a name (``sac``, ``slgail``, ...) to a class — the rl-zoo registration, the file
checks that tell which algorithm saved a zip, the experiment's agent specs — reads :data:`ALGORITHMS`.
"""

from __future__ import annotations

import importlib

__all__ = ["ALGORITHMS", "OUR_ALGORITHMS", "algorithm_class"]

OUR_ALGORITHMS: dict[str, str] = {
    "recurrent_sac": "sb3_slgail.recurrent_sac:RecurrentSAC",
    "slgail": "sb3_slgail.slgail:SLGAIL",
    "sac_gail": "sb3_slgail.slgail:SACGAIL",
    "caps_sac": "sb3_slgail.caps_sac:CAPSSAC",
}
"""The algorithms of this package, ``name -> "module:Class"``."""

ALGORITHMS: dict[str, str] = {
    "a2c": "stable_baselines3:A2C",
    "ddpg": "stable_baselines3:DDPG",
    "ppo": "stable_baselines3:PPO",
    "sac": "stable_baselines3:SAC",
    "td3": "stable_baselines3:TD3",
    "tqc": "sb3_contrib:TQC",
    "ppo_lstm": "sb3_contrib:RecurrentPPO",
    **OUR_ALGORITHMS,
}
"""Every algorithm known by name (rl-zoo's names), ``name -> "module:Class"``."""


def algorithm_class(name: str) -> type:
    """The class registered under ``name`` (imported on demand).

    :raises ValueError: an unknown name (the known ones are listed) or a class that cannot be imported
    """
    try:
        module, attr = ALGORITHMS[name.lower()].split(":")
    except KeyError:
        raise ValueError(f"unknown algorithm {name!r}; choose one of {sorted(ALGORITHMS)}") from None
    try:
        return getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as exc:
        raise ValueError(f"algorithm {name!r} ({ALGORITHMS[name.lower()]}) is not available: {exc}") from exc
