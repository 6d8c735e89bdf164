"""Rigid-body model of the 3-DoF Phantom Omni arm (paper Eqs. 1–4, Table A1), on batches of states.

Equation of motion (Eq. 1)::

    M(θ) θ̈ + C(θ, θ̇) θ̇ + G(θ) = τ + τ_d

with, writing ``s_i = sin θ_i``, ``c_i = cos θ_i``, ``s23 = sin(θ2+θ3)``, ``c23 = cos(θ2+θ3)``::

    M = [[m11, 0, 0], [0, m22, m23], [0, m23, k3]]
        m11 = k1 + k2 c2² + k3 c23² + 2 k4 c2 c23,  m22 = k2 + k3 + 2 k4 c3,  m23 = k3 + k4 c3
    G = [0, g k5 c2 + g k6 c23, g k6 c23]                       (gradient of P = g k5 s2 + g k6 s23)
    a1 = k2 c2 s2 + k3 c23 s23 + k4 sin(2θ2+θ3),  a2 = k3 c23 s23 + k4 c2 s23,  a3 = k4 s3
    C = [[-a1 θ̇2 - a2 θ̇3, -a1 θ̇1, -a2 θ̇1], [a1 θ̇1, -a3 θ̇3, -a3 (θ̇2+θ̇3)], [a2 θ̇1, a3 θ̇2, 0]]

C is the Christoffel-symbol matrix of M, so ``Ṁ − 2C`` is skew-symmetric; the k4 term of a1 is
``sin(2θ2+θ3)``, the derivative of M's ``2 k4 c2 c23`` (Eq. 2 prints ``cos``, which is inconsistent with M).
With τ = τ_d = 0 the energy ``½ θ̇ᵀ M θ̇ + P`` is conserved. Forward kinematics (Eq. 4), z up::

    r = l2 c2 + l3 c23,   x = [r c1, r s1, l2 s2 + l3 s23],   ẋ = J(θ) θ̇

Every function takes arrays of shape ``(N, 3)`` (or ``(3,)`` for one state) and returns the matching
batch shape. The arithmetic lives once, in scalar numba kernels (``_terms``, ``_accel``, ...); the
batched functions loop over states inside compiled code, so the same code is fast for N = 1 (the gym
env) and for N = 1024 (vectorised evaluation).
"""

from __future__ import annotations

from dataclasses import astuple, dataclass

import numba
import numpy as np

__all__ = [
    "PhantomOmniParams",
    "DEFAULT_PARAMS",
    "mass_matrix",
    "coriolis_matrix",
    "model_matrices",
    "gravity",
    "potential_energy",
    "kinetic_energy",
    "joint_acceleration",
    "forward_kinematics",
    "jacobian",
    "jacobian_dot",
    "tip_velocity",
    "inverse_kinematics",
    "elbow_position",
    "rk4_step",
    "Integrator",
]

_JIT = dict(cache=True, error_model="numpy")


@dataclass(frozen=True)
class PhantomOmniParams:
    """Physical parameters of the arm (paper Table A1).

    :param g: gravitational acceleration (m/s²)
    :param l2: length of link 2 (m)
    :param l3: length of link 3 (m)
    :param k1: inertia parameter k1 (kg·m²)
    :param k2: inertia parameter k2 (kg·m²)
    :param k3: inertia parameter k3 (kg·m²)
    :param k4: inertia coupling parameter k4 (kg·m²)
    :param k5: gravity parameter k5 (kg·m), so that ``g k5`` is a torque
    :param k6: gravity parameter k6 (kg·m)
    """

    g: float = 9.806
    l2: float = 0.135
    l3: float = 0.13
    k1: float = 3.7e-3
    k2: float = 7.0e-3
    k3: float = 8.0e-3
    k4: float = 0.4e-3
    k5: float = 9.1e-3
    k6: float = 5.2e-3

    def __post_init__(self) -> None:
        values = np.asarray(astuple(self), dtype=np.float64)
        if not np.all(np.isfinite(values)):
            raise ValueError(f"PhantomOmniParams must be finite, got {self}")
        if self.l2 <= 0 or self.l3 <= 0:
            raise ValueError(f"link lengths must be positive, got l2={self.l2}, l3={self.l3}")
        if min(self.k1, self.k2, self.k3) <= 0:
            raise ValueError(f"inertia parameters k1, k2, k3 must be positive, got {self}")

    def as_array(self) -> np.ndarray:
        """The parameters packed as ``[g, l2, l3, k1, ..., k6]`` for the compiled kernels."""
        return np.asarray(astuple(self), dtype=np.float64)

    @property
    def reach(self) -> float:
        """Radius of the reachable sphere around the shoulder, ``l2 + l3`` (m)."""
        return self.l2 + self.l3


