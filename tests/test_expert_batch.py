"""``expert_batch_fraction``: demonstration steps in the generator's batch (RLPD's symmetric sampling)."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from imitation.data.types import Trajectory, TrajectoryWithRew

from sb3_slgail.common.recurrent_types import RecurrentStates
from sb3_slgail.demonstrations import DemonstrationError
from sb3_slgail.slgail import SACGAIL, SLGAIL

ALGOS = {"SACGAIL": (SACGAIL, "MlpPolicy"), "SLGAIL": (SLGAIL, "MlpLstmPolicy")}


@pytest.fixture(scope="module")
def demos():
    """Pendulum-shaped demonstrations whose every observation is distinct, so a batch row names its source row."""
    rng = np.random.default_rng(0)
    low, high = np.array([-1, -1, -8]), np.array([1, 1, 8])
    return [TrajectoryWithRew(obs=rng.uniform(low, high, (41, 3)).astype(np.float32),
                              acts=rng.uniform(-2, 2, (40, 1)).astype(np.float32), infos=None, terminal=i == 0,
                              rews=rng.normal(size=40).astype(np.float32)) for i in range(3)]


def _model(algo, demos, env="Pendulum-v1", **kwargs):
    cls, policy = ALGOS[algo]
    settings = dict(demonstrations=demos, buffer_size=1000, learning_starts=50, batch_size=64, seed=0,
                    policy_kwargs=dict(net_arch=[16]), expert_batch_fraction=0.5)
    if cls is SLGAIL:
        settings["sequence_length"] = 8
    return cls(policy, env, **{**settings, **kwargs})


def _expert_row(model, obs):
    """The demonstration row whose observation is ``obs`` (no VecNormalize here: stored raw)."""
    matches = np.flatnonzero(np.all(np.isclose(model.adversarial.expert["obs"], obs, atol=1e-6), axis=1))
    assert len(matches) == 1, f"{len(matches)} demonstration rows have observation {obs}"
    return int(matches[0])


@pytest.mark.parametrize("algo", sorted(ALGOS))
def test_batch_is_replay_then_demonstration_steps_rewarded_by_the_discriminator(demos, algo):
    model = _model(algo, demos)
    model.learn(120)  # a 200-step episode is not over: the replay holds no demonstration state
    expert = model.adversarial.expert
    batch = model._sample_replay(64)
    replay_obs = model.replay_buffer.observations[: model.replay_buffer.pos, 0]
    if algo == "SACGAIL":
        assert batch.observations.shape == (64, 3) and batch.rewards.shape == (64, 1)
        replay, demo = slice(0, 32), slice(32, 64)
        obs = batch.observations[demo].numpy()
        rows = [_expert_row(model, o) for o in obs]
        np.testing.assert_allclose(batch.actions[demo].numpy(), expert["acts"][rows], atol=1e-6)
        np.testing.assert_allclose(batch.next_observations[demo].numpy(), expert["next_obs"][rows], atol=1e-6)
        np.testing.assert_array_equal(batch.dones[demo].numpy().ravel(), expert["dones"][rows])
        flat = lambda t: t[demo]  # noqa: E731
    else:
        assert batch.observations.shape == (8, 8, 3) and batch.mask.shape == (8, 8)
        replay, demo = slice(0, 4), slice(4, 8)
        th.testing.assert_close(batch.mask[demo], th.ones(4, 8))
        for window, actions in zip(batch.observations[demo].numpy(), batch.actions[demo].numpy()):
            first = _expert_row(model, window[0])  # eight consecutive steps of one demonstration episode
            np.testing.assert_allclose(window, expert["obs"][first:first + 8], atol=1e-6)
            np.testing.assert_allclose(actions, expert["acts"][first:first + 8], atol=1e-6)
        flat = lambda t: t[demo].reshape(-1, *t.shape[2:])  # noqa: E731
    for o in batch.observations[replay].reshape(-1, 3).numpy():  # the replay part holds the generator's own steps
        assert np.any(np.all(np.isclose(replay_obs, o, atol=1e-6), axis=1)) or not np.any(o)  # (LSTM: or padding)
    expected = model.adversarial.rewards(flat(batch.observations), flat(batch.actions), flat(batch.next_observations),
                                         flat(batch.dones))
    th.testing.assert_close(flat(batch.rewards).reshape(-1), expected.reshape(-1))


@pytest.mark.parametrize("algo", sorted(ALGOS))
def test_the_discriminator_never_sees_demonstration_rows_as_generator_samples(demos, algo):
    model = _model(algo, demos, disc_batch_size=32)  # SAC-GAIL: the 32 replay rows are the shared generator sample
    model.learn(60)
    seen = []
    original = model.adversarial.update_with_rewards
    model.adversarial.update_with_rewards = lambda generator: seen.append(generator) or original(generator)
    for _ in range(3):
        model._sample_replay(64)
    assert len(seen) == 3
    expert_obs = model.adversarial.expert["obs"]
    for generator in seen:
        assert len(generator.observations) == 32
        for o in generator.observations.numpy():
            assert not np.any(np.all(np.isclose(expert_obs, o, atol=1e-6), axis=1))


def test_stored_state_windows_enter_with_the_actor_warmed_on_the_steps_before_them(demos):
    model = _model("SLGAIL", demos)
    model.learn(60)
    batch = model._sample_replay(64)
    states = RecurrentStates.unpack(batch.hidden_states[4:])
    starts = model._bc_expert["starts"]
    checked_prefix = False
    for i, window in enumerate(batch.observations[4:].numpy()):
        first = _expert_row(model, window[0])
        offset = first - starts[np.searchsorted(starts, first, side="right") - 1]
        burn = min(offset, model.sequence_length)
        expected = model.policy.initial_state(1).actor
        if burn:
            prefix = th.as_tensor(model.adversarial.expert["obs"][first - burn:first][None])
            _, expected = model.actor(prefix, expected)  # the actor run from zeros on the steps before the window
            checked_prefix = True
        th.testing.assert_close(states.actor.hidden[:, i:i + 1], expected.hidden)
        th.testing.assert_close(states.actor.cell[:, i:i + 1], expected.cell)
    assert checked_prefix
    assert bool((batch.burn_in_lengths[4:] == 0).all())


def test_zero_state_windows_get_the_steps_before_them_as_burn_in(demos):
    model = _model("SLGAIL", demos, hidden_state_init="zeros", burn_in=4)
    model.learn(60)
    batch = model._sample_replay(64)
    assert batch.hidden_states is None and batch.burn_in_observations.shape == (8, 4, 3)
    starts = model._bc_expert["starts"]
    for window, burn_in, length in zip(batch.observations[4:].numpy(), batch.burn_in_observations[4:].numpy(),
                                       batch.burn_in_lengths[4:].numpy()):
        first = _expert_row(model, window[0])
        offset = first - starts[np.searchsorted(starts, first, side="right") - 1]
        assert length == min(offset, 4)
        np.testing.assert_allclose(burn_in[:length], model.adversarial.expert["obs"][first - length:first], atol=1e-6)
        assert not np.any(burn_in[length:])


def test_a_recurrent_critic_gets_its_own_warmed_state(demos):
    model = _model("SLGAIL", demos, policy_kwargs=dict(net_arch=[16], enable_critic_lstm=True))
    model.learn(60)
    batch = model._sample_replay(64)
    states = RecurrentStates.unpack(batch.hidden_states)
    assert states.critic is not None and states.critic.hidden.shape[1] == 8
    assert np.isfinite(model.logger.name_to_value["train/critic_loss"])


@pytest.mark.parametrize("algo", sorted(ALGOS))
def test_hybrid_reward_adds_the_demonstrations_recorded_rewards(demos, algo):
    model = _model(algo, demos, env_reward_weight=0.5)
    model.learn(60)
    batch = model._sample_replay(64)
    demo = slice(32, 64) if algo == "SACGAIL" else slice(4, 8)
    obs = batch.observations[demo].reshape(32, 3)
    rows = [_expert_row(model, o) for o in obs.numpy()]
    expected = model.adversarial.rewards(obs, batch.actions[demo].reshape(32, 1), batch.next_observations[demo].reshape(32, 3),
                                         batch.dones[demo].reshape(32))
    expected = expected + 0.5 * th.as_tensor(model.adversarial.expert["rews"][rows])
    th.testing.assert_close(batch.rewards[demo].reshape(-1), expected)
    np.testing.assert_array_equal(model.adversarial.expert["rews"], np.concatenate([t.rews for t in demos]))


@pytest.mark.parametrize("algo", sorted(ALGOS))
def test_training_with_demonstration_rows_runs_and_the_fraction_is_saved(tmp_path, demos, algo):
    model = _model(algo, demos, bc_weight=0.2, replay_bc_weight=0.2)
    model.learn(100)
    assert np.isfinite(model.logger.name_to_value["train/critic_loss"])
    assert np.isfinite(model.logger.name_to_value["train/actor_loss"])
    model.save(tmp_path / "gail.zip")
    loaded = ALGOS[algo][0].load(tmp_path / "gail.zip", env=gym.make("Pendulum-v1"), demonstrations=demos)
    assert loaded.expert_batch_fraction == 0.5
    loaded.learn(20, reset_num_timesteps=False)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"expert_batch_fraction": 1.0}, r"expert_batch_fraction must be a number in \[0, 1\)"),
        ({"expert_batch_fraction": -0.1}, r"expert_batch_fraction must be a number in \[0, 1\)"),
        ({"expert_batch_fraction": float("nan")}, r"expert_batch_fraction must be a number in \[0, 1\)"),
        ({"expert_batch_fraction": True}, "expert_batch_fraction"),
        ({"expert_batch_fraction": 0.001}, "leaves 0 demonstration"),
        ({"expert_batch_fraction": 0.999}, "and 0 replay ones"),
    ],
)
@pytest.mark.parametrize("algo", sorted(ALGOS))
def test_bad_fractions(demos, algo, kwargs, message):
    with pytest.raises(ValueError, match=message):
        _model(algo, demos, **kwargs)


@pytest.mark.parametrize("algo", sorted(ALGOS))
def test_hybrid_reward_needs_the_demonstrations_rewards(demos, algo):
    without_rewards = [Trajectory(obs=t.obs, acts=t.acts, infos=None, terminal=t.terminal) for t in demos]
    with pytest.raises(DemonstrationError, match="needs their recorded env rewards"):
        _model(algo, without_rewards, env_reward_weight=1.0)
    _model(algo, without_rewards)  # the discriminator's reward alone needs none


def test_windows_longer_than_every_demonstration_episode_are_refused(demos):
    short = [Trajectory(obs=t.obs[:6], acts=t.acts[:5], infos=None, terminal=False) for t in demos]
    with pytest.raises(DemonstrationError, match=r"sequence_length \(8\) steps .* the longest episode has 5 steps"):
        _model("SLGAIL", short)
    _model("SLGAIL", short, expert_batch_fraction=0.0)  # the discriminator and the BC term take shorter episodes


class _PendulumWithRewardOption(gym.Wrapper):
    """Pendulum whose constructor takes a ``reward`` option, as the tracking env's does (its value is unused)."""

    def __init__(self, reward: str = "a") -> None:
        super().__init__(gym.make("Pendulum-v1"))


