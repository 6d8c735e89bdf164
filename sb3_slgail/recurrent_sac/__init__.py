"""RecurrentSAC: SAC with an LSTM actor (SAC-LSTM, Hu et al. 2024, Algorithm 1)."""

from sb3_slgail.recurrent_sac.policies import CnnLstmPolicy, MlpLstmPolicy, MultiInputLstmPolicy
from sb3_slgail.recurrent_sac.recurrent_sac import RecurrentSAC

__all__ = ["CnnLstmPolicy", "MlpLstmPolicy", "MultiInputLstmPolicy", "RecurrentSAC"]
