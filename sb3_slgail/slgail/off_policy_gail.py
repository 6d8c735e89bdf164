"""What turns an off-policy SAC into off-policy GAIL: one implementation for SLGAIL and SACGAIL."""

from __future__ import annotations

import os
from collections import defaultdict
from typing import Any, Sequence

import numpy as np
import torch as th
from gymnasium import spaces

try:
    from imitation.rewards.reward_nets import BasicRewardNet, RewardNet
except ModuleNotFoundError as exc:  # pip cannot install imitation 1.0.1 with its stale pins beside SB3 2.9
    if exc.name != "imitation":
        raise
    raise ModuleNotFoundError(
        "sb3-slgail needs imitation 1.0.1, installed without its stale pins: pip install --no-deps imitation==1.0.1 "
        "(README, 'Install as a library')", name="imitation"
    ) from exc

from sb3_slgail.behavior_cloning import cloning_error
from sb3_slgail.common.checks import check_fraction, check_weight
from sb3_slgail.common.recurrent_types import RecurrentStates
from sb3_slgail.demonstrations import (
    DemonstrationError,
    demonstration_meta,
    flatten_transitions,
    load_demonstrations,
    recorded_reward_mismatch,
)
from sb3_slgail.recurrent_sac.policies import LstmActor, LstmCritic
from sb3_slgail.recurrent_sac.recurrent_sac import masked_mean
from sb3_slgail.slgail.adversarial import AdversarialReward, ExpertBatch

__all__ = ["AdversarialImitationMixin", "DEFAULT_REWARD_NET_KWARGS"]

DEFAULT_REWARD_NET_KWARGS: dict[str, Any] = {"hid_sizes": (256,)}
"""The paper's discriminator: one fully connected hidden layer, then the output (§3.3)."""


def _appended(batch: Any, rows: dict[str, th.Tensor | None]) -> Any:
    """``batch`` (a named tuple of tensors) with ``rows`` appended to its fields along the first dimension, in each
    field's dtype; a field given as ``None`` stays ``None``."""
    return batch._replace(**{key: None if value is None else th.cat([getattr(batch, key), value.to(getattr(batch, key).dtype)])
                             for key, value in rows.items()})


