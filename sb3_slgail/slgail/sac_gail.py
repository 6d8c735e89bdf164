"""SACGAIL: off-policy GAIL with SB3's SAC as the generator (the paper's SAC-GAIL baseline)."""

from __future__ import annotations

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
    :param disc_obs_scale: the discriminator's observations: ``"training"`` (as the generator sees them,
        default) or ``"expert"`` (standardised by the demonstrations' per-dimension mean and spread, so
        the gradient penalty's unit is the expert's spread; see :mod:`sb3_slgail.slgail.disc_input`)
    :param replay_buffer_class: must mix in ``RewardRelabellingMixin`` (default ``RelabellingReplayBuffer``)
    :param kwargs: every other argument of :class:`~stable_baselines3.SAC`
    """

    default_replay_buffer_class = RelabellingReplayBuffer
