"""SACGAIL: off-policy GAIL with SB3's SAC as the generator (the paper's SAC-GAIL baseline)."""

from __future__ import annotations

from sb3_slgail.common.sac_base import SACBase
from sb3_slgail.slgail.off_policy_gail import AdversarialImitationMixin

__all__ = ["SACGAIL"]


class SACGAIL(AdversarialImitationMixin, SACBase):
    """GAIL with an SAC generator, trained off-policy (Discriminator-Actor-Critic style).

    The generator is SB3's SAC (:class:`~sb3_slgail.common.sac_base.SACBase`: SB3's update, with its own
    learning rate per optimizer); every replay batch is relabelled with the
    current discriminator's reward, which is trained from replay vs expert transitions (see
    :mod:`sb3_slgail.slgail.adversarial`). The env's reward is only logged.

    :param policy: SAC policy (``"MlpPolicy"``, ...)
    :param env: the environment (id, gym env or VecEnv)
    :param demonstrations: expert demonstrations: a folder saved by
        :func:`sb3_slgail.demonstrations.save_demonstrations` or a sequence of imitation ``Trajectory``
    :param reward_net: the discriminator, an imitation ``RewardNet`` instance for the env's spaces
        (``None``: built from ``reward_net_class`` and ``reward_net_kwargs``)
    :param reward_net_class: discriminator network, any imitation ``RewardNet`` subclass (``BasicRewardNet``
        by default; ``BasicShapedRewardNet`` for AIRL-style shaping)
    :param reward_net_kwargs: its keyword arguments (default: one hidden layer of 256)
    :param disc_learning_rate: discriminator learning rate (Table A2: 1e-3)
    :param disc_batch_size: expert and generator transitions per discriminator update (each)
    :param n_disc_updates: discriminator updates each time it is trained
    :param disc_train_freq: train the discriminator every this many generator gradient steps
    :param gradient_penalty: weight of the discriminator's gradient penalty (0: none)
    :param reward_form: ``"logit"`` (log D − log(1−D), default), ``"gail"`` (−log(1−D)) or ``"log_d"`` (log D)
    :param env_reward_weight: weight w of the env's reward in the hybrid reward ``r_D + w · r_env``
        (Zhu et al. 2018); 0 (default): the discriminator's reward alone, GAIL proper
    :param bc_weight: weight λ of a behaviour-cloning term in the generator's actor loss,
        ``λ · mean|Q| · MSE(tanh μ(s_E), a_E)`` on demonstration steps (scaled by the batch's Q as TD3+BC;
        Jena et al. 2020); 0 (default): none, GAIL proper
    :param replay_bc_weight: weight of the same term against the replay batch's own actions,
        ``λ_R · mean|Q| · MSE(tanh μ(s), a)`` on the generator's batch (TD3+BC's term on the online buffer: the
        actor stays among the actions its critic was trained on, e.g. while fine-tuning a behaviour-cloned
        generator); 0 (default): none
    :param expert_batch_fraction: share f in [0, 1) of every generator batch drawn from the demonstrations
        (RLPD's symmetric sampling, Ball et al. 2023: f = 0.5), rewarded by the discriminator like the
        replay rows (plus ``w`` times their recorded rewards with the hybrid reward); 0 (default): the replay only
    :param kwargs: every other argument of :class:`~sb3_slgail.common.sac_base.SACBase` (SB3's SAC's,
        plus ``qf_learning_rate``, ``ent_coef_learning_rate``, ``critic_warmup_steps``, ``actor_update`` and
        ``advantage_temperature``)
    """
