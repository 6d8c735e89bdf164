"""SB3 callbacks of sb3-slgail."""

from sb3_slgail.callbacks.rerun_callback import RerunCallback

__all__ = ["RerunCallback"]
