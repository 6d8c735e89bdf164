"""RecurrentSAC: SAC with an LSTM actor (SAC-LSTM, SPEC §4)."""

from sb3_slgail.recurrent_sac.policies import CnnLstmPolicy, MlpLstmPolicy, MultiInputLstmPolicy
from sb3_slgail.recurrent_sac.recurrent_sac import RecurrentSAC

__all__ = ["CnnLstmPolicy", "MlpLstmPolicy", "MultiInputLstmPolicy", "RecurrentSAC"]
