"""Rerun logging: recordings read back with rerun-sdk's RrdReader, the callback in learn(), the replay CLI."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import gymnasium as gym
import numpy as np
import pyarrow as pa
import pytest
from rerun.chunk import RrdReader
from stable_baselines3 import SAC
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from phantom_omni import DENV_ID, TrainingStarts, dynamics
from phantom_omni.controllers import ComputedTorqueController
from sb3_slgail import rerun_logging
from slgail_paper import replay
from sb3_slgail.callbacks import RerunCallback
from slgail_paper.evaluation import make_protocol_env, rollout

PER_STEP = rerun_logging.WORLD_ENTITIES + rerun_logging.SERIES_ENTITIES


class Recording:
    """The temporal rows of an ``.rrd`` file, per entity, as arrow columns."""

    def __init__(self, path: Path):
        reader = RrdReader(path)
        self.n_blueprints = len(reader.blueprints())
        batches: dict[str, list[pa.RecordBatch]] = defaultdict(list)
        self.static: set[str] = set()
        for chunk in reader.stream():
            if chunk.is_static:
                self.static.add(chunk.entity_path)
            else:
                batches[chunk.entity_path].append(chunk.to_record_batch())
        self.tables = {path: pa.Table.from_batches(b) for path, b in batches.items()}

    def column(self, entity: str, name: str) -> np.ndarray:
        table = self.tables[entity].sort_by("step" if "step" in self.tables[entity].column_names else name)
        column = table.column(name)
        if pa.types.is_duration(column.type):
            column = column.cast(pa.int64())  # nanoseconds
        return np.array(column.to_pylist(), dtype=np.float64)

    def subtrees(self, root: str) -> set[str]:
        depth = root.count("/") + 1
        return {"/".join(p.split("/")[: depth + 1]) for p in self.tables if p.startswith(root + "/")}


@pytest.fixture(scope="module")
def controller_recording(tmp_path_factory) -> tuple[Recording, np.ndarray, np.ndarray]:
    """A 3000-step DENV rollout of the computed-torque controller, logged; plus the env's own FK and elbow."""
    path = tmp_path_factory.mktemp("rrd") / "controller.rrd"
    episode = rollout(ComputedTorqueController(), DENV_ID, seeds=[0])
    recording = rerun_logging.open_recording(str(path), blueprint=rerun_logging.rollout_blueprint(["ct/DENV"]))
    rerun_logging.log_rollout(recording, "ct/DENV", episode.episode())
    recording.flush()
    recording.disconnect()

    env = make_protocol_env(DENV_ID)
    obs, _ = env.reset(seed=0)
    controller, state = ComputedTorqueController(), None
    fk, elbow = [], []
    for _ in range(3000):
        action, state = controller.predict(obs[None], state)
        obs, *_ = env.step(action[0])
        theta = env.unwrapped.state[0]
        fk.append(dynamics.forward_kinematics(theta))
        elbow.append(dynamics.elbow_position(theta))
    return Recording(path), np.array(fk), np.array(elbow)


def test_rollout_recording_holds_every_entity_with_3000_steps(controller_recording):
    rec, _, _ = controller_recording
    for entity in PER_STEP:
        steps = rec.column(f"/ct/DENV/{entity}", "step")
        assert len(steps) == 3000, entity
        np.testing.assert_array_equal(steps, np.arange(3000))
    np.testing.assert_allclose(rec.column("/ct/DENV/error", "sim_time") / 1e9, 0.01 * np.arange(1, 3001), atol=1e-9)
    assert {"/ct/DENV/world", "/ct/DENV/world/target_curve"} <= rec.static
    assert rec.n_blueprints == 1
    disturbance = rec.column("/ct/DENV/disturbance", "Scalars:scalars")[:, 0]
    assert set(np.unique(disturbance)) == {0.0, 1.0} and 0.1 < disturbance.mean() < 0.3  # Eq. 26: p = 0.2


def test_logged_tip_and_arm_match_the_env_kinematics(controller_recording):
    rec, fk, elbow = controller_recording
    tip = rec.column("/ct/DENV/world/tip", "Points3D:positions")[:, 0]  # (T, 1 point, 3)
    np.testing.assert_allclose(tip, fk, atol=1e-6)  # stored as float32
    arm = rec.column("/ct/DENV/world/arm", "LineStrips3D:strips")[:, 0]  # (T, 3 points, 3)
    np.testing.assert_allclose(arm[:, 0], 0.0)
    np.testing.assert_allclose(arm[:, 1], elbow, atol=1e-5)
    np.testing.assert_allclose(arm[:, 2], fk, atol=1e-6)
    trail = rec.column("/ct/DENV/world/tip_trail", "LineStrips3D:strips")[:, 0]
    np.testing.assert_allclose(trail[:, -1], fk, atol=1e-6)
    np.testing.assert_allclose(trail[500, 0], fk[401], atol=1e-6)


def _sac(env):
    return SAC("MlpPolicy", env, learning_starts=30, batch_size=16, policy_kwargs={"net_arch": [16]}, seed=0)


