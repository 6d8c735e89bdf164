"""Reward readings for the tracking task, selectable by name (SPEC §3, paper Eq. 23).

The paper's Eq. 23 is garbled in the PDF extraction. With ``d = ‖e‖`` (tracking error norm, m),
sensitivity ``ς`` and benefit threshold ``ϵ``, the forms offered are:

==================== =============================== ===============================================
name                 r(d)                            notes
==================== =============================== ===============================================
``exp``              exp(−ς d / ϵ)                   SPEC §3's reading of Eq. 23; (0, 1], ~0 beyond 5 cm
``reciprocal``       1 / (1 + ς d / ϵ)               bounded (0, 1], long (1/d) tail
``negative_log``     −log(1 + ς d / ϵ)               unbounded below, logarithmic tail
``negative_distance`` −d / ϵ                         dense, linear in the error
``exp_squared``      exp(−ς d / ϵ) − (d / 10ϵ)²       ``exp`` near the reference, quadratic far away
==================== =============================== ===============================================

``exp_squared`` prices large errors as the RMSE does (quadratically) so that the protocol's start
transient (23 cm of error, where ``exp`` is flat at ~0) is worth shortening: at 23 cm the quadratic
term is −1.3, the whole range of the ``exp`` term; at 1 cm it is −0.0025.

Any form can be combined with a torque penalty ``− c · mean_j (τ_j / τ_max)²``. The tracking metrics
(AAE, RMSE, AAT) do not depend on the reward, so the choice only affects learning.
"""

from __future__ import annotations

import math
from typing import Callable

__all__ = ["REWARD_FUNCTIONS", "get_reward_function"]

RewardFunction = Callable[[float, float, float], float]
"""Signature ``f(error_norm, sensitivity, threshold) -> reward``."""


def exp_reward(d: float, sensitivity: float, threshold: float) -> float:
    """``exp(−ς d / ϵ)``: SPEC §3's reading of the paper's Eq. 23."""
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


def exp_squared_reward(d: float, sensitivity: float, threshold: float) -> float:
    """``exp(−ς d / ϵ) − (d / 10ϵ)²``: the ``exp`` reading plus a quadratic tail for large errors."""
    return math.exp(-sensitivity * d / threshold) - (d / (10.0 * threshold)) ** 2


REWARD_FUNCTIONS: dict[str, RewardFunction] = {
    "exp": exp_reward,
    "reciprocal": reciprocal_reward,
    "negative_log": negative_log_reward,
    "negative_distance": negative_distance_reward,
    "exp_squared": exp_squared_reward,
}


def get_reward_function(name: str | RewardFunction) -> RewardFunction:
    """Look a reward form up by name, or pass a callable ``f(error_norm, ς, ϵ)`` through."""
    if callable(name):
        return name
    try:
        return REWARD_FUNCTIONS[name]
    except KeyError:
        raise ValueError(f"unknown reward {name!r}; choose one of {sorted(REWARD_FUNCTIONS)} or pass a callable") from None