DEFAULT_PARAMS = PhantomOmniParams()


# --------------------------------------------------------------------------------------------------
# Scalar kernels: the equations, written once.
# --------------------------------------------------------------------------------------------------


@numba.njit(**_JIT)
def _terms(p, q1, q2, d0, d1, d2):
    """M entries, C θ̇ and G of one state (θ1 does not enter). Returns (m11, m22, m23, m33, Cθ̇, G1, G2)."""
    g, k1, k2, k3, k4, k5, k6 = p[0], p[3], p[4], p[5], p[6], p[7], p[8]
    s2, c2 = np.sin(q1), np.cos(q1)
    s3, c3 = np.sin(q2), np.cos(q2)
    s23 = s2 * c3 + c2 * s3
    c23 = c2 * c3 - s2 * s3
    s223 = s2 * c23 + c2 * s23  # sin(2θ2 + θ3)
    m11 = k1 + k2 * c2 * c2 + k3 * c23 * c23 + 2.0 * k4 * c2 * c23
    m22 = k2 + k3 + 2.0 * k4 * c3
    m23 = k3 + k4 * c3
    a1 = k2 * c2 * s2 + k3 * c23 * s23 + k4 * s223
    a2 = k3 * c23 * s23 + k4 * c2 * s23
    a3 = k4 * s3
    cq0 = (-a1 * d1 - a2 * d2) * d0 - a1 * d0 * d1 - a2 * d0 * d2
    cq1 = a1 * d0 * d0 - a3 * d2 * d1 - a3 * (d1 + d2) * d2
    cq2 = a2 * d0 * d0 + a3 * d1 * d1
    g1 = g * k5 * c2 + g * k6 * c23
    g2 = g * k6 * c23
    return m11, m22, m23, k3, cq0, cq1, cq2, g1, g2


@numba.njit(**_JIT)
def _accel(p, q1, q2, d0, d1, d2, t0, t1, t2):
    """θ̈ = M⁻¹ (τ − C θ̇ − G) of one state (M is block diagonal: 1 + 2×2), as three scalars."""
    m11, m22, m23, m33, cq0, cq1, cq2, g1, g2 = _terms(p, q1, q2, d0, d1, d2)
    b0 = t0 - cq0
    b1 = t1 - cq1 - g1
    b2 = t2 - cq2 - g2
    det = m22 * m33 - m23 * m23
    return b0 / m11, (m33 * b1 - m23 * b2) / det, (m22 * b2 - m23 * b1) / det


@numba.njit(**_JIT)
def _stop(q, dq, lower, upper, vmax):
    """Joint stop on one joint: clip θ into [lower, upper], zero the velocity driving into it.

    The velocity is also clipped to ±vmax (a motor speed limit; ``inf`` disables it).
    """
    dq = min(max(dq, -vmax), vmax)
    if q <= lower:
        return lower, (dq if dq > 0.0 else 0.0)
    if q >= upper:
        return upper, (dq if dq < 0.0 else 0.0)
    return q, dq