gym.register("RewardOptionPendulum-v0", entry_point=_PendulumWithRewardOption, max_episode_steps=200)


@pytest.mark.parametrize("algo", sorted(ALGOS))
def test_hybrid_reward_refuses_demonstrations_recorded_with_another_reward(demos, algo, tmp_path):
    from stable_baselines3.common.env_util import make_vec_env

    from sb3_slgail.demonstrations import save_demonstrations

    path = save_demonstrations(demos, tmp_path / "demos", env_id="RewardOptionPendulum-v0",
                               env_kwargs={"reward": "b", "max_episode_steps": 200})

    def model(reward, **kwargs):
        return _model(algo, str(path), make_vec_env("RewardOptionPendulum-v0", env_kwargs={"reward": reward}), **kwargs)

    with pytest.raises(DemonstrationError, match=r"recorded with reward='b' \(the env's: 'a'\)"):
        model("a", env_reward_weight=1.0)
    model("b", env_reward_weight=1.0)  # the same reward
    model("a")  # the discriminator's reward alone never reads the recorded rewards
    model("a", env_reward_weight=1.0, expert_batch_fraction=0.0)  # nor does the hybrid on replay rows only


def test_demonstration_meta(demos, tmp_path):
    from sb3_slgail.demonstrations import META_FILE, demonstration_meta, save_demonstrations

    path = save_demonstrations(demos, tmp_path / "demos", env_id="Pendulum-v1", env_kwargs={"g": 9.81})
    meta = demonstration_meta(path)
    assert meta["env_id"] == "Pendulum-v1" and meta["env_kwargs"] == {"g": 9.81} and meta["n_trajectories"] == 3
    assert demonstration_meta(demos) == {}  # a sequence has none
    (path / META_FILE).unlink()
    assert demonstration_meta(path) == {}  # a folder saved by imitation alone
    (path / META_FILE).write_text("{not json")
    with pytest.raises(DemonstrationError, match=f"{META_FILE} is corrupt"):
        demonstration_meta(path)
    (path / META_FILE).write_text("[1, 2]")
    with pytest.raises(DemonstrationError, match="holds a list, expected a JSON object"):
        demonstration_meta(path)


