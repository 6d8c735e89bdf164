"""Reward forms for the tracking task, selectable by name (paper Eq. 23).

With ``d = ‖e‖`` (tracking-error norm, m), sensitivity ``ς`` and benefit threshold ``ϵ`` (Eq. 23:
ς = 2, ϵ = 0.02 m), the forms offered are:

===================== =============================== ==============================================
name                  r(d)                            notes
===================== =============================== ==============================================
``exp``               exp(−ς d / ϵ)                   the reading of Eq. 23 used by default; (0, 1]
``reciprocal``        1 / (1 + ς d / ϵ)               bounded (0, 1], long (1/d) tail
``negative_log``      −log(1 + ς d / ϵ)               unbounded below, logarithmic tail
``negative_distance`` −d / ϵ                          dense, linear in the error
===================== =============================== ==============================================

The signs and fraction bars of Eq. 23 are ambiguous in the published text; ``exp`` is the bounded
reading that equals 1 at zero error and e^−ς at ``d = ϵ``. The tracking metrics (Eqs. 27–29) do
not depend on the reward, so the choice only affects learning.
"""

from __future__ import annotations

import math
from typing import Callable

__all__ = ["REWARD_FUNCTIONS", "RewardFunction", "get_reward_function"]

RewardFunction = Callable[[float, float, float], float]
"""Signature ``f(error_norm, sensitivity, threshold) -> reward``."""


def exp_reward(d: float, sensitivity: float, threshold: float) -> float:
    """``exp(−ς d / ϵ)``: the reading of Eq. 23."""
    return math.exp(-sensitivity * d / threshold)


def reciprocal_reward(d: float, sensitivity: float, threshold: float) -> float:
    """``1 / (1 + ς d / ϵ)``: bounded, with a long tail that still rewards progress far away."""
    return 1.0 / (1.0 + sensitivity * d / threshold)


def negative_log_reward(d: float, sensitivity: float, threshold: float) -> float:
    """``−log(1 + ς d / ϵ)``: zero at zero error, sharp near it, logarithmic far away."""
    return -math.log1p(sensitivity * d / threshold)


def negative_distance_reward(d: float, sensitivity: float, threshold: float) -> float:
    """``−d / ϵ``: dense negative distance in units of the threshold (ς unused)."""
    return -d / threshold


REWARD_FUNCTIONS: dict[str, RewardFunction] = {
    "exp": exp_reward,
    "reciprocal": reciprocal_reward,
    "negative_log": negative_log_reward,
    "negative_distance": negative_distance_reward,
}


def get_reward_function(name: str | RewardFunction) -> RewardFunction:
    """Look a reward form up by name, or pass a callable ``f(error_norm, ς, ϵ)`` through."""
    if callable(name):
        return name
    try:
        return REWARD_FUNCTIONS[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown reward {name!r}; choose one of {sorted(REWARD_FUNCTIONS)} or pass a callable") from None
