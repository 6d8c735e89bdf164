"""Physical properties of the Phantom Omni model (SPEC §1): each would fail if the equations broke."""

import numpy as np
import pytest

from phantom_omni import dynamics as dyn

RNG = np.random.default_rng(1234)
POSES = RNG.uniform(-np.pi, np.pi, size=(200, 3))
VELS = RNG.normal(0.0, 2.0, size=(200, 3))


def _fd(fun, theta, h=1e-6):
    """Central finite differences of fun(θ) with respect to each θ_k: returns (..., 3) stacked on the last axis."""
    cols = []
    for k in range(3):
        dp = theta.copy()
        dm = theta.copy()
        dp[..., k] += h
        dm[..., k] -= h
        cols.append((fun(dp) - fun(dm)) / (2 * h))
    return np.stack(cols, axis=-1)


def test_mass_matrix_symmetric_positive_definite():
    mass = dyn.mass_matrix(POSES)
    assert mass.shape == (200, 3, 3)
    np.testing.assert_allclose(mass, np.swapaxes(mass, 1, 2), atol=0)
    assert np.linalg.eigvalsh(mass).min() > 0


def test_mdot_minus_2c_is_skew_symmetric():
    mass_dot = np.einsum("nijk,nk->nij", _fd(dyn.mass_matrix, POSES), VELS)
    skew = mass_dot - 2 * dyn.coriolis_matrix(POSES, VELS)
    np.testing.assert_allclose(skew, -np.swapaxes(skew, 1, 2), atol=1e-8)
    assert np.abs(skew).max() > 1e-4  # not trivially zero


def test_coriolis_from_lagrangian():
    """C θ̇ = Ṁ θ̇ − ½ ∇θ(θ̇ᵀ M θ̇)."""
    mass_dot = np.einsum("nijk,nk->nij", _fd(dyn.mass_matrix, POSES), VELS)
    grad_ke = _fd(lambda q: np.einsum("ni,nij,nj->n", VELS, dyn.mass_matrix(q), VELS), POSES)
    expected = np.einsum("nij,nj->ni", mass_dot, VELS) - 0.5 * grad_ke
    actual = np.einsum("nij,nj->ni", dyn.coriolis_matrix(POSES, VELS), VELS)
    np.testing.assert_allclose(actual, expected, atol=1e-8)


def test_gravity_is_gradient_of_potential():
    np.testing.assert_allclose(dyn.gravity(POSES), _fd(dyn.potential_energy, POSES), atol=1e-9)


def test_energy_conserved_without_torque():
    # Swinging about the hanging pose (θ2 = −π/2, θ3 = 0), with base rotation: far from the stops.
    theta = np.array([[0.3, -1.2, 0.6], [1.0, -2.0, -0.5], [-2.0, -1.0, 0.3]])
    dtheta = np.array([[0.5, -0.3, 0.2], [0.0, 1.0, -1.0], [1.0, 0.0, 0.5]])
    energy0 = dyn.kinetic_energy(theta, dtheta) + dyn.potential_energy(theta)
    integ = dyn.Integrator(0.01, substeps=1)
    max_abs = np.zeros(3)
    for _ in range(100):  # 1 s
        integ.step(theta, dtheta, np.zeros((3, 3)))
        max_abs = np.maximum(max_abs, np.abs(theta))
    assert max_abs.max() < np.pi - 0.1  # stayed away from the stops
    energy = dyn.kinetic_energy(theta, dtheta) + dyn.potential_energy(theta)
    # Relative to the energy scale of the motion (potential swing + kinetic energy).
    scale = np.abs(energy0) + dyn.kinetic_energy(theta, dtheta)
    assert np.all(np.abs(energy - energy0) / scale < 1e-6), (energy - energy0) / scale


def test_jacobian_matches_finite_differences_of_fk():
    np.testing.assert_allclose(dyn.jacobian(POSES), _fd(dyn.forward_kinematics, POSES), atol=1e-8)


