"""Reliability: kill and resume, bad files, divergence, memory bounds, what is never unpickled.

The kill tests start real trainings (``train.py``, rl_zoo3's trainer) in subprocesses, SIGKILL them —
once mid-run, once while a checkpoint is being written — and resume them with ``-i``. The other tests
run in-process on Pendulum-v1 or the plant with tiny nets and a few hundred steps.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path
from typing import Callable, Dict, List

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3 import SAC
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from pendulum_expert import PendulumExpert
from sb3_slgail import CAPSSAC, SACGAIL, SLGAIL, RecurrentSAC
from slgail_paper.agents import load_agent
from sb3_slgail.callbacks import AtomicCheckpointCallback, DivergenceCallback
from sb3_slgail.checkpoints import Checkpoint, continue_learning, latest_checkpoint, resume
from sb3_slgail.common import SequenceReplayBuffer
from sb3_slgail.common.divergence import TrainingDivergedError
from sb3_slgail.demonstrations import collect_demonstrations, save_demonstrations
from sb3_slgail.files import BadFileError, atomic_write, load_model, load_replay_buffer, load_vecnormalize

ROOT = Path(__file__).resolve().parent.parent
PLANT = "PhantomOmniTracking-v0"
SMALL = dict(buffer_size=1000, learning_starts=50, batch_size=32, seed=0, device="cpu")
SMALL_NET = dict(net_arch=[16])
SMALL_LSTM = dict(net_arch=[16], lstm_hidden_size=16)


def lin(initial: float) -> Callable[[float], float]:
    return lambda progress: progress * initial


def tiny_sac(env="Pendulum-v1", **kwargs) -> SAC:
    return SAC("MlpPolicy", env, policy_kwargs=SMALL_NET, **{**SMALL, **kwargs})


def tiny_recurrent(env="Pendulum-v1", cls=RecurrentSAC, **kwargs) -> RecurrentSAC:
    return cls("MlpLstmPolicy", env, sequence_length=8, policy_kwargs=SMALL_LSTM, **{**SMALL, **kwargs})


@pytest.fixture(scope="module")
def demos():
    return collect_demonstrations(PendulumExpert(), "Pendulum-v1", n_episodes=1, seed=0)


@pytest.fixture(scope="module")
def zips(tmp_path_factory, demos) -> Dict[str, Path]:
    """One tiny saved model per algorithm (Pendulum-v1, untrained)."""
    folder = tmp_path_factory.mktemp("zips")
    models = {
        "sac": tiny_sac(),
        "recurrent_sac": tiny_recurrent(),
        "sac_gail": SACGAIL("MlpPolicy", "Pendulum-v1", demonstrations=demos, disc_batch_size=32,
                            policy_kwargs=SMALL_NET, **SMALL),
        "slgail": tiny_recurrent(cls=SLGAIL, demonstrations=demos, disc_batch_size=32),
        "caps_sac": CAPSSAC("MlpPolicy", "Pendulum-v1", policy_kwargs=SMALL_NET, **SMALL),
    }
    for name, model in models.items():
        model.save(folder / f"{name}.zip")
    return {name: folder / f"{name}.zip" for name in models}


# ------------------------------------------------------------------------------------------ atomic writes


def test_atomic_write_keeps_the_old_file_when_the_writer_fails(tmp_path):
    target = tmp_path / "model.zip"
    target.write_bytes(b"old")

    def half_then_crash(path: Path) -> None:
        path.write_bytes(b"half a new fi")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_write(target, half_then_crash)
    assert target.read_bytes() == b"old" and sorted(os.listdir(tmp_path)) == ["model.zip"]
    atomic_write(target, lambda path: path.write_bytes(b"new"))
    assert target.read_bytes() == b"new" and sorted(os.listdir(tmp_path)) == ["model.zip"]


# ------------------------------------------------------------------------------------------ bad model zips


def _damaged(source: Path, folder: Path, case: str) -> Path:
    bad = folder / f"{case}.zip"
    data = source.read_bytes()
    if case == "truncated":
        bad.write_bytes(data[: len(data) // 2])
    elif case == "not_a_zip":
        bad.write_text("this is not a model")
    elif case == "no_data_entry":
        with zipfile.ZipFile(source) as src, zipfile.ZipFile(bad, "w") as dst:
            for name in src.namelist():
                if name != "data":
                    dst.writestr(name, src.read(name))
    elif case == "bad_json":
        with zipfile.ZipFile(source) as src, zipfile.ZipFile(bad, "w") as dst:
            for name in src.namelist():
                dst.writestr(name, b"{not json" if name == "data" else src.read(name))
    elif case == "flipped_byte":  # a stored (uncompressed) entry with one byte changed: its CRC fails
        with zipfile.ZipFile(source) as src, zipfile.ZipFile(bad, "w", zipfile.ZIP_STORED) as dst:
            for name in src.namelist():
                dst.writestr(name, src.read(name))
        raw = bytearray(bad.read_bytes())
        offset = raw.index(b"policy.pth") + 200
        raw[offset] ^= 0xFF
        bad.write_bytes(bytes(raw))
    return bad


@pytest.mark.parametrize(
    "case, message",
    [
        ("missing", "model file does not exist"),
        ("truncated", "not a zip file, or a truncated one"),
        ("not_a_zip", "not a zip file, or a truncated one"),
        ("no_data_entry", "not an SB3 model zip \\(no 'data' entry"),
        ("bad_json", "corrupt model zip \\(its 'data' entry is not valid JSON"),
        ("flipped_byte", "corrupt model zip \\(entry .* fails its CRC check|truncated or corrupt model zip"),
    ],
)
@pytest.mark.parametrize("algo", ["sac", "recurrent_sac"])
def test_corrupt_model_zips_are_named(tmp_path, zips, algo, case, message):
    path = tmp_path / "gone.zip" if case == "missing" else _damaged(zips[algo], tmp_path, case)
    cls = {"sac": SAC, "recurrent_sac": RecurrentSAC}[algo]
    with pytest.raises(BadFileError, match=f"^{re.escape(str(path))}: {message}"):
        load_model(cls, path)


@pytest.mark.parametrize(
    "saved, loader, message",
    [
        ("sac", RecurrentSAC, "a model saved by sac \\(policy stable_baselines3.sac.policies:SACPolicy, without a discriminator\\), not by RecurrentSAC"),
        ("sac", SACGAIL, "a model saved by sac .*not by SACGAIL"),
        ("sac", SLGAIL, "a model saved by sac .*not by SLGAIL"),
        ("recurrent_sac", SAC, "a model saved by recurrent_sac \\(policy sb3_slgail.recurrent_sac.policies:MlpLstmPolicy, .*not by SAC"),
        ("recurrent_sac", SLGAIL, "a model saved by recurrent_sac .*not by SLGAIL"),
        ("slgail", RecurrentSAC, "a model saved by slgail \\(.*with a discriminator\\), not by RecurrentSAC"),
        ("sac_gail", SAC, "a model saved by sac_gail .*not by SAC"),
        ("sac_gail", SLGAIL, "a model saved by sac_gail .*not by SLGAIL"),
        # CAPSSAC also loads SB3 SAC zips (their policy is in its compatible_policies), but sac is who saved one
        ("caps_sac", RecurrentSAC, "a model saved by caps_sac \\(policy sb3_slgail.common.critics:MlpPolicy, without a discriminator\\), not by RecurrentSAC"),
        ("caps_sac", SACGAIL, "a model saved by caps_sac .*not by SACGAIL"),
    ],
)
def test_model_of_another_algorithm_is_named(zips, saved, loader, message):
    with pytest.raises(BadFileError, match=f"^{re.escape(str(zips[saved]))}: {message}; load it with that algorithm"):
        load_model(loader, zips[saved])


@pytest.mark.parametrize("algo, cls", [("sac", SAC), ("recurrent_sac", RecurrentSAC)])
def test_model_for_another_env_is_named(zips, algo, cls):
    with pytest.raises(BadFileError, match=f"^{re.escape(str(zips[algo]))}: a model for another env "
                                           "\\(Observation spaces do not match: Box.*\\(3,\\).*!= Box.*\\(24,\\)"):
        load_model(cls, zips[algo], env=gym.make(PLANT))


def test_matching_models_load(zips, demos):
    for name, cls in [("sac", SAC), ("recurrent_sac", RecurrentSAC), ("sac_gail", SACGAIL), ("slgail", SLGAIL),
                      ("caps_sac", CAPSSAC)]:
        kwargs = {"demonstrations": demos} if name in ("sac_gail", "slgail") else {}
        assert type(load_model(cls, zips[name], env=gym.make("Pendulum-v1"), **kwargs)) is cls


# ------------------------------------------------------------------------------------------ bad replay buffers


@pytest.fixture(scope="module")
def buffers(tmp_path_factory) -> Dict[str, Path]:
    folder = tmp_path_factory.mktemp("buffers")
    paths = {}
    for name, model in [("sac", tiny_sac()), ("recurrent_sac", tiny_recurrent()), ("plant_recurrent", tiny_recurrent(PLANT))]:
        model.learn(60)
        model.save_replay_buffer(folder / f"{name}.pkl")
        paths[name] = folder / f"{name}.pkl"
    return paths


@pytest.mark.parametrize(
    "case, message",
    [
        ("missing", "replay buffer file does not exist"),
        ("truncated", "truncated or corrupt replay buffer file \\((UnpicklingError|EOFError)"),
        ("garbage", "truncated or corrupt replay buffer file"),
        ("not_a_buffer", "not a replay buffer \\(it holds a dict\\)"),
        ("other_algorithm", "holds a ReplayBuffer, but RecurrentSAC needs a SequenceReplayBuffer"),
        ("other_env", "a replay buffer of another env \\(its observation space is Box.*\\(24,\\).*the model's Box.*\\(3,\\)"),
    ],
)
def test_bad_replay_buffers_are_named(tmp_path, buffers, case, message):
    import pickle

    path = tmp_path / f"{case}.pkl"
    if case == "truncated":
        path.write_bytes(buffers["recurrent_sac"].read_bytes()[:3000])
    elif case == "garbage":
        path.write_bytes(b"\x00\x01 not a pickle at all")
    elif case == "not_a_buffer":
        path.write_bytes(pickle.dumps({"observations": []}))
    elif case == "other_algorithm":
        path = buffers["sac"]
    elif case == "other_env":
        path = buffers["plant_recurrent"]
    model = tiny_recurrent()
    before = model.replay_buffer
    with pytest.raises(BadFileError, match=f"^{re.escape(str(path))}: {message}"):
        load_replay_buffer(model, path)
    assert model.replay_buffer is before  # the model keeps its buffer


def test_bad_replay_buffer_for_sb3_algorithms(tmp_path, buffers):
    model = tiny_sac(PLANT)
    with pytest.raises(BadFileError, match="a replay buffer of another env"):
        load_replay_buffer(model, buffers["sac"])
    load_replay_buffer(tiny_sac(), buffers["sac"])  # the right one loads


def test_gail_relabels_a_loaded_replay_buffer(tmp_path, demos):
    """Regression: a loaded replay buffer once skipped the relabelling, so GAIL went on training on the
    env's reward after every resume. Batches of a loaded buffer carry the discriminator's rewards."""
    for model in (SACGAIL("MlpPolicy", "Pendulum-v1", demonstrations=demos, disc_batch_size=32, policy_kwargs=SMALL_NET, **SMALL),
                  tiny_recurrent(cls=SLGAIL, demonstrations=demos, disc_batch_size=32)):
        model.learn(60)
        model.save_replay_buffer(tmp_path / "buffer.pkl")
        load_replay_buffer(model, tmp_path / "buffer.pkl")
        model.disc_train_freq = 10**9  # no discriminator update in the sample below: rewards are comparable
        np.random.seed(0)
        batch = model._sample_replay(32)
        expected = model.adversarial.rewards(batch.observations, batch.actions, batch.next_observations, batch.dones)
        th.testing.assert_close(batch.rewards, expected.reshape(batch.rewards.shape))
        np.random.seed(0)
        stored = model.replay_buffer.sample(32, env=model._vec_normalize_env)
        assert not th.allclose(stored.rewards, batch.rewards)  # the env's rewards were replaced


# ------------------------------------------------------------------------------------------ bad VecNormalize files


def _vecnormalize_file(folder: Path, env_id: str) -> Path:
    path = folder / f"{env_id}.pkl"
    VecNormalize(DummyVecEnv([lambda: gym.make(env_id)])).save(str(path))
    return path


@pytest.mark.parametrize(
    "case, message",
    [
        ("missing", "VecNormalize statistics file does not exist"),
        ("truncated", "truncated or corrupt VecNormalize statistics file"),
        ("not_vecnormalize", "not VecNormalize statistics \\(it holds a list\\)"),
        ("other_env", "VecNormalize statistics of another env \\(observation space Box.*\\(3,\\).*the env's Box.*\\(24,\\)"),
    ],
)
def test_bad_vecnormalize_files_are_named(tmp_path, case, message):
    import pickle

    path = tmp_path / "vecnormalize.pkl"
    if case == "truncated":
        path.write_bytes(_vecnormalize_file(tmp_path, PLANT).read_bytes()[:100])
    elif case == "not_vecnormalize":
        path.write_bytes(pickle.dumps([1, 2]))
    elif case == "other_env":
        path = _vecnormalize_file(tmp_path, "Pendulum-v1")
    with pytest.raises(BadFileError, match=f"^{re.escape(str(path))}: {message}"):
        load_vecnormalize(path, DummyVecEnv([lambda: gym.make(PLANT)]))


def test_load_agent_names_bad_vecnormalize(tmp_path):
    run = tmp_path / "run"
    (run / PLANT).mkdir(parents=True)
    tiny_sac(PLANT).save(run / f"{PLANT}.zip")
    (run / PLANT / "vecnormalize.pkl").write_bytes(b"\x80\x04\x95")
    with pytest.raises(BadFileError, match="vecnormalize.pkl: truncated or corrupt VecNormalize statistics"):
        load_agent(f"sac:{run}", env_id=PLANT)
    _vecnormalize_file(tmp_path, "Pendulum-v1").replace(run / PLANT / "vecnormalize.pkl")
    with pytest.raises(BadFileError, match="vecnormalize.pkl: VecNormalize statistics of another env"):
        load_agent(f"sac:{run}", env_id=PLANT)


# ------------------------------------------------------------------------------------------ checkpoints and resume


class LearningRates(BaseCallback):
    """Records (step, actor, critic, α learning rates) at every rollout start."""

    def __init__(self):
        super().__init__()
        self.seen: List[tuple] = []

    def _on_rollout_start(self) -> None:
        m = self.model
        self.seen.append((m.num_timesteps, *(o.param_groups[0]["lr"] for o in m._optimizers())))

    def _on_step(self) -> bool:
        return True


def _normalized_pendulum() -> VecNormalize:
    return VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]), norm_reward=False)


def test_resume_continues_counter_buffer_statistics_and_schedules(tmp_path):
    schedules = dict(learning_rate=lin(1e-3), qf_learning_rate=lin(3e-3), ent_coef_learning_rate=lin(5e-4))
    uninterrupted, rates = tiny_recurrent(_normalized_pendulum(), **schedules), LearningRates()
    checkpoints = AtomicCheckpointCallback(100, str(tmp_path), save_replay_buffer=True, save_vecnormalize=True,
                                           keep_replay_buffers=2)
    (tmp_path / ".rl_model_7_steps.zip.123.tmp").write_bytes(b"left by a killed save")
    uninterrupted.learn(300, callback=[checkpoints, rates])
    names = sorted(os.listdir(tmp_path))
    assert names == ["rl_model_100_steps.zip", "rl_model_200_steps.zip", "rl_model_300_steps.zip",
                     "rl_model_replay_buffer_200_steps.pkl", "rl_model_replay_buffer_300_steps.pkl",
                     "rl_model_vecnormalize_100_steps.pkl", "rl_model_vecnormalize_200_steps.pkl",
                     "rl_model_vecnormalize_300_steps.pkl"]  # stale temp file gone, oldest buffer pruned
    assert latest_checkpoint(tmp_path).num_timesteps == 300

    checkpoint = Checkpoint.from_model_path(tmp_path / "rl_model_200_steps.zip")
    resumed, resumed_rates = resume(RecurrentSAC, checkpoint, env=DummyVecEnv([lambda: gym.make("Pendulum-v1")])), LearningRates()
    assert resumed.num_timesteps == 200 and resumed.replay_buffer.size() == 200  # the buffer holds every counted step
    saved = RecurrentSAC.load(checkpoint.model)
    load_replay_buffer(saved, checkpoint.replay_buffer)
    for name in ("observations", "actions", "rewards", "episode_starts", "hidden_states"):
        np.testing.assert_array_equal(getattr(resumed.replay_buffer, name), getattr(saved.replay_buffer, name))
    statistics = resumed.get_vec_normalize_env()
    assert statistics is not None and statistics.obs_rms.count == pytest.approx(201, abs=1)  # 200 steps + reset

    continue_learning(resumed, 300, callback=resumed_rates)
    assert resumed.num_timesteps == 300 and resumed.replay_buffer.size() == 300
    assert resumed._n_updates == uninterrupted._n_updates
    # The same learning rates at the same steps: the schedules went on where the checkpoint was.
    after = [seen for seen in rates.seen if seen[0] >= 200]
    np.testing.assert_allclose(np.array(resumed_rates.seen), np.array(after), rtol=1e-9)
    assert after[0][1] == pytest.approx(1e-3 * (1 - 200 / 300), rel=0.02)


def test_gail_checkpoint_restores_discriminator_and_its_optimizer(tmp_path, demos):
    model = tiny_recurrent(cls=SLGAIL, demonstrations=demos, disc_batch_size=32)
    model.learn(100, callback=AtomicCheckpointCallback(100, str(tmp_path), save_replay_buffer=True))
    resumed = resume(SLGAIL, tmp_path / "rl_model_100_steps.zip", env="Pendulum-v1", demonstrations=demos)
    for key, value in model.adversarial.reward_net.state_dict().items():
        assert th.equal(value, resumed.adversarial.reward_net.state_dict()[key])
    saved_state, resumed_state = model.adversarial.optimizer.state_dict(), resumed.adversarial.optimizer.state_dict()
    assert saved_state["param_groups"] == resumed_state["param_groups"]
    for index, state in saved_state["state"].items():
        assert all(th.equal(state[k], resumed_state["state"][index][k]) for k in ("exp_avg", "exp_avg_sq", "step"))
    assert resumed.replay_buffer.size() == 100
    continue_learning(resumed, 150)
    assert resumed.num_timesteps == 150


def test_resume_names_a_bad_checkpoint(tmp_path):
    with pytest.raises(BadFileError, match="not a checkpoint \\(its name must be <prefix>_<steps>_steps.zip\\)"):
        resume(SAC, tmp_path / "model.zip", env="Pendulum-v1")
    model = tiny_sac()
    model.learn(60, callback=AtomicCheckpointCallback(60, str(tmp_path), save_replay_buffer=True))
    (tmp_path / "rl_model_60_steps.zip").rename(tmp_path / "rl_model_70_steps.zip")
    with pytest.raises(BadFileError, match="rl_model_70_steps.zip: its name says step 70, the model inside is at step 60"):
        resume(SAC, tmp_path / "rl_model_70_steps.zip", env="Pendulum-v1")


# ------------------------------------------------------------------------------------------ zoo: bad -i files


@pytest.fixture(scope="module")
def zoo_checkpoint(tmp_path_factory) -> Checkpoint:
    """A checkpoint of SB3's SAC on the plant with VecNormalize, as ``train.py --save-freq`` writes it."""
    folder = tmp_path_factory.mktemp("zoo_checkpoint")
    env = VecNormalize(DummyVecEnv([lambda: gym.make(PLANT, max_episode_steps=50)]), norm_reward=False)
    callback = AtomicCheckpointCallback(60, str(folder), save_replay_buffer=True, save_vecnormalize=True)
    tiny_sac(env).learn(60, callback=callback)
    return callback.last_checkpoint


