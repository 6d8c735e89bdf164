"""Action-smoothness regularisation of an SAC actor: CAPS (Mysore et al. 2021, "Regularizing Action Policies
for Smooth Control with Reinforcement Learning", ICRA, arXiv:2012.06644).

A policy that switches between saturated actions from one step to the next (bang-bang chatter) can track as
well as a smooth one while wasting effort and exciting unmodelled dynamics. CAPS adds two terms to the actor's
loss, on the deterministic action μ(s) (the squashed mean)::

    temporal    L_T = mean ‖μ(s_t) − μ(s_{t+1})‖₂          consecutive states of the replay batch
    spatial     L_S = mean ‖μ(s) − μ(s̃)‖₂,  s̃ ~ N(s, σ²)     nearby states

    actor loss  += λ_T L_T + λ_S L_S

The temporal term asks consecutive actions to be close, the spatial one asks the policy to be a smooth function
of the state; together they remove chatter without a reward term the critic has to learn.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, Union

import torch as th
from gymnasium import spaces
from stable_baselines3.common.preprocessing import is_image_space

from sb3_slgail.common.checks import check_weight

__all__ = ["ActionSmoothness", "perturbed_observations"]

Observations = Union[th.Tensor, Dict[str, th.Tensor]]


def _observation_scale(space: spaces.Space) -> float:
    """What σ is measured in: pixel observations (uint8 images, which the policy divides by 255) in their
    0–255 range, so that σ is a share of the full scale there too; every other Box in its own units."""
    return 255.0 if is_image_space(space, check_channels=False) else 1.0


def perturbed_observations(observations: Observations, space: spaces.Space, noise_std: float) -> Observations:
    """``observations`` plus Gaussian noise of standard deviation ``noise_std`` (per key of a Dict space), as
    float tensors; the policy's preprocessing (e.g. an image's division by 255) then applies as to real ones."""
    if isinstance(space, spaces.Dict):
        assert isinstance(observations, dict)
        return {key: perturbed_observations(observations[key], sub, noise_std) for key, sub in space.spaces.items()}
    assert isinstance(observations, th.Tensor)
    values = observations.float()
    return values + th.randn_like(values) * (noise_std * _observation_scale(space))


@dataclass(frozen=True)
class ActionSmoothness:
    """The CAPS weights of an actor loss (this module's docstring).

    :param temporal: λ_T, the weight of ‖μ(s_t) − μ(s_{t+1})‖₂ (0: no temporal term)
    :param spatial: λ_S, the weight of ‖μ(s) − μ(s̃)‖₂ (0: no spatial term)
    :param noise_std: σ of s̃ ~ N(s, σ²), in the units the actor sees (normalised ones under VecNormalize;
        a share of 255 for pixel observations)
    """

    temporal: float = 0.0
    spatial: float = 0.0
    noise_std: float = 0.05

    def __post_init__(self) -> None:
        object.__setattr__(self, "temporal", check_weight("temporal_smoothness", self.temporal, "no temporal term"))
        object.__setattr__(self, "spatial", check_weight("spatial_smoothness", self.spatial, "no spatial term"))
        noise_std = check_weight("smoothness_noise_std", self.noise_std, "only without the spatial term")
        if self.spatial > 0 and noise_std == 0:
            raise ValueError("smoothness_noise_std must be > 0 when spatial_smoothness is > 0 (s̃ would equal s)")
        object.__setattr__(self, "noise_std", noise_std)

    @property
    def active(self) -> bool:
        return self.temporal > 0 or self.spatial > 0

    def loss(self, actor: Any, observations: Observations, next_observations: Observations,
             mean_actions: th.Tensor, space: spaces.Space) -> tuple[th.Tensor | float, Dict[str, float]]:
        """λ_T L_T + λ_S L_S for one batch, and the two distances for the log.

        :param actor: SB3's SAC ``Actor`` (``get_action_dist_params`` gives the Gaussian mean before the tanh)
        :param observations: the batch's states s_t (as the actor sees them)
        :param next_observations: the batch's s_{t+1}
        :param mean_actions: the actor's Gaussian mean at ``observations``, already computed by the caller
        :param space: the observation space (the noise's scale per key)
        """
        if not self.active:
            return 0.0, {}
        actions = th.tanh(mean_actions)
        total: th.Tensor | float = 0.0
        records: Dict[str, float] = {}
        if self.temporal > 0:
            next_actions = th.tanh(actor.get_action_dist_params(next_observations)[0])
            temporal = th.linalg.vector_norm(actions - next_actions, dim=-1).mean()
            total = total + self.temporal * temporal
            records["temporal_smoothness_loss"] = temporal.item()
        if self.spatial > 0:
            nearby = perturbed_observations(observations, space, self.noise_std)
            nearby_actions = th.tanh(actor.get_action_dist_params(nearby)[0])
            spatial = th.linalg.vector_norm(actions - nearby_actions, dim=-1).mean()
            total = total + self.spatial * spatial
            records["spatial_smoothness_loss"] = spatial.item()
        return total, records
