"""Named tuples for recurrent state and sampled sequence batches.

Shapes follow ``torch.nn.LSTM``: a state is ``(hidden, cell)``, each ``(n_layers, n_sequences, hidden_size)``.
The replay buffer stores one env's state at one step as an array ``(k, n_layers, hidden_size)``, with
``k = 2`` for the actor's ``(h, c)`` and ``k = 4`` when a recurrent critic adds its own ``(h, c)``;
:meth:`RecurrentStates.pack` and :meth:`RecurrentStates.unpack` convert between the two layouts.
"""

from __future__ import annotations

from typing import Callable, Dict, NamedTuple, Optional, Tuple, Union

import torch as th

Observations = Union[th.Tensor, Dict[str, th.Tensor]]
"""A batch of observations: a tensor, or a dict of tensors for a ``Dict`` observation space."""


def map_observations(function: Callable[[th.Tensor], th.Tensor], obs: Observations) -> Observations:
    """``function`` applied to a tensor of observations, or to each tensor of a dict of them."""
    return {key: function(value) for key, value in obs.items()} if isinstance(obs, dict) else function(obs)


def observation_batch_shape(obs: Observations, n_dims: int) -> Tuple[int, ...]:
    """The first ``n_dims`` (batch) dimensions of a tensor of observations or of a dict of them."""
    first = next(iter(obs.values())) if isinstance(obs, dict) else obs
    return tuple(first.shape[:n_dims])


class LSTMStates(NamedTuple):
    """``(hidden, cell)`` of an ``nn.LSTM``, each ``(n_layers, n_sequences, hidden_size)``; passes as ``hx``."""

    hidden: th.Tensor
    cell: th.Tensor

    def reset(self, episode_starts: th.Tensor) -> LSTMStates:
        """Zero the state of every sequence whose ``episode_starts`` (shape ``(n_sequences,)``) is true."""
        keep = (1.0 - episode_starts.float()).view(1, -1, 1)
        return LSTMStates(self.hidden * keep, self.cell * keep)

    @classmethod
    def zeros(cls, n_layers: int, n_sequences: int, hidden_size: int, device: th.device) -> LSTMStates:
        """The state an episode starts from."""
        zeros = th.zeros(n_layers, n_sequences, hidden_size, device=device)
        return cls(zeros, zeros.clone())


class RecurrentStates(NamedTuple):
    """Recurrent state of a RecurrentSAC policy: the actor's LSTM, and the critic's (``None`` for an MLP critic)."""

    actor: LSTMStates
    critic: Optional[LSTMStates] = None

    def reset(self, episode_starts: th.Tensor) -> RecurrentStates:
        """Zero the states of the sequences that start an episode."""
        return RecurrentStates(
            self.actor.reset(episode_starts), None if self.critic is None else self.critic.reset(episode_starts)
        )

    def pack(self) -> th.Tensor:
        """One tensor ``(n_sequences, k, n_layers, hidden_size)``, the layout the replay buffer stores."""
        parts = list(self.actor) + ([] if self.critic is None else list(self.critic))
        return th.stack(parts, dim=0).permute(2, 0, 1, 3)

    @classmethod
    def unpack(cls, packed: th.Tensor) -> RecurrentStates:
        """Inverse of :meth:`pack`; ``k`` = 2 gives an actor state only, ``k`` = 4 adds the critic's."""
        if packed.ndim != 4 or packed.shape[1] not in (2, 4):
            raise ValueError(
                f"packed recurrent states must have shape (n_sequences, 2 or 4, n_layers, hidden_size), got {tuple(packed.shape)}"
            )
        parts = packed.permute(1, 2, 0, 3).contiguous()
        actor = LSTMStates(parts[0], parts[1])
        critic = LSTMStates(parts[2], parts[3]) if packed.shape[1] == 4 else None
        return cls(actor, critic)


class SequenceReplayBufferSamples(NamedTuple):
    """A batch of ``n`` windows of ``sequence_length`` contiguous steps of one episode each.

    Steps are left-aligned; ``mask`` is 1 on the steps that hold a transition and 0 on the padding
    after an episode end or the write head. The optional burn-in prefix holds up to ``burn_in`` steps
    just before each window (left-aligned, ``burn_in_lengths`` of them valid); it only warms the hidden
    state. ``hidden_states`` is the stored state the policy entered the first step (of the burn-in, or
    of the window when there is none) with, or ``None`` when windows start from zeros.

    Shapes: ``observations``, ``next_observations`` ``(n, T, *obs_shape)`` (a dict of such tensors for a
    ``Dict`` observation space); ``actions`` ``(n, T, action_dim)``
    (scaled to [-1, 1] like SB3 stores them); ``rewards``, ``dones``, ``mask`` ``(n, T)``;
    ``burn_in_observations`` ``(n, burn_in, *obs_shape)``; ``burn_in_lengths`` ``(n,)``;
    ``hidden_states`` ``(n, k, n_layers, hidden_size)``. ``dones`` is 1 only for true terminations
    (time-limit truncations are 0, as in SB3).
    """

    observations: Observations
    actions: th.Tensor
    next_observations: Observations
    dones: th.Tensor
    rewards: th.Tensor
    mask: th.Tensor
    burn_in_observations: Observations
    burn_in_lengths: th.Tensor
    hidden_states: Optional[th.Tensor]