def _zoo_train(tmp_path: Path, algo: str, trained_agent: Path) -> str:
    from slgail_paper.zoo import train

    with pytest.raises(SystemExit) as exit_info:
        train(["--algo", algo, "--env", PLANT, "-n", "100", "-f", str(tmp_path / "logs"), "--eval-freq", "-1",
               "--num-threads", "1", "-i", str(trained_agent), "--env-kwargs", "max_episode_steps:50",
               "-params", "buffer_size:1000", "learning_starts:50", "batch_size:32"])
    return str(exit_info.value.code)


@pytest.mark.parametrize(
    "case, message",
    [
        ("missing", "gone.zip: --trained-agent must be an existing .zip model file"),
        ("truncated_model", "rl_model_60_steps.zip: not a zip file, or a truncated one"),
        ("corrupt_replay_buffer", "rl_model_replay_buffer_60_steps.pkl: truncated or corrupt replay buffer file"),
        ("corrupt_vecnormalize", "rl_model_vecnormalize_60_steps.pkl: truncated or corrupt VecNormalize statistics file"),
        ("other_algorithm", "rl_model_60_steps.zip: a model saved by sac .* not by RecurrentSAC"),
    ],
)
def test_zoo_resume_names_bad_files(tmp_path, zoo_checkpoint, case, message):
    folder = tmp_path / "run"
    folder.mkdir()
    for path in (zoo_checkpoint.model, zoo_checkpoint.replay_buffer, zoo_checkpoint.vecnormalize):
        (folder / path.name).write_bytes(path.read_bytes())
    checkpoint = Checkpoint.from_model_path(folder / zoo_checkpoint.model.name)
    algo, trained_agent = "sac", checkpoint.model
    if case == "missing":
        trained_agent = folder / "gone.zip"
    elif case == "truncated_model":
        checkpoint.model.write_bytes(checkpoint.model.read_bytes()[:1000])
    elif case == "corrupt_replay_buffer":
        checkpoint.replay_buffer.write_bytes(checkpoint.replay_buffer.read_bytes()[:1000])
    elif case == "corrupt_vecnormalize":
        checkpoint.vecnormalize.write_bytes(b"garbage")
    else:
        algo = "recurrent_sac"
    out = _zoo_train(tmp_path, algo, trained_agent)
    assert out.startswith("error: ") and re.search(message, out), out


