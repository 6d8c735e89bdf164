"""Layer normalisation in the twin critics (RLPD, Ball et al. 2023, §3.2), and SAC policies that offer it.

A critic trained beside a fixed set of demonstrations, or a behaviour-cloned actor, is asked for ∂Q/∂a at actions
it has never seen; a LayerNorm after each hidden linear layer bounds how far ``Q`` can extrapolate there (Ball et
al. 2023: the norm of the last hidden layer's output, so ``|Q|``, is bounded by its weights). With
``layer_norm=True`` in ``policy_kwargs`` (the name SBX's SAC policies use), every Q network of the critic and of its
target is ``Linear → LayerNorm → activation`` per hidden layer, then the output ``Linear``; the actor is unchanged.
"""

from __future__ import annotations

from typing import Any, Dict, Optional

from stable_baselines3.common.policies import ContinuousCritic
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.sac.policies import CnnPolicy as SB3CnnPolicy
from stable_baselines3.sac.policies import MlpPolicy as SB3MlpPolicy
from stable_baselines3.sac.policies import MultiInputPolicy as SB3MultiInputPolicy
from torch import nn

__all__ = ["CnnPolicy", "MlpPolicy", "MultiInputPolicy", "add_layer_norm", "check_layer_norm"]


def check_layer_norm(layer_norm: Any) -> None:
    """``layer_norm`` (a policy argument) must be a bool."""
    if not isinstance(layer_norm, bool):
        raise ValueError(f"layer_norm must be True or False, got {layer_norm!r}")


def _layer_normed(q_net: nn.Sequential) -> nn.Sequential:
    """``q_net`` with a LayerNorm after every linear layer but the output one (the same linear modules)."""
    linears = [module for module in q_net if isinstance(module, nn.Linear)]
    if not linears:
        raise ValueError(f"a critic's Q network must contain linear layers, got {q_net}")
    if any(isinstance(module, nn.LayerNorm) for module in q_net):
        raise ValueError("the critic's Q networks already hold LayerNorm layers")
    layers = []
    for module in q_net:
        layers.append(module)
        if isinstance(module, nn.Linear) and module is not linears[-1]:
            layers.append(nn.LayerNorm(module.out_features))
    return nn.Sequential(*layers)


def add_layer_norm(critic: ContinuousCritic) -> ContinuousCritic:
    """Put a LayerNorm after each hidden linear layer of every Q network of ``critic`` (in place; returned).

    Works for SB3's ``ContinuousCritic`` and its subclasses that keep their Q networks in ``q_networks`` registered
    as ``qf0``, ``qf1``, … (SB3's layout; RecurrentSAC's sequence and recurrent critics).
    """
    device = next(critic.parameters()).device
    for index, q_net in enumerate(critic.q_networks):
        normed = _layer_normed(q_net).to(device)
        critic.add_module(f"qf{index}", normed)  # replaces the registered module of the same name
        critic.q_networks[index] = normed
    return critic


class _LayerNormCriticMixin:
    """Adds ``layer_norm`` to an SB3 SAC policy (before it in the bases): the critic's Q networks normalised."""

    def __init__(self, *args: Any, layer_norm: bool = False, **kwargs: Any):
        check_layer_norm(layer_norm)
        self.layer_norm = layer_norm  # read by make_critic, which the parent's __init__ calls
        super().__init__(*args, **kwargs)

    def make_critic(self, features_extractor: Optional[BaseFeaturesExtractor] = None) -> ContinuousCritic:
        critic = super().make_critic(features_extractor)  # type: ignore[misc]
        return add_layer_norm(critic) if self.layer_norm else critic

    def _get_constructor_parameters(self) -> Dict[str, Any]:
        data = super()._get_constructor_parameters()  # type: ignore[misc]
        data["layer_norm"] = self.layer_norm
        return data


class MlpPolicy(_LayerNormCriticMixin, SB3MlpPolicy):
    """SB3's SAC ``MlpPolicy`` with one more argument (every other is SB3's).

    :param layer_norm: a LayerNorm after each hidden linear layer of the critics (RLPD); False (default): SB3's
    """


class CnnPolicy(_LayerNormCriticMixin, SB3CnnPolicy):
    """SB3's SAC ``CnnPolicy`` with one more argument (every other is SB3's).

    :param layer_norm: a LayerNorm after each hidden linear layer of the critics (RLPD); False (default): SB3's
    """


class MultiInputPolicy(_LayerNormCriticMixin, SB3MultiInputPolicy):
    """SB3's SAC ``MultiInputPolicy`` with one more argument (every other is SB3's).

    :param layer_norm: a LayerNorm after each hidden linear layer of the critics (RLPD); False (default): SB3's
    """
