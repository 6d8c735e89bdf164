"""SLGAIL: off-policy GAIL whose generator is RecurrentSAC (SAC-LSTM), the paper's Algorithm 2."""

from __future__ import annotations

from sb3_slgail.recurrent_sac import RecurrentSAC
from sb3_slgail.slgail.off_policy_gail import AdversarialImitationMixin

__all__ = ["SLGAIL"]


class SLGAIL(AdversarialImitationMixin, RecurrentSAC):
    """SL-GAIL (Hu et al., Biomimetics 2024, Algorithm 2): GAIL with a SAC-LSTM generator, off-policy.

    The generator is :class:`~sb3_slgail.RecurrentSAC` (an LSTM actor over windows of each episode);
    every sampled window's rewards are recomputed by the current discriminator, which is trained from
    replay vs expert transitions (see :mod:`sb3_slgail.slgail.adversarial`). Same adversarial code as
    :class:`~sb3_slgail.SACGAIL`; by default the env's reward is only logged
    (``env_reward_weight``: the hybrid reward).

    :param policy: ``"MlpLstmPolicy"`` (or a subclass of ``MlpLstmPolicy``)
    :param env: the environment (id, gym env or VecEnv)
    :param demonstrations: expert demonstrations: a folder saved by
        :func:`sb3_slgail.demonstrations.save_demonstrations` or a sequence of imitation ``Trajectory``
    :param reward_net: the discriminator, an imitation ``RewardNet`` instance for the env's spaces
        (``None``: built from ``reward_net_class`` and ``reward_net_kwargs``)
    :param reward_net_class: discriminator network, any imitation ``RewardNet`` subclass
    :param reward_net_kwargs: its keyword arguments (default: one hidden layer of 256)
    :param disc_learning_rate: discriminator learning rate (Table A2: 1e-3)
    :param disc_batch_size: transitions per discriminator update (each side); generator transitions are
        drawn one at a time from the sequence buffer (``sample_transitions``), so any size works
    :param n_disc_updates: discriminator updates each time it is trained
    :param disc_train_freq: train the discriminator every this many generator gradient steps
    :param gradient_penalty: weight of the discriminator's gradient penalty (0: none)
    :param reward_form: ``"logit"`` (default), ``"gail"`` or ``"log_d"``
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
        (RLPD's symmetric sampling, Ball et al. 2023: f = 0.5): whole windows of ``sequence_length`` steps of one
        demonstration episode, entered with the actor's state warmed on up to ``sequence_length`` steps before
        them, rewarded by the discriminator like the replay rows (plus ``w`` times their recorded rewards with the hybrid reward); 0 (default): the replay only
    :param kwargs: every other argument of :class:`~sb3_slgail.RecurrentSAC`
    """