@pytest.fixture(scope="module")
def zoo_run(tmp_path_factory) -> Path:
    """A finished ``train.py`` run of SAC on the plant (zoo layout, VecNormalize statistics)."""
    from slgail_paper.zoo import train

    logs = tmp_path_factory.mktemp("zoo_run") / "logs"
    train(["--algo", "sac", "--env", PLANT, "-n", "60", "-f", str(logs), "--eval-freq", "-1", "--num-threads", "1",
           "--env-kwargs", "max_episode_steps:50", "-params", "buffer_size:1000", "learning_starts:50",
           "batch_size:32", "policy_kwargs:dict(net_arch=[16])"])
    return logs


@pytest.mark.parametrize(
    "case, message",
    [
        ("model", f"{PLANT}.zip: not a zip file, or a truncated one"),
        ("vecnormalize", "vecnormalize.pkl: truncated or corrupt VecNormalize statistics file"),
        ("missing_vecnormalize", f"VecNormalize stats {{run}}/{PLANT}/vecnormalize.pkl not found"),
        ("other_env_vecnormalize", f"{{run}}/{PLANT}/vecnormalize.pkl: VecNormalize statistics of another env"),
        ("weights_only", f"{{run}}/{PLANT}.zip: torch refuses a tensor file in it (weights_only=True: Unsupported "
                         "global: GLOBAL fractions.Fraction"),
    ],
)
def test_enjoy_names_bad_files(tmp_path, zoo_run, case, message):
    import shutil

    from slgail_paper.zoo import enjoy

    logs = tmp_path / "logs"
    shutil.copytree(zoo_run, logs)
    run = logs / "sac" / f"{PLANT}_1"
    bad = run / f"{PLANT}.zip" if case in ("model", "weights_only") else run / PLANT / "vecnormalize.pkl"
    if case == "missing_vecnormalize":
        bad.unlink()
    elif case == "other_env_vecnormalize":
        _vecnormalize_file(tmp_path, "Pendulum-v1").replace(bad)
    elif case == "weights_only":
        _with_unsafe_tensor_file(bad)
    else:
        bad.write_bytes(bad.read_bytes()[:200])
    with pytest.raises(SystemExit) as exit_info:
        enjoy(["--algo", "sac", "--env", PLANT, "-f", str(logs), "--exp-id", "1", "--no-render", "-n", "5"])
    code = str(exit_info.value.code)
    assert code.startswith("error: ") and message.format(run=run) in code and "\n" not in code, code


