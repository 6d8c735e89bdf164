"""SB3's algorithm contract for RecurrentSAC, SLGAIL, SACGAIL and CAPSSAC, with SB3's SAC as the control.

What SB3's own test suite checks of SAC (tests/test_save_load.py, test_predict.py, test_spaces.py,
test_deterministic.py, test_train_eval_mode.py, test_vec_normalize.py, test_callbacks.py ...), written here
for our classes: ``predict`` shapes and dtypes on every supported space with 1 and 2 envs; save/load of the
model, the policy and the replay buffer, by path and by open file, with and without env; seeding; train/eval
mode; VecNormalize; callbacks; ``set_env``; ``learn(progress_bar=True)``. Every case is tiny (nets of 8
units, tens of steps); envs, demonstrations and models come from ``contract_spaces``.
"""

from __future__ import annotations

import io

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3 import SAC
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecNormalize

from contract_spaces import (
    ADVERSARIAL,
    ALGORITHMS,
    RECURRENT,
    SPACES,
    demonstrations,
    make_env,
    make_model,
    policy_name,
    supported,
)
from sb3_slgail import SACGAIL, SLGAIL, RecurrentSAC
from sb3_slgail.files import check_model_file, load_model, load_replay_buffer

SUPPORTED = [
    pytest.param(algorithm, space, id=f"{algorithm.__name__}-{space}")
    for algorithm in ALGORITHMS
    for space in SPACES
    if supported(algorithm, space)
]
ALGORITHM_IDS = [algorithm.__name__ for algorithm in ALGORITHMS]
LEARN_STEPS = 24  # past learning_starts (10): some gradient steps on windows or batches of 8


def single_observation(vectorized, index: int = 0):
    if isinstance(vectorized, dict):
        return {key: value[index] for key, value in vectorized.items()}
    return vectorized[index]


def assert_actions(actions: np.ndarray, action_space: spaces.Box, leading: tuple) -> None:
    assert actions.shape == leading + action_space.shape
    assert actions.dtype == np.float32
    assert np.all(actions >= action_space.low - 1e-6) and np.all(actions <= action_space.high + 1e-6)


def parameters(model) -> list:
    modules = [model.policy] + ([model.adversarial.reward_net] if hasattr(model, "adversarial") else [])
    return [p.detach().clone() for module in modules for p in module.state_dict().values()]


# ------------------------------------------------------------------------------------------- predict / learn


@pytest.mark.parametrize("n_envs", [1, 2])
@pytest.mark.parametrize("algorithm, space", SUPPORTED)
def test_learn_and_predict_shapes(algorithm, space, n_envs):
    """learn past learning_starts on n_envs envs, then predict on vectorised and single observations."""
    model = make_model(algorithm, space, n_envs=n_envs)
    model.learn(LEARN_STEPS)
    assert model.num_timesteps >= LEARN_STEPS and model.replay_buffer.n_envs == n_envs
    assert model._n_updates > 0
    action_space = model.action_space
    obs = model.get_env().reset()
    for deterministic in (False, True):
        actions, state = model.predict(obs, deterministic=deterministic)
        assert_actions(actions, action_space, (n_envs,))
        actions, _ = model.predict(single_observation(obs), deterministic=deterministic)
        assert_actions(actions, action_space, ())
    if algorithm in RECURRENT:
        hidden, cell = state
        assert hidden.shape == cell.shape == (1, n_envs, 8)
        actions, _ = model.predict(obs, state=state, episode_start=np.zeros(n_envs, dtype=bool))
        assert_actions(actions, action_space, (n_envs,))


@pytest.mark.parametrize("algorithm", ADVERSARIAL, ids=lambda a: a.__name__)
def test_gail_on_dict_observations_says_what_it_supports(algorithm):
    with pytest.raises(ValueError, match="takes Box observations.*not Dict") as info:
        make_model(algorithm, "dict", demonstrations=None)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("space", ["box_2x3", "image"])
def test_sacgail_uses_its_flat_replay_batch_as_the_generator_sample(space):
    """A flat SAC batch of disc_batch_size transitions is the discriminator's generator sample whatever the
    observations' shape (the test reads the actions' dims, not the observations')."""
    model = make_model(SACGAIL, space)
    model.learn(LEARN_STEPS)
    batch = model.replay_buffer.sample(model.disc_batch_size, env=model._vec_normalize_env)
    shared = model._as_generator_batch(batch)
    assert shared is not None and shared.observations.shape == (8, *model.observation_space.shape)


