"""SACGAIL: off-policy GAIL with SB3's SAC as the generator (the paper's SAC-GAIL baseline)."""

from __future__ import annotations

import os
from typing import Any, Sequence

from imitation.rewards.reward_nets import BasicRewardNet, RewardNet
from stable_baselines3 import SAC
from stable_baselines3.common.buffers import ReplayBuffer

from sb3_slgail.slgail.adversarial import RewardRelabellingMixin
from sb3_slgail.slgail.imitation_mixin import AdversarialImitationMixin

__all__ = ["SACGAIL", "RelabellingReplayBuffer"]


class RelabellingReplayBuffer(RewardRelabellingMixin, ReplayBuffer):
    """SB3's ``ReplayBuffer`` whose sampled rewards come from the current discriminator."""


class SACGAIL(AdversarialImitationMixin, SAC):
    """GAIL with an SAC generator, trained off-policy (Discriminator-Actor-Critic style).

    The generator is SB3's :class:`~stable_baselines3.SAC`; every replay batch is relabelled with the
    current discriminator's reward, which is trained from replay vs expert transitions (see
    :mod:`sb3_slgail.slgail.adversarial`). The env's reward is only logged.

    :param policy: SAC policy (``"MlpPolicy"``, ...)
    :param env: the environment (id, gym env or VecEnv)
    :param demonstrations: expert demonstrations: a folder saved by
        :func:`sb3_slgail.demonstrations.save_demonstrations` or a sequence of imitation ``Trajectory``
    :param reward_net_class: discriminator network, any imitation ``RewardNet`` subclass (``BasicRewardNet``
        by default; ``BasicShapedRewardNet`` for AIRL-style shaping)
    :param reward_net_kwargs: its keyword arguments (default: one hidden layer of 256)
    :param disc_learning_rate: discriminator learning rate (Table A2: 1e-3)
    :param disc_batch_size: expert and generator transitions per discriminator update (each)
    :param n_disc_updates: discriminator updates each time it is trained
    :param disc_train_freq: train the discriminator every this many generator gradient steps
    :param gradient_penalty: weight of the discriminator's gradient penalty (0: none)
    :param reward_form: ``"logit"`` (log D − log(1−D), default), ``"gail"`` (−log(1−D)) or ``"log_d"`` (log D)
    :param replay_buffer_class: must mix in ``RewardRelabellingMixin`` (default ``RelabellingReplayBuffer``)
    :param kwargs: every other argument of :class:`~stable_baselines3.SAC`
    """

    def __init__(
        self,
        policy: str | type,
        env: Any,
        demonstrations: str | os.PathLike | Sequence | None = None,
        reward_net_class: type[RewardNet] = BasicRewardNet,
        reward_net_kwargs: dict[str, Any] | None = None,
        disc_learning_rate: float = 1e-3,
        disc_batch_size: int = 256,
        n_disc_updates: int = 1,
        disc_train_freq: int = 1,
        gradient_penalty: float = 0.0,
        reward_form: str = "logit",
        replay_buffer_class: type | None = None,
        _init_setup_model: bool = True,
        **kwargs: Any,
    ):
        self._init_adversarial(demonstrations, reward_net_class, reward_net_kwargs, disc_learning_rate,
                               disc_batch_size, n_disc_updates, disc_train_freq, gradient_penalty, reward_form)
        super().__init__(policy, env, replay_buffer_class=self._check_buffer_class(replay_buffer_class, RelabellingReplayBuffer),
                         _init_setup_model=_init_setup_model, **kwargs)
        if _init_setup_model and self.demonstrations is not None:
            self._load_expert()