def _with_unsafe_tensor_file(model: Path) -> None:
    """Replace the zip's ``policy.pth`` by a torch file holding a pickled object torch will not load with
    ``weights_only=True``."""
    import fractions
    import io

    buffer = io.BytesIO()
    th.save({"weight": fractions.Fraction(1, 3)}, buffer)
    with zipfile.ZipFile(model) as src:
        entries = {name: src.read(name) for name in src.namelist()}
    entries["policy.pth"] = buffer.getvalue()
    with zipfile.ZipFile(model, "w") as dst:
        for name, data in entries.items():
            dst.writestr(name, data)


def test_weights_only_refusal_is_one_line_naming_the_file(tmp_path, zips, capsys):
    from slgail_paper import evaluate

    bad = tmp_path / "unsafe.zip"
    bad.write_bytes(zips["sac"].read_bytes())
    _with_unsafe_tensor_file(bad)
    with pytest.raises(BadFileError, match="^" + re.escape(f"{bad}: torch refuses a tensor file in it")) as info:
        load_model(SAC, bad)
    assert "\n" not in str(info.value)
    with pytest.raises(SystemExit):
        evaluate.main(["--agent", f"sac:{bad}"])
    err = capsys.readouterr().err
    assert err.startswith(f"error: cannot load sac model from {bad}: torch refuses") and err.count("\n") == 1, err