@pytest.mark.parametrize("algorithm", ADVERSARIAL, ids=lambda a: a.__name__)
def test_gail_image_demonstrations_are_channel_first_like_the_model(algorithm):
    """Demonstrations recorded on the channel-last image env are transposed to VecTransposeImage's space."""
    model = make_model(algorithm, "image")
    model._load_expert()
    assert model.observation_space.shape == (1, 36, 36)
    assert model.adversarial.expert["obs"].shape[1:] == (1, 36, 36)


@pytest.mark.parametrize("algorithm", RECURRENT, ids=lambda a: a.__name__)
def test_unknown_policy_names_the_offered_ones(algorithm):
    with pytest.raises(ValueError, match="MlpLstmPolicy, CnnLstmPolicy, MultiInputLstmPolicy"):
        algorithm("MlpPolicy", make_env("box"))


@pytest.mark.parametrize("option", ["use_sde", "optimize_memory_usage"])
@pytest.mark.parametrize("algorithm", ALGORITHMS, ids=ALGORITHM_IDS)
def test_sde_and_memory_optimisation(algorithm, option):
    """SACGAIL supports both (it is SB3's SAC); RecurrentSAC and SLGAIL refuse them in one line."""
    kwargs = {option: True}
    if option == "optimize_memory_usage":
        kwargs["replay_buffer_kwargs"] = {"handle_timeout_termination": False}  # SB3's requirement
    if algorithm in RECURRENT:
        with pytest.raises(ValueError, match=f"does not support {option}=True") as info:
            make_model(algorithm, "box", **kwargs)
        assert "\n" not in str(info.value)
        return
    model = make_model(algorithm, "box", **kwargs)
    model.learn(LEARN_STEPS)
    assert model._n_updates > 0
    assert_actions(model.predict(model.get_env().reset())[0], model.action_space, (1,))


@pytest.mark.parametrize("algorithm", ALGORITHMS, ids=ALGORITHM_IDS)
def test_default_sde_and_memory_arguments_are_accepted(algorithm):
    make_model(algorithm, "box", use_sde=False, optimize_memory_usage=False, use_sde_at_warmup=False, sde_sample_freq=-1)


# ------------------------------------------------------------------------------------------- save / load


def _save_load_model(model, tmp_path, how, env):
    if how == "path":
        path = tmp_path / "model.zip"
        model.save(path)
        return type(model).load(path, env=env, device="cpu"), load_model(type(model), path, env=env, device="cpu")
    buffer = io.BytesIO()
    model.save(buffer)
    buffer.seek(0)
    loaded = type(model).load(buffer, env=env, device="cpu")
    path = tmp_path / "model.zip"
    path.write_bytes(buffer.getvalue())
    with open(path, "rb") as file:
        assert isinstance(file, io.BufferedIOBase)
        check_model_file(file, type(model))
        assert file.tell() == 0
        checked = load_model(type(model), file, env=env, device="cpu")
    return loaded, checked


