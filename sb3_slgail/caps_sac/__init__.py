"""CAPSSAC: SAC with the CAPS action-smoothness terms in its actor loss (Mysore et al. 2021)."""

from sb3_slgail.caps_sac.caps_sac import CAPSSAC

__all__ = ["CAPSSAC"]