# ------------------------------------------------------------------------------------------ divergence


class NonFiniteAt(gym.Wrapper):
    """Emit a NaN observation or an inf reward at the env's ``at``-th step (counted over all episodes)."""

    def __init__(self, env: gym.Env, at: int, what: str):
        super().__init__(env)
        self.at, self.what, self.steps = at, what, 0

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.steps += 1
        if self.steps == self.at:
            if self.what == "observation":
                obs = obs.copy()
                obs[1] = np.nan
            else:
                reward = float("inf")
        return obs, reward, terminated, truncated, info


def _gail(demos, env):
    return SACGAIL("MlpPolicy", env, demonstrations=demos, disc_batch_size=32, policy_kwargs=SMALL_NET, **SMALL)


@pytest.mark.parametrize("what", ["observation", "reward"])
@pytest.mark.parametrize("algo", ["recurrent_sac", "sac_gail", "sac+callback"])
def test_non_finite_env_values_stop_training_at_their_step(demos, algo, what):
    env = NonFiniteAt(gym.make("Pendulum-v1"), at=73, what=what)
    if algo == "recurrent_sac":
        model, callback = tiny_recurrent(env), None
    elif algo == "sac_gail":
        model, callback = _gail(demos, env), None
    else:
        model, callback = tiny_sac(env), DivergenceCallback()
    with pytest.raises(TrainingDivergedError, match=f"^training diverged at step 73: the {what} is not finite in env 0") as error:
        model.learn(200, callback=callback)
    assert (error.value.step, error.value.quantity) == (73, what)
    assert model.replay_buffer.size() == 72  # the bad step was never stored