@numba.njit(**_JIT)
def _rk4_one(p, q, dq, tau, dt, substeps, lower, upper, vmax):
    """Advance one state (rows ``q``, ``dq`` of length 3) in place by ``dt`` with ``substeps`` RK4 steps.

    Classical RK4 on the first-order system (θ, θ̇) under constant τ: the θ-slopes of the stages are
    the θ̇ stages, so θ⁺ = θ + h θ̇ + h²/6 (k1 + k2 + k3) and θ̇⁺ = θ̇ + h/6 (k1 + 2 k2 + 2 k3 + k4).
    Scalars only: no allocation in the hot loop.
    """
    h = dt / substeps
    x0, x1, x2 = q[0], q[1], q[2]
    v0, v1, v2 = dq[0], dq[1], dq[2]
    t0, t1, t2 = tau[0], tau[1], tau[2]
    for _ in range(substeps):
        a0, a1, a2 = _accel(p, x1, x2, v0, v1, v2, t0, t1, t2)
        b0, b1, b2 = _accel(p, x1 + 0.5 * h * v1, x2 + 0.5 * h * v2,
                            v0 + 0.5 * h * a0, v1 + 0.5 * h * a1, v2 + 0.5 * h * a2, t0, t1, t2)
        c0, c1, c2 = _accel(p, x1 + 0.5 * h * (v1 + 0.5 * h * a1), x2 + 0.5 * h * (v2 + 0.5 * h * a2),
                            v0 + 0.5 * h * b0, v1 + 0.5 * h * b1, v2 + 0.5 * h * b2, t0, t1, t2)
        e0, e1, e2 = _accel(p, x1 + h * (v1 + 0.5 * h * b1), x2 + h * (v2 + 0.5 * h * b2),
                            v0 + h * c0, v1 + h * c1, v2 + h * c2, t0, t1, t2)
        x0, v0 = _stop(x0 + h * v0 + h * h / 6.0 * (a0 + b0 + c0), v0 + h / 6.0 * (a0 + 2.0 * b0 + 2.0 * c0 + e0), lower[0], upper[0], vmax)
        x1, v1 = _stop(x1 + h * v1 + h * h / 6.0 * (a1 + b1 + c1), v1 + h / 6.0 * (a1 + 2.0 * b1 + 2.0 * c1 + e1), lower[1], upper[1], vmax)
        x2, v2 = _stop(x2 + h * v2 + h * h / 6.0 * (a2 + b2 + c2), v2 + h / 6.0 * (a2 + 2.0 * b2 + 2.0 * c2 + e2), lower[2], upper[2], vmax)
    q[0], q[1], q[2] = x0, x1, x2
    dq[0], dq[1], dq[2] = v0, v1, v2


@numba.njit(**_JIT)
def _fk_one(p, q, out):
    l2, l3 = p[1], p[2]
    c1, s1 = np.cos(q[0]), np.sin(q[0])
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    c23, s23 = np.cos(q[1] + q[2]), np.sin(q[1] + q[2])
    r = l2 * c2 + l3 * c23
    out[0] = r * c1
    out[1] = r * s1
    out[2] = l2 * s2 + l3 * s23


@numba.njit(**_JIT)
def _jac_one(p, q, out):
    l2, l3 = p[1], p[2]
    c1, s1 = np.cos(q[0]), np.sin(q[0])
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    c23, s23 = np.cos(q[1] + q[2]), np.sin(q[1] + q[2])
    r = l2 * c2 + l3 * c23
    z = l2 * s2 + l3 * s23
    out[0, 0] = -r * s1
    out[0, 1] = -z * c1
    out[0, 2] = -l3 * c1 * s23
    out[1, 0] = r * c1
    out[1, 1] = -z * s1
    out[1, 2] = -l3 * s1 * s23
    out[2, 0] = 0.0
    out[2, 1] = r
    out[2, 2] = l3 * c23


