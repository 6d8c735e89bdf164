"""The 3-DoF Phantom Omni tracking plant of the SL-GAIL paper (Hu et al., Biomimetics 2024).

Importing this package registers (``gym.make("phantom_omni:PhantomOmniTracking-v0")`` imports it),
both with a 3000-step time limit (30 s):

* ``PhantomOmniTracking-v0`` — the disturbance-free environment (DFENV of the paper).
* ``PhantomOmniTrackingDisturbed-v0`` — the disturbed environment (DENV, Eq. 26: p = 0.2, scale 5 N·m).

Training curricula and task distributions are wrappers (:mod:`phantom_omni.wrappers`) that choose
each episode's reset options.
"""

from phantom_omni.registration import DENV_ID, DFENV_ID, register_envs

from phantom_omni.env import PhantomOmniTrackingEnv  # noqa: E402
from phantom_omni.wrappers import RandomTasks, ResetOptions, TrainingStarts, split_legacy_env_kwargs  # noqa: E402

register_envs()

__all__ = [
    "PhantomOmniTrackingEnv",
    "register_envs",
    "DFENV_ID",
    "DENV_ID",
    "ResetOptions",
    "TrainingStarts",
    "RandomTasks",
    "split_legacy_env_kwargs",
]
