"""SB3's squashed diagonal Gaussian (SAC's policy distribution) without torch's per-call argument checks.

SB3's ``SquashedDiagGaussianDistribution`` builds a ``torch.distributions.Normal`` at every call; with
torch's default ``validate_args`` the ``Normal`` checks its mean (finite) and standard deviation
(positive) when built and each sample it scores, which at SAC's batch sizes takes more time than the
arithmetic. :class:`UncheckedSquashedDiagGaussianDistribution` builds it with ``validate_args=False``:
the same operations, numbers and random draws. A NaN is then caught by the algorithms' own checks
(:mod:`sb3_slgail.common.divergence`: the action before it is stored, every loss before its step).
"""

from __future__ import annotations

from typing import Any, TypeVar

import torch as th
from stable_baselines3.common.distributions import SquashedDiagGaussianDistribution
from torch.distributions import Normal

__all__ = ["UncheckedSquashedDiagGaussianDistribution", "without_argument_checks"]

SelfUnchecked = TypeVar("SelfUnchecked", bound="UncheckedSquashedDiagGaussianDistribution")


class UncheckedSquashedDiagGaussianDistribution(SquashedDiagGaussianDistribution):
    """SB3's ``SquashedDiagGaussianDistribution`` whose ``Normal`` skips torch's argument checks (see the module).

    :param action_dim: Dimension of the action space
    :param epsilon: Small value in the squash correction's log, as SB3's
    """

    def proba_distribution(self: SelfUnchecked, mean_actions: th.Tensor, log_std: th.Tensor) -> SelfUnchecked:
        # SB3's DiagGaussianDistribution.proba_distribution, with validate_args=False
        action_std = th.ones_like(mean_actions) * log_std.exp()
        self.distribution = Normal(mean_actions, action_std, validate_args=False)
        return self


def without_argument_checks(distribution: Any) -> Any:
    """``distribution`` as an :class:`UncheckedSquashedDiagGaussianDistribution` if it is exactly SB3's
    ``SquashedDiagGaussianDistribution`` (same ``action_dim`` and ``epsilon``); any other one unchanged
    (gSDE's, a user's subclass)."""
    if type(distribution) is not SquashedDiagGaussianDistribution:
        return distribution
    return UncheckedSquashedDiagGaussianDistribution(distribution.action_dim, epsilon=distribution.epsilon)