@pytest.mark.parametrize("how", ["path", "file"])
@pytest.mark.parametrize("algorithm, space", SUPPORTED)
def test_save_load_model_and_policy(algorithm, space, how, tmp_path):
    """Model (SB3's load and sb3_slgail.files.load_model), with and without env, and the policy alone."""
    model = make_model(algorithm, space)
    model.learn(LEARN_STEPS)
    obs = model.get_env().reset()
    expected, _ = model.predict(obs, deterministic=True)
    for env in (model.get_env(), None):
        for loaded in _save_load_model(model, tmp_path, how, env):
            assert type(loaded.policy) is type(model.policy)
            for saved, restored in zip(parameters(model), parameters(loaded)):
                assert th.equal(saved, restored)
            np.testing.assert_allclose(loaded.predict(obs, deterministic=True)[0], expected, rtol=1e-5, atol=1e-6)
            assert (loaded.get_env() is None) == (env is None)
    loaded.set_env(model.get_env())
    if algorithm in ADVERSARIAL:  # in-memory demonstrations are not copied into the zip (documented)
        loaded.set_demonstrations(demonstrations(space))
    loaded.learn(4, reset_num_timesteps=False)  # a model loaded without env trains once it has one

    policy_file = tmp_path / "policy.zip"
    if how == "path":
        model.policy.save(policy_file)
        policy = type(model.policy).load(policy_file, device="cpu")
    else:
        with open(policy_file, "wb") as file:
            model.policy.save(file)
        with open(policy_file, "rb") as file:
            policy = type(model.policy).load(file, device="cpu")
    np.testing.assert_allclose(policy.predict(obs, deterministic=True)[0], expected, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("how", ["path", "file"])
@pytest.mark.parametrize("algorithm, space", SUPPORTED)
def test_save_load_replay_buffer(algorithm, space, how, tmp_path):
    """SB3's save/load_replay_buffer and sb3_slgail.files.load_replay_buffer, by path or open file."""
    model = make_model(algorithm, space)
    model.learn(LEARN_STEPS)
    path = tmp_path / "buffer.pkl"
    if how == "path":
        model.save_replay_buffer(path)
    else:
        with open(path, "wb") as file:
            model.save_replay_buffer(file)
    for loader in (lambda m, source: m.load_replay_buffer(source), load_replay_buffer):
        fresh = make_model(algorithm, space)
        if how == "path":
            loader(fresh, path)
        else:
            with open(path, "rb") as file:
                loader(fresh, file)
        assert type(fresh.replay_buffer) is type(model.replay_buffer)
        assert fresh.replay_buffer.size() == model.replay_buffer.size() == LEARN_STEPS
        observations = model.replay_buffer.observations
        restored = fresh.replay_buffer.observations
        if isinstance(observations, dict):
            assert all(np.array_equal(observations[key], restored[key]) for key in observations)
        else:
            assert np.array_equal(observations, restored)
        fresh.learn(4, reset_num_timesteps=False)  # training continues on the loaded buffer


# ------------------------------------------------------------------------------------------- behaviour


@pytest.mark.parametrize("space", ["box", "image"])
@pytest.mark.parametrize("algorithm", ALGORITHMS, ids=ALGORITHM_IDS)
def test_seeding_is_deterministic(algorithm, space):
    """Two runs with one seed give identical parameters (policy, and discriminator for GAIL)."""
    runs = [make_model(algorithm, space, seed=3).learn(LEARN_STEPS) for _ in range(2)]
    for first, second in zip(parameters(runs[0]), parameters(runs[1])):
        assert th.equal(first, second)
    other = make_model(algorithm, space, seed=4).learn(LEARN_STEPS)
    assert any(not th.equal(a, b) for a, b in zip(parameters(runs[0]), parameters(other)))


class _BatchNormExtractor(th.nn.Module):
    """Flatten → BatchNorm → Dropout features (SB3's test_train_eval_mode uses the same idea)."""

    def __new__(cls, observation_space, features_dim: int = 4):
        from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

        class Extractor(BaseFeaturesExtractor):
            def __init__(self, observation_space, features_dim: int = 4):
                super().__init__(observation_space, features_dim)
                self.net = th.nn.Sequential(
                    th.nn.Flatten(), th.nn.Linear(int(np.prod(observation_space.shape)), features_dim),
                    th.nn.BatchNorm1d(features_dim), th.nn.Dropout(0.5),
                )

            def forward(self, observations):
                return self.net(observations)

        return Extractor(observation_space, features_dim)


def _batch_norm_stats(model) -> th.Tensor:
    return model.actor.features_extractor.net[2].running_mean.clone()


@pytest.mark.parametrize("algorithm", ALGORITHMS, ids=ALGORITHM_IDS)
def test_train_and_eval_mode(algorithm):
    """Collection and predict run in eval mode (BatchNorm statistics frozen, no dropout), train in train mode."""
    model = make_model(algorithm, "box", learning_starts=1000,
                       policy_kwargs={"features_extractor_class": _BatchNormExtractor})
    before = _batch_norm_stats(model)
    model.learn(LEARN_STEPS)  # collection only (learning_starts not reached)
    assert th.equal(before, _batch_norm_stats(model))
    obs = model.get_env().reset()
    first, _ = model.predict(obs, deterministic=True)
    assert not model.policy.training and not model.actor.training
    assert th.equal(before, _batch_norm_stats(model))
    np.testing.assert_array_equal(first, model.predict(obs, deterministic=True)[0])
    model.learning_starts = 0
    model.learn(LEARN_STEPS, reset_num_timesteps=False)
    assert not th.equal(before, _batch_norm_stats(model))  # training updated the statistics
    model.policy.set_training_mode(True)
    assert model.actor.training and model.critic.training
    model.policy.set_training_mode(False)
    assert not model.actor.training and not model.critic.training


@pytest.mark.parametrize("algorithm", ALGORITHMS, ids=ALGORITHM_IDS)
def test_vec_normalize(algorithm, tmp_path):
    """Training on a VecNormalize env: the buffer keeps raw observations, samples are normalised."""
    env = VecNormalize(make_env("box", n_envs=2), norm_obs=True, norm_reward=True, clip_obs=10.0)
    model = make_model(algorithm, "box", env=env)
    model.learn(LEARN_STEPS)
    assert model.get_vec_normalize_env() is env
    assert env.obs_rms.count > 1
    sample = model.replay_buffer.sample(model.batch_size, env=model.get_vec_normalize_env())
    assert th.all(sample.observations.abs() <= 10.0)
    actions, _ = model.predict(env.reset())
    assert_actions(actions, model.action_space, (2,))
    env.save(tmp_path / "vecnormalize.pkl")
    loaded = VecNormalize.load(tmp_path / "vecnormalize.pkl", make_env("box", n_envs=2))
    np.testing.assert_allclose(loaded.obs_rms.mean, env.obs_rms.mean)


class _CountingCallback(BaseCallback):
    def __init__(self):
        super().__init__()
        self.steps = 0
        self.events = []

    def _on_training_start(self) -> None:
        self.events.append("training_start")

    def _on_rollout_start(self) -> None:
        self.events.append("rollout_start")

    def _on_step(self) -> bool:
        self.steps += 1
        return True

    def _on_training_end(self) -> None:
        self.events.append("training_end")


class _StopAfter(BaseCallback):
    def __init__(self, n_steps: int):
        super().__init__()
        self.n_steps = n_steps

    def _on_step(self) -> bool:
        return self.n_calls < self.n_steps


@pytest.mark.parametrize("algorithm", ALGORITHMS, ids=ALGORITHM_IDS)
def test_callbacks(algorithm):
    """A callback sees every env step (on_step, n_envs steps at a time) and can stop training."""
    model = make_model(algorithm, "box", n_envs=2)
    counting = _CountingCallback()
    model.learn(LEARN_STEPS, callback=[counting])
    assert counting.steps == LEARN_STEPS // 2
    assert counting.events[0] == "training_start" and counting.events[-1] == "training_end"
    assert counting.model is model and counting.locals is not None
    stopped = make_model(algorithm, "box")
    stopped.learn(LEARN_STEPS, callback=_StopAfter(5))
    assert stopped.num_timesteps == 5


@pytest.mark.parametrize("algorithm", ALGORITHMS, ids=ALGORITHM_IDS)
def test_set_env(algorithm):
    """set_env to another env of the same spaces and number of envs, then continue; other spaces are refused."""
    model = make_model(algorithm, "box", n_envs=2)
    model.learn(LEARN_STEPS)
    new_env = make_env("box", n_envs=2, seed=1)
    model.set_env(new_env)
    assert model.get_env() is new_env
    model.learn(LEARN_STEPS, reset_num_timesteps=False)
    assert model.num_timesteps == 2 * LEARN_STEPS
    with pytest.raises(ValueError):
        model.set_env(make_env("box_2x3", n_envs=2))


@pytest.mark.parametrize("algorithm", ALGORITHMS, ids=ALGORITHM_IDS)
def test_progress_bar(algorithm):
    model = make_model(algorithm, "box")
    model.learn(LEARN_STEPS, progress_bar=True)
    assert model.num_timesteps == LEARN_STEPS


def test_policy_names_follow_sb3():
    """The recurrent algorithms offer sb3-contrib's three LSTM policies; the others SB3's."""
    assert set(RecurrentSAC.policy_aliases) == set(SLGAIL.policy_aliases) == {
        "MlpLstmPolicy", "CnnLstmPolicy", "MultiInputLstmPolicy"}
    assert {policy_name(SAC, space) for space in SPACES} <= set(SACGAIL.policy_aliases)
