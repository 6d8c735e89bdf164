"""Frozen observation normalisation: apply a training run's ``VecNormalize`` statistics, never update them."""

from __future__ import annotations

import os
from typing import Union

from stable_baselines3.common.vec_env import VecEnv, VecNormalize

__all__ = ["frozen_vec_normalize"]


def frozen_vec_normalize(statistics: Union[VecNormalize, str, os.PathLike], venv: VecEnv) -> VecNormalize:
    """Wrap ``venv`` in a copy of ``statistics`` (a ``VecNormalize`` or the path of a ``vecnormalize.pkl``)
    that normalises observations only and never updates its running mean and variance.

    A path is read with ``VecNormalize.load`` (a pickle: trusted files only; check untrusted ones with
    :func:`sb3_slgail.files.load_vecnormalize` first).
    """
    if isinstance(statistics, VecNormalize):
        wrapped = VecNormalize(venv, norm_obs=statistics.norm_obs, norm_reward=False, clip_obs=statistics.clip_obs)
        wrapped.obs_rms = statistics.obs_rms.copy() if hasattr(statistics.obs_rms, "copy") else statistics.obs_rms
        wrapped.epsilon = statistics.epsilon
    else:
        wrapped = VecNormalize.load(str(statistics), venv)
    wrapped.training = False
    wrapped.norm_reward = False
    return wrapped
