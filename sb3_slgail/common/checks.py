"""Checks of numeric constructor arguments that SB3 would take silently, each refusing in one line that names
the argument."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["check_fraction", "check_weight"]


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


def check_weight(name: str, value: Any, zero_means: str) -> float:
    """A loss or reward weight: a finite number >= 0 (not a bool); returns it as a float.

    :param name: the argument's name, for the message
    :param value: what was given
    :param zero_means: what a weight of 0 does, for the message
    :raises ValueError: naming the argument and the value
    """
    if not (_is_number(value) and np.isfinite(value) and value >= 0):
        raise ValueError(f"{name} must be a finite number >= 0 (0: {zero_means}), got {value!r}")
    return float(value)


def check_fraction(name: str, value: Any) -> float:
    """A share of a batch: a number in [0, 1) (not a bool); returns it as a float.

    :param name: the argument's name, for the message
    :param value: what was given
    :raises ValueError: naming the argument and the value
    """
    if not (_is_number(value) and 0 <= value < 1):
        raise ValueError(f"{name} must be a number in [0, 1) (0: none), got {value!r}")
    return float(value)
