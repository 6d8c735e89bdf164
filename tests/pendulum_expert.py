"""A hand-written Pendulum-v1 expert (energy pumping + PD at the top), with SB3's ``predict`` signature."""

import numpy as np


class PendulumExpert:
    """Swing-up by energy pumping, then a saturated PD catch near upright (Pendulum-v1: g = 10, m = l = 1)."""

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        obs = np.atleast_2d(obs)
        cos, sin, w = obs[:, 0], obs[:, 1], obs[:, 2]
        theta = np.arctan2(sin, cos)
        energy = 0.5 * w**2 + 15.0 * (cos - 1.0)  # 0 at upright rest, −30 hanging
        pump = np.where(energy < 0, 2.0 * np.sign(w + 1e-6), -0.5 * np.sign(w))
        catch = -(10.0 * theta + 2.0 * w)
        near = (np.abs(theta) < 0.6) & (np.abs(w) < 5.0)
        action = np.clip(np.where(near, catch, pump), -2.0, 2.0).astype(np.float32)[:, None]
        return action, state
