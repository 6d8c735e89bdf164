"""Tracking metrics of the paper (Eqs. 27–29) and the geometric floor of the paper's reference.

Per axis ``i`` of the tip error ``e = x − x_d`` and per joint ``j`` of the applied torque τ (after
saturation, disturbance excluded), over the T steps of an episode::

    RMSE_i = sqrt(mean_t e_i²)      AAE_i = mean_t |e_i|      AAT_j = mean_t |τ_j|
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from phantom_omni import dynamics
from phantom_omni.references import PaperReference

__all__ = ["TrackingMetrics", "tracking_metrics", "geometric_floor"]


@dataclass
class TrackingMetrics:
    """AAE and RMSE per axis (m), AAT per joint (N·m) of one episode (Eqs. 27–29)."""

    aae: np.ndarray
    rmse: np.ndarray
    aat: np.ndarray

    def as_dict(self) -> dict[str, list[float]]:
        return {"aae": self.aae.tolist(), "rmse": self.rmse.tolist(), "aat": self.aat.tolist()}


def tracking_metrics(errors: np.ndarray, torques: np.ndarray) -> TrackingMetrics:
    """Metrics of Eqs. 27–29 from errors (T, 3) in metres and applied torques (T, 3) in N·m."""
    errors = np.asarray(errors, dtype=np.float64)
    torques = np.asarray(torques, dtype=np.float64)
    if errors.ndim != 2 or errors.shape[1] != 3 or torques.shape != errors.shape:
        raise ValueError(f"errors and torques must both have shape (T, 3), got {errors.shape} and {torques.shape}")
    if errors.shape[0] == 0:
        raise ValueError("cannot compute tracking metrics of an empty episode")
    return TrackingMetrics(
        aae=np.mean(np.abs(errors), axis=0),
        rmse=np.sqrt(np.mean(errors**2, axis=0)),
        aat=np.mean(np.abs(torques), axis=0),
    )



def geometric_floor(n_steps: int = 3000, dt: float = 0.01) -> TrackingMetrics:
    """Error of the best possible tip path on the paper's reference: x_d projected onto the workspace.

    Part of Eq. 25 lies outside the reachable sphere ``|x| ≤ l2 + l3``; the closest reachable point is
    its radial projection, so no controller can have a smaller error at any step. AAT is reported as 0.
    """
    target = PaperReference().position(dt * np.arange(1, n_steps + 1))
    best = dynamics.forward_kinematics(dynamics.inverse_kinematics(target))
    return tracking_metrics(best - target, np.zeros_like(target))