def test_recorded_reward_mismatch_compares_only_reward_options_both_envs_name():
    from stable_baselines3.common.env_util import make_vec_env

    from sb3_slgail.demonstrations import recorded_reward_mismatch

    meta = {"env_kwargs": {"reward": "b", "max_episode_steps": 50}}
    assert recorded_reward_mismatch(meta, make_vec_env("RewardOptionPendulum-v0", env_kwargs={"reward": "a"})) == {
        "reward": ("b", "a")}
    assert recorded_reward_mismatch(meta, gym.make("RewardOptionPendulum-v0", reward="a")) == {"reward": ("b", "a")}
    assert recorded_reward_mismatch(meta, gym.make("RewardOptionPendulum-v0")) == {}  # the env's default: not named
    # made directly, not by gym.make: its spec is the inner Pendulum-v1's, which names no reward
    assert recorded_reward_mismatch(meta, _PendulumWithRewardOption(reward="a")) == {}
    assert recorded_reward_mismatch({}, gym.make("RewardOptionPendulum-v0", reward="a")) == {}
    assert recorded_reward_mismatch(meta, None) == {}


class _ScaledReward(gym.RewardWrapper, gym.utils.RecordConstructorArgs):
    """A reward-changing wrapper (gymnasium's RewardWrapper) whose constructor arguments the spec records."""

    def __init__(self, env: gym.Env, scale: float = 2.0) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, scale=scale)
        gym.RewardWrapper.__init__(self, env)
        self.scale = scale

    def reward(self, reward):
        return self.scale * reward


