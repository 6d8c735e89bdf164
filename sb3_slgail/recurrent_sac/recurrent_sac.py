"""RecurrentSAC: Soft Actor-Critic with an LSTM actor, trained on windows of episodes (Hu et al. 2024, Section 4.2, Algorithm 1)."""

from __future__ import annotations

from typing import Any, ClassVar, Dict, List, NamedTuple, Optional, Tuple, Type, TypeVar, Union

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule

from sb3_slgail.common.advantage_weighted import advantage_weighted_terms
from sb3_slgail.common.recurrent_types import (
    LSTMStates,
    Observations,
    RecurrentStates,
    SequenceReplayBufferSamples,
    observation_batch_shape,
)
from sb3_slgail.common.sac_base import SACBase, check_off_policy_arguments, frozen
from sb3_slgail.common.sequence_buffer import DictSequenceReplayBuffer, SequenceReplayBuffer
from sb3_slgail.recurrent_sac.policies import (
    CnnLstmPolicy,
    LstmActor,
    LstmCritic,
    MlpLstmPolicy,
    MultiInputLstmPolicy,
    SequenceCritic,
)

SelfRecurrentSAC = TypeVar("SelfRecurrentSAC", bound="RecurrentSAC")

HIDDEN_STATE_INITS = ("stored", "zeros")
BUFFER_OWN_KWARGS = ("sequence_length", "burn_in", "store_hidden_states")


class WindowStates(NamedTuple):
    """LSTM states at the first loss step of each window: the actor's and, for a recurrent critic, both critics'."""

    actor: LSTMStates
    critic: Optional[LSTMStates]
    critic_target: Optional[LSTMStates]


class _RecurrentStepWriter:
    """Gives ``SequenceReplayBuffer.add`` this step's episode starts and recurrent states, behind SB3's
    ``_store_transition``, which only knows ``add(obs, next_obs, action, reward, done, infos)``."""

    def __init__(self, buffer: SequenceReplayBuffer, episode_start: np.ndarray, hidden_state: np.ndarray):
        self.buffer = buffer
        self.episode_start = episode_start
        self.hidden_state = hidden_state

    def add(self, *transition: Any) -> None:
        self.buffer.add(*transition, episode_start=self.episode_start, hidden_state=self.hidden_state)


def _observation_history(batch: SequenceReplayBufferSamples) -> Observations:
    """``o_1 … o_T, o'_T`` of each window, ``(n, T + 1, *obs_shape)`` (per key for dict observations)."""
    if isinstance(batch.observations, dict):
        return {key: th.cat([obs[:, :1], batch.next_observations[key]], dim=1) for key, obs in batch.observations.items()}
    return th.cat([batch.observations[:, :1], batch.next_observations], dim=1)


def masked_mean(values: th.Tensor, mask: th.Tensor) -> th.Tensor:
    """Mean of ``values`` over the steps where ``mask`` is 1 (the valid, non-padding steps)."""
    return (values * mask).sum() / mask.sum().clamp(min=1.0)


