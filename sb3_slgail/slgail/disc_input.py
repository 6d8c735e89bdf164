"""The discriminator's observation scale: as the generator sees them, or standardised by the expert.

With ``VecNormalize`` the generator, the discriminator and the demonstrations share one observation
normalisation (the issue's requirement), whose statistics are those of everything the replay buffer
ever held: on the plant, the tracking error e has a standard deviation of ≈ 50 mm there, while the
expert's own e spreads ≈ 5 mm. A gradient penalty (‖∇f‖ ≈ 1, WGAN-GP / DAC) acts in the space the
discriminator sees, so with the shared scale a 2 mm tip error is 0.04 input units and can move the
logit by at most ≈ 0.04 — the flat reward near the expert measured by
``benchmarks/discriminator_sensitivity.py``. Standardising the discriminator's observations by the
demonstrations' own mean and spread (per dimension)::

    z_E = (s − μ_E) / σ_E

puts a 2 mm error at ≈ 0.4 units instead. Generator observations arrive normalised by the current
VecNormalize statistics (mean m, variance v, ε), so ``s = z·√(v + ε) + m`` and z_E is affine in the
normalised observation, computed at every batch from the statistics of that moment (VecNormalize's
clipping, ±10 of its own standard deviations, is not undone: beyond it the observation is far from any
expert state anyway). μ_E and σ_E are fixed when the demonstrations are first loaded and saved with the
model, so a loaded discriminator keeps the geometry it was trained in.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
import torch as th

__all__ = ["DISC_OBS_SCALES", "ExpertObsStandardizer", "expert_obs_statistics"]

DISC_OBS_SCALES = ("training", "expert")
"""``"training"``: the discriminator sees observations as the generator does; ``"expert"``: z_E above."""

RELATIVE_STD_FLOOR = 1e-2
"""σ_E of a dimension is at least this fraction of its root-mean-square over the demonstrations, so a
dimension the expert holds (nearly) constant is not blown up into huge inputs."""


def expert_obs_statistics(observations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-dimension mean and (floored) standard deviation of the expert's raw observations (N, D)."""
    obs = np.asarray(observations, dtype=np.float64)
    if obs.ndim != 2 or len(obs) < 2:
        raise ValueError(f"expert observations must be (N >= 2, D) to standardise by, got shape {obs.shape}")
    if not np.all(np.isfinite(obs)):
        raise ValueError("expert observations contain NaN or inf: cannot standardise the discriminator's input by them")
    mean, std = obs.mean(axis=0), obs.std(axis=0)
    rms = np.sqrt(np.mean(obs ** 2, axis=0))
    std = np.maximum(std, RELATIVE_STD_FLOOR * rms + 1e-8)
    return mean.astype(np.float32), std.astype(np.float32)


class ExpertObsStandardizer:
    """Maps the observations the generator sees to the discriminator's expert-standardised ones.

    :param mean: μ_E, the expert's per-dimension mean of raw observations
    :param std: σ_E, the expert's per-dimension standard deviation (floored, :func:`expert_obs_statistics`)
    :param vec_normalize: returns the training's ``VecNormalize`` (or ``None`` if observations are not
        normalised), asked at every call since its statistics move while training
    :param device: torch device of the discriminator
    """

    def __init__(self, mean: np.ndarray, std: np.ndarray, vec_normalize: Callable[[], Any | None],
                 device: th.device | str = "cpu"):
        mean, std = np.asarray(mean, dtype=np.float64), np.asarray(std, dtype=np.float64)
        if mean.shape != std.shape or mean.ndim != 1:
            raise ValueError(f"mean and std must be vectors of one shape, got {mean.shape} and {std.shape}")
        if not (np.all(np.isfinite(std)) and np.all(std > 0)):
            raise ValueError("std must be finite and > 0 in every dimension")
        self.mean, self.std = mean, std
        self.vec_normalize = vec_normalize
        self.device = th.device(device)
        self._key: tuple | None = None
        self._affine: tuple[th.Tensor, th.Tensor] | None = None

    def affine(self) -> tuple[th.Tensor, th.Tensor]:
        """(a, b) with z_E = z·a + b for observations z as the generator sees them (cached per statistics)."""
        vec_normalize = self.vec_normalize()
        rms = getattr(vec_normalize, "obs_rms", None) if vec_normalize is not None and vec_normalize.norm_obs else None
        if rms is None:
            key: tuple = ("raw",)
            scale, shift = np.ones_like(self.mean), np.zeros_like(self.mean)
        else:
            key = (id(rms), float(rms.count), float(vec_normalize.epsilon))
            scale, shift = np.sqrt(rms.var + vec_normalize.epsilon), rms.mean
        if key != self._key or self._affine is None:
            if np.shape(scale) != self.mean.shape:
                raise ValueError(f"the expert's observation statistics have shape {self.mean.shape}, "
                                 f"the VecNormalize statistics {np.shape(scale)}")
            a = scale / self.std
            b = (shift - self.mean) / self.std
            self._affine = (th.as_tensor(a, dtype=th.float32, device=self.device),
                            th.as_tensor(b, dtype=th.float32, device=self.device))
            self._key = key
        return self._affine

    def __call__(self, obs: th.Tensor) -> th.Tensor:
        """Observations as the generator sees them (..., D) → expert-standardised (..., D)."""
        a, b = self.affine()
        return obs * a + b

    def from_raw(self, obs: np.ndarray) -> np.ndarray:
        """Raw env observations (..., D) → expert-standardised, without any VecNormalize."""
        return ((np.asarray(obs, dtype=np.float64) - self.mean) / self.std).astype(np.float32)
