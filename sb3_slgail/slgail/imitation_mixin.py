"""What turns an SB3 off-policy algorithm into off-policy GAIL: one implementation for SLGAIL and SACGAIL."""

from __future__ import annotations

import os
from collections import defaultdict
from typing import Any, Sequence

import numpy as np
import torch as th

try:
    from imitation.rewards.reward_nets import BasicRewardNet, RewardNet
except ModuleNotFoundError as exc:  # pip cannot install imitation 1.0.1 with its stale pins beside SB3 2.9
    if exc.name != "imitation":
        raise
    raise ModuleNotFoundError(
        "sb3-slgail needs imitation 1.0.1, installed without its stale pins: pip install --no-deps imitation==1.0.1 "
        "(README, 'Install as a library')", name="imitation"
    ) from exc

from sb3_slgail.common.divergence import DivergenceGuardMixin
from sb3_slgail.files import CheckedFilesMixin
from sb3_slgail.slgail.adversarial import AdversarialReward, ExpertBatch, RewardRelabellingMixin
from sb3_slgail.slgail.disc_input import DISC_OBS_SCALES, ExpertObsStandardizer, expert_obs_statistics

__all__ = ["AdversarialImitationMixin", "DEFAULT_REWARD_NET_KWARGS"]

DEFAULT_REWARD_NET_KWARGS: dict[str, Any] = {"hid_sizes": (256,)}
"""The paper's discriminator: one fully connected hidden layer, then the output (§3.3)."""


