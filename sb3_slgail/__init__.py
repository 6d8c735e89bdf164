"""sb3-slgail: recurrent SAC and off-policy GAIL for trajectory tracking, in the Stable-Baselines3 API."""

__version__ = "0.1.0"