def test_non_finite_action_is_named(monkeypatch):
    model = tiny_recurrent()
    sample = model._sample_action

    def nan_at_step_61(*args, **kwargs):
        action, buffer_action = sample(*args, **kwargs)
        if model.num_timesteps + 1 == 61:
            action, buffer_action = np.full_like(action, np.nan), np.full_like(buffer_action, np.nan)
        return action, buffer_action

    monkeypatch.setattr(model, "_sample_action", nan_at_step_61)
    with pytest.raises(TrainingDivergedError, match="^training diverged at step 61: the action is not finite in env 0"):
        model.learn(100)


def test_non_finite_losses_stop_before_the_update(demos):
    recurrent = tiny_recurrent()
    recurrent.learn(100)
    recurrent.replay_buffer.rewards[:] = np.inf  # as if a bad reward had been stored unchecked
    with pytest.raises(TrainingDivergedError, match="^training diverged at step 101: the critic loss is not finite"):
        recurrent.learn(20, reset_num_timesteps=False)
    assert all(bool(th.isfinite(p).all()) for p in recurrent.critic.parameters())  # stopped before the step

    gail = _gail(demos, "Pendulum-v1")
    gail.learn(100)
    gail.replay_buffer.observations[:] = np.nan
    with pytest.raises(TrainingDivergedError, match="^training diverged at step 101: the discriminator loss is not finite"):
        gail.learn(20, reset_num_timesteps=False)
    assert all(bool(th.isfinite(p).all()) for p in gail.adversarial.reward_net.parameters())

    sac = tiny_sac()
    sac.learn(100)
    sac.replay_buffer.rewards[:] = np.inf
    with pytest.raises(TrainingDivergedError, match="^training diverged at step 101: the critic loss is not finite .*after the last update"):
        sac.learn(20, reset_num_timesteps=False, callback=DivergenceCallback())


def test_divergence_check_can_be_turned_off():
    model = tiny_recurrent(NonFiniteAt(gym.make("Pendulum-v1"), at=5, what="reward"))
    model.check_divergence = False
    model.learn(10)  # stores the inf reward; training starts at 50 steps


# ------------------------------------------------------------------------------------------ untrusted inputs, bounds


def test_our_code_loads_tensors_with_weights_only():
    calls = [(path, line) for path in (ROOT / "sb3_slgail").rglob("*.py") for line in path.read_text().splitlines()
             if re.search(r"\b(torch|th)\.load\(", line)]
    assert all("weights_only=True" in line for _, line in calls), calls


def test_sequence_buffer_arrays_take_the_documented_bytes():
    obs_space = spaces.Box(-1, 1, (24,), np.float32)
    action_space = spaces.Box(-1, 1, (3,), np.float32)
    buffer = SequenceReplayBuffer(1000, obs_space, action_space, device="cpu", n_envs=2, sequence_length=8)
    state = np.zeros((2, 2, 1, 16), dtype=np.float32)  # (n_envs, (h, c), layers, hidden)
    buffer.add(np.zeros((2, 24)), np.zeros((2, 24)), np.zeros((2, 3)), np.zeros(2), np.zeros(2), [{}, {}], hidden_state=state)
    arrays = [buffer.observations, buffer.next_observations, buffer.actions, buffer.rewards, buffer.dones,
              buffer.timeouts, buffer.episode_starts, buffer.hidden_states]
    total = sum(array.nbytes for array in arrays)
    assert total == SequenceReplayBuffer.expected_nbytes(1000, 24, 3, state_floats=2 * 16, n_envs=2)
    assert total == 1000 * (8 * 24 + 4 * 3 + 13 + 4 * 32)


# ------------------------------------------------------------------------------------------ SIGKILL and resume (subprocesses)

ZOO_SMALL = ["learning_starts:50", "buffer_size:2000", "batch_size:32"]
BLOCKING_DRIVER = """
import os, sys, time
replace = os.replace
def blocking_replace(src, dst):
    if os.fspath(dst).endswith(os.environ["BLOCK_REPLACE_OF"]):
        time.sleep(600)  # killed here: the temporary file is written, not yet renamed into place
    return replace(src, dst)
os.replace = blocking_replace
from slgail_paper.zoo import train
train(sys.argv[1:])
"""


class Run:
    """A training command in a subprocess, its output in files (no pipe to fill up)."""

    def __init__(self, folder: Path, name: str, command: List[str], extra_env: Dict[str, str] | None = None):
        self.name, self.out, self.err = name, folder / f"{name}.out", folder / f"{name}.err"
        with open(self.out, "w") as out, open(self.err, "w") as err:
            self.process = subprocess.Popen([sys.executable, *command], cwd=folder, stdout=out, stderr=err,
                                            env={**os.environ, "OMP_NUM_THREADS": "1", **(extra_env or {})})

    def output(self) -> str:
        return self.out.read_text() + self.err.read_text()

    def kill_when(self, condition: Callable[[], bool], timeout: float = 240) -> None:
        deadline = time.monotonic() + timeout
        while not condition():
            assert self.process.poll() is None, f"{self.name} ended before it could be killed:\n{self.output()[-3000:]}"
            assert time.monotonic() < deadline, f"{self.name}: timed out\n{self.output()[-3000:]}"
            time.sleep(0.01)
        self.process.send_signal(signal.SIGKILL)
        assert self.process.wait(timeout=30) == -signal.SIGKILL

    def finish(self, timeout: float = 240) -> str:
        try:
            code = self.process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.process.kill()
            raise
        assert code == 0, f"{self.name} failed:\n{self.output()[-4000:]}"
        return self.output()