class AdversarialImitationMixin(CheckedFilesMixin, DivergenceGuardMixin):
    """Mixin placed before an SB3 off-policy algorithm class (``class SACGAIL(AdversarialImitationMixin, SAC)``).

    It adds the discriminator (:class:`~sb3_slgail.slgail.adversarial.AdversarialReward`), trains it
    every ``disc_train_freq`` generator gradient steps on ``n_disc_updates`` batches of
    ``disc_batch_size`` expert vs replay transitions, and relabels every sampled batch's rewards with
    it (the buffer must mix in :class:`RewardRelabellingMixin`). When SAC's flat batch has
    ``disc_batch_size`` rows, the discriminator trains on that batch as its generator sample and the same
    forward pass relabels it (one pass instead of two, one sampling instead of two); a sequence
    buffer's windows are not reused (the discriminator draws single transitions uniformly instead,
    which windows would not be near episode starts). The discriminator and its optimiser
    are saved with the model; a demonstration *path* is saved too and re-read on ``load``, a sequence
    of trajectories is not (pass ``demonstrations=`` to ``load`` to resume training). A replay buffer
    loaded with ``load_replay_buffer`` is relabelled like the one it replaces. The discriminator's loss
    and rewards are checked for NaN/inf like the generator's values (``TrainingDivergedError``).
    """

    default_replay_buffer_class: type
    """The relabelling buffer of the generator algorithm (set by each concrete class)."""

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
        disc_obs_scale: str = "training",
        replay_buffer_class: type | None = None,
        _init_setup_model: bool = True,
        **kwargs: Any,
    ):
        if disc_batch_size < 1:
            raise ValueError(f"disc_batch_size must be >= 1, got {disc_batch_size}")
        if n_disc_updates < 0:
            raise ValueError(f"n_disc_updates must be >= 0, got {n_disc_updates}")
        if disc_train_freq < 1:
            raise ValueError(f"disc_train_freq must be >= 1 (generator gradient steps), got {disc_train_freq}")
        if disc_obs_scale not in DISC_OBS_SCALES:
            raise ValueError(f"unknown disc_obs_scale {disc_obs_scale!r}; choose one of {list(DISC_OBS_SCALES)}")
        if not (isinstance(reward_net_class, type) and issubclass(reward_net_class, RewardNet)):
            raise ValueError(f"reward_net_class must be a subclass of imitation's RewardNet, got {reward_net_class!r}")
        self.demonstrations = str(demonstrations) if isinstance(demonstrations, os.PathLike) else demonstrations
        self.reward_net_class = reward_net_class
        self.reward_net_kwargs = dict(DEFAULT_REWARD_NET_KWARGS if reward_net_kwargs is None else reward_net_kwargs)
        self.disc_learning_rate = float(disc_learning_rate)
        self.disc_batch_size = int(disc_batch_size)
        self.n_disc_updates = int(n_disc_updates)
        self.disc_train_freq = int(disc_train_freq)
        self.gradient_penalty = float(gradient_penalty)
        self.reward_form = reward_form
        self.disc_obs_scale = disc_obs_scale
        self.disc_obs_stats: tuple[np.ndarray, np.ndarray] | None = None
        self._gen_steps_since_disc = 0
        self._generator_training = False
        self._disc_stats: dict[str, list[float]] = defaultdict(list)
        buffer_class = self._check_buffer_class(replay_buffer_class, self.default_replay_buffer_class)
        super().__init__(policy, env, replay_buffer_class=buffer_class, _init_setup_model=_init_setup_model, **kwargs)  # type: ignore[call-arg]
        if _init_setup_model and self.demonstrations is not None:
            self._load_expert()

    @staticmethod
    def _check_buffer_class(replay_buffer_class: type | None, default: type) -> type:
        cls = default if replay_buffer_class is None else replay_buffer_class
        if not issubclass(cls, RewardRelabellingMixin):
            raise ValueError(f"replay_buffer_class must mix in RewardRelabellingMixin (rewards are relabelled at "
                             f"sample time), got {cls.__name__}; use {default.__name__}")
        return cls

    # ---------------------------------------------------------------- set-up
    def _setup_model(self) -> None:
        super()._setup_model()  # type: ignore[misc]
        net = self.reward_net_class(self.observation_space, self.action_space, **self.reward_net_kwargs)
        self.adversarial = AdversarialReward(
            net, expert=None, learning_rate=self.disc_learning_rate, batch_size=self.disc_batch_size,
            reward_form=self.reward_form, gradient_penalty=self.gradient_penalty,
            normalize_obs=self._normalize_expert_obs, device=self.device, seed=self.seed,
        )
        self.replay_buffer.relabel = self._relabel
        self.adversarial.check_loss = self._check_tensor
        self._set_disc_obs_transform()

    def _set_disc_obs_transform(self) -> None:
        """The discriminator's observation scale (``disc_obs_scale``, :mod:`sb3_slgail.slgail.disc_input`).

        The expert statistics are fixed once (first demonstrations loaded, or restored by ``load``).
        """
        if self.disc_obs_scale == "expert" and self.disc_obs_stats is not None:
            mean, std = self.disc_obs_stats
            self.adversarial.obs_transform = ExpertObsStandardizer(
                mean, std, lambda: getattr(self, "_vec_normalize_env", None), device=self.device)
        else:
            self.adversarial.obs_transform = None

    def _load_expert(self) -> None:
        """Read and validate the demonstrations against the env's spaces (clear errors, before training)."""
        # Imported here so that `python -m sb3_slgail.demonstrations` does not find its module already
        # imported by the package (runpy's double-import warning).
        from sb3_slgail.demonstrations import DemonstrationError, flatten_transitions, load_demonstrations

        if self.demonstrations is None:
            raise DemonstrationError(f"{type(self).__name__} needs demonstrations=... (a folder or a sequence of Trajectory)")
        trajectories = load_demonstrations(self.demonstrations, self._spaces_holder())
        flat = flatten_transitions(trajectories)
        low, high = self.action_space.low, self.action_space.high
        flat["acts"] = self.policy.scale_action(np.clip(flat["acts"], low, high)).astype(np.float32)
        self.adversarial.expert = flat
        if self.disc_obs_scale == "expert" and self.disc_obs_stats is None:
            self.disc_obs_stats = expert_obs_statistics(flat["obs"])
            self._set_disc_obs_transform()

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

    # ---------------------------------------------------------------- relabelling and training
    def _relabel(self, batch: Any) -> Any:
        """The sampled batch with rewards from the current discriminator (the env reward is discarded).

        During ``train`` each sampled batch is one generator gradient step of the discriminator's
        schedule; when an update falls due, it runs first, and if the batch is flat transitions of
        ``disc_batch_size`` (SAC's batch), the first update trains on that very batch as the generator
        sample and its forward pass gives the batch's rewards — those of the discriminator current at
        sampling time (see :meth:`AdversarialReward.update_with_rewards`). Sampling outside ``train``
        only relabels.
        """
        rewards = None
        if self._generator_training and self._disc_update_due():
            shared = self._as_generator_batch(batch)
            for i in range(self.n_disc_updates):
                if i == 0 and shared is not None:
                    stats, rewards = self.adversarial.update_with_rewards(shared)
                else:
                    stats = self.adversarial.update(self._generator_batch(self.disc_batch_size))
                for key, value in stats.items():
                    self._disc_stats[key].append(value)
        if rewards is None:
            rewards = self.adversarial.rewards(batch.observations, batch.actions, batch.next_observations, batch.dones)
        self._check_tensor("discriminator reward", rewards)
        return batch._replace(rewards=rewards.reshape(batch.rewards.shape).to(batch.rewards.dtype))

    def _disc_update_due(self) -> bool:
        """Count one generator gradient step; ``True`` every ``disc_train_freq``-th."""
        self._gen_steps_since_disc += 1
        if self._gen_steps_since_disc < self.disc_train_freq:
            return False
        self._gen_steps_since_disc = 0
        return True

    def _as_generator_batch(self, batch: Any) -> ExpertBatch | None:
        """The sampled batch as the discriminator's generator sample, if it is one (flat, right size)."""
        if not isinstance(batch.observations, th.Tensor) or batch.observations.ndim != 2:
            return None  # windows of a sequence buffer, or dict observations
        if len(batch.actions) != self.disc_batch_size:
            return None
        return ExpertBatch(batch.observations, batch.actions, batch.next_observations, batch.dones.reshape(-1))

    def _generator_batch(self, n: int) -> ExpertBatch:
        """``n`` generator transitions from the replay buffer, flat, as the discriminator sees them.

        A sequence buffer gives single transitions drawn uniformly (``sample_transitions``), not windows:
        the discriminator scores transitions one at a time, and windows would cost their bookkeeping
        (episode cuts, stored states, burn-in) for nothing and over-weight no step.
        """
        sample = getattr(self.replay_buffer, "sample_transitions", None) or self.replay_buffer.sample_raw
        batch = sample(n, env=self._vec_normalize_env)
        return ExpertBatch(batch.observations, batch.actions, batch.next_observations, batch.dones.reshape(-1))

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        self._disc_stats = defaultdict(list)
        self._generator_training = True
        try:
            super().train(gradient_steps, batch_size)  # type: ignore[misc]
        finally:
            self._generator_training = False
        for key, values in self._disc_stats.items():
            self.logger.record(key, float(np.mean(values)))

    # ---------------------------------------------------------------- persistence
    def load_replay_buffer(self, *args: Any, **kwargs: Any) -> None:
        """Load a replay buffer (checked, see :mod:`sb3_slgail.files`) and relabel its samples too."""
        super().load_replay_buffer(*args, **kwargs)  # type: ignore[misc]
        self.replay_buffer.relabel = self._relabel

    def _excluded_save_params(self) -> list[str]:
        excluded = super()._excluded_save_params() + ["adversarial", "_disc_stats", "_generator_training"]  # type: ignore[misc]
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
        transform = self.adversarial.obs_transform
        if isinstance(transform, ExpertObsStandardizer):
            normalize = transform.from_raw  # the discriminator's space straight from raw observations
        else:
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
        forward = self.adversarial.disc_space_logits if isinstance(transform, ExpertObsStandardizer) else self.adversarial.logits
        with th.no_grad():
            return forward(as_t(obs), as_t(acts), as_t(next_obs), as_t(dones)).cpu().numpy()
