"""Off-policy adversarial imitation: SLGAIL (RecurrentSAC generator) and SACGAIL (SAC generator)."""

from sb3_slgail.slgail.adversarial import REWARD_FORMS, AdversarialReward, RewardRelabellingMixin
from sb3_slgail.slgail.sac_gail import RelabellingReplayBuffer, SACGAIL
from sb3_slgail.slgail.slgail import SLGAIL, RelabellingSequenceReplayBuffer

__all__ = ["REWARD_FORMS", "AdversarialReward", "RewardRelabellingMixin", "RelabellingReplayBuffer", "SACGAIL",
           "SLGAIL", "RelabellingSequenceReplayBuffer"]
