"""SB3 callbacks of sb3-slgail."""

from sb3_slgail.callbacks.behavior_cloning_callback import BehaviorCloningCallback
from sb3_slgail.callbacks.checkpoint_callback import AtomicCheckpointCallback
from sb3_slgail.callbacks.freeze_parameters_callback import FreezeParametersCallback
from sb3_slgail.common.divergence import DivergenceCallback
from sb3_slgail.callbacks.rerun_callback import RerunCallback

__all__ = ["AtomicCheckpointCallback", "BehaviorCloningCallback", "DivergenceCallback", "FreezeParametersCallback", "RerunCallback"]
