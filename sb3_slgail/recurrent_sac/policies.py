"""Policies of RecurrentSAC: an LSTM actor over the observation sequence (Hu et al. 2024, Algorithm 1).

``MlpLstmPolicy`` (vectors and matrices, flattened), ``CnnLstmPolicy`` (images, ``NatureCNN`` features)
and ``MultiInputLstmPolicy`` (``Dict`` observations, ``CombinedExtractor`` features), as sb3-contrib's
RecurrentPPO offers them: the features of each observation enter the LSTM.
"""

from __future__ import annotations

from typing import Any, Dict, List, Optional, Tuple, Type, Union

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy, ContinuousCritic
from stable_baselines3.common.preprocessing import get_action_dim
from stable_baselines3.common.torch_layers import (
    BaseFeaturesExtractor,
    CombinedExtractor,
    FlattenExtractor,
    NatureCNN,
    create_mlp,
)
from stable_baselines3.common.type_aliases import Schedule
from stable_baselines3.sac.policies import LOG_STD_MAX, LOG_STD_MIN, SACPolicy
from torch import nn
from torch.nn.utils.rnn import pack_padded_sequence

from sb3_slgail.common.critics import add_layer_norm, check_layer_norm
from sb3_slgail.common.distributions import UncheckedSquashedDiagGaussianDistribution
from sb3_slgail.common.recurrent_types import LSTMStates, RecurrentStates, Observations, map_observations, observation_batch_shape


def merge_time(obs: Observations) -> Observations:
    """``(n, T, *obs_shape)`` → ``(n T, *obs_shape)``, for a tensor or each tensor of a dict."""
    return map_observations(lambda x: x.reshape(x.shape[0] * x.shape[1], *x.shape[2:]), obs)


def _flat_features(model: BasePolicy, obs: Observations) -> th.Tensor:
    """Features of a ``(n, T, *obs_shape)`` batch of sequences (or a dict of them), shape ``(n, T, features_dim)``."""
    n_sequences, n_steps = observation_batch_shape(obs, 2)
    features = model.extract_features(merge_time(obs), model.features_extractor)
    return features.reshape(n_sequences, n_steps, features.shape[-1])


def _add_time(obs: Observations) -> Observations:
    """``(n, *obs_shape)`` → ``(n, 1, *obs_shape)``: single observations as sequences of one step."""
    return map_observations(lambda x: x.unsqueeze(1), obs)


def warm_up_lstm(lstm: nn.LSTM, features: th.Tensor, lengths: th.Tensor, states: LSTMStates) -> LSTMStates:
    """
    The state after the first ``lengths[i]`` steps of sequence ``i`` of ``features`` (``(n, T, F)``),
    from ``states``: the burn-in of R2D2 (Kapturowski et al. 2019, §3), in one packed LSTM call.
    Sequences of length 0 keep their state. Call it under ``th.no_grad()``.
    """
    has_steps = lengths > 0
    if features.shape[1] == 0 or not bool(has_steps.any()):
        return states
    packed = pack_padded_sequence(features, lengths.clamp(min=1).cpu(), batch_first=True, enforce_sorted=False)
    _, (hidden, cell) = lstm(packed, tuple(states))
    keep = has_steps.view(1, -1, 1)
    return LSTMStates(th.where(keep, hidden, states.hidden), th.where(keep, cell, states.cell))


