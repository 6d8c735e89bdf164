"""Tracking metrics (Eqs. 27–29), the protocol runner, the yardstick controller and the CLI."""

import json

import gymnasium as gym
import numpy as np
import pytest

from phantom_omni.controllers import ComputedTorqueController
from slgail_paper import evaluate as evaluate_cli
from slgail_paper.evaluation import PROTOCOL, evaluate_tracking, geometric_floor, make_protocol_env, rollout, tracking_metrics


def test_metrics_match_hand_computed_values():
    errors = np.array([[0.01, -0.02, 0.0], [-0.03, 0.02, 0.04]])
    torques = np.array([[1.0, -2.0, 0.5], [-3.0, 0.0, 0.5]])
    m = tracking_metrics(errors, torques)
    np.testing.assert_allclose(m.aae, [0.02, 0.02, 0.02])
    np.testing.assert_allclose(m.rmse, [np.sqrt(0.0005), 0.02, np.sqrt(0.0008)])
    np.testing.assert_allclose(m.aat, [2.0, 1.0, 0.5])
    np.testing.assert_allclose(m.torque_rate, [4.0, 2.0, 0.0])  # |τ(2) − τ(1)| per joint
    assert m.as_dict()["torque_rate"] == [4.0, 2.0, 0.0]


def test_torque_rate_is_the_mean_change_per_step_and_zero_for_one_step():
    from phantom_omni.metrics import torque_rate

    chatter = np.tile([[0.3, -0.1, 0.0], [-0.3, 0.1, 0.0]], (50, 1))  # reverses every step
    np.testing.assert_allclose(torque_rate(chatter), [0.6, 0.2, 0.0])
    ramp = np.linspace(0.0, 1.0, 101)[:, None] * np.ones(3)
    np.testing.assert_allclose(torque_rate(ramp), [0.01] * 3)
    np.testing.assert_array_equal(torque_rate(np.ones((1, 3))), [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="shape"):
        torque_rate(np.zeros(5))


def test_protocol_results_report_the_torque_rate():
    result = evaluate_tracking(ComputedTorqueController(), seeds=(0,), environments=("DFENV",))["DFENV"]
    rate = np.asarray(result["torque_rate"]["mean"])
    assert rate.shape == (3,) and np.all(rate > 0) and np.all(rate < np.asarray(result["aat"]["mean"]))


def test_metrics_reject_bad_shapes():
    with pytest.raises(ValueError, match="shape"):
        tracking_metrics(np.zeros((5, 2)), np.zeros((5, 2)))
    with pytest.raises(ValueError, match="empty"):
        tracking_metrics(np.zeros((0, 3)), np.zeros((0, 3)))


def test_geometric_floor_matches_spec():
    floor = geometric_floor()
    np.testing.assert_allclose(floor.aae * 1e3, [1.7, 1.5, 0.7], atol=0.05)
    np.testing.assert_allclose(floor.rmse * 1e3, [4.1, 3.4, 1.7], atol=0.05)


def test_protocol_is_forced_over_training_options():
    # A shipped run's legacy env_kwargs: the curriculum is dropped (it was a training wrapper), the reward kept.
    env = make_protocol_env("PhantomOmniTracking-v0", {"max_episode_steps": 500, "random_reference_phase": True,
                                                        "reward": "negative_distance", "protocol_start_probability": 0.5})
    assert env.spec.max_episode_steps == PROTOCOL["max_episode_steps"] and isinstance(env, gym.wrappers.TimeLimit)
    assert env.unwrapped.reward_function.__name__ == "negative_distance_reward"  # a training option that is kept
    obs, _ = env.reset(seed=0)
    np.testing.assert_array_equal(obs, gym.make("PhantomOmniTracking-v0").reset(seed=0)[0])  # the protocol start


def test_training_under_disturbance_leaves_the_environments_their_own():
    # An agent trained with DENV's disturbance (a recipe option) is still evaluated undisturbed in DFENV,
    # and DENV keeps its own probability.
    dfenv = make_protocol_env("PhantomOmniTracking-v0", {"disturbance_probability": 0.2}).unwrapped
    denv = make_protocol_env("PhantomOmniTrackingDisturbed-v0", {"disturbance_probability": 0.9}).unwrapped
    assert dfenv.disturbance_probability == 0.0 and denv.disturbance_probability == pytest.approx(0.2)


@pytest.fixture(scope="module")
def controller_results():
    return evaluate_tracking(ComputedTorqueController(), seeds=[0, 1], environments=["DFENV", "DENV"])


def test_controller_within_twice_the_geometric_floor_in_dfenv(controller_results):
    aae = np.array(controller_results["DFENV"]["aae"]["mean"])
    assert np.all(aae <= 2 * geometric_floor().aae), aae


def test_dfenv_is_deterministic_and_denv_depends_on_seed(controller_results):
    dfenv = np.array(controller_results["DFENV"]["aae"]["per_seed"])
    denv = np.array(controller_results["DENV"]["aae"]["per_seed"])
    np.testing.assert_array_equal(dfenv[0], dfenv[1])
    assert not np.array_equal(denv[0], denv[1])
    assert np.all(denv.mean(0) > dfenv.mean(0))


def test_rollout_threads_recurrent_state_and_episode_start():
    calls = []

    class Probe:
        def predict(self, obs, state=None, episode_start=None, deterministic=False):
            calls.append((None if state is None else int(state[0]), episode_start.copy()))
            return np.zeros((len(obs), 3), dtype=np.float32), np.array([len(calls)])

    rollout(Probe(), seeds=[0, 1])
    assert calls[0][0] is None and calls[0][1].all()
    assert calls[1][0] == 1 and not calls[1][1].any()
    assert len(calls) == 3000


def test_cli_writes_results_and_tables(tmp_path, capsys):
    evaluate_cli.main(["--controller", "computed_torque", "--seeds", "0", "--envs", "DFENV", "--output", str(tmp_path)])
    payload = json.loads((tmp_path / "results.json").read_text())
    aae = payload["agents"]["computed-torque"]["DFENV"]["aae"]["mean"]
    assert len(aae) == 3 and all(np.isfinite(aae))
    tables = (tmp_path / "tables.md").read_text()
    assert "paper SL-GAIL" in tables and "ours: computed-torque" in tables and "0.0058" in tables
    assert "Table 2" in capsys.readouterr().out


def test_cli_names_a_missing_model(tmp_path):
    with pytest.raises(SystemExit) as exc:
        evaluate_cli.main(["--agent", f"sac:{tmp_path / 'nope.zip'}"])
    assert exc.value.code == 2


def test_initial_theta_replaces_only_the_start_angles():
    env = make_protocol_env("PhantomOmniTracking-v0", {"reward": "exp"}, initial_theta=(0.3, 0.3, -0.8))
    assert env.spec.max_episode_steps == 3000
    obs, info = env.reset(seed=0)
    np.testing.assert_allclose(obs[0:3], [0.3, 0.3, -0.8], rtol=1e-6)
    np.testing.assert_array_equal(obs[3:6], 0.0)
    # SPEC's reading starts 156 mm off in Z; the θ3 sign flip only 22 mm.
    assert abs(info["tracking_error"][2]) == pytest.approx(0.0224, abs=1e-3)
    for bad in [(0.3, 0.3), (0.3, float("nan"), 0.8)]:
        with pytest.raises(ValueError, match="initial_theta must be 3 finite"):
            make_protocol_env("PhantomOmniTracking-v0", initial_theta=bad)
    with pytest.raises(ValueError, match="not both"):
        rollout(ComputedTorqueController(), initial_theta=(0.3, 0.3, -0.8), env_factory=lambda: env)


def test_cli_initial_theta_is_recorded_and_changes_the_transient(tmp_path):
    printed = tmp_path / "printed"
    flipped = tmp_path / "flipped"
    evaluate_cli.main(["--controller", "computed_torque", "--seeds", "0", "--envs", "DFENV", "--output", str(printed)])
    evaluate_cli.main(["--controller", "computed_torque", "--seeds", "0", "--envs", "DFENV", "--output", str(flipped),
                       "--initial-theta", "0.3", "0.3", "-0.8"])
    a, b = (json.loads((d / "results.json").read_text()) for d in (printed, flipped))
    assert a["initial_theta"] == [0.3, 0.3, 0.8] and b["initial_theta"] == [0.3, 0.3, -0.8]
    rmse_z = [r["agents"]["computed-torque"]["DFENV"]["rmse"]["mean"][2] for r in (a, b)]
    assert rmse_z[1] < 0.5 * rmse_z[0]  # 22 mm instead of 156 mm of initial Z error
    assert "not our reading" in (flipped / "tables.md").read_text()
    assert "not our reading" not in (printed / "tables.md").read_text()


def test_the_recorded_command_is_one_a_shell_runs_again(tmp_path):
    """A label with spaces (``"SAC (seed 0)"``, as the reports name seeds) is quoted in the recorded command."""
    import shlex

    argv = ["--agent", "computed torque (seed 0)=computed_torque", "--seeds", "0", "--envs", "DFENV",
            "--output", str(tmp_path / "out")]
    evaluate_cli.main(argv)
    command = json.loads((tmp_path / "out" / "results.json").read_text())["command"]
    assert shlex.split(command) == ["python", "-m", "slgail_paper.evaluate", *argv]
