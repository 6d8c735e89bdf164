"""sb3-slgail: recurrent SAC and off-policy GAIL for trajectory tracking, in the Stable-Baselines3 API."""

from sb3_slgail.caps_sac import CAPSSAC
from sb3_slgail.recurrent_sac import RecurrentSAC
from sb3_slgail.slgail import SACGAIL, SLGAIL

__version__ = "0.2.0"

__all__ = ["CAPSSAC", "RecurrentSAC", "SACGAIL", "SLGAIL", "__version__"]
