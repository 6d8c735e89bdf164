"""The advantage-weighted actor update (AWAC, Nair et al. 2020, arXiv:2006.09359), SAC's alternative to following ∂Q/∂a.

SAC moves its actor along the critic's action gradient, ``min_k Q_k(s, ã)`` with ``ã ~ π(·|s)`` reparameterised:
wherever the critic is wrong off the data, the actor goes there. AWAC's actor instead maximises the
likelihood of the batch's own actions, each weighted by how much better than the policy it is::

    actor loss   −mean_i w_i log π(a_i|s_i) + mean_i α log π(ã_i|s_i),
    A_i = min_k Q_k(s_i, a_i) − min_k Q_k(s_i, ã_i),   w = n · softmax(A / λ) over the batch's n steps

(AWAC's Eq. 9 with the weights normalised over the batch, as its reference implementation, and ``V(s)`` estimated
by one sample of the policy). The actor only ever moves towards actions that are in the batch (replay and,
for GAIL with ``expert_batch_fraction``, demonstrations), so an untrained critic cannot pull a pretrained actor
away from the data. The second term is SAC's entropy term, kept so that α still sets the policy's entropy
that the soft critic's targets assume. λ (``advantage_temperature``) is in the critic's units: small λ
imitates only the best actions of each batch, large λ every action alike (behaviour cloning of the batch).
"""

from __future__ import annotations

from typing import Any, Optional, Tuple

import numpy as np
import torch as th

__all__ = [
    "ACTOR_UPDATES", "ATANH_CLIP", "advantage_weighted_terms", "advantage_weights", "check_actor_update",
    "squashed_log_likelihood",
]

ACTOR_UPDATES = ("sac", "awac")
"""``actor_update`` values: SAC's reparameterised update, or the advantage-weighted one of this module."""

#: batch actions are clipped to ±ATANH_CLIP before ``atanh`` (a saturated action, ±1, has an infinite pre-squash value)
ATANH_CLIP = 0.995


def check_actor_update(actor_update: Any, advantage_temperature: Any, use_sde: bool = False) -> None:
    """Refuse an unknown ``actor_update``, a temperature that is not a finite number > 0, and AWAC with gSDE.

    :raises ValueError: naming the argument
    """
    if actor_update not in ACTOR_UPDATES:
        raise ValueError(f"actor_update must be one of {', '.join(map(repr, ACTOR_UPDATES))}, got {actor_update!r}")
    number = isinstance(advantage_temperature, (int, float, np.integer, np.floating)) and not isinstance(advantage_temperature, bool)
    if not (number and np.isfinite(advantage_temperature) and advantage_temperature > 0):
        raise ValueError(f"advantage_temperature must be a finite number > 0, got {advantage_temperature!r}")
    if actor_update == "awac" and use_sde:
        raise ValueError("actor_update='awac' needs the squashed Gaussian's own log-std: it does not work with use_sde=True")


def squashed_log_likelihood(mean: th.Tensor, log_std: th.Tensor, actions: th.Tensor) -> th.Tensor:
    """``log N(atanh a; μ, σ)`` summed over the last (action) axis, for actions in [-1, 1] (clipped to ±``ATANH_CLIP``).

    This is ``log π(a|s)`` of SAC's squashed Gaussian up to the tanh Jacobian ``−Σ log(1 − a²)``, which does
    not depend on the actor's parameters and so has no gradient to give."""
    pre_squash = th.atanh(actions.clamp(-ATANH_CLIP, ATANH_CLIP))
    log_std = th.ones_like(mean) * log_std
    squared = ((pre_squash - mean) * th.exp(-log_std)) ** 2
    return (-0.5 * squared - log_std - 0.5 * np.log(2 * np.pi)).sum(dim=-1)


def advantage_weights(advantages: th.Tensor, temperature: float, mask: Optional[th.Tensor] = None) -> th.Tensor:
    """``n · softmax(A / λ)`` over the ``n`` valid entries of ``advantages`` (any shape; ``mask``: 1 where valid,
    padding gets weight 0), without gradient. They average to 1 over the valid entries."""
    with th.no_grad():
        scores = advantages / temperature
        if mask is not None:
            scores = scores.masked_fill(mask <= 0, float("-inf"))
        n_valid = scores.numel() if mask is None else (mask > 0).sum()
        weights = th.softmax(scores.reshape(-1), dim=0).reshape(scores.shape) * n_valid
        return weights if mask is None else weights * (mask > 0)


def advantage_weighted_terms(
    q_data: th.Tensor,
    q_policy: th.Tensor,
    mean: th.Tensor,
    log_std: th.Tensor,
    actions: th.Tensor,
    log_prob: th.Tensor,
    ent_coef: th.Tensor,
    temperature: float,
    mask: Optional[th.Tensor] = None,
) -> Tuple[th.Tensor, th.Tensor]:
    """The module's actor loss per step, ``α log π(ã|s) − w log π(a|s)``, and the weights ``w``; its mean over the
    (valid) steps is the loss.

    :param q_data: ``min_k Q_k(s, a)`` of the batch's actions (any shape, e.g. ``(n,)`` or windows ``(n, T)``)
    :param q_policy: ``min_k Q_k(s, ã)`` of the policy's sampled actions, same shape
    :param mean: the actor's pre-squash mean, ``(*shape, action_dim)``
    :param log_std: its log-std, same shape
    :param actions: the batch's actions in [-1, 1], same shape
    :param log_prob: ``log π(ã|s)`` of the sampled actions, ``shape``
    :param ent_coef: α
    :param temperature: λ
    :param mask: 1 on valid steps (windows' padding: 0), ``shape``
    """
    weights = advantage_weights(q_data - q_policy, temperature, mask)
    return ent_coef * log_prob - weights * squashed_log_likelihood(mean, log_std, actions), weights