class LstmActor(BasePolicy):
    """
    SAC actor with an LSTM (the paper's SAC-LSTM): ``h_t = LSTM(o_1 … o_t)``; the hidden state of every step goes
    through the fully connected head to the mean and log-std of a Gaussian, squashed by tanh:
    ``a_t = tanh(μ(h_t) + σ(h_t) ε)``, ``log σ`` clipped to [-20, 2] as in SB3's SAC.

    All tensors are batches of sequences ``(n_sequences, T, ...)``; states are ``LSTMStates``.

    :param observation_space: Observation space
    :param action_space: Action space
    :param net_arch: Sizes of the fully connected layers after the LSTM
    :param features_extractor: Network to extract features from one observation (``FlattenExtractor``)
    :param features_dim: Number of features (the LSTM's input size)
    :param lstm_hidden_size: Hidden units of each LSTM layer
    :param n_lstm_layers: Number of LSTM layers
    :param lstm_kwargs: Extra keyword arguments of ``nn.LSTM``
    :param activation_fn: Activation function of the fully connected head
    :param normalize_images: Whether to divide image observations by 255
    """

    action_space: spaces.Box

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        net_arch: List[int],
        features_extractor: nn.Module,
        features_dim: int,
        lstm_hidden_size: int = 128,
        n_lstm_layers: int = 1,
        lstm_kwargs: Optional[Dict[str, Any]] = None,
        activation_fn: Type[nn.Module] = nn.ReLU,
        normalize_images: bool = True,
    ):
        super().__init__(
            observation_space,
            action_space,
            features_extractor=features_extractor,
            normalize_images=normalize_images,
            squash_output=True,
        )
        self.net_arch = net_arch
        self.features_dim = features_dim
        self.lstm_hidden_size = lstm_hidden_size
        self.n_lstm_layers = n_lstm_layers
        self.lstm_kwargs = lstm_kwargs or {}
        self.activation_fn = activation_fn

        self.lstm = nn.LSTM(features_dim, lstm_hidden_size, num_layers=n_lstm_layers, batch_first=True, **self.lstm_kwargs)
        self.latent_pi = nn.Sequential(*create_mlp(lstm_hidden_size, -1, net_arch, activation_fn))
        last_layer_dim = net_arch[-1] if len(net_arch) > 0 else lstm_hidden_size
        action_dim = get_action_dim(self.action_space)
        self.mu = nn.Linear(last_layer_dim, action_dim)
        self.log_std = nn.Linear(last_layer_dim, action_dim)
        # SB3's SquashedDiagGaussianDistribution, without torch's per-call argument checks (same numbers)
        self.action_dist = UncheckedSquashedDiagGaussianDistribution(action_dim)

    def _get_constructor_parameters(self) -> Dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            dict(
                net_arch=self.net_arch,
                features_extractor=self.features_extractor,
                features_dim=self.features_dim,
                lstm_hidden_size=self.lstm_hidden_size,
                n_lstm_layers=self.n_lstm_layers,
                lstm_kwargs=self.lstm_kwargs,
                activation_fn=self.activation_fn,
            )
        )
        return data

    def get_action_dist_params(self, obs: th.Tensor, lstm_states: LSTMStates) -> Tuple[th.Tensor, th.Tensor, LSTMStates]:
        """Mean and log-std ``(n, T, action_dim)`` of every step, and the state after the last step."""
        hidden, states = self.lstm(_flat_features(self, obs), tuple(lstm_states))
        latent_pi = self.latent_pi(hidden)
        log_std = th.clamp(self.log_std(latent_pi), LOG_STD_MIN, LOG_STD_MAX)
        return self.mu(latent_pi), log_std, LSTMStates(*states)

    def forward(  # type: ignore[override]
        self, obs: th.Tensor, lstm_states: LSTMStates, deterministic: bool = False
    ) -> Tuple[th.Tensor, LSTMStates]:
        """Squashed actions ``(n, T, action_dim)`` in [-1, 1] and the state after the last step."""
        mean_actions, log_std, states = self.get_action_dist_params(obs, lstm_states)
        shape = mean_actions.shape
        actions = self.action_dist.actions_from_params(
            mean_actions.reshape(-1, shape[-1]), log_std.reshape(-1, shape[-1]), deterministic=deterministic
        )
        return actions.reshape(shape), states

    def action_log_prob(self, obs: th.Tensor, lstm_states: LSTMStates) -> Tuple[th.Tensor, th.Tensor, LSTMStates]:
        """Sampled squashed actions ``(n, T, action_dim)``, their log-probabilities ``(n, T)`` and the last state."""
        actions, log_prob, _, _, states = self.action_log_prob_and_params(obs, lstm_states)
        return actions, log_prob, states

    def action_log_prob_and_params(
        self, obs: th.Tensor, lstm_states: LSTMStates
    ) -> Tuple[th.Tensor, th.Tensor, th.Tensor, th.Tensor, LSTMStates]:
        """:meth:`action_log_prob` with the distribution's mean and log-std ``(n, T, action_dim)`` before the sampled
        actions' log-probabilities: actions, log-probabilities, mean, log-std, last state."""
        mean_actions, log_std, states = self.get_action_dist_params(obs, lstm_states)
        shape = mean_actions.shape
        actions, log_prob = self.action_dist.log_prob_from_params(
            mean_actions.reshape(-1, shape[-1]), log_std.reshape(-1, shape[-1])
        )
        return actions.reshape(shape), log_prob.reshape(shape[:-1]), mean_actions, log_std, states

    def warm_up(self, obs: th.Tensor, lengths: th.Tensor, lstm_states: LSTMStates) -> LSTMStates:
        """Burn-in: the state after the first ``lengths[i]`` observations of each sequence (no gradient)."""
        with th.no_grad():
            return warm_up_lstm(self.lstm, _flat_features(self, obs), lengths, lstm_states)

    def _predict(self, observation: th.Tensor, deterministic: bool = False) -> th.Tensor:
        """Actions for single observations ``(n, *obs_shape)``, each the first step of an episode."""
        n_sequences = observation_batch_shape(observation, 1)[0]
        zeros = LSTMStates.zeros(self.n_lstm_layers, n_sequences, self.lstm_hidden_size, self.device)
        return self(_add_time(observation), zeros, deterministic)[0][:, 0]