@numba.njit(**_JIT)
def _jac_dot_one(p, q, dq, out):
    """dJ/dt = Σ_k ∂J/∂θ_k θ̇_k, by differentiating each entry of J."""
    l2, l3 = p[1], p[2]
    c1, s1 = np.cos(q[0]), np.sin(q[0])
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    c23, s23 = np.cos(q[1] + q[2]), np.sin(q[1] + q[2])
    d1, d2, d3 = dq[0], dq[1], dq[2]
    r = l2 * c2 + l3 * c23
    z = l2 * s2 + l3 * s23
    rdot = -l2 * s2 * d2 - l3 * s23 * (d2 + d3)  # dr/dt = -z-like terms
    zdot = l2 * c2 * d2 + l3 * c23 * (d2 + d3)
    s23dot = c23 * (d2 + d3)
    c23dot = -s23 * (d2 + d3)
    out[0, 0] = -rdot * s1 - r * c1 * d1
    out[0, 1] = -zdot * c1 + z * s1 * d1
    out[0, 2] = -l3 * (-s1 * d1 * s23 + c1 * s23dot)
    out[1, 0] = rdot * c1 - r * s1 * d1
    out[1, 1] = -zdot * s1 - z * c1 * d1
    out[1, 2] = -l3 * (c1 * d1 * s23 + s1 * s23dot)
    out[2, 0] = 0.0
    out[2, 1] = rdot
    out[2, 2] = l3 * c23dot


# --------------------------------------------------------------------------------------------------
# Batched loops (compiled): one call per batch, whatever N is.
# --------------------------------------------------------------------------------------------------


@numba.njit(**_JIT)
def _rk4_batch(p, q, dq, tau, dt, substeps, lower, upper, vmax):
    for n in range(q.shape[0]):
        _rk4_one(p, q[n], dq[n], tau[n], dt, substeps, lower, upper, vmax)


@numba.njit(**_JIT)
def _accel_batch(p, q, dq, tau, out):
    for n in range(q.shape[0]):
        out[n, 0], out[n, 1], out[n, 2] = _accel(p, q[n, 1], q[n, 2], dq[n, 0], dq[n, 1], dq[n, 2], tau[n, 0], tau[n, 1], tau[n, 2])


@numba.njit(**_JIT)
def _matrices_batch(p, q, dq, mass, coriolis, grav):
    for n in range(q.shape[0]):
        m11, m22, m23, m33, _, _, _, g1, g2 = _terms(p, q[n, 1], q[n, 2], 0.0, 0.0, 0.0)
        mass[n, 0, 0] = m11
        mass[n, 1, 1] = m22
        mass[n, 1, 2] = m23
        mass[n, 2, 1] = m23
        mass[n, 2, 2] = m33
        grav[n, 1] = g1
        grav[n, 2] = g2
        # The C matrix itself (not just C θ̇), for the skew-symmetry property and for controllers.
        k2, k3, k4 = p[4], p[5], p[6]
        s2, c2 = np.sin(q[n, 1]), np.cos(q[n, 1])
        s3 = np.sin(q[n, 2])
        s23, c23 = np.sin(q[n, 1] + q[n, 2]), np.cos(q[n, 1] + q[n, 2])
        a1 = k2 * c2 * s2 + k3 * c23 * s23 + k4 * np.sin(2.0 * q[n, 1] + q[n, 2])
        a2 = k3 * c23 * s23 + k4 * c2 * s23
        a3 = k4 * s3
        d1, d2, d3 = dq[n, 0], dq[n, 1], dq[n, 2]
        coriolis[n, 0, 0] = -a1 * d2 - a2 * d3
        coriolis[n, 0, 1] = -a1 * d1
        coriolis[n, 0, 2] = -a2 * d1
        coriolis[n, 1, 0] = a1 * d1
        coriolis[n, 1, 1] = -a3 * d3
        coriolis[n, 1, 2] = -a3 * (d2 + d3)
        coriolis[n, 2, 0] = a2 * d1
        coriolis[n, 2, 1] = a3 * d2
        coriolis[n, 2, 2] = 0.0


@numba.njit(**_JIT)
def _kinematics_batch(p, q, dq, pos, vel, jac):
    for n in range(q.shape[0]):
        _fk_one(p, q[n], pos[n])
        _jac_one(p, q[n], jac[n])
        for i in range(3):
            vel[n, i] = jac[n, i, 0] * dq[n, 0] + jac[n, i, 1] * dq[n, 1] + jac[n, i, 2] * dq[n, 2]


@numba.njit(**_JIT)
def _jac_dot_batch(p, q, dq, out):
    for n in range(q.shape[0]):
        _jac_dot_one(p, q[n], dq[n], out[n])


