"""Off-policy adversarial imitation: SLGAIL (RecurrentSAC generator) and SACGAIL (SAC generator)."""

from sb3_slgail.slgail.adversarial import REWARD_FORMS, AdversarialReward
from sb3_slgail.slgail.off_policy_gail import AdversarialImitationMixin
from sb3_slgail.slgail.sac_gail import SACGAIL
from sb3_slgail.slgail.slgail import SLGAIL

__all__ = ["REWARD_FORMS", "AdversarialImitationMixin", "AdversarialReward", "SACGAIL", "SLGAIL"]