class SequenceCritic(ContinuousCritic):
    """
    SB3's twin MLP critic ``Q_k(s_t, a_t)`` (the paper's choice), applied to every step of a batch of
    sequences. Same arguments as ``ContinuousCritic``.
    """

    def forward(  # type: ignore[override]
        self, obs: th.Tensor, actions: th.Tensor, lstm_states: Optional[LSTMStates] = None
    ) -> th.Tensor:
        """Q-values ``(n, T, n_critics)`` of observations ``(n, T, *obs_shape)`` and actions ``(n, T, action_dim)``;
        ``lstm_states`` is unused (kept for the recurrent critic's signature)."""
        n_sequences, n_steps = observation_batch_shape(obs, 2)
        q_values = super().forward(merge_time(obs), actions.reshape(n_sequences * n_steps, -1))
        return th.cat(q_values, dim=1).reshape(n_sequences, n_steps, -1)

    def next_step_q_values(
        self, history: th.Tensor, next_actions: th.Tensor, lstm_states: Optional[LSTMStates] = None
    ) -> th.Tensor:
        """Q-values ``(n, T, n_critics)`` of steps 1 … T of ``history`` (``(n, T + 1, *obs_shape)``) with ``next_actions``."""
        return self(map_observations(lambda x: x[:, 1:], history), next_actions)