# --------------------------------------------------------------------------------------------------
# Public API: shape handling and validation around the compiled loops.
# --------------------------------------------------------------------------------------------------


def _as_batch(*arrays: np.ndarray) -> tuple[bool, list[np.ndarray]]:
    """Return (was_single, [contiguous float64 (N, 3) arrays]); raises on a shape that is not (3,)/(N,3)."""
    out = []
    single = None
    for a in arrays:
        arr = np.asarray(a, dtype=np.float64)
        if arr.ndim == 1 and arr.shape == (3,):
            is_single = True
            arr = arr[None, :]
        elif arr.ndim == 2 and arr.shape[1] == 3:
            is_single = False
        else:
            raise ValueError(f"expected an array of shape (3,) or (N, 3), got shape {arr.shape}")
        if single is None:
            single = is_single
        elif single != is_single:
            raise ValueError("mixing single states (3,) and batches (N, 3) is not supported")
        out.append(np.ascontiguousarray(arr))
    n = {a.shape[0] for a in out}
    if len(n) > 1:
        raise ValueError(f"batch sizes differ: {[a.shape for a in out]}")
    return bool(single), out


def _unbatch(single: bool, *arrays: np.ndarray):
    res = tuple(a[0] if single else a for a in arrays)
    return res[0] if len(res) == 1 else res


def _params(params: PhantomOmniParams | None) -> np.ndarray:
    return (params or DEFAULT_PARAMS).as_array()


def mass_matrix(theta: np.ndarray, params: PhantomOmniParams | None = None) -> np.ndarray:
    """Inertia matrix M(θ), shape (3, 3) or (N, 3, 3)."""
    mass, _, _ = _matrices(theta, np.zeros_like(np.asarray(theta, dtype=np.float64)), params)
    return mass


def coriolis_matrix(theta: np.ndarray, dtheta: np.ndarray, params: PhantomOmniParams | None = None) -> np.ndarray:
    """Coriolis/centrifugal matrix C(θ, θ̇) (Christoffel form), shape (3, 3) or (N, 3, 3)."""
    _, coriolis, _ = _matrices(theta, dtheta, params)
    return coriolis


def gravity(theta: np.ndarray, params: PhantomOmniParams | None = None) -> np.ndarray:
    """Gravity torque G(θ) = ∇P(θ), shape (3,) or (N, 3)."""
    _, _, grav = _matrices(theta, np.zeros_like(np.asarray(theta, dtype=np.float64)), params)
    return grav


