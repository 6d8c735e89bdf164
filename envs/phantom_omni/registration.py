"""Gymnasium registration of the Phantom Omni environments (``import phantom_omni`` calls it).

Kept free of module-level gymnasium imports, so importing the ids costs nothing.
"""

DFENV_ID = "PhantomOmniTracking-v0"
DENV_ID = "PhantomOmniTrackingDisturbed-v0"

ENV_KWARGS = {
    DFENV_ID: {},
    DENV_ID: {"disturbance_probability": 0.2, "disturbance_scale": 5.0},
}
"""Registered variants: DFENV (disturbance-free) and DENV (Eq. 26: p = 0.2, scale 5 N·m)."""


def register_envs() -> None:
    """Register both environments with gymnasium (idempotent)."""
    from gymnasium.envs.registration import register, registry

    for env_id, kwargs in ENV_KWARGS.items():
        if env_id not in registry:
            register(id=env_id, entry_point="phantom_omni.env:PhantomOmniTrackingEnv", kwargs=dict(kwargs))