class AdversarialImitationMixin:
    """Placed before a :class:`~sb3_slgail.common.sac_base.SACBase` class (``class SACGAIL(AdversarialImitationMixin, SACBase)``).

    It adds the discriminator (:class:`~sb3_slgail.slgail.adversarial.AdversarialReward`) and one step
    to each generator gradient step of ``train``: :meth:`_sample_replay` samples the replay batch,
    trains the discriminator when it is due (every ``disc_train_freq`` generator gradient steps,
    ``n_disc_updates`` updates of ``disc_batch_size`` expert vs replay transitions each), then
    replaces the batch's rewards by the current discriminator's (Discriminator-Actor-Critic, Kostrikov
    et al. 2019: no reward in the buffer is ever stale). With ``env_reward_weight`` w > 0 the batch's
    reward is the hybrid ``r_D(s, a) + w · r_env`` (Zhu et al. 2018, "Reinforcement and Imitation
    Learning for Diverse Visuomotor Skills"): the imitation reward and the env's own task reward as the
    replay batch gives it (scaled by VecNormalize if that normalises rewards); with w = 0 (the default, GAIL proper) the env's reward is never learnt from. When
    the batch is flat transitions of ``disc_batch_size`` rows (SAC's), the first update uses it as
    its generator sample and its forward pass gives the batch's rewards (those of the discriminator
    before that update); a sequence buffer's windows are not reused (the discriminator draws single
    transitions uniformly instead) and are relabelled after the updates.

    With ``expert_batch_fraction`` f > 0, a share f of every generator batch is demonstration steps
    (RLPD's symmetric sampling, Ball et al. 2023, with f = 0.5; DQfD/DDPGfD's demonstrations in the replay,
    Hester et al. 2018, Večerík et al. 2017): the critic then learns the value of the expert's actions
    beside the generator's own, and the actor's gradient is taken on expert states too. These rows get
    the discriminator's reward like the replay's (plus ``w`` times the demonstrations' recorded rewards
    with the hybrid reward); the discriminator itself never sees them as generator samples. The LSTM
    generator gets whole windows of ``sequence_length`` steps of one demonstration episode each,
    entering them with its state warmed from zeros on up to ``sequence_length`` steps before the window
    (the replay windows' ``burn_in`` when they start from zeros instead of stored states).

    The discriminator and its optimiser are saved with the model; a demonstration *path* is saved
    too and re-read on ``load``, a sequence of trajectories is not (pass ``demonstrations=`` to
    ``load`` to resume training). A ``reward_net`` instance is not pickled into the zip either (its
    weights are): pass ``reward_net=`` to ``load`` when its class needs constructor arguments.
    """

    def __init__(
        self,
        policy: str | type,
        env: Any,
        demonstrations: str | os.PathLike | Sequence | None = None,
        reward_net: RewardNet | None = None,
        reward_net_class: type[RewardNet] = BasicRewardNet,
        reward_net_kwargs: dict[str, Any] | None = None,
        disc_learning_rate: float = 1e-3,
        disc_batch_size: int = 256,
        n_disc_updates: int = 1,
        disc_train_freq: int = 1,
        gradient_penalty: float = 0.0,
        reward_form: str = "logit",
        env_reward_weight: float = 0.0,
        bc_weight: float = 0.0,
        replay_bc_weight: float = 0.0,
        expert_batch_fraction: float = 0.0,
        _init_setup_model: bool = True,
        **kwargs: Any,
    ):
        if disc_batch_size < 1:
            raise ValueError(f"disc_batch_size must be >= 1, got {disc_batch_size}")
        if n_disc_updates < 0:
            raise ValueError(f"n_disc_updates must be >= 0, got {n_disc_updates}")
        if disc_train_freq < 1:
            raise ValueError(f"disc_train_freq must be >= 1 (generator gradient steps), got {disc_train_freq}")
        check_weight("env_reward_weight", env_reward_weight, "the discriminator's reward alone")
        check_weight("bc_weight", bc_weight, "no behaviour-cloning term")
        check_weight("replay_bc_weight", replay_bc_weight, "no replay behaviour-cloning term")
        check_fraction("expert_batch_fraction", expert_batch_fraction)
        if reward_net is not None and not isinstance(reward_net, RewardNet):
            raise ValueError(f"reward_net must be an imitation RewardNet instance, got {type(reward_net).__name__}")
        if reward_net is not None:
            reward_net_class = type(reward_net)
        if not (isinstance(reward_net_class, type) and issubclass(reward_net_class, RewardNet)):
            raise ValueError(f"reward_net_class must be a subclass of imitation's RewardNet, got {reward_net_class!r}")
        self.demonstrations = str(demonstrations) if isinstance(demonstrations, os.PathLike) else demonstrations
        self.reward_net = reward_net
        self.reward_net_class = reward_net_class
        self.reward_net_kwargs = dict(DEFAULT_REWARD_NET_KWARGS if reward_net_kwargs is None else reward_net_kwargs)
        self.disc_learning_rate = float(disc_learning_rate)
        self.disc_batch_size = int(disc_batch_size)
        self.n_disc_updates = int(n_disc_updates)
        self.disc_train_freq = int(disc_train_freq)
        self.gradient_penalty = float(gradient_penalty)
        self.reward_form = reward_form
        self.env_reward_weight = float(env_reward_weight)
        self.bc_weight = float(bc_weight)
        self.replay_bc_weight = float(replay_bc_weight)
        self.expert_batch_fraction = float(expert_batch_fraction)
        self._replay_batch: Any = None  # the batch of the current gradient step (for the replay BC term)
        self._bc_expert: dict[str, np.ndarray] | None = None  # the demonstration episodes' starts and lengths
        self._gen_steps_since_disc = 0
        self._disc_stats: dict[str, list[float]] = defaultdict(list)
        super().__init__(policy, env, _init_setup_model=_init_setup_model, **kwargs)  # type: ignore[call-arg]
        if _init_setup_model:
            self._expert_batch_rows(self.batch_size)  # a fraction that leaves no expert or no replay rows fails here
        if _init_setup_model and self.demonstrations is not None:
            self._load_expert()

    # ---------------------------------------------------------------- set-up
    def _setup_model(self) -> None:
        if not isinstance(self.observation_space, spaces.Box):
            raise ValueError(f"{type(self).__name__}'s discriminator (an imitation RewardNet) takes Box observations (vectors, "
                             f"matrices, images), not {type(self.observation_space).__name__}: flatten Dict observations "
                             "with gymnasium.wrappers.FlattenObservation")
        super()._setup_model()  # type: ignore[misc]
        net = self.reward_net
        if net is None:
            net = self.reward_net_class(self.observation_space, self.action_space, **self.reward_net_kwargs)
        elif net.observation_space != self.observation_space or net.action_space != self.action_space:
            raise ValueError(f"reward_net was built for observation space {net.observation_space} and action space "
                             f"{net.action_space}; the env has {self.observation_space} and {self.action_space}")
        self.adversarial = AdversarialReward(
            net, expert=None, learning_rate=self.disc_learning_rate, batch_size=self.disc_batch_size,
            reward_form=self.reward_form, gradient_penalty=self.gradient_penalty,
            normalize_obs=self._normalize_expert_obs, device=self.device, seed=self.seed,
        )
        self.adversarial.check_loss = self._check_finite

    def _load_expert(self) -> None:
        """Read and validate the demonstrations against the env's spaces (clear errors, before training)."""
        if self.demonstrations is None:
            raise DemonstrationError(f"{type(self).__name__} needs demonstrations=... (a folder or a sequence of Trajectory)")
        trajectories = load_demonstrations(self.demonstrations, self._spaces_holder(), transpose_images=True)
        flat = flatten_transitions(trajectories)
        low, high = self.action_space.low, self.action_space.high
        scaled = self.policy.scale_action(np.clip(flat["acts"], low, high))
        flat["acts"] = scaled.reshape(len(scaled), -1).astype(np.float32)  # (N, action_dim), as SB3's buffers store them
        hybrid_demonstration_rows = bool(self.expert_batch_fraction and self.env_reward_weight)
        if all(getattr(t, "rews", None) is not None for t in trajectories):
            flat["rews"] = np.concatenate([np.asarray(t.rews, dtype=np.float32) for t in trajectories])
        elif hybrid_demonstration_rows:
            raise DemonstrationError(
                "expert_batch_fraction with env_reward_weight > 0 gives demonstration steps the hybrid reward, which "
                "needs their recorded env rewards: these demonstrations have none (record them as TrajectoryWithRew)")
        if hybrid_demonstration_rows:
            mismatch = recorded_reward_mismatch(demonstration_meta(self.demonstrations), self.env)
            if mismatch:
                options = ", ".join(f"{key}={recorded!r} (the env's: {current!r})"
                                    for key, (recorded, current) in mismatch.items())
                raise DemonstrationError(
                    f"expert_batch_fraction with env_reward_weight > 0 adds the demonstrations' recorded env rewards "
                    f"to the replay's, but they were recorded with {options}: record the demonstrations with the "
                    "training env's reward, or train with theirs")
        self.adversarial.expert = flat
        lengths = np.array([len(t.acts) for t in trajectories])
        self._bc_expert = {"starts": np.cumsum(lengths) - lengths, "lengths": lengths}
        if self.expert_batch_fraction and isinstance(self.actor, LstmActor) and lengths.max() < self.sequence_length:
            raise DemonstrationError(
                f"expert_batch_fraction takes windows of sequence_length ({self.sequence_length}) steps of one "
                f"demonstration episode, but the longest episode has {lengths.max()} steps")

    def _spaces_holder(self) -> Any:
        class _Spaces:
            observation_space = self.observation_space
            action_space = self.action_space

        return _Spaces()

    def _normalize_expert_obs(self, obs: np.ndarray) -> np.ndarray:
        vec_normalize = getattr(self, "_vec_normalize_env", None)
        return obs if vec_normalize is None else vec_normalize.normalize_obs(obs)

    def _setup_learn(self, *args: Any, **kwargs: Any):
        if self.adversarial.expert is None:
            self._load_expert()
        return super()._setup_learn(*args, **kwargs)  # type: ignore[misc]

    # ---------------------------------------------------------------- the adversarial step of train()
    def _sample_replay(self, batch_size: int) -> Any:
        """The batch of one generator gradient step, with rewards from the current discriminator.

        1. sample the replay batch (the generator's own sampling);
        2. when the discriminator is due (:meth:`_disc_update_due`), train it: ``n_disc_updates``
           updates on ``disc_batch_size`` expert vs replay transitions; the first one uses this very
           batch as its generator sample when it is flat and of that size (:meth:`_as_generator_batch`),
           and then also gives the batch's rewards from its forward pass, before the update;
        3. relabel: the batch's rewards are the discriminator's surrogate reward, plus ``env_reward_weight``
           times the env's stored reward (with the default weight 0 the env's are dropped);
        4. with ``expert_batch_fraction``, append that share of demonstration steps, relabelled the same way
           (:meth:`_with_expert_rows`); steps 1–3 then work on the rest of ``batch_size``.
        """
        n_expert = self._expert_batch_rows(batch_size)
        batch = super()._sample_replay(batch_size - n_expert)  # type: ignore[misc]
        rewards = self._train_discriminator(batch) if self._disc_update_due() else None
        if rewards is None:
            rewards = self.adversarial.rewards(batch.observations, batch.actions, batch.next_observations, batch.dones)
        self._check_finite("discriminator reward", rewards)
        rewards = rewards.reshape(batch.rewards.shape).to(batch.rewards.dtype)
        if self.env_reward_weight:
            rewards = rewards + self.env_reward_weight * batch.rewards
        batch = batch._replace(rewards=rewards)
        if n_expert:
            batch = self._with_expert_rows(batch, n_expert)
        self._replay_batch = batch if self.replay_bc_weight else None
        return batch

    # ---------------------------------------------------------------- demonstrations in the generator's batch
    def _expert_batch_rows(self, batch_size: int) -> int:
        """How many of a gradient step's ``batch_size`` transitions are demonstration steps (whole windows for
        the LSTM generator); 0 without ``expert_batch_fraction``."""
        if not self.expert_batch_fraction:
            return 0
        unit = self.sequence_length if isinstance(self.actor, LstmActor) else 1
        n_units = batch_size // unit
        n_expert = int(round(self.expert_batch_fraction * n_units))
        if not 0 < n_expert < n_units:
            what = f"{n_units} windows of {unit} steps" if unit > 1 else f"{n_units} transitions"
            raise ValueError(f"expert_batch_fraction {self.expert_batch_fraction} of a batch of {what} leaves "
                             f"{n_expert} demonstration and {n_units - n_expert} replay ones: both must be >= 1")
        return n_expert * unit

    def _with_expert_rows(self, batch: Any, n: int) -> Any:
        """``batch`` with ``n`` demonstration steps appended (``n // sequence_length`` windows for the LSTM
        generator), normalised like the replay's and rewarded by the current discriminator.

        Their ``dones`` are the demonstrations' terminal flags: false at a time-limit cut for demonstrations
        recorded by :func:`~sb3_slgail.demonstrations.collect_demonstrations`, so such a last step bootstraps as the
        replay's truncations do (sets recorded with imitation's ``rollout`` alone mark every episode end terminal)."""
        if self._bc_expert is None:
            self._load_expert()
        expert = self.adversarial.expert
        assert expert is not None
        if isinstance(self.actor, LstmActor):
            return self._with_expert_windows(batch, n // self.sequence_length)
        rows = self.adversarial.rng.integers(0, len(expert["acts"]), size=n)
        obs, acts, next_obs, dones = self._expert_steps(rows)
        extra = {"observations": obs, "actions": acts, "next_observations": next_obs,
                 "dones": dones.reshape(-1, 1), "rewards": self._expert_rewards(rows, obs, acts, next_obs, dones).reshape(-1, 1)}
        if getattr(batch, "discounts", None) is not None:  # n-step replay: a demonstration row is one step
            extra["discounts"] = th.full((n, 1), self.gamma, dtype=batch.discounts.dtype, device=self.device)
        return _appended(batch, extra)

    def _with_expert_windows(self, batch: Any, n_windows: int) -> Any:
        """The LSTM generator's windows of :meth:`_with_expert_rows`: ``n_windows`` windows of
        ``sequence_length`` steps inside one demonstration episode each. With stored states the replay
        windows enter with, a demonstration window enters with the actor's (and a recurrent critic's)
        state warmed from zeros on up to ``sequence_length`` steps before it; with windows from zeros it
        gets up to ``burn_in`` of those steps as its burn-in, like the replay's."""
        starts, burn = self._expert_windows(n_windows, self.sequence_length)
        rows = starts[:, None] + np.arange(self.sequence_length)
        obs, acts, next_obs, dones = self._expert_steps(rows)
        rewards = self._expert_rewards(rows, obs, acts, next_obs, dones)
        burn_in = batch.burn_in_observations.shape[1]
        if batch.hidden_states is None:
            lengths = np.minimum(burn, burn_in)
            burn_in_obs = self._expert_prefix(starts, lengths, burn_in)
            hidden_states = None
        else:
            lengths = np.zeros(n_windows, dtype=np.int64)
            burn_in_obs = th.zeros((n_windows, burn_in, *obs.shape[2:]), device=self.device)
            k = batch.hidden_states.shape[1]  # 2: the actor's (h, c); 4: a recurrent critic's too
            if k == 4 and not isinstance(self.critic, LstmCritic):
                raise ValueError("the replay buffer stores critic states, but the policy's critic is not recurrent")
            hidden_states = self._warmed_expert_states(starts, burn, with_critic=k == 4).pack()
        parts = {
            "observations": obs, "actions": acts, "next_observations": next_obs, "dones": dones, "rewards": rewards,
            "mask": th.ones_like(dones), "burn_in_observations": burn_in_obs,
            "burn_in_lengths": th.as_tensor(lengths, device=self.device), "hidden_states": hidden_states,
        }
        return _appended(batch, parts)

    def _warmed_expert_states(self, starts: np.ndarray, burn: np.ndarray, with_critic: bool = False) -> RecurrentStates:
        """The actor's (and, ``with_critic``, the recurrent critic's) state after the ``burn[i]`` demonstration steps
        before ``starts[i]``, from zeros."""
        prefix = self._expert_prefix(starts, burn, max(1, int(burn.max())))
        lengths = th.as_tensor(burn, device=self.device)
        seeds = self.policy.initial_state(len(starts))
        actor = self.actor.warm_up(prefix, lengths, seeds.actor)
        critic = self.critic.warm_up(prefix, lengths, seeds.critic) if with_critic else None
        return RecurrentStates(actor, critic)

    def _expert_windows(self, n_windows: int, length: int) -> tuple[np.ndarray, np.ndarray]:
        """Flat start rows of ``n_windows`` windows of ``length`` steps, each inside one demonstration episode
        (uniform over all such windows), and how many steps of its episode precede each, capped at ``length``."""
        assert self._bc_expert is not None
        lengths, episode_starts = self._bc_expert["lengths"], self._bc_expert["starts"]
        counts = np.where(lengths >= length, lengths - length + 1, 0)
        ends = np.cumsum(counts)
        assert ends[-1] > 0, "windows longer than every demonstration episode (refused by _load_expert)"
        picks = self.adversarial.rng.integers(0, ends[-1], size=n_windows)
        episode = np.searchsorted(ends, picks, side="right")
        offset = picks - (ends - counts)[episode]
        return episode_starts[episode] + offset, np.minimum(offset, length)

    def _expert_prefix(self, starts: np.ndarray, lengths: np.ndarray, width: int) -> th.Tensor:
        """``(n, width, *obs_shape)``: the ``lengths[i]`` normalised demonstration observations just before
        ``starts[i]``, left-aligned, zeros after them."""
        assert self.adversarial.expert is not None
        obs = self.adversarial.expert["obs"]
        steps = np.arange(width)
        rows = np.clip(starts[:, None] - lengths[:, None] + steps, 0, None)
        valid = steps < lengths[:, None]
        prefix = self._normalized_expert_obs(obs[rows]) * valid.reshape(*valid.shape, *([1] * (obs.ndim - 1)))
        return th.as_tensor(np.asarray(prefix, dtype=np.float32), device=self.device)

    def _expert_steps(self, rows: np.ndarray) -> tuple[th.Tensor, th.Tensor, th.Tensor, th.Tensor]:
        """Normalised observations, scaled actions, next observations and terminal flags of demonstration rows
        (any index shape)."""
        expert = self.adversarial.expert
        assert expert is not None
        as_t = lambda a: th.as_tensor(np.asarray(a, dtype=np.float32), device=self.device)  # noqa: E731
        return (as_t(self._normalized_expert_obs(expert["obs"][rows])), as_t(expert["acts"][rows]),
                as_t(self._normalized_expert_obs(expert["next_obs"][rows])), as_t(expert["dones"][rows]))

    def _normalized_expert_obs(self, obs: np.ndarray) -> np.ndarray:
        """Demonstration observations ``(*lead, *obs_shape)`` normalised like the generator's (any leading shape)."""
        shape = self.observation_space.shape
        lead = obs.shape[: obs.ndim - len(shape)]
        return self._normalize_expert_obs(obs.reshape(-1, *shape)).reshape(*lead, *shape)

    def _expert_rewards(self, rows: np.ndarray, obs: th.Tensor, acts: th.Tensor, next_obs: th.Tensor,
                        dones: th.Tensor) -> th.Tensor:
        """The reward the replay's rows get, for demonstration rows: the discriminator's, plus ``w`` times the
        recorded env reward (scaled as the replay's when VecNormalize normalises rewards)."""
        rewards = self.adversarial.rewards(obs, acts, next_obs, dones)
        self._check_finite("discriminator reward", rewards)
        if self.env_reward_weight:
            env_rewards = self.adversarial.expert["rews"][rows]  # type: ignore[index]
            vec_normalize = getattr(self, "_vec_normalize_env", None)
            if vec_normalize is not None:
                env_rewards = vec_normalize.normalize_reward(env_rewards)
            rewards = rewards + self.env_reward_weight * th.as_tensor(np.asarray(env_rewards, dtype=np.float32), device=self.device)
        return rewards

    def _train_discriminator(self, batch: Any) -> th.Tensor | None:
        """``n_disc_updates`` discriminator updates; the rewards of ``batch`` if the first update used it."""
        rewards = None
        shared = self._as_generator_batch(batch)
        for i in range(self.n_disc_updates):
            if i == 0 and shared is not None:
                stats, rewards = self.adversarial.update_with_rewards(shared)
            else:
                stats = self.adversarial.update(self._generator_batch(self.disc_batch_size))
            for key, value in stats.items():
                self._disc_stats[key].append(value)
        return rewards

    def _disc_update_due(self) -> bool:
        """Count one generator gradient step; ``True`` every ``disc_train_freq``-th."""
        self._gen_steps_since_disc += 1
        if self._gen_steps_since_disc < self.disc_train_freq:
            return False
        self._gen_steps_since_disc = 0
        return True

    def _as_generator_batch(self, batch: Any) -> ExpertBatch | None:
        """The sampled batch as the discriminator's generator sample, if it is one (flat, right size)."""
        if not isinstance(batch.observations, th.Tensor) or batch.actions.ndim != 2:
            return None  # windows of a sequence buffer ((n, T, action_dim) actions), or dict observations
        if len(batch.actions) != self.disc_batch_size:
            return None
        return ExpertBatch(batch.observations, batch.actions, batch.next_observations, batch.dones.reshape(-1))

    def _generator_batch(self, n: int) -> ExpertBatch:
        """``n`` generator transitions from the replay buffer, flat, as the discriminator sees them.

        A sequence buffer gives single transitions drawn uniformly (``sample_transitions``), not windows:
        the discriminator scores transitions one at a time, and windows would cost their bookkeeping
        (episode cuts, stored states, burn-in) for nothing and over-weight no step.
        """
        sample = getattr(self.replay_buffer, "sample_transitions", None) or self.replay_buffer.sample
        batch = sample(n, env=self._vec_normalize_env)
        return ExpertBatch(batch.observations, batch.actions, batch.next_observations, batch.dones.reshape(-1))

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        self._disc_stats = defaultdict(list)
        super().train(gradient_steps, batch_size)  # type: ignore[misc]
        for key, values in self._disc_stats.items():
            self.logger.record(key, float(np.mean(values)))

    # ---------------------------------------------------------------- the behaviour-cloning term
    def _actor_regularization(self, q_values: th.Tensor, mask: th.Tensor | None = None) -> th.Tensor | float:
        """``mean|Q| · (bc_weight · BC + replay_bc_weight · BC_replay)`` added to the generator's actor loss (0 with
        the default weights); ``q_values``: the actor's ``min_k Q_k(s, π(s))`` on the batch (``mask``: its valid
        steps).

        BC is the mean squared error between the actor's squashed mean action and the expert's on a batch of
        demonstrations (:meth:`_bc_loss`), BC_replay the same against the replay batch's own actions
        (:meth:`_replay_bc_loss`); scaling by the batch's mean ``|Q|`` makes the weights independent of the
        reward's scale, as TD3+BC's normalisation (Fujimoto & Gu 2021: their α = 2.5 is a weight of 0.4).
        GAIL with a BC term: Jena et al. 2020, "Augmenting GAIL with BC for sample efficient imitation learning".
        """
        if not (self.bc_weight or self.replay_bc_weight):
            return 0.0
        q_magnitude = q_values.detach().abs()
        q_scale = q_magnitude.mean() if mask is None else masked_mean(q_magnitude, mask)
        term: th.Tensor | float = 0.0
        if self.bc_weight:
            bc_loss = self._bc_loss()
            self._disc_stats["train/bc_loss"].append(bc_loss.item())
            term = term + self.bc_weight * bc_loss
        if self.replay_bc_weight:
            replay_bc_loss = self._replay_bc_loss()
            self._disc_stats["train/replay_bc_loss"].append(replay_bc_loss.item())
            term = term + self.replay_bc_weight * replay_bc_loss
        return q_scale * term

    def _replay_bc_loss(self) -> th.Tensor:
        """Behaviour-cloning error of the actor on the current replay batch's own actions: TD3+BC's term
        (Fujimoto & Gu 2021) on the generator's buffer, which keeps the actor among the actions its critic was
        trained on (windows from their stored or burnt-in states for the LSTM actor, padding excluded)."""
        batch = self._replay_batch
        if batch is None:
            raise RuntimeError("the replay behaviour-cloning term needs the gradient step's batch (_sample_replay)")
        if not isinstance(self.actor, LstmActor):
            return cloning_error(self.actor, batch.observations, batch.actions).mean()
        states = self._window_states(batch).actor
        return masked_mean(cloning_error(self.actor, batch.observations, batch.actions, states), batch.mask)

    def _bc_loss(self) -> th.Tensor:
        """Behaviour-cloning error of the actor on ``batch_size`` demonstration steps.

        A feed-forward actor reads single transitions; the LSTM actor reads ``batch_size // sequence_length``
        windows of ``sequence_length`` steps of one demonstration episode each, its state warmed from the zero
        state on up to ``sequence_length`` steps before the window (from the episode's start when it is
        nearer): the actor's training windows' burn-in.
        """
        if self._bc_expert is None:
            self._load_expert()
        assert self._bc_expert is not None and self.adversarial.expert is not None
        if not isinstance(self.actor, LstmActor):
            rows = self.adversarial.rng.integers(0, len(self.adversarial.expert["acts"]), size=self.batch_size)
            obs, acts, _, _ = self._expert_steps(rows)
            return cloning_error(self.actor, obs, acts).mean()
        length = int(min(self.sequence_length, self._bc_expert["lengths"].max()))
        n_windows = max(1, self.batch_size // self.sequence_length)
        starts, burn = self._expert_windows(n_windows, length)
        obs, acts, _, _ = self._expert_steps(starts[:, None] + np.arange(length))
        return cloning_error(self.actor, obs, acts, self._warmed_expert_states(starts, burn).actor).mean()

    # ---------------------------------------------------------------- persistence
    def _excluded_save_params(self) -> list[str]:
        excluded = super()._excluded_save_params() + [  # type: ignore[misc]
            "adversarial", "_disc_stats", "reward_net", "_bc_expert", "_replay_batch"]
        if not isinstance(self.demonstrations, str):
            excluded.append("demonstrations")  # trajectories in memory are not copied into the zip
        return excluded

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        state_dicts, variables = super()._get_torch_save_params()  # type: ignore[misc]
        return state_dicts + ["adversarial.reward_net", "adversarial.optimizer"], variables

    def set_demonstrations(self, demonstrations: str | os.PathLike | Sequence) -> None:
        """Replace the demonstrations (e.g. after ``load`` of a model trained from in-memory trajectories)."""
        self.demonstrations = str(demonstrations) if isinstance(demonstrations, os.PathLike) else demonstrations
        self._load_expert()

    def discriminator_logits(self, obs: np.ndarray, actions: np.ndarray, next_obs: np.ndarray | None = None,
                             dones: np.ndarray | None = None, vec_normalize: Any | None = None) -> np.ndarray:
        """Logits f(s, a, s', done) for env-scale actions and raw observations (normalised like training).

        ``next_obs`` and ``dones`` matter only to reward nets that use them (e.g. imitation's
        ``BasicShapedRewardNet``, whose potential shaping reads s'); such a net needs ``next_obs``.
        ``vec_normalize``: the training's ``VecNormalize`` statistics, for a model loaded without its
        env (a saved ``vecnormalize.pkl``); by default the model's own env's, if it has one.
        """
        uses_next = getattr(self.adversarial.reward_net, "use_next_state", False) or hasattr(self.adversarial.reward_net, "potential")
        if next_obs is None and uses_next:
            raise ValueError(f"{type(self.adversarial.reward_net).__name__} reads the next observation: pass next_obs")
        if vec_normalize is not None and not hasattr(vec_normalize, "normalize_obs"):
            raise ValueError(f"vec_normalize must be VecNormalize statistics, got {type(vec_normalize).__name__}")
        normalize = self._normalize_expert_obs if vec_normalize is None else vec_normalize.normalize_obs
        obs = normalize(np.asarray(obs, dtype=np.float32))
        next_obs = obs if next_obs is None else normalize(np.asarray(next_obs, dtype=np.float32))
        if next_obs.shape != obs.shape:
            raise ValueError(f"next_obs must have the shape of obs {obs.shape}, got {next_obs.shape}")
        dones = np.zeros(len(obs), dtype=np.float32) if dones is None else np.asarray(dones, dtype=np.float32).reshape(-1)
        if len(dones) != len(obs):
            raise ValueError(f"dones must have one entry per observation ({len(obs)}), got {len(dones)}")
        acts = self.policy.scale_action(np.clip(np.asarray(actions, dtype=np.float32), self.action_space.low, self.action_space.high))
        as_t = lambda a: th.as_tensor(np.asarray(a, dtype=np.float32), device=self.device)  # noqa: E731
        with th.no_grad():
            return self.adversarial.logits(as_t(obs), as_t(acts), as_t(next_obs), as_t(dones)).cpu().numpy()