class RecurrentSAC(SACBase):
    """
    Soft Actor-Critic (Haarnoja et al. 2018, arXiv:1812.05905) with an LSTM actor: SAC-LSTM, the paper's
    Algorithm 1 (Section 4.2). SB3's SAC, trained on windows of ``sequence_length`` contiguous steps of one
    episode (``SequenceReplayBuffer``) with every loss averaged over the valid steps only:

    - critic: ``½ Σ_k mean_t (Q_k(s_t, a_t) − y_t)²``, ``y_t = r_t + γ (1 − d_t)(min_k Q'_k(s_{t+1}, a') − α log π(a'|h_{t+1}))``,
      ``a' ~ π(·|h_{t+1})``, with target critics updated by Polyak averaging (``tau``);
    - actor: ``mean_t (α log π(a_t|h_t) − min_k Q_k(s_t, a_t))``, ``a_t ~ π(·|h_t)``;
    - temperature (``ent_coef='auto'``): ``−log α · mean_t (log π(a_t|h_t) + H̄)``.

    ``h_t`` is the actor's LSTM state after ``o_1 … o_t`` of the window, seeded with the state stored at
    collection time or zeros (``hidden_state_init``), optionally warmed by a ``burn_in`` prefix. One LSTM pass
    over ``o_1 … o_T, o'_T`` gives both ``h_t`` and ``h_{t+1}``. With ``enable_critic_lstm`` in
    ``policy_kwargs``, ``Q_k`` reads ``h^Q_t`` of its own LSTM instead of ``s_t``.

    During rollouts each env's LSTM state is carried from step to step (also during ``learning_starts``,
    when actions are random) and reset at episode starts. ``predict(obs, state, episode_start,
    deterministic)`` works as in sb3-contrib's RecurrentPPO.

    Each gradient step of ``train`` is :meth:`_sample_replay` (a batch of windows) then
    :meth:`_gradient_step`, as in :class:`~sb3_slgail.common.sac_base.SACBase`; subclasses that change
    what a batch holds (e.g. rewards relabelled at sample time) override :meth:`_sample_replay`.
    Training stops with a ``TrainingDivergedError`` at the first NaN/inf in an action, observation or
    reward (before it is stored) or in a loss or α (before its optimizer step), naming the step and the
    quantity (``check_divergence``, see :class:`~sb3_slgail.common.sac_base.SACBase`).

    :param policy: The policy model to use (``"MlpLstmPolicy"``, ``"CnnLstmPolicy"`` for images,
        ``"MultiInputLstmPolicy"`` for ``Dict`` observations, or a subclass of ``MlpLstmPolicy``)
    :param env: The environment to learn from (if registered in Gym, can be str)
    :param learning_rate: Learning rate of the actor's optimizer (a float or a schedule of the progress
        remaining, from 1 to 0)
    :param qf_learning_rate: Learning rate (or schedule) of the critic's optimizer; ``None``: ``learning_rate``
    :param ent_coef_learning_rate: Learning rate (or schedule) of the entropy coefficient's optimizer;
        ``None``: ``learning_rate``
    :param buffer_size: Size of the replay buffer (see ``SequenceReplayBuffer`` for its memory)
    :param learning_starts: How many steps of the model to collect transitions for before learning starts
    :param batch_size: Transitions per gradient step, padding included: ``batch_size // sequence_length``
        windows; a multiple of ``sequence_length``
    :param sequence_length: Steps per sampled window
    :param burn_in: Max number of steps before each window that only warm the LSTM states (0: none)
    :param hidden_state_init: What seeds a window's LSTM states: ``"stored"`` (the states at collection
        time, kept in the buffer) or ``"zeros"``
    :param tau: The soft update coefficient ("Polyak update", between 0 and 1)
    :param gamma: The discount factor
    :param train_freq: Update the model every ``train_freq`` steps, or a tuple like ``(2, "episode")``
    :param gradient_steps: How many gradient steps to do after each rollout (-1: as many as env steps)
    :param critic_warmup_steps: How many gradient steps, from the first, train the critic only (the actor and the
        entropy coefficient stay as they are; 0: none)
    :param actor_update: ``"sac"`` (the reparameterised update along ∂Q/∂a) or ``"awac"`` (the advantage-weighted
        likelihood of the windows' actions, AWAC: :mod:`sb3_slgail.common.advantage_weighted`)
    :param advantage_temperature: λ of ``"awac"``, in the critic's units (unused by ``"sac"``)
    :param action_noise: Action noise added to the squashed actions (None by default)
    :param replay_buffer_class: A subclass of ``SequenceReplayBuffer`` (``None``: ``SequenceReplayBuffer``, or
        ``DictSequenceReplayBuffer`` for a ``Dict`` observation space)
    :param replay_buffer_kwargs: Further keyword arguments of the replay buffer (not those set here)
    :param optimize_memory_usage: Must be ``False`` (accepted for SB3 compatibility; the sequence buffer
        stores next observations apart)
    :param ent_coef: Entropy coefficient α; ``'auto'`` (or ``'auto_0.1'`` for 0.1 as initial value) learns it
    :param target_update_interval: Update the target networks every ``target_update_interval`` gradient steps
    :param target_entropy: Target entropy H̄ when learning α (``'auto'``: −dim(action))
    :param use_sde: Must be ``False`` (accepted for SB3 compatibility; gSDE does not apply to an LSTM actor)
    :param sde_sample_freq: Unused (gSDE)
    :param use_sde_at_warmup: Must be ``False`` (gSDE)
    :param stats_window_size: Window size for the rollout logging (episodes)
    :param tensorboard_log: The log location for tensorboard (if None, no logging)
    :param policy_kwargs: Additional arguments of the policy (``lstm_hidden_size``, ``n_lstm_layers``,
        ``net_arch``, ``enable_critic_lstm``, ...)
    :param verbose: Verbosity level: 0 none, 1 info, 2 debug
    :param seed: Seed for the pseudo random generators
    :param device: Device (cpu, cuda, ...) on which the code should be run
    :param _init_setup_model: Whether or not to build the network at the creation of the instance
    """

    policy_aliases: ClassVar[Dict[str, Type[BasePolicy]]] = {
        "MlpLstmPolicy": MlpLstmPolicy,
        "CnnLstmPolicy": CnnLstmPolicy,
        "MultiInputLstmPolicy": MultiInputLstmPolicy,
    }
    compatible_policies: ClassVar[Tuple[type, ...]] = ()  # not SACBase's: SB3's SAC policies are SAC's
    policy: MlpLstmPolicy
    actor: LstmActor
    critic: Union[SequenceCritic, LstmCritic]
    critic_target: Union[SequenceCritic, LstmCritic]
    replay_buffer: SequenceReplayBuffer

    def __init__(
        self,
        policy: Union[str, Type[MlpLstmPolicy]],
        env: Union[GymEnv, str],
        learning_rate: Union[float, Schedule] = 3e-4,
        qf_learning_rate: Optional[Union[float, Schedule]] = None,
        ent_coef_learning_rate: Optional[Union[float, Schedule]] = None,
        buffer_size: int = 1_000_000,
        learning_starts: int = 100,
        batch_size: int = 256,
        sequence_length: int = 16,
        burn_in: int = 0,
        hidden_state_init: str = "stored",
        tau: float = 0.005,
        gamma: float = 0.99,
        train_freq: Union[int, Tuple[int, str]] = 1,
        gradient_steps: int = 1,
        critic_warmup_steps: int = 0,
        actor_update: str = "sac",
        advantage_temperature: float = 1.0,
        action_noise: Optional[ActionNoise] = None,
        replay_buffer_class: Optional[Type[SequenceReplayBuffer]] = None,
        replay_buffer_kwargs: Optional[Dict[str, Any]] = None,
        optimize_memory_usage: bool = False,
        ent_coef: Union[str, float] = "auto",
        target_update_interval: int = 1,
        target_entropy: Union[str, float] = "auto",
        use_sde: bool = False,
        sde_sample_freq: int = -1,
        use_sde_at_warmup: bool = False,
        stats_window_size: int = 100,
        tensorboard_log: Optional[str] = None,
        policy_kwargs: Optional[Dict[str, Any]] = None,
        verbose: int = 0,
        seed: Optional[int] = None,
        device: Union[th.device, str] = "auto",
        _init_setup_model: bool = True,
    ):
        if optimize_memory_usage:
            raise ValueError("RecurrentSAC does not support optimize_memory_usage=True: its sequence replay buffer "
                             "keeps next observations apart (windows need them at episode ends)")
        if use_sde or use_sde_at_warmup:
            raise ValueError("RecurrentSAC does not support use_sde=True: gSDE's noise is a function of the features of "
                             "one observation, the LSTM actor's depend on the history")
        replay_buffer_kwargs = dict(replay_buffer_kwargs or {})
        check_off_policy_arguments(
            buffer_size, learning_starts, batch_size, tau, gamma, gradient_steps, critic_warmup_steps
        )
        self._check_sequence_arguments(
            buffer_size, batch_size, sequence_length, burn_in, hidden_state_init, replay_buffer_class,
            replay_buffer_kwargs,
        )
        replay_buffer_kwargs.update(
            sequence_length=sequence_length, burn_in=burn_in, store_hidden_states=hidden_state_init == "stored"
        )
        super().__init__(
            policy,
            env,
            learning_rate=learning_rate,
            qf_learning_rate=qf_learning_rate,
            ent_coef_learning_rate=ent_coef_learning_rate,
            buffer_size=buffer_size,
            learning_starts=learning_starts,
            batch_size=batch_size,
            tau=tau,
            gamma=gamma,
            train_freq=train_freq,
            gradient_steps=gradient_steps,
            critic_warmup_steps=critic_warmup_steps,
            actor_update=actor_update,
            advantage_temperature=advantage_temperature,
            action_noise=action_noise,
            replay_buffer_class=replay_buffer_class,
            replay_buffer_kwargs=replay_buffer_kwargs,
            ent_coef=ent_coef,
            target_update_interval=target_update_interval,
            target_entropy=target_entropy,
            stats_window_size=stats_window_size,
            tensorboard_log=tensorboard_log,
            policy_kwargs=policy_kwargs,
            verbose=verbose,
            seed=seed,
            device=device,
            _init_setup_model=False,
        )
        if not (isinstance(self.policy_class, type) and issubclass(self.policy_class, MlpLstmPolicy)):
            raise ValueError(f"RecurrentSAC needs an MlpLstmPolicy (or a subclass), got {self.policy_class}")
        if self.replay_buffer_class is None:  # as SB3 picks DictReplayBuffer for Dict observations
            dict_observations = isinstance(getattr(self, "observation_space", None), spaces.Dict)
            self.replay_buffer_class = DictSequenceReplayBuffer if dict_observations else SequenceReplayBuffer
        self.sequence_length = sequence_length
        self.burn_in = burn_in
        self.hidden_state_init = hidden_state_init
        self._last_lstm_states: Optional[RecurrentStates] = None
        self._next_lstm_states: Optional[RecurrentStates] = None
        if _init_setup_model:
            self._setup_model()

    @staticmethod
    def _check_sequence_arguments(
        buffer_size: int,
        batch_size: int,
        sequence_length: int,
        burn_in: int,
        hidden_state_init: str,
        replay_buffer_class: Optional[Type[SequenceReplayBuffer]],
        replay_buffer_kwargs: Dict[str, Any],
    ) -> None:
        if sequence_length < 1 or burn_in < 0:
            raise ValueError(f"need sequence_length >= 1 and burn_in >= 0, got {sequence_length} and {burn_in}")
        if buffer_size < sequence_length:
            raise ValueError(f"buffer_size ({buffer_size}) must be >= sequence_length ({sequence_length}): a window "
                             "is sequence_length contiguous steps of the buffer")
        if batch_size < sequence_length or batch_size % sequence_length != 0:
            raise ValueError(f"batch_size ({batch_size}) must be a positive multiple of sequence_length ({sequence_length})")
        if hidden_state_init not in HIDDEN_STATE_INITS:
            raise ValueError(f"hidden_state_init must be one of {HIDDEN_STATE_INITS}, got {hidden_state_init!r}")
        if replay_buffer_class is not None and not issubclass(replay_buffer_class, SequenceReplayBuffer):
            raise ValueError(f"replay_buffer_class must be a subclass of SequenceReplayBuffer, got {replay_buffer_class}")
        clashes = sorted(set(BUFFER_OWN_KWARGS) & set(replay_buffer_kwargs))
        if clashes:
            raise ValueError(f"pass {clashes} to RecurrentSAC itself, not in replay_buffer_kwargs")

    # ----------------------------------------------------------------------------------------- rollouts

    def _setup_learn(
        self,
        total_timesteps: int,
        callback: MaybeCallback = None,
        reset_num_timesteps: bool = True,
        tb_log_name: str = "run",
        progress_bar: bool = False,
    ):
        env_will_reset = reset_num_timesteps or self._last_obs is None
        result = super()._setup_learn(total_timesteps, callback, reset_num_timesteps, tb_log_name, progress_bar)
        if env_will_reset or self._last_lstm_states is None:
            self._last_lstm_states = self.policy.initial_state(self.n_envs)
        return result

    def _sample_action(
        self,
        learning_starts: int,
        action_noise: Optional[ActionNoise] = None,
        n_envs: int = 1,
    ) -> Tuple[np.ndarray, np.ndarray]:
        """
        As SB3's, except that the policy's LSTM always reads the observation, so its state follows the
        episode also while actions are uniformly random (before ``learning_starts``).

        :return: the action to take in the env, and the action scaled to [-1, 1] to store in the buffer
        """
        assert self._last_obs is not None and self._last_lstm_states is not None, "call learn() to collect rollouts"
        policy_action, self._next_lstm_states = self.policy.rollout_step(self._last_obs, self._last_lstm_states)  # type: ignore[arg-type]
        if self.num_timesteps < learning_starts:
            scaled_action = self.policy.scale_action(np.array([self.action_space.sample() for _ in range(n_envs)]))
        else:
            scaled_action = policy_action
        if action_noise is not None:
            scaled_action = np.clip(scaled_action + action_noise(), -1, 1)
        return self.policy.unscale_action(scaled_action), scaled_action

    def _store_transition(
        self,
        replay_buffer: SequenceReplayBuffer,  # type: ignore[override]
        buffer_action: np.ndarray,
        new_obs: Union[np.ndarray, Dict[str, np.ndarray]],
        reward: np.ndarray,
        dones: np.ndarray,
        infos: List[Dict[str, Any]],
    ) -> None:
        """Store the step with its episode starts and the states each env's LSTMs entered it with, then
        advance the states (reset where the episode ended)."""
        assert self._last_lstm_states is not None and self._next_lstm_states is not None
        writer = _RecurrentStepWriter(
            replay_buffer, np.asarray(self._last_episode_starts), self._last_lstm_states.pack().cpu().numpy()
        )
        super()._store_transition(writer, buffer_action, new_obs, reward, dones, infos)  # type: ignore[arg-type]
        self._last_lstm_states = self._next_lstm_states.reset(th.as_tensor(dones, device=self.device))
        self._last_episode_starts = dones

    # ----------------------------------------------------------------------------------------- training

    def _gradient_step(self, batch: SequenceReplayBufferSamples) -> Dict[str, float]:
        """One SAC update on a batch of windows: temperature, critic, actor (in SB3's order)."""
        states = self._window_states(batch)
        # o_1 … o_T, o'_T: within a window o'_t = o_{t+1}, so one LSTM pass gives π(·|h_t) and π(·|h_{t+1}).
        history = _observation_history(batch)
        actions_pi, log_prob, mean_actions, log_std, _ = self.actor.action_log_prob_and_params(history, states.actor)
        records: Dict[str, float] = {}

        ent_coef = self._update_ent_coef(log_prob[:, :-1].detach(), batch.mask, records)
        target_q_values = self._target_q_values(
            batch, history, actions_pi[:, 1:].detach(), log_prob[:, 1:].detach(), ent_coef, states.critic_target
        )
        records["critic_loss"] = self._update_critic(batch, target_q_values, states.critic)
        if self._actor_learns() and self.actor_update == "awac":
            records["actor_loss"], records["awac_max_weight"] = self._update_actor_advantage_weighted(
                batch, mean_actions[:, :-1], log_std[:, :-1], actions_pi[:, :-1], log_prob[:, :-1], ent_coef, states.critic
            )
        elif self._actor_learns():
            records["actor_loss"] = self._update_actor(
                batch, actions_pi[:, :-1], log_prob[:, :-1], ent_coef, states.critic
            )
        return records

    def _window_states(self, batch: SequenceReplayBufferSamples) -> WindowStates:
        """Seed each window's LSTMs (stored states or zeros) and warm them on the burn-in prefix."""
        n_windows = observation_batch_shape(batch.observations, 1)[0]
        seeds = self.policy.initial_state(n_windows) if batch.hidden_states is None else RecurrentStates.unpack(batch.hidden_states)
        burn_in_obs, burn_in_lengths = batch.burn_in_observations, batch.burn_in_lengths
        actor = self.actor.warm_up(burn_in_obs, burn_in_lengths, seeds.actor)
        if not isinstance(self.critic, LstmCritic):
            return WindowStates(actor, None, None)
        if seeds.critic is None:
            raise ValueError("the replay buffer stores actor states only, but the policy has a recurrent critic")
        assert isinstance(self.critic_target, LstmCritic)
        return WindowStates(
            actor,
            self.critic.warm_up(burn_in_obs, burn_in_lengths, seeds.critic),
            self.critic_target.warm_up(burn_in_obs, burn_in_lengths, seeds.critic),
        )

    def _update_ent_coef(self, log_prob: th.Tensor, mask: th.Tensor, records: Dict[str, float]) -> th.Tensor:
        """One step on the temperature loss ``−log α · mean_t (log π + H̄)`` (none while the critic warms up);
        returns α (detached)."""
        if self.ent_coef_optimizer is None or self.log_ent_coef is None:
            records["ent_coef"] = self.ent_coef_tensor.item()
            return self.ent_coef_tensor
        ent_coef = th.exp(self.log_ent_coef.detach())
        self._check_finite("entropy coefficient", ent_coef)
        records["ent_coef"] = ent_coef.item()
        if self._actor_learns():
            ent_coef_loss = -(self.log_ent_coef * masked_mean(log_prob + self.target_entropy, mask)).sum()
            records["ent_coef_loss"] = self._optimizer_step(self.ent_coef_optimizer, ent_coef_loss, "entropy coefficient loss")
        return ent_coef

    def _target_q_values(
        self,
        batch: SequenceReplayBufferSamples,
        history: th.Tensor,
        next_actions: th.Tensor,
        next_log_prob: th.Tensor,
        ent_coef: th.Tensor,
        critic_target_states: Optional[LSTMStates],
    ) -> th.Tensor:
        """Soft twin-Q target ``y_t`` of every step, ``(n, T)``."""
        with th.no_grad():
            next_q_values = self.critic_target.next_step_q_values(history, next_actions, critic_target_states)
            soft_next_values = next_q_values.min(dim=-1).values - ent_coef * next_log_prob
            return batch.rewards + (1.0 - batch.dones) * self.gamma * soft_next_values

    def _update_critic(
        self, batch: SequenceReplayBufferSamples, target_q_values: th.Tensor, critic_states: Optional[LSTMStates]
    ) -> float:
        """One step on ``½ Σ_k mean_t (Q_k(s_t, a_t) − y_t)²``."""
        current_q_values = self.critic(batch.observations, batch.actions, critic_states)
        squared_errors = ((current_q_values - target_q_values.unsqueeze(-1)) ** 2).sum(dim=-1)
        critic_loss = 0.5 * masked_mean(squared_errors, batch.mask)
        return self._optimizer_step(self.critic.optimizer, critic_loss, "critic loss")

    def _update_actor(
        self,
        batch: SequenceReplayBufferSamples,
        actions_pi: th.Tensor,
        log_prob: th.Tensor,
        ent_coef: th.Tensor,
        critic_states: Optional[LSTMStates],
    ) -> float:
        """One step on ``mean_t (α log π(a_t|h_t) − min_k Q_k(s_t, a_t))`` with the just-updated critic."""
        with frozen(self._critic_parameters()):
            min_q_pi = self.critic(batch.observations, actions_pi, critic_states).min(dim=-1).values
        actor_loss = masked_mean(ent_coef * log_prob - min_q_pi, batch.mask)
        actor_loss = actor_loss + self._actor_regularization(min_q_pi, batch.mask)
        return self._optimizer_step(self.actor.optimizer, actor_loss, "actor loss")

    def _update_actor_advantage_weighted(
        self,
        batch: SequenceReplayBufferSamples,
        mean_actions: th.Tensor,
        log_std: th.Tensor,
        actions_pi: th.Tensor,
        log_prob: th.Tensor,
        ent_coef: th.Tensor,
        critic_states: Optional[LSTMStates],
    ) -> Tuple[float, float]:
        """One step on AWAC's ``−mean_t w_t log π(a_t|h_t) + mean_t α log π(ã_t|h_t)`` over the windows' valid steps,
        ``w = n · softmax((min_k Q_k(s_t, a_t) − min_k Q_k(s_t, ã_t)) / λ)`` (:mod:`sb3_slgail.common.advantage_weighted`);
        returns the loss and the largest weight."""
        with th.no_grad():
            min_q_data = self.critic(batch.observations, batch.actions, critic_states).min(dim=-1).values
            min_q_pi = self.critic(batch.observations, actions_pi.detach(), critic_states).min(dim=-1).values
        terms, weights = advantage_weighted_terms(min_q_data, min_q_pi, mean_actions, log_std, batch.actions, log_prob,
                                                  ent_coef, self.advantage_temperature, batch.mask)
        actor_loss = masked_mean(terms, batch.mask)
        actor_loss = actor_loss + self._actor_regularization(min_q_data, batch.mask)
        return self._optimizer_step(self.actor.optimizer, actor_loss, "actor loss"), weights.max().item()

    def learn(
        self: SelfRecurrentSAC,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 4,
        tb_log_name: str = "RecurrentSAC",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfRecurrentSAC:
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )

    def _get_policy_from_name(self, policy_name: str) -> Type[BasePolicy]:
        if policy_name not in self.policy_aliases:
            raise ValueError(f"Policy {policy_name} unknown: {type(self).__name__} offers {', '.join(self.policy_aliases)}")
        return self.policy_aliases[policy_name]

    def _excluded_save_params(self) -> List[str]:
        return super()._excluded_save_params() + ["_next_lstm_states"]