def _recurrent_sac(env):
    try:
        from sb3_slgail import RecurrentSAC
    except ImportError:
        pytest.skip("sb3_slgail.RecurrentSAC is not available yet")
    return RecurrentSAC("MlpLstmPolicy", env, learning_starts=30, batch_size=16, seed=0)


@pytest.mark.parametrize("make_model", [_sac, _recurrent_sac], ids=["SAC", "RecurrentSAC"])
def test_callback_logs_every_nth_episode_during_learn(make_model, tmp_path):
    steps = 40
    venv = VecNormalize(DummyVecEnv([lambda: TrainingStarts(Monitor(gym.make("PhantomOmniTracking-v0", max_episode_steps=steps)),
                                                            initial_noise=0.1)]))
    model = make_model(venv)
    callback = RerunCallback(log_every_episodes=3, recording_path=str(tmp_path / "train.rrd"))
    model.learn(7 * steps, callback=callback, log_interval=1)
    assert callback.logged_episodes == [0, 3, 6]
    callback.close()

    rec = Recording(tmp_path / "train.rrd")
    assert rec.subtrees("/train") == {f"/train/episode_{k:05d}" for k in (0, 3, 6)}
    for k in (0, 3, 6):
        prefix = f"/train/episode_{k:05d}"
        for entity in PER_STEP:
            assert len(rec.tables[f"{prefix}/{entity}"]) == steps
        training_steps = rec.column(f"{prefix}/reward", "training_step")
        np.testing.assert_array_equal(training_steps, k * steps + np.arange(1, steps + 1))
        arm = rec.column(f"{prefix}/world/arm", "LineStrips3D:strips")[:, 0]
        params = dynamics.DEFAULT_PARAMS  # the elbow from the logged θ sits on both links
        np.testing.assert_allclose(np.linalg.norm(arm[:, 1], axis=1), params.l2, atol=1e-4)
        np.testing.assert_allclose(np.linalg.norm(arm[:, 2] - arm[:, 1], axis=1), params.l3, atol=1e-4)
    assert "/sb3/rollout/ep_rew_mean" in rec.tables and "/sb3/train/actor_loss" in rec.tables
    assert rec.n_blueprints == 3  # re-sent for each logged episode
    assert callback._writer not in model.logger.output_formats


def test_callback_rejects_other_envs(tmp_path):
    model = SAC("MlpPolicy", "Pendulum-v1", learning_starts=10, policy_kwargs={"net_arch": [8]})
    with pytest.raises(ValueError, match=r"RerunCallback needs the env's info to hold .*env 0 lacks \['tip_position'"):
        model.learn(5, callback=RerunCallback(recording_path=str(tmp_path / "x.rrd")))
    with pytest.raises(ValueError, match="log_every_episodes"):
        RerunCallback(log_every_episodes=0)


@pytest.fixture(scope="module")
def tiny_sac_zip(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("models") / "tiny_sac.zip"
    env = make_protocol_env("PhantomOmniTracking-v0")
    SAC("MlpPolicy", env, policy_kwargs={"net_arch": [8]}, buffer_size=10).save(path)
    return path


def test_replay_cli_writes_one_subtree_per_policy(tiny_sac_zip, tmp_path):
    output = tmp_path / "replay.rrd"
    assert replay.main([str(tiny_sac_zip), "--controller", "--envs", "DFENV", "--output", str(output)]) == output
    rec = Recording(output)
    assert rec.subtrees("/sac") == {"/sac/DFENV"} and rec.subtrees("/computed-torque") == {"/computed-torque/DFENV"}
    for prefix in ("/sac/DFENV", "/computed-torque/DFENV"):
        for entity in PER_STEP:
            assert len(rec.tables[f"{prefix}/{entity}"]) == 3000
    assert rec.n_blueprints == 1


def test_replay_infers_the_algorithm_of_zoo_folders(tmp_path):
    run = tmp_path / "logs" / "sac" / "PhantomOmniTracking-v0_1"
    run.mkdir(parents=True)
    assert replay.infer_spec(str(run)) == f"sac:{run}"
    assert replay.infer_spec("td3:model.zip") == "td3:model.zip"


@pytest.mark.parametrize(
    "agent, message",
    [
        ("sac:{tmp}/missing.zip", "missing.zip does not exist"),
        ("{tmp}/missing.zip", "neither 'computed_torque', 'ALGO:PATH' nor an existing path"),
        ("{tmp}/corrupt.zip", "corrupt.zip is not an SB3 model zip"),
        ("sac:{tmp}/corrupt.zip", "cannot load sac model from"),
        ("nope:{tmp}/corrupt.zip", "unknown algorithm 'nope'"),
        ("{tmp}", "cannot tell the algorithm"),
    ],
)
def test_replay_cli_explains_bad_agents(agent, message, tmp_path, capsys):
    (tmp_path / "corrupt.zip").write_bytes(b"not a zip")
    with pytest.raises(SystemExit) as exit_info:
        replay.main([agent.format(tmp=tmp_path), "--output", str(tmp_path / "out.rrd")])
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out.rrd").exists()