class LstmCritic(ContinuousCritic):
    """
    Recurrent twin critic ``Q_k(h_t, a_t)``, ``h_t = LSTM(o_1 … o_t)``: one LSTM over the observations
    feeds the ``n_critics`` MLP heads on ``concat(h_t, a_t)`` (the target critic has its own copy).

    :param observation_space: Observation space
    :param action_space: Action space
    :param net_arch: Sizes of each head's hidden layers
    :param features_extractor: Network to extract features from one observation
    :param features_dim: Number of features (the LSTM's input size)
    :param lstm_hidden_size: Hidden units of each LSTM layer
    :param n_lstm_layers: Number of LSTM layers
    :param lstm_kwargs: Extra keyword arguments of ``nn.LSTM``
    :param activation_fn: Activation function
    :param normalize_images: Whether to divide image observations by 255
    :param n_critics: Number of Q heads
    :param share_features_extractor: Whether the features extractor is the actor's (then not trained here)
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        net_arch: List[int],
        features_extractor: BaseFeaturesExtractor,
        features_dim: int,
        lstm_hidden_size: int = 128,
        n_lstm_layers: int = 1,
        lstm_kwargs: Optional[Dict[str, Any]] = None,
        activation_fn: Type[nn.Module] = nn.ReLU,
        normalize_images: bool = True,
        n_critics: int = 2,
        share_features_extractor: bool = False,
    ):
        super().__init__(
            observation_space,
            action_space,
            net_arch,
            features_extractor,
            lstm_hidden_size,  # the heads read the LSTM's hidden state
            activation_fn=activation_fn,
            normalize_images=normalize_images,
            n_critics=n_critics,
            share_features_extractor=share_features_extractor,
        )
        self.lstm = nn.LSTM(features_dim, lstm_hidden_size, num_layers=n_lstm_layers, batch_first=True, **(lstm_kwargs or {}))

    def _features(self, obs: th.Tensor) -> th.Tensor:
        with th.set_grad_enabled(not self.share_features_extractor and th.is_grad_enabled()):
            return _flat_features(self, obs)

    def forward(self, obs: th.Tensor, actions: th.Tensor, lstm_states: LSTMStates) -> th.Tensor:  # type: ignore[override]
        """Q-values ``(n, T, n_critics)`` of observation sequences from ``lstm_states``, with actions ``(n, T, action_dim)``."""
        hidden, _ = self.lstm(self._features(obs), tuple(lstm_states))
        q_input = th.cat([hidden, actions], dim=-1)
        return th.cat([q_net(q_input) for q_net in self.q_networks], dim=-1)

    def next_step_q_values(self, history: th.Tensor, next_actions: th.Tensor, lstm_states: LSTMStates) -> th.Tensor:
        """Q-values ``(n, T, n_critics)`` of steps 1 … T of ``history`` (``(n, T + 1, *obs_shape)``), whose LSTM
        reads the whole history from ``lstm_states``, with ``next_actions``."""
        padded_actions = th.cat([th.zeros_like(next_actions[:, :1]), next_actions], dim=1)
        return self(history, padded_actions, lstm_states)[:, 1:]

    def step(self, obs: th.Tensor, lstm_states: LSTMStates) -> LSTMStates:
        """The LSTM state after observation sequences ``obs`` (``(n, T, *obs_shape)``)."""
        _, states = self.lstm(self._features(obs), tuple(lstm_states))
        return LSTMStates(*states)

    def warm_up(self, obs: th.Tensor, lengths: th.Tensor, lstm_states: LSTMStates) -> LSTMStates:
        """Burn-in, as :meth:`LstmActor.warm_up`."""
        with th.no_grad():
            return warm_up_lstm(self.lstm, self._features(obs), lengths, lstm_states)


class MlpLstmPolicy(SACPolicy):
    """
    Policy for RecurrentSAC: an LSTM actor (hidden 128, 1 layer by default) whose every step's
    hidden state goes through the fully connected head (``net_arch``) to the squashed-Gaussian parameters,
    and SB3's twin MLP critics ``Q(s, a)`` with targets; ``enable_critic_lstm=True`` gives a recurrent critic.

    ``predict(observation, state, episode_start, deterministic)`` works as in sb3-contrib's RecurrentPPO:
    ``state`` is the actor's ``(h, c)``, each ``(n_lstm_layers, n_envs, lstm_hidden_size)``.

    :param observation_space: Observation space (``Box``; ``Dict`` with ``MultiInputLstmPolicy``)
    :param action_space: Action space (``Box``, any shape)
    :param lr_schedule: Learning rate schedule of both optimizers (RecurrentSAC then sets the critic's own)
    :param net_arch: Fully connected layers, as in SB3's SAC (list, or dict with ``pi`` and ``qf``);
        the actor's follow the LSTM
    :param activation_fn: Activation function
    :param use_sde: Not supported (must be False)
    :param log_std_init: Unused without gSDE (kept for SB3's signature)
    :param use_expln: Unused without gSDE (kept for SB3's signature)
    :param clip_mean: Unused without gSDE (kept for SB3's signature)
    :param features_extractor_class: Features extractor of one observation
    :param features_extractor_kwargs: Keyword arguments of the features extractor
    :param normalize_images: Whether to divide image observations by 255
    :param optimizer_class: The optimizer, ``th.optim.Adam`` by default
    :param optimizer_kwargs: Additional keyword arguments of the optimizer, excluding the learning rate
    :param n_critics: Number of critic networks
    :param share_features_extractor: Whether actor and critic share the features extractor
    :param lstm_hidden_size: Hidden units of each LSTM layer (actor, and critic if recurrent)
    :param n_lstm_layers: Number of LSTM layers
    :param enable_critic_lstm: Give the critic its own LSTM over the observations
    :param lstm_kwargs: Extra keyword arguments of ``nn.LSTM``
    :param layer_norm: A LayerNorm after each hidden linear layer of the critics' Q heads
        (:mod:`sb3_slgail.common.critics`, RLPD); False (default): SB3's critic
    """

    actor: LstmActor
    critic: Union[SequenceCritic, LstmCritic]
    critic_target: Union[SequenceCritic, LstmCritic]

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        lr_schedule: Schedule,
        net_arch: Optional[Union[List[int], Dict[str, List[int]]]] = None,
        activation_fn: Type[nn.Module] = nn.ReLU,
        use_sde: bool = False,
        log_std_init: float = -3,
        use_expln: bool = False,
        clip_mean: float = 2.0,
        features_extractor_class: Type[BaseFeaturesExtractor] = FlattenExtractor,
        features_extractor_kwargs: Optional[Dict[str, Any]] = None,
        normalize_images: bool = True,
        optimizer_class: Type[th.optim.Optimizer] = th.optim.Adam,
        optimizer_kwargs: Optional[Dict[str, Any]] = None,
        n_critics: int = 2,
        share_features_extractor: bool = False,
        lstm_hidden_size: int = 128,
        n_lstm_layers: int = 1,
        enable_critic_lstm: bool = False,
        lstm_kwargs: Optional[Dict[str, Any]] = None,
        layer_norm: bool = False,
    ):
        if use_sde:
            raise ValueError("MlpLstmPolicy does not support gSDE (use_sde=True)")
        check_layer_norm(layer_norm)
        if not isinstance(observation_space, (spaces.Box, spaces.Dict)):
            raise ValueError(
                f"{type(self).__name__} needs a Box observation space (or a Dict one, with MultiInputLstmPolicy), "
                f"got {observation_space}"
            )
        if isinstance(observation_space, spaces.Dict) and features_extractor_class is FlattenExtractor:
            raise ValueError(f"{type(self).__name__} cannot flatten a Dict observation space: use MultiInputLstmPolicy")
        if lstm_hidden_size < 1 or n_lstm_layers < 1:
            raise ValueError(
                f"lstm_hidden_size and n_lstm_layers must be positive, got {lstm_hidden_size} and {n_lstm_layers}"
            )
        if lstm_kwargs is not None and "batch_first" in lstm_kwargs:
            raise ValueError("lstm_kwargs must not set batch_first: the policy's LSTMs are batch-first")
        self.lstm_hidden_size = lstm_hidden_size
        self.n_lstm_layers = n_lstm_layers
        self.enable_critic_lstm = enable_critic_lstm
        self.lstm_kwargs = lstm_kwargs or {}
        self.layer_norm = layer_norm
        super().__init__(
            observation_space,
            action_space,
            lr_schedule,
            net_arch=net_arch,
            activation_fn=activation_fn,
            use_sde=False,
            log_std_init=log_std_init,
            use_expln=use_expln,
            clip_mean=clip_mean,
            features_extractor_class=features_extractor_class,
            features_extractor_kwargs=features_extractor_kwargs,
            normalize_images=normalize_images,
            optimizer_class=optimizer_class,
            optimizer_kwargs=optimizer_kwargs,
            n_critics=n_critics,
            share_features_extractor=share_features_extractor,
        )

    def _get_constructor_parameters(self) -> Dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(self._lstm_arguments(), enable_critic_lstm=self.enable_critic_lstm, layer_norm=self.layer_norm)
        return data

    def _lstm_arguments(self) -> Dict[str, Any]:
        return dict(lstm_hidden_size=self.lstm_hidden_size, n_lstm_layers=self.n_lstm_layers, lstm_kwargs=self.lstm_kwargs)

    def make_actor(self, features_extractor: Optional[BaseFeaturesExtractor] = None) -> LstmActor:  # type: ignore[override]
        kwargs = self._update_features_extractor(self.actor_kwargs, features_extractor)
        return LstmActor(
            observation_space=kwargs["observation_space"],
            action_space=kwargs["action_space"],
            net_arch=kwargs["net_arch"],
            features_extractor=kwargs["features_extractor"],
            features_dim=kwargs["features_dim"],
            activation_fn=kwargs["activation_fn"],
            normalize_images=kwargs["normalize_images"],
            **self._lstm_arguments(),
        ).to(self.device)

    def make_critic(  # type: ignore[override]
        self, features_extractor: Optional[BaseFeaturesExtractor] = None
    ) -> Union[SequenceCritic, LstmCritic]:
        kwargs = self._update_features_extractor(self.critic_kwargs, features_extractor)
        if self.enable_critic_lstm:
            critic: Union[SequenceCritic, LstmCritic] = LstmCritic(**kwargs, **self._lstm_arguments()).to(self.device)
        else:
            critic = SequenceCritic(**kwargs).to(self.device)
        return add_layer_norm(critic) if self.layer_norm else critic

    def initial_state(self, n_envs: int) -> RecurrentStates:
        """Zero states of ``n_envs`` episodes that start (the critic's only with ``enable_critic_lstm``)."""
        size = (self.n_lstm_layers, n_envs, self.lstm_hidden_size)
        return RecurrentStates(
            LSTMStates.zeros(*size, self.device), LSTMStates.zeros(*size, self.device) if self.enable_critic_lstm else None
        )

    def rollout_step(self, observation: np.ndarray, states: RecurrentStates) -> Tuple[np.ndarray, RecurrentStates]:
        """
        One stochastic step of every env during data collection: squashed actions ``(n_envs, *action_shape)`` in
        [-1, 1] and the states after this observation (the critic's LSTM advances too, for the buffer).
        """
        obs, _ = self.obs_to_tensor(observation)
        with th.no_grad():
            actions, actor_states = self.actor(_add_time(obs), states.actor)
            critic_states = None
            if isinstance(self.critic, LstmCritic) and states.critic is not None:
                critic_states = self.critic.step(_add_time(obs), states.critic)
        return self._shaped(actions[:, 0]), RecurrentStates(actor_states, critic_states)

    def _shaped(self, actions: th.Tensor) -> np.ndarray:
        """Flat actions ``(n, action_dim)`` as an array ``(n, *action_space.shape)``, as SB3's ``BasePolicy.predict``."""
        return actions.cpu().numpy().reshape((-1, *self.action_space.shape))

    def _predict(self, observation: th.Tensor, deterministic: bool = False) -> th.Tensor:
        return self.actor._predict(observation, deterministic)

    def _actor_states(
        self, state: Optional[Tuple[np.ndarray, ...]], episode_start: Optional[np.ndarray], n_envs: int
    ) -> LSTMStates:
        """The actor state to continue from, checked, with the episodes that start reset."""
        expected = (self.n_lstm_layers, n_envs, self.lstm_hidden_size)
        if state is None:
            states = LSTMStates.zeros(*expected, self.device)
        else:
            if len(state) != 2 or any(np.shape(part) != expected for part in state):
                raise ValueError(
                    f"state must be the (h, c) returned by predict, each of shape {expected} "
                    f"(n_lstm_layers, n_envs, lstm_hidden_size), got shapes {[np.shape(part) for part in state]}"
                )
            states = LSTMStates(*(th.as_tensor(np.asarray(part), dtype=th.float32, device=self.device) for part in state))
        if episode_start is not None:
            starts = np.asarray(episode_start, dtype=np.float32).reshape(-1)
            if starts.shape != (n_envs,):
                raise ValueError(f"episode_start must have one flag per env ({n_envs}), got shape {np.shape(episode_start)}")
            states = states.reset(th.as_tensor(starts, device=self.device))
        return states

    def predict(  # type: ignore[override]
        self,
        observation: Union[np.ndarray, Dict[str, np.ndarray]],
        state: Optional[Tuple[np.ndarray, ...]] = None,
        episode_start: Optional[np.ndarray] = None,
        deterministic: bool = False,
    ) -> Tuple[np.ndarray, Tuple[np.ndarray, ...]]:
        """
        Action(s) for an observation (or a batch, one per env), continuing from ``state``.

        :param observation: The observation(s)
        :param state: The actor's ``(h, c)`` returned by the previous call; ``None`` starts from zeros
        :param episode_start: Per env, whether this observation starts an episode (its state is reset)
        :param deterministic: Return the mean action instead of a sample
        :return: the action(s) in the action space's scale and the next state
        """
        self.set_training_mode(False)
        obs, vectorized_env = self.obs_to_tensor(observation)
        lstm_states = self._actor_states(state, episode_start, observation_batch_shape(obs, 1)[0])
        with th.no_grad():
            actions, next_states = self.actor(_add_time(obs), lstm_states, deterministic)
        unscaled = self.unscale_action(self._shaped(actions[:, 0]))
        if not vectorized_env:
            unscaled = unscaled.squeeze(axis=0)
        return unscaled, (next_states.hidden.cpu().numpy(), next_states.cell.cpu().numpy())


class CnnLstmPolicy(MlpLstmPolicy):
    """:class:`MlpLstmPolicy` on image observations: ``NatureCNN`` features of each frame enter the LSTM
    (sb3-contrib's ``CnnLstmPolicy``). Same arguments; images are channel-first (SB3 wraps the env in
    ``VecTransposeImage``) and divided by 255 (``normalize_images``)."""

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        lr_schedule: Schedule,
        *args: Any,
        features_extractor_class: Type[BaseFeaturesExtractor] = NatureCNN,
        **kwargs: Any,
    ):
        super().__init__(observation_space, action_space, lr_schedule, *args, features_extractor_class=features_extractor_class, **kwargs)


class MultiInputLstmPolicy(MlpLstmPolicy):
    """:class:`MlpLstmPolicy` on ``Dict`` observations: ``CombinedExtractor`` features (a CNN per image key,
    a flatten per vector key, concatenated) enter the LSTM (sb3-contrib's ``MultiInputLstmPolicy``).
    Same arguments."""

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        lr_schedule: Schedule,
        *args: Any,
        features_extractor_class: Type[BaseFeaturesExtractor] = CombinedExtractor,
        **kwargs: Any,
    ):
        super().__init__(observation_space, action_space, lr_schedule, *args, features_extractor_class=features_extractor_class, **kwargs)
