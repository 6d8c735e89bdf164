"""benchmarks/torque_transient.py: the protocol's AAT split at the start transient, and the inverse-dynamics torque."""

import json

import numpy as np
import pytest

from benchmark_scripts import load_benchmark
from phantom_omni import dynamics
from phantom_omni.references import Reference


@pytest.fixture(scope="module")
def torque_transient():
    return load_benchmark("torque_transient.py", "torque_transient")


class _Still(Reference):
    """A reference that stays at one point: following it takes the gravity torque alone."""

    def __init__(self, point):
        self.point = np.asarray(point, dtype=float)

    def evaluate(self, t):
        t = np.atleast_1d(t)
        return np.tile(self.point, (len(t), 1)), np.zeros((len(t), 3)), np.zeros((len(t), 3))


def test_holding_a_point_takes_its_gravity_torque_and_moving_takes_more(torque_transient):
    point = np.array([0.1, 0.12, 0.05])
    held = torque_transient.inverse_dynamics_torque(_Still(point), duration=1.0, dt=0.01)
    gravity = np.abs(dynamics.gravity(dynamics.inverse_kinematics(point)))
    np.testing.assert_allclose(held, gravity, rtol=1e-9, atol=1e-12)
    assert held[0] == pytest.approx(0.0, abs=1e-12)  # joint 1 turns about the vertical: no gravity on it
    from phantom_omni.references import PaperReference

    moving = torque_transient.inverse_dynamics_torque(PaperReference(), duration=30.0, dt=0.01)
    assert moving[0] > 1e-3  # the base has to accelerate the arm around the curve


def test_the_two_parts_add_up_to_the_aat(torque_transient):
    rng = np.random.default_rng(0)
    torques, errors = rng.normal(size=(50, 3)), rng.normal(size=(50, 3)) * 1e-3
    split = torque_transient.torque_split(torques, errors, horizon=7)
    np.testing.assert_allclose(np.add(split["first_steps"], split["other_steps"]), np.abs(torques).mean(axis=0))
    np.testing.assert_allclose(split["mean_after"], np.abs(torques[7:]).mean(axis=0))
    np.testing.assert_allclose(split["aae_after_mm"], np.abs(errors[7:]).mean(axis=0) * 1e3)
    with pytest.raises(ValueError, match="horizon must be between 1 and"):
        torque_transient.torque_split(torques, errors, horizon=50)


def test_it_writes_where_asked_with_the_command_that_made_it(torque_transient, tmp_path):
    out = tmp_path / "sub" / "torque"
    result = torque_transient.main(["--horizon", "20", "--agents", "computed_torque", "--output", str(out)])
    assert json.loads(out.with_name("torque.json").read_text()) == result
    assert f"--horizon 20 --agents computed_torque --output {out}`" in out.with_name("torque.md").read_text()
    ct = result["agents"]["computed_torque"]
    # computed torque follows the curve closely after its transient: it spends about what exact tracking needs
    np.testing.assert_allclose(ct["mean_after"], result["inverse_dynamics_mean_abs_torque"], rtol=0.25)


def test_a_horizon_outside_the_episode_is_refused(torque_transient, tmp_path, capsys):
    with pytest.raises(SystemExit):
        torque_transient.main(["--horizon", "0", "--agents", "--output", str(tmp_path / "x")])
    assert "--horizon must be between 1 and 2999" in capsys.readouterr().err
