"""CAPSSAC: SB3's SAC whose actor is also asked for smooth actions (CAPS, :mod:`sb3_slgail.common.smoothness`)."""

from __future__ import annotations

from typing import Any, Dict, Tuple, Union

import torch as th
from stable_baselines3.common.type_aliases import GymEnv, ReplayBufferSamples
from stable_baselines3.sac.policies import SACPolicy

from sb3_slgail.common.sac_base import SACBase
from sb3_slgail.common.smoothness import ActionSmoothness

__all__ = ["CAPSSAC"]


class CAPSSAC(SACBase):
    """SAC with CAPS regularisation (Conditioning for Action Policy Smoothness; Mysore et al. 2021, ICRA,
    arXiv:2012.06644): the actor's loss of SB3's SAC plus

    ``λ_T · mean ‖μ(s_t) − μ(s_{t+1})‖₂ + λ_S · mean ‖μ(s) − μ(s̃)‖₂``,  ``s̃ ~ N(s, σ²)``,

    on the deterministic action μ (the squashed Gaussian mean) over the replay batch: consecutive actions close
    to each other and a policy that is a smooth function of the state, against the bang-bang chatter SAC learns
    on control tasks with saturated actuators. With both weights 0 it is SB3's SAC
    (:class:`~sb3_slgail.common.sac_base.SACBase`).

    :param policy: The policy model to use (``"MlpPolicy"``, ``"CnnPolicy"``, ``"MultiInputPolicy"``)
    :param env: The environment to learn from (if registered in Gym, can be str)
    :param temporal_smoothness: λ_T, the weight of the temporal term (0: none). The weights act against the critic's
        pull on the action, ‖∂Q/∂a‖: well above it early in training, the smoothest policy, a constant one, wins
    :param spatial_smoothness: λ_S, the weight of the spatial term (0: none)
    :param smoothness_noise_std: σ of the nearby states s̃, in the units the actor sees (normalised ones under
        ``VecNormalize``; for pixel observations a share of their 0–255 range)
    :param kwargs: every other argument of :class:`~sb3_slgail.common.sac_base.SACBase` (SB3's SAC's, plus
        ``qf_learning_rate``, ``ent_coef_learning_rate``, ``critic_warmup_steps``, ``actor_update`` and
        ``advantage_temperature``)
    """

    def __init__(
        self,
        policy: Union[str, type[SACPolicy]],
        env: Union[GymEnv, str],
        temporal_smoothness: float = 0.1,
        spatial_smoothness: float = 0.1,
        smoothness_noise_std: float = 0.05,
        _init_setup_model: bool = True,
        **kwargs: Any,
    ):
        ActionSmoothness(temporal_smoothness, spatial_smoothness, smoothness_noise_std)  # refuse bad values first
        super().__init__(policy, env, _init_setup_model=False, **kwargs)
        self.temporal_smoothness = float(temporal_smoothness)
        self.spatial_smoothness = float(spatial_smoothness)
        self.smoothness_noise_std = float(smoothness_noise_std)
        if _init_setup_model:
            self._setup_model()

    def _setup_model(self) -> None:
        self.smoothness = ActionSmoothness(self.temporal_smoothness, self.spatial_smoothness, self.smoothness_noise_std)
        super()._setup_model()

    def _action_smoothness(self, batch: ReplayBufferSamples, mean_actions: th.Tensor) -> Tuple[th.Tensor | float, Dict[str, float]]:
        return self.smoothness.loss(self.actor, batch.observations, batch.next_observations, mean_actions,
                                    self.observation_space)

    def _excluded_save_params(self) -> list[str]:
        return super()._excluded_save_params() + ["smoothness"]  # rebuilt from the three numbers on load