def model_matrices(
    theta: np.ndarray, dtheta: np.ndarray, params: PhantomOmniParams | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(M(θ), C(θ, θ̇), G(θ)) in one pass, shapes (…, 3, 3), (…, 3, 3), (…, 3)."""
    return _matrices(theta, dtheta, params)


def _matrices(theta, dtheta, params):
    single, (q, dq) = _as_batch(theta, dtheta)
    n = q.shape[0]
    mass = np.zeros((n, 3, 3))
    coriolis = np.zeros((n, 3, 3))
    grav = np.zeros((n, 3))
    _matrices_batch(_params(params), q, dq, mass, coriolis, grav)
    return _unbatch(single, mass, coriolis, grav)


def potential_energy(theta: np.ndarray, params: PhantomOmniParams | None = None) -> np.ndarray:
    """P(θ) = g k5 sin θ2 + g k6 sin(θ2+θ3) (J), shape () or (N,)."""
    p = params or DEFAULT_PARAMS
    q = np.asarray(theta, dtype=np.float64)
    return p.g * p.k5 * np.sin(q[..., 1]) + p.g * p.k6 * np.sin(q[..., 1] + q[..., 2])


def kinetic_energy(theta: np.ndarray, dtheta: np.ndarray, params: PhantomOmniParams | None = None) -> np.ndarray:
    """½ θ̇ᵀ M(θ) θ̇ (J), shape () or (N,)."""
    mass = mass_matrix(theta, params)
    dq = np.asarray(dtheta, dtype=np.float64)
    return 0.5 * np.einsum("...i,...ij,...j->...", dq, mass, dq)


def joint_acceleration(
    theta: np.ndarray, dtheta: np.ndarray, tau: np.ndarray, params: PhantomOmniParams | None = None
) -> np.ndarray:
    """θ̈ = M(θ)⁻¹ (τ − C(θ, θ̇) θ̇ − G(θ)) (Eq. 1 solved for θ̈), shape (3,) or (N, 3)."""
    single, (q, dq, t) = _as_batch(theta, dtheta, tau)
    out = np.empty_like(q)
    _accel_batch(_params(params), q, dq, t, out)
    return _unbatch(single, out)


def forward_kinematics(theta: np.ndarray, params: PhantomOmniParams | None = None) -> np.ndarray:
    """Tip position x(θ) (Eq. 4), metres, shape (3,) or (N, 3)."""
    pos, _, _ = _kinematics(theta, np.zeros_like(np.asarray(theta, dtype=np.float64)), params)
    return pos


def jacobian(theta: np.ndarray, params: PhantomOmniParams | None = None) -> np.ndarray:
    """Tip Jacobian J(θ) = ∂x/∂θ, shape (3, 3) or (N, 3, 3)."""
    _, _, jac = _kinematics(theta, np.zeros_like(np.asarray(theta, dtype=np.float64)), params)
    return jac


def tip_velocity(theta: np.ndarray, dtheta: np.ndarray, params: PhantomOmniParams | None = None) -> np.ndarray:
    """Tip velocity ẋ = J(θ) θ̇ (m/s), shape (3,) or (N, 3)."""
    _, vel, _ = _kinematics(theta, dtheta, params)
    return vel


def _kinematics(theta, dtheta, params):
    single, (q, dq) = _as_batch(theta, dtheta)
    n = q.shape[0]
    pos = np.empty((n, 3))
    vel = np.empty((n, 3))
    jac = np.empty((n, 3, 3))
    _kinematics_batch(_params(params), q, dq, pos, vel, jac)
    return _unbatch(single, pos, vel, jac)


def jacobian_dot(theta: np.ndarray, dtheta: np.ndarray, params: PhantomOmniParams | None = None) -> np.ndarray:
    """Time derivative of the Jacobian along θ̇, so that ẍ = J θ̈ + J̇ θ̇; shape (3, 3) or (N, 3, 3)."""
    single, (q, dq) = _as_batch(theta, dtheta)
    out = np.empty((q.shape[0], 3, 3))
    _jac_dot_batch(_params(params), q, dq, out)
    return _unbatch(single, out)


def elbow_position(theta: np.ndarray, params: PhantomOmniParams | None = None) -> np.ndarray:
    """Position of the elbow (end of link 2), metres, shape (3,) or (N, 3). The shoulder is the origin."""
    p = params or DEFAULT_PARAMS
    q = np.asarray(theta, dtype=np.float64)
    r = p.l2 * np.cos(q[..., 1])
    return np.stack([r * np.cos(q[..., 0]), r * np.sin(q[..., 0]), p.l2 * np.sin(q[..., 1])], axis=-1)


def inverse_kinematics(
    position: np.ndarray, params: PhantomOmniParams | None = None, elbow: float = 1.0, margin: float = 0.0
) -> np.ndarray:
    """Joint angles that put the tip at ``position`` (elbow branch ``sign(θ3) = elbow``).

    Points outside the reachable shell ``|l2 − l3| ≤ |x| ≤ l2 + l3`` are first projected radially onto
    it (shrunk by ``margin`` metres), which is the closest reachable point. Shape (3,) or (N, 3).
    """
    p = params or DEFAULT_PARAMS
    x = np.asarray(position, dtype=np.float64)
    radius = np.linalg.norm(x, axis=-1, keepdims=True)
    r_max = p.l2 + p.l3 - margin
    r_min = abs(p.l2 - p.l3) + margin
    scale = np.clip(radius, r_min, r_max) / np.maximum(radius, 1e-12)
    x = x * scale
    theta1 = np.arctan2(x[..., 1], x[..., 0])
    rho = np.hypot(x[..., 0], x[..., 1])
    z = x[..., 2]
    cos3 = (rho**2 + z**2 - p.l2**2 - p.l3**2) / (2.0 * p.l2 * p.l3)
    theta3 = np.sign(elbow) * np.arccos(np.clip(cos3, -1.0, 1.0))
    theta2 = np.arctan2(z, rho) - np.arctan2(p.l3 * np.sin(theta3), p.l2 + p.l3 * np.cos(theta3))
    return np.stack([theta1, theta2, theta3], axis=-1)


def rk4_step(
    theta: np.ndarray,
    dtheta: np.ndarray,
    tau: np.ndarray,
    dt: float,
    substeps: int = 1,
    params: PhantomOmniParams | None = None,
    joint_limits: tuple[float, float] = (-np.pi, np.pi),
    velocity_limit: float = np.inf,
    out: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Advance (θ, θ̇) by ``dt`` under zero-order-hold torque ``tau`` (N·m, already saturated).

    ``substeps`` classical RK4 steps of ``dt / substeps``; after each, the joint stops
    clip θ into ``joint_limits`` and zero the velocity components that drive into a stop; velocities
    are clipped to ``±velocity_limit`` (rad/s). Returns new arrays ``(θ, θ̇)``; pass ``out=(θ, θ̇)`` (contiguous float64 (N, 3)) to update in place.
    """
    if not dt > 0:
        raise ValueError(f"dt must be positive, got {dt}")
    if int(substeps) < 1:
        raise ValueError(f"substeps must be a positive integer, got {substeps}")
    single, (q, dq, t) = _as_batch(theta, dtheta, tau)
    if out is not None:
        q_out, dq_out = out
        q_out[...] = q
        dq_out[...] = dq
        q, dq = q_out, dq_out
    else:
        q, dq = q.copy(), dq.copy()
    lower = np.full(3, joint_limits[0], dtype=np.float64)
    upper = np.full(3, joint_limits[1], dtype=np.float64)
    _rk4_batch(_params(params), q, dq, t, float(dt), int(substeps), lower, upper, float(velocity_limit))
    return _unbatch(single, q, dq)


@numba.njit(**_JIT)
def _tip_state(p, q, dq):
    """Tip position and velocity of one state, as a (6,) array [x, ẋ]."""
    out = np.empty(6)
    jac = np.empty((3, 3))
    _fk_one(p, q, out[:3])
    _jac_one(p, q, jac)
    for i in range(3):
        out[3 + i] = jac[i, 0] * dq[0] + jac[i, 1] * dq[1] + jac[i, 2] * dq[2]
    return out


class Integrator:
    """The RK4 integrator with joint stops bound to fixed settings, for hot loops (the gym env).

    Operates in place on contiguous float64 arrays of shape (N, 3), skipping the shape handling of
    :func:`rk4_step` (same compiled kernel).

    :param dt: control period (s)
    :param substeps: RK4 sub-steps per period
    :param params: physical parameters
    :param joint_limits: (lower, upper) joint stops (rad)
    :param velocity_limit: joint speed limit (rad/s), ``inf`` for none
    """

    def __init__(
        self,
        dt: float,
        substeps: int = 1,
        params: PhantomOmniParams | None = None,
        joint_limits: tuple[float, float] = (-np.pi, np.pi),
        velocity_limit: float = np.inf,
    ):
        if not dt > 0:
            raise ValueError(f"dt must be positive, got {dt}")
        if int(substeps) < 1:
            raise ValueError(f"substeps must be a positive integer, got {substeps}")
        self.dt = float(dt)
        self.substeps = int(substeps)
        self._p = _params(params)
        self._lower = np.full(3, joint_limits[0], dtype=np.float64)
        self._upper = np.full(3, joint_limits[1], dtype=np.float64)
        self._vmax = float(velocity_limit)

    def step(self, theta: np.ndarray, dtheta: np.ndarray, tau: np.ndarray) -> None:
        """Advance the (N, 3) arrays ``theta``, ``dtheta`` in place by one period under ``tau``."""
        _rk4_batch(self._p, theta, dtheta, tau, self.dt, self.substeps, self._lower, self._upper, self._vmax)