def _train_args(algo: str, logs: Path, n: int, *extra: str, params: List[str] = ()) -> List[str]:
    return ["--algo", algo, "--env", PLANT, "--num-threads", "1", "-n", str(n), "-f", str(logs), "--save-freq", "100",
            "--eval-freq", "-1", "--env-kwargs", "max_episode_steps:100", *extra, "-params", *ZOO_SMALL, *params]


@pytest.fixture(scope="module")
def killed_runs(tmp_path_factory):
    """Two trainings SIGKILLed and resumed with ``-i``, side by side (the machine is shared):

    * ``slgail``: killed mid-run once ``rl_model_200_steps.zip`` exists; resumed from the latest checkpoint;
    * ``sac``: killed while writing its second checkpoint (its ``os.replace`` of ``rl_model_200_steps.zip``
      blocks, the temporary file written); resumed from ``rl_model_100_steps.zip``.
    """
    from phantom_omni.controllers import ComputedTorqueController

    folder = tmp_path_factory.mktemp("killed")
    demos = save_demonstrations(
        collect_demonstrations(ComputedTorqueController(), PLANT, n_episodes=1, env_kwargs={"max_episode_steps": 100}),
        folder / "demos",
    )
    slgail_params = ["sequence_length:8", "disc_batch_size:32", "policy_kwargs:dict(net_arch=[16],lstm_hidden_size=8)",
                     f"demonstrations:'{demos}'"]
    train = str(ROOT / "train.py")
    runs = {
        "slgail": Run(folder, "slgail", [train, *_train_args("slgail", folder / "logs", 400, params=slgail_params)]),
        "sac": Run(folder, "sac", ["-c", BLOCKING_DRIVER, *_train_args("sac", folder / "logs", 300)],
                   {"BLOCK_REPLACE_OF": "rl_model_200_steps.zip"}),
    }
    slgail_run, sac_run = folder / "logs" / "slgail" / f"{PLANT}_1", folder / "logs" / "sac" / f"{PLANT}_1"
    try:
        runs["slgail"].kill_when(lambda: (slgail_run / "rl_model_200_steps.zip").exists())
        runs["sac"].kill_when(lambda: any(sac_run.glob(".rl_model_200_steps.zip.*.tmp")))
        after_kill = {"sac": sorted(os.listdir(sac_run)), "slgail": latest_checkpoint(slgail_run)}
        resumed = {
            "slgail": Run(folder, "slgail_resumed", [train, *_train_args(
                "slgail", folder / "logs", 400, "-i", str(after_kill["slgail"].model), "--save-replay-buffer",
                params=slgail_params)]),
            "sac": Run(folder, "sac_resumed", [train, *_train_args(
                "sac", folder / "logs", 300, "-i", str(sac_run / "rl_model_100_steps.zip"), "--save-replay-buffer")]),
        }
        outputs = {name: run.finish() for name, run in resumed.items()}
        yield {"folder": folder, "after_kill": after_kill, "outputs": outputs, "demos": demos,
               "runs": {"slgail": slgail_run, "sac": sac_run}}
    finally:
        for run in [*runs.values(), *locals().get("resumed", {}).values()]:
            if run.process.poll() is None:
                run.process.kill()
                run.process.wait()


def _final(algo: str, cls, folder: Path, **kwargs):
    run = folder / "logs" / algo / f"{PLANT}_2"
    model = load_model(cls, run / f"{PLANT}.zip", **kwargs)
    load_replay_buffer(model, run / "replay_buffer.pkl")
    return model


@pytest.mark.slow
def test_sigkill_mid_run_resumes_from_the_checkpoint(killed_runs):
    checkpoint: Checkpoint = killed_runs["after_kill"]["slgail"]
    steps = checkpoint.num_timesteps
    assert steps >= 200 and checkpoint.replay_buffer.exists() and checkpoint.vecnormalize.exists()
    out = killed_runs["outputs"]["slgail"]
    assert f"Resuming checkpoint {checkpoint.model} at step {steps} ({steps} replay transitions); training to step 400" in out
    assert "Loading saved VecNormalize stats" in out

    final = _final("slgail", SLGAIL, killed_runs["folder"], demonstrations=killed_runs["demos"])
    # The counter went on from the checkpoint to the run's budget; schedules' progress is over all 400 steps.
    assert (final.num_timesteps, final._num_timesteps_at_start, final._total_timesteps) == (400, steps, 400)
    assert final.replay_buffer.size() == 400  # the checkpoint's steps, then the resumed ones
    saved = load_model(SLGAIL, checkpoint.model, demonstrations=killed_runs["demos"])
    load_replay_buffer(saved, checkpoint.replay_buffer)
    np.testing.assert_array_equal(final.replay_buffer.observations[:steps], saved.replay_buffer.observations[:steps])
    assert final.replay_buffer.episode_starts[steps].all()  # the episode that was cut restarts


