"""SB3's squashed diagonal Gaussian (SAC's policy distribution), computed without a ``torch.distributions.Normal``.

SB3's ``SquashedDiagGaussianDistribution`` builds a ``Normal`` at every call, whose argument checks
(``validate_args``, on by default) take more time than the arithmetic at SAC's batch sizes. These
functions do the same operations in the same order — the actions and log-probabilities are bit-identical
and the same random numbers are drawn — and nothing else::

    σ = 1 · exp(log σ),   u = μ + ε σ  (ε ~ N(0, 1)),   a = tanh(u)
    log π(a) = Σ_i [−(u − μ)² / (2σ²) − log σ − log √(2π)] − Σ_i log(1 − a² + ε_squash)
"""

from __future__ import annotations

import math
from typing import Any, Tuple

import torch as th
from stable_baselines3.common.distributions import SquashedDiagGaussianDistribution

__all__ = ["is_squashed_gaussian", "squashed_gaussian_action_log_prob", "squashed_gaussian_actions"]

_LOG_SQRT_2PI = math.log(math.sqrt(2 * math.pi))


def _gaussian_actions(mean: th.Tensor, log_std: th.Tensor) -> Tuple[th.Tensor, th.Tensor]:
    std = th.ones_like(mean) * log_std.exp()
    noise = th.empty(mean.shape, dtype=mean.dtype, device=mean.device).normal_()
    return mean + noise * std, std


def squashed_gaussian_actions(mean: th.Tensor, log_std: th.Tensor, deterministic: bool = False) -> th.Tensor:
    """``actions_from_params`` of SB3's ``SquashedDiagGaussianDistribution``: ``tanh(μ)`` or a sample ``tanh(μ + εσ)``."""
    if deterministic:
        return th.tanh(mean)
    return th.tanh(_gaussian_actions(mean, log_std)[0])


def squashed_gaussian_action_log_prob(
    mean: th.Tensor, log_std: th.Tensor, epsilon: float = 1e-6
) -> Tuple[th.Tensor, th.Tensor]:
    """``log_prob_from_params`` of SB3's ``SquashedDiagGaussianDistribution`` for ``(batch, action_dim)`` parameters:
    a reparametrised sample ``a`` and ``log π(a)`` of shape ``(batch,)``, with ``epsilon`` its squash correction's."""
    gaussian_actions, std = _gaussian_actions(mean, log_std)
    actions = th.tanh(gaussian_actions)
    log_prob = -((gaussian_actions - mean) ** 2) / (2 * std**2) - std.log() - _LOG_SQRT_2PI
    return actions, log_prob.sum(dim=1) - th.sum(th.log(1 - actions**2 + epsilon), dim=1)


def is_squashed_gaussian(distribution: Any) -> bool:
    """Whether ``distribution`` is exactly SB3's ``SquashedDiagGaussianDistribution`` (not a subclass, not gSDE's)."""
    return type(distribution) is SquashedDiagGaussianDistribution