class _MarkedRewardChange(gym.Wrapper):
    """Changes the reward in ``step`` (not a RewardWrapper): says so with ``changes_reward``."""

    changes_reward = True


class _ObservationOnly(gym.ObservationWrapper):
    def observation(self, observation):
        return observation


def test_reward_wrappers_are_the_reward_changing_wrappers_innermost_first():
    from stable_baselines3.common.env_util import make_vec_env

    from sb3_slgail.common.env_spec import reward_wrappers

    module = __name__
    env = _MarkedRewardChange(_ObservationOnly(_ScaledReward(gym.make("Pendulum-v1"), scale=3.0)))
    assert reward_wrappers(env) == [{"entry_point": f"{module}:_ScaledReward", "kwargs": {"scale": 3.0}},
                                    {"entry_point": f"{module}:_MarkedRewardChange", "kwargs": None}]
    assert reward_wrappers(gym.make("Pendulum-v1")) == [] and reward_wrappers(None) == []
    venv = make_vec_env("Pendulum-v1", wrapper_class=_ScaledReward)  # SB3's Monitor goes inside, and is no reward wrapper
    assert reward_wrappers(venv) == [{"entry_point": f"{module}:_ScaledReward", "kwargs": {"scale": 2.0}}]


def test_recorded_reward_mismatch_compares_the_reward_wrappers_when_the_set_records_them():
    from sb3_slgail.demonstrations import recorded_reward_mismatch

    scaled = [{"entry_point": f"{__name__}:_ScaledReward", "kwargs": {"scale": 2.0}}]
    plain, wrapped = gym.make("Pendulum-v1"), _ScaledReward(gym.make("Pendulum-v1"))
    assert recorded_reward_mismatch({"reward_wrappers": []}, wrapped) == {"reward_wrappers": ([], scaled)}
    assert recorded_reward_mismatch({"reward_wrappers": scaled}, plain) == {"reward_wrappers": (scaled, [])}
    assert recorded_reward_mismatch({"reward_wrappers": scaled}, wrapped) == {}
    other_scale = [{"entry_point": scaled[0]["entry_point"], "kwargs": {"scale": 5.0}}]
    assert recorded_reward_mismatch({"reward_wrappers": other_scale}, wrapped) == {
        "reward_wrappers": (other_scale, scaled)}
    assert recorded_reward_mismatch({}, wrapped) == {}  # a set saved without its recording env: nothing to compare
    from gymnasium.envs.classic_control import PendulumEnv

    # made directly, not by gym.make: no spec, so no wrapper list to compare
    assert recorded_reward_mismatch({"reward_wrappers": []}, _ScaledReward(PendulumEnv())) == {}


@pytest.mark.parametrize("algo", sorted(ALGOS))
def test_hybrid_reward_refuses_demonstrations_recorded_without_the_training_envs_reward_wrapper(demos, algo, tmp_path):
    from stable_baselines3.common.env_util import make_vec_env

    from sb3_slgail.demonstrations import demonstration_meta, save_demonstrations

    path = save_demonstrations(demos, tmp_path / "demos", env=gym.make("Pendulum-v1"), env_id="Pendulum-v1")
    assert demonstration_meta(path)["reward_wrappers"] == []

    def model(wrapper_class, **kwargs):
        return _model(algo, str(path), make_vec_env("Pendulum-v1", wrapper_class=wrapper_class), **kwargs)

    with pytest.raises(DemonstrationError, match=r"recorded with reward_wrappers=\[\] \(the env's: \[\{'entry_point': "
                                                 r"'[\w.]+:_ScaledReward'"):
        model(_ScaledReward, env_reward_weight=1.0)
    model(_ObservationOnly, env_reward_weight=1.0)  # a wrapper that leaves the reward alone
    model(_ScaledReward)  # the discriminator's reward alone never reads the recorded rewards
