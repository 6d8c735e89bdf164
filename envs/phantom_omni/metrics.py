"""Tracking metrics of the paper (Eqs. 27–29) and the geometric floor of the paper's reference.

Per axis ``i`` of the tip error ``e = x − x_d`` and per joint ``j`` of the applied torque τ (after
saturation, disturbance excluded), over the T steps of an episode::

    RMSE_i = sqrt(mean_t e_i²)      AAE_i = mean_t |e_i|      AAT_j = mean_t |τ_j|

and, beside the paper's three, the smoothness of the torque (not in the paper; a controller that chatters
can have a small AAT and still wear out a real motor)::

    torque rate_j = mean_{t ≥ 2} |τ_j(t) − τ_j(t − 1)|      (N·m per control step; 0 for a one-step episode)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from phantom_omni import dynamics
from phantom_omni.references import PaperReference

__all__ = ["METRICS", "TrackingMetrics", "geometric_floor", "torque_rate", "tracking_metrics"]

METRICS = ("aae", "rmse", "aat", "torque_rate")
"""The fields of :class:`TrackingMetrics`, the keys of every result that reports them."""


@dataclass
class TrackingMetrics:
    """One episode's metrics.

    :param aae: AAE per axis (m), Eq. 28
    :param rmse: RMSE per axis (m), Eq. 27
    :param aat: AAT per joint (N·m), Eq. 29
    :param torque_rate: mean absolute torque change per control step, per joint (N·m)
    """

    aae: np.ndarray
    rmse: np.ndarray
    aat: np.ndarray
    torque_rate: np.ndarray

    def as_dict(self) -> dict[str, list[float]]:
        return {"aae": self.aae.tolist(), "rmse": self.rmse.tolist(), "aat": self.aat.tolist(),
                "torque_rate": self.torque_rate.tolist()}


def tracking_metrics(errors: np.ndarray, torques: np.ndarray) -> TrackingMetrics:
    """Metrics of Eqs. 27–29 and the torque rate from errors (T, 3) in metres and applied torques (T, 3) in N·m."""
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
        torque_rate=torque_rate(torques),
    )


def torque_rate(torques: np.ndarray) -> np.ndarray:
    """Mean ``|τ(t) − τ(t − 1)|`` per joint of torques (T, J), N·m per control step (zeros for T < 2)."""
    torques = np.asarray(torques, dtype=np.float64)
    if torques.ndim != 2:
        raise ValueError(f"torques must have shape (T, J), got {torques.shape}")
    if torques.shape[0] < 2:
        return np.zeros(torques.shape[1])
    return np.mean(np.abs(np.diff(torques, axis=0)), axis=0)


def geometric_floor(n_steps: int = 3000, dt: float = 0.01) -> TrackingMetrics:
    """Error of the best possible tip path on the paper's reference: x_d projected onto the workspace.

    Part of Eq. 25 lies outside the reachable sphere ``|x| ≤ l2 + l3``; the closest reachable point is
    its radial projection, so no controller can have a smaller error at any step. AAT is reported as 0.
    """
    target = PaperReference().position(dt * np.arange(1, n_steps + 1))
    best = dynamics.forward_kinematics(dynamics.inverse_kinematics(target))
    return tracking_metrics(best - target, np.zeros_like(target))
