"""Model-based yardstick: computed-torque control with the exact model of Eq. 1.

Joint-space computed torque with PID on the inverse-kinematics target, saturated at ±τ_max::

    θ_d = IK(proj(x_d))                         closest reachable point, elbow up (θ3 > 0)
    θ̇_d, θ̈_d                                   backward differences of θ_d over the control period
    v   = θ̈_d + K_d (θ̇_d − θ̇) + K_p (θ_d − θ) + K_i ∫(θ_d − θ) dt
    τ   = clip(M(θ) v + C(θ, θ̇) θ̇ + G(θ), −τ_max, τ_max)

The loop is feedback-linearised, so each joint error obeys ë + K_d ė + K_p e + K_i ∫e = 0 while the
torque does not saturate. Default gains: ω_n = 35 rad/s, ζ = 1, K_p = ω_n², K_d = 2ζω_n,
K_i = 0.3 ω_n³; the integral term rejects the slowly varying mean of the Eq. 26 disturbance. ``proj``
projects out-of-reach targets radially onto the workspace sphere ``|x| ≤ l2 + l3``, the closest
reachable point.

The controller behaves like an SB3 model: ``predict(obs, state, episode_start, deterministic)``
returns ``(actions, state)`` and carries its target history in ``state``.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from phantom_omni import dynamics
from phantom_omni.dynamics import PhantomOmniParams

__all__ = ["ComputedTorqueController"]


class ComputedTorqueController:
    """Computed-torque PID controller on the exact Phantom Omni model.

    :param kp: proportional gain per joint (1/s²)
    :param kd: derivative gain per joint (1/s)
    :param ki: integral gain per joint (1/s³)
    :param integral_limit: bound on each joint's error integral (rad·s), anti-windup
    :param dt: control period (s), used for the target derivatives and the integral
    :param torque_limit: saturation (N·m)
    :param params: physical parameters of the model
    """

    def __init__(
        self,
        kp: float | Sequence[float] = 1225.0,
        kd: float | Sequence[float] = 70.0,
        ki: float | Sequence[float] = 12862.5,
        integral_limit: float = 0.05,
        dt: float = 0.01,
        torque_limit: float = 5.0,
        params: PhantomOmniParams | None = None,
    ):
        self.kp = np.broadcast_to(np.asarray(kp, dtype=np.float64), (3,)).copy()
        self.kd = np.broadcast_to(np.asarray(kd, dtype=np.float64), (3,)).copy()
        self.ki = np.broadcast_to(np.asarray(ki, dtype=np.float64), (3,)).copy()
        self.integral_limit = float(integral_limit)
        self.dt = float(dt)
        self.torque_limit = float(torque_limit)
        self.params = params or dynamics.DEFAULT_PARAMS

    @classmethod
    def for_env(cls, env, **kwargs) -> "ComputedTorqueController":
        """A controller matched to ``env``'s period, torque limit and parameters."""
        base = env.unwrapped
        return cls(dt=base.dt, torque_limit=base.torque_limit, params=base.params, **kwargs)

    def predict(
        self,
        observation: np.ndarray,
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        """Torques for one observation (24,) or a batch (N, 24); ``state`` as returned last call."""
        obs = np.asarray(observation, dtype=np.float64)
        single = obs.ndim == 1
        obs = np.atleast_2d(obs)
        if obs.shape[1] != 24:
            raise ValueError(f"expected observations of 24 entries (Eq. 20), got shape {np.shape(observation)}")
        n = obs.shape[0]
        theta, dtheta, target = obs[:, 0:3], obs[:, 3:6], obs[:, 12:15]
        theta_d = dynamics.inverse_kinematics(target, self.params, elbow=1.0)

        fresh = np.ones(n, dtype=bool) if state is None else np.asarray(
            episode_start if episode_start is not None else np.zeros(n, dtype=bool), dtype=bool
        ).reshape(n)
        prev_theta_d, prev_dtheta_d, integral = (
            (theta_d.copy(), np.zeros((n, 3)), np.zeros((n, 3))) if state is None else (s.copy() for s in state)
        )
        prev_theta_d[fresh] = theta_d[fresh]
        prev_dtheta_d[fresh] = 0.0
        integral[fresh] = 0.0

        step = theta_d - prev_theta_d
        step[:, 0] = np.angle(np.exp(1j * step[:, 0]))  # the base angle wraps at ±π
        dtheta_d = step / self.dt
        ddtheta_d = (dtheta_d - prev_dtheta_d) / self.dt
        ddtheta_d[fresh] = 0.0
        error = theta_d - theta
        error[:, 0] = np.angle(np.exp(1j * error[:, 0]))
        integral = np.clip(integral + error * self.dt, -self.integral_limit, self.integral_limit)

        v = ddtheta_d + self.kd * (dtheta_d - dtheta) + self.kp * error + self.ki * integral
        mass, coriolis, grav = dynamics.model_matrices(theta, dtheta, self.params)
        tau = np.einsum("nij,nj->ni", mass, v) + np.einsum("nij,nj->ni", coriolis, dtheta) + grav
        tau = np.clip(tau, -self.torque_limit, self.torque_limit).astype(np.float32)
        new_state = (theta_d, dtheta_d, integral)
        return (tau[0] if single else tau), new_state
