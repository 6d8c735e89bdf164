"""The 3-DoF Phantom Omni tracking plant of the SL-GAIL paper (Hu et al., Biomimetics 2024).

Importing this package registers (``gym.make("phantom_omni:PhantomOmniTracking-v0")`` imports it):

* ``PhantomOmniTracking-v0`` — the disturbance-free environment (DFENV of the paper).
* ``PhantomOmniTrackingDisturbed-v0`` — the disturbed environment (DENV, Eq. 26: p = 0.2, scale 5 N·m).
"""

from phantom_omni.registration import DENV_ID, DFENV_ID, register_envs

from phantom_omni.env import PhantomOmniTrackingEnv  # noqa: E402

register_envs()

__all__ = ["PhantomOmniTrackingEnv", "register_envs", "DFENV_ID", "DENV_ID"]
