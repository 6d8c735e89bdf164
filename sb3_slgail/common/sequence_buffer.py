"""Replay buffer that samples windows of contiguous steps of one episode, for recurrent off-policy RL."""

from __future__ import annotations

from typing import Any, Dict, List, Optional, Union

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import DictReplayBuffer, ReplayBuffer
from stable_baselines3.common.type_aliases import ReplayBufferSamples
from stable_baselines3.common.vec_env import VecNormalize

from sb3_slgail.common.recurrent_types import SequenceReplayBufferSamples


class SequenceReplayBuffer(ReplayBuffer):
    """
    SB3 ``ReplayBuffer`` whose ``sample`` returns windows of ``sequence_length`` contiguous steps of one
    episode, for a recurrent policy (R2D2's stored-state + burn-in scheme, Kapturowski et al. 2019, §3).

    Each env's transitions are kept in time order in column ``env`` of ``(buffer_size // n_envs, n_envs)``
    arrays, exactly like SB3's buffer, plus an ``episode_starts`` flag per step and, optionally, the
    recurrent state the policy entered each step with. A window starts at a step drawn uniformly among the
    stored ones (and a uniform env) and runs for ``sequence_length`` steps; it never crosses an episode
    start or the write head (where the newest step meets the oldest), so it is cut there, padded and masked.
    The optional burn-in prefix holds up to ``burn_in`` steps just before the window, of the same episode
    and retained, to warm the hidden state; it enters no loss. The state that seeds the first step is the
    stored one (``store_hidden_states=True``) or zeros (``hidden_states`` is then ``None``).

    Observations are stored raw and normalised at sample time through the ``VecNormalize`` env passed to
    :meth:`sample`, rewards likewise, as SB3 does. Actions are stored as given: SB3 algorithms store them
    scaled to [-1, 1].

    Memory is linear in ``buffer_size``, all preallocated (the state array on the first ``add`` that
    carries a state, when its shape is known) and touched as it fills (:meth:`expected_nbytes`). Bytes
    per stored step with float32 observations: ``8 * obs_dim + 4 * action_dim + 13`` (obs, next obs,
    action, reward, done, timeout, episode start) plus ``4 * k * n_layers * hidden_size`` for the state
    (k = 2 for the actor's ``(h, c)``, 4 with a recurrent critic): 1 KiB per step for one 128-unit LSTM
    layer, so 1 GiB for a 1e6-step buffer. Sampling allocates only per batch; ``save_replay_buffer``
    pickles the arrays without copying them.

    :param buffer_size: Max number of transitions in the buffer (over all envs)
    :param observation_space: Observation space (``Box``)
    :param action_space: Action space
    :param device: PyTorch device of the sampled tensors
    :param n_envs: Number of parallel environments
    :param optimize_memory_usage: Not supported (must be False): a window needs each step's next observation
    :param handle_timeout_termination: Treat time-limit truncations as non-terminal (SB3's meaning)
    :param sequence_length: Steps per window; ``sample(batch_size)`` draws ``batch_size // sequence_length``
        windows, and ``batch_size`` must be a multiple of it
    :param burn_in: Max number of steps before each window used only to warm the hidden state (0: none)
    :param store_hidden_states: Keep the recurrent state of every step and seed windows with it;
        otherwise windows start from zeros
    """

    episode_starts: np.ndarray
    hidden_states: Optional[np.ndarray]

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        device: Union[th.device, str] = "auto",
        n_envs: int = 1,
        optimize_memory_usage: bool = False,
        handle_timeout_termination: bool = True,
        sequence_length: int = 16,
        burn_in: int = 0,
        store_hidden_states: bool = True,
    ):
        if optimize_memory_usage:
            raise ValueError("SequenceReplayBuffer does not support optimize_memory_usage=True")
        expected_space = spaces.Dict if isinstance(self, DictReplayBuffer) else spaces.Box
        if not isinstance(observation_space, expected_space):
            hint = " (DictSequenceReplayBuffer stores Dict observations)" if isinstance(observation_space, spaces.Dict) else ""
            raise ValueError(f"{type(self).__name__} needs a {expected_space.__name__} observation space, got {observation_space}{hint}")
        if sequence_length < 1:
            raise ValueError(f"sequence_length must be at least 1, got {sequence_length}")
        if burn_in < 0:
            raise ValueError(f"burn_in must be non-negative, got {burn_in}")
        super().__init__(
            buffer_size,
            observation_space,
            action_space,
            device=device,
            n_envs=n_envs,
            optimize_memory_usage=False,
            handle_timeout_termination=handle_timeout_termination,
        )
        self.sequence_length = sequence_length
        self.burn_in = burn_in
        self.store_hidden_states = store_hidden_states
        self.episode_starts = np.zeros((self.buffer_size, self.n_envs), dtype=bool)
        self.hidden_states = None
        # Without an explicit flag, a step starts an episode when the previous one was done.
        self._previous_dones = np.ones(self.n_envs, dtype=bool)

    @staticmethod
    def expected_nbytes(buffer_size: int, obs_dim: int, action_dim: int, state_floats: int = 0, n_envs: int = 1) -> int:
        """Bytes of the buffer's arrays once full (float32 observations and actions, as SB3 stores a ``Box``).

        ``rows * n_envs * (8 obs_dim + 4 action_dim + 13 + 4 state_floats)`` with ``rows = buffer_size // n_envs``
        and ``state_floats = k * n_layers * hidden_size`` per stored state (0 without stored states).
        """
        rows = max(buffer_size // n_envs, 1)
        return rows * n_envs * (8 * obs_dim + 4 * action_dim + 13 + 4 * state_floats)

    def add(
        self,
        obs: np.ndarray,
        next_obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: List[Dict[str, Any]],
        episode_start: Optional[np.ndarray] = None,
        hidden_state: Optional[np.ndarray] = None,
    ) -> None:
        """
        Add one step of every env.

        :param episode_start: Which envs start an episode at this step, shape ``(n_envs,)``; by default
            those whose previous step was done (and all at the first ``add``). Pass it when an env was
            reset without a done, e.g. at the start of ``learn``.
        :param hidden_state: The recurrent state each env's policy entered this step with,
            shape ``(n_envs, k, n_layers, hidden_size)``; ignored unless ``store_hidden_states``
        """
        if episode_start is None:
            episode_start = self._previous_dones
        self.episode_starts[self.pos] = np.asarray(episode_start, dtype=bool).reshape(self.n_envs)
        self._previous_dones = np.asarray(done, dtype=bool).reshape(self.n_envs).copy()
        if self.store_hidden_states:
            self._store_hidden_state(hidden_state)
        super().add(obs, next_obs, action, reward, done, infos)

    def _store_hidden_state(self, hidden_state: Optional[np.ndarray]) -> None:
        if hidden_state is None:
            if self.hidden_states is not None:
                self.hidden_states[self.pos] = 0.0
            return
        hidden_state = np.asarray(hidden_state, dtype=np.float32)
        if hidden_state.ndim != 4 or hidden_state.shape[0] != self.n_envs:
            raise ValueError(
                f"hidden_state must have shape (n_envs={self.n_envs}, k, n_layers, hidden_size), got {hidden_state.shape}"
            )
        if self.hidden_states is None:
            self.hidden_states = np.zeros((self.buffer_size, *hidden_state.shape), dtype=np.float32)
        elif self.hidden_states.shape[1:] != hidden_state.shape:
            raise ValueError(
                f"hidden_state shape {hidden_state.shape} differs from the stored states' {self.hidden_states.shape[1:]}"
            )
        self.hidden_states[self.pos] = hidden_state

    def sample(self, batch_size: int, env: Optional[VecNormalize] = None) -> SequenceReplayBufferSamples:  # type: ignore[override]
        """
        Sample ``batch_size // sequence_length`` windows.

        :param batch_size: Number of transitions, padding included; a multiple of ``sequence_length``
        :param env: ``VecNormalize`` env to normalise observations and rewards with, if any
        """
        n_windows, remainder = divmod(batch_size, self.sequence_length)
        if n_windows == 0 or remainder != 0:
            raise ValueError(
                f"batch_size ({batch_size}) must be a positive multiple of sequence_length ({self.sequence_length})"
            )
        if self.size() == 0:
            raise ValueError("cannot sample from an empty SequenceReplayBuffer")
        starts = np.random.randint(0, self.size(), size=n_windows)
        env_indices = np.random.randint(0, self.n_envs, size=n_windows)
        return self.get_windows(starts, env_indices, env)

    def sample_transitions(self, batch_size: int, env: Optional[VecNormalize] = None) -> ReplayBufferSamples:
        """
        ``batch_size`` single transitions drawn uniformly among the stored ones (SB3's ``ReplayBuffer.sample``):
        no windows, padding or states, for consumers that see transitions one at a time (a discriminator).

        :param batch_size: Number of transitions (any positive number)
        :param env: ``VecNormalize`` env to normalise observations and rewards with, if any
        """
        if self.size() == 0:
            raise ValueError("cannot sample from an empty SequenceReplayBuffer")
        return ReplayBuffer.sample(self, batch_size, env)

    def get_windows(
        self, starts: np.ndarray, env_indices: np.ndarray, env: Optional[VecNormalize] = None
    ) -> SequenceReplayBufferSamples:
        """The windows that start at buffer rows ``starts`` of envs ``env_indices`` (arrays of one length)."""
        columns = env_indices[:, None]
        steps = (starts[:, None] + np.arange(self.sequence_length)) % self.buffer_size
        # Entering step j > 0 of a window crosses a boundary if it starts an episode or is the write head.
        crossings = self.episode_starts[steps, columns] | (steps == self.pos)
        crossings[:, 0] = False
        mask = ~np.logical_or.accumulate(crossings, axis=1)

        burn_in_lengths = self._burn_in_lengths(starts, columns)
        first_steps = (starts - burn_in_lengths) % self.buffer_size
        burn_in_steps = (first_steps[:, None] + np.arange(self.burn_in)) % self.buffer_size
        burn_in_mask = np.arange(self.burn_in) < burn_in_lengths[:, None]

        valid_dones = self.dones[steps, columns] * (1.0 - self.timeouts[steps, columns])
        rewards = self._normalize_reward(self.rewards[steps, columns], env)
        hidden_states = None
        if self.store_hidden_states and self.hidden_states is not None:
            hidden_states = self._tensor(self.hidden_states[first_steps, env_indices])
        return SequenceReplayBufferSamples(
            observations=self._window_obs(self.observations, steps, columns, mask, env),
            actions=self._tensor(self.actions[steps, columns] * mask[..., None]),
            next_observations=self._window_obs(self.next_observations, steps, columns, mask, env),
            dones=self._tensor(valid_dones * mask),
            rewards=self._tensor(rewards * mask),
            mask=self._tensor(mask.astype(np.float32)),
            burn_in_observations=self._window_obs(self.observations, burn_in_steps, columns, burn_in_mask, env),
            burn_in_lengths=th.as_tensor(burn_in_lengths, device=self.device),
            hidden_states=hidden_states,
        )

    def _burn_in_lengths(self, starts: np.ndarray, columns: np.ndarray) -> np.ndarray:
        """How many retained steps of the same episode precede each start, capped at ``burn_in``."""
        if self.burn_in == 0:
            return np.zeros(len(starts), dtype=np.int64)
        oldest = self.pos if self.full else 0
        # Steps start, start-1, ..., start-burn_in+1: stepping back past one of them is impossible if it
        # starts an episode or is the oldest retained step.
        back = (starts[:, None] - np.arange(self.burn_in)) % self.buffer_size
        segment_starts = self.episode_starts[back, columns] | (back == oldest)
        return np.where(segment_starts.any(axis=1), segment_starts.argmax(axis=1), self.burn_in).astype(np.int64)

    def _window_obs(
        self,
        stored: Union[np.ndarray, Dict[str, np.ndarray]],
        steps: np.ndarray,
        columns: np.ndarray,
        mask: np.ndarray,
        env: Optional[VecNormalize],
    ) -> Union[th.Tensor, Dict[str, th.Tensor]]:
        """Observations at ``steps`` of envs ``columns``, normalised, zero where ``mask`` is 0 (per key of a dict)."""
        if isinstance(stored, dict):
            normalized = self._normalize_obs({key: values[steps, columns] for key, values in stored.items()}, env)
            return {key: self._tensor(self._masked(obs, mask)) for key, obs in normalized.items()}  # type: ignore[union-attr]
        return self._tensor(self._masked(self._normalize_obs(stored[steps, columns], env), mask))

    @staticmethod
    def _masked(obs: np.ndarray, mask: np.ndarray) -> np.ndarray:
        return obs * mask.reshape(*mask.shape, *([1] * (obs.ndim - mask.ndim)))

    def _tensor(self, array: np.ndarray) -> th.Tensor:
        return th.as_tensor(np.ascontiguousarray(array, dtype=np.float32), device=self.device)


class DictSequenceReplayBuffer(SequenceReplayBuffer, DictReplayBuffer):
    """:class:`SequenceReplayBuffer` for ``Dict`` observation spaces: observations are stored per key, as SB3's
    ``DictReplayBuffer`` does, and windows hold a dict of ``(n, T, *key_shape)`` tensors. RecurrentSAC picks it
    for a ``Dict`` observation space, as SB3 picks ``DictReplayBuffer``. Same arguments as ``SequenceReplayBuffer``;
    ``sample_transitions`` returns SB3's ``DictReplayBufferSamples``."""
