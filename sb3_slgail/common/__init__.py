"""What the recurrent algorithms share: the sequence replay buffer and the recurrent state types."""

from sb3_slgail.common.recurrent_types import LSTMStates, RecurrentStates, SequenceReplayBufferSamples
from sb3_slgail.common.sequence_buffer import DictSequenceReplayBuffer, SequenceReplayBuffer

__all__ = ["DictSequenceReplayBuffer", "LSTMStates", "RecurrentStates", "SequenceReplayBufferSamples", "SequenceReplayBuffer"]