@pytest.mark.slow
def test_resuming_removes_what_the_killed_save_left(killed_runs):
    """The kill blocked the rename of ``rl_model_200_steps.zip``: its temporary file and the companions already
    renamed (replay buffer, statistics of step 200) were left in the killed run's folder; ``-i`` removes them."""
    run = killed_runs["runs"]["sac"]
    left = [name for name in killed_runs["after_kill"]["sac"] if "200" in name]
    assert sorted(re.sub(r"\.\d+\.tmp$", ".<pid>.tmp", name) for name in left) == [
        ".rl_model_200_steps.zip.<pid>.tmp", "rl_model_replay_buffer_200_steps.pkl",
        "rl_model_vecnormalize_200_steps.pkl"]
    remaining = sorted(os.listdir(run))
    assert not [name for name in remaining if "200" in name], remaining
    assert {"rl_model_100_steps.zip", "rl_model_replay_buffer_100_steps.pkl", "rl_model_vecnormalize_100_steps.pkl"} <= set(remaining)
    out = killed_runs["outputs"]["sac"]
    assert all(f"Removed {run / name}, left by an interrupted save" in out for name in left), out[-3000:]


@pytest.mark.slow
def test_sigkill_during_a_checkpoint_write_leaves_the_previous_one_intact(killed_runs):
    run = killed_runs["runs"]["sac"]
    names = killed_runs["after_kill"]["sac"]
    assert "rl_model_200_steps.zip" not in names  # the interrupted checkpoint never appeared...
    assert any(re.fullmatch(r"\.rl_model_200_steps\.zip\.\d+\.tmp", name) for name in names), names  # ...half-done
    assert latest_checkpoint(run).num_timesteps == 100
    previous = Checkpoint.from_model_path(run / "rl_model_100_steps.zip")
    model = load_model(SAC, previous.model, env=load_vecnormalize(previous.vecnormalize, DummyVecEnv([lambda: gym.make(PLANT)])))
    load_replay_buffer(model, previous.replay_buffer)
    assert model.num_timesteps == 100 and model.replay_buffer.size() == 100

    out = killed_runs["outputs"]["sac"]
    assert f"Resuming checkpoint {previous.model} at step 100 (100 replay transitions); training to step 300" in out
    final = _final("sac", SAC, killed_runs["folder"])
    assert (final.num_timesteps, final._num_timesteps_at_start, final._total_timesteps) == (300, 100, 300)
    assert final.replay_buffer.size() == 300
    np.testing.assert_array_equal(final.replay_buffer.observations[:100], model.replay_buffer.observations[:100])


# ------------------------------------------------------------------------------------------ constructor arguments

BAD_ARGUMENTS = [
    (dict(buffer_size=0), "buffer_size must be >= 1, got 0"),
    (dict(buffer_size=-5), "buffer_size must be >= 1, got -5"),
    (dict(gamma=-0.1), "gamma must be in [0, 1], got -0.1"),
    (dict(gamma=1.5), "gamma must be in [0, 1], got 1.5"),
    (dict(tau=0.0), "tau must be in (0, 1], got 0.0"),
    (dict(tau=1.5), "tau must be in (0, 1], got 1.5"),
    (dict(learning_starts=-1), "learning_starts must be >= 0, got -1"),
    (dict(gradient_steps=0), "gradient_steps must be >= 1 or -1 (as many as env steps), got 0"),
    (dict(batch_size=0), "batch_size must be >= 1, got 0"),
    (dict(critic_warmup_steps=-1), "critic_warmup_steps must be >= 0, got -1"),
    (dict(critic_warmup_steps=2.5), "critic_warmup_steps must be an integer >= 0, got 2.5"),
]


def _build(algo: str, demos, **kwargs):
    if algo == "sac_gail":
        return SACGAIL("MlpPolicy", "Pendulum-v1", demonstrations=demos, disc_batch_size=32, policy_kwargs=SMALL_NET,
                       **{**SMALL, **kwargs})
    return tiny_recurrent(cls={"recurrent_sac": RecurrentSAC, "slgail": SLGAIL}[algo], **(
        {"demonstrations": demos, "disc_batch_size": 32} if algo == "slgail" else {}), **kwargs)


@pytest.mark.parametrize("kwargs, message", BAD_ARGUMENTS, ids=[next(iter(k)) + str(next(iter(k.values()))) for k, _ in BAD_ARGUMENTS])
@pytest.mark.parametrize("algo", ["recurrent_sac", "sac_gail", "slgail"])
def test_out_of_range_arguments_are_refused_by_name(demos, algo, kwargs, message):
    with pytest.raises(ValueError, match="^" + re.escape(message) + "$"):
        _build(algo, demos, **kwargs)


@pytest.mark.parametrize("algo", ["recurrent_sac", "slgail"])
def test_a_buffer_shorter_than_a_window_is_refused(demos, algo):
    with pytest.raises(ValueError, match=re.escape("buffer_size (5) must be >= sequence_length (8)")):
        _build(algo, demos, buffer_size=5)


def test_edge_values_stay_legal(demos):
    model = _build("recurrent_sac", demos, gamma=1.0, tau=1.0, learning_starts=0, gradient_steps=-1, buffer_size=8)
    model.learn(20)  # gradient_steps=-1: as many as env steps (SB3's meaning)
    assert model._n_updates == 20
    _build("sac_gail", demos, gamma=0.0, buffer_size=1)


@pytest.mark.parametrize(
    "exc, line",
    [
        (BadFileError("model.zip: not a zip file"), "model.zip: not a zip file"),
        (TrainingDivergedError("critic loss", 7), "training diverged at step 7: the critic loss is not finite"),
        (TypeError("first\n\tsecond\n"), "TypeError: first [1 more lines: SB3_SLGAIL_TRACEBACK=1 shows them]"),
        (KeyError("k"), "KeyError: 'k'"),
    ],
)
def test_errors_become_one_line(exc, line):
    from sb3_slgail.cli import one_line

    assert one_line(exc).startswith(line) and "\n" not in one_line(exc)