def test_jacobian_dot_matches_finite_differences():
    h = 1e-6
    numeric = (dyn.jacobian(POSES + h * VELS) - dyn.jacobian(POSES - h * VELS)) / (2 * h)
    np.testing.assert_allclose(dyn.jacobian_dot(POSES, VELS), numeric, atol=1e-7)


def test_tip_velocity_is_j_theta_dot():
    np.testing.assert_allclose(dyn.tip_velocity(POSES, VELS), np.einsum("nij,nj->ni", dyn.jacobian(POSES), VELS))


def test_inverse_kinematics_round_trip_and_projection():
    theta = np.column_stack([RNG.uniform(-3, 3, 50), RNG.uniform(-1.4, 1.4, 50), RNG.uniform(0.2, 2.8, 50)])
    x = dyn.forward_kinematics(theta)
    np.testing.assert_allclose(dyn.forward_kinematics(dyn.inverse_kinematics(x)), x, atol=1e-12)
    far = np.array([0.3, 0.2, 0.1])
    projected = dyn.forward_kinematics(dyn.inverse_kinematics(far))
    np.testing.assert_allclose(projected, far / np.linalg.norm(far) * 0.265, atol=1e-12)


def test_rk4_converges_to_fine_integration_under_random_torques():
    """The env's integration (dt 0.01, 1 sub-step) agrees with a 100x finer one to < 1e-6 m over 1 s."""
    rng = np.random.default_rng(7)
    torques = rng.uniform(-0.3, 0.3, size=(100, 3))  # moderate torques keep the arm off the stops
    gravity_hold = dyn.gravity(np.array([0.3, 0.3, 0.8]))

    def run(substeps):
        q = np.array([[0.3, 0.3, 0.8]])
        dq = np.zeros((1, 3))
        integ = dyn.Integrator(0.01, substeps=substeps)
        peak = 0.0
        for tau in torques:
            integ.step(q, dq, (tau + gravity_hold)[None])
            peak = max(peak, np.abs(q).max())
        return dyn.forward_kinematics(q[0]), peak

    coarse, peak = run(1)
    fine, _ = run(100)
    assert peak < np.pi - 0.1
    assert np.linalg.norm(coarse - fine) < 1e-6
    assert np.linalg.norm(coarse - dyn.forward_kinematics(np.array([0.3, 0.3, 0.8]))) > 1e-2  # it moved


def test_joint_stops_clip_angle_and_zero_inward_velocity():
    q = np.array([[0.0, 0.0, np.pi - 1e-4]])
    dq = np.array([[0.0, 0.0, 50.0]])
    dyn.Integrator(0.01).step(q, dq, np.array([[0.0, 0.0, 5.0]]))
    assert q[0, 2] == pytest.approx(np.pi)
    assert dq[0, 2] == 0.0


def test_batched_equals_single():
    q = POSES[:5].copy()
    dq = VELS[:5].copy()
    tau = RNG.uniform(-1, 1, size=(5, 3))
    batch_q, batch_dq = dyn.rk4_step(q, dq, tau, 0.01, substeps=2)
    for n in range(5):
        one_q, one_dq = dyn.rk4_step(q[n], dq[n], tau[n], 0.01, substeps=2)
        np.testing.assert_array_equal(one_q, batch_q[n])
        np.testing.assert_array_equal(one_dq, batch_dq[n])


def test_bad_shapes_and_arguments_raise():
    with pytest.raises(ValueError, match="shape"):
        dyn.forward_kinematics(np.zeros(4))
    with pytest.raises(ValueError, match="batch sizes"):
        dyn.joint_acceleration(np.zeros((2, 3)), np.zeros((3, 3)), np.zeros((2, 3)))
    with pytest.raises(ValueError, match="dt"):
        dyn.rk4_step(np.zeros(3), np.zeros(3), np.zeros(3), dt=-0.01)
    with pytest.raises(ValueError, match="link lengths"):
        dyn.PhantomOmniParams(l2=0.0)
