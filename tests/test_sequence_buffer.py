"""SequenceReplayBuffer: windows never cross an episode start or the write head, masks mark exactly the
valid steps, burn-in prefixes and stored states line up with their steps (hypothesis, exhaustive over starts)."""

from dataclasses import dataclass

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from hypothesis import given, settings
from hypothesis import strategies as st
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from sb3_slgail.common import SequenceReplayBuffer

th.set_num_threads(1)

# Observation of a step: (env, time index in the env, episode id); the stored state encodes the same.
OBS_SPACE = spaces.Box(-np.inf, np.inf, (3,), np.float32)
ACTION_SPACE = spaces.Box(-1.0, 1.0, (2,), np.float32)
STATE_SHAPE = (2, 1, 3)  # (k, n_layers, hidden_size)


@dataclass
class Step:
    episode: int
    first_t: int  # first time index of the episode
    last_t: int  # last time index of the episode, or of the simulation if it is still running
    terminated: bool  # the step ends the episode by termination (not a time-limit truncation)


def state_code(env: int, t: int, episode: int) -> np.ndarray:
    return np.broadcast_to(np.array([env, t, episode], np.float32), STATE_SHAPE)


def simulate(buffer, n_steps, episode_lengths, ends, explicit_starts, rng):
    """Step ``n_envs`` envs in lockstep for ``n_steps``; returns per env the ``Step`` of every time index.

    ``ends[e][k]`` says how episode k of env e ends: "terminated", "truncated" (done and timeout) or
    "reset" (no done at all: the env was reset, as ``learn`` does; needs ``explicit_starts``)."""
    n_envs = buffer.n_envs
    steps = [[] for _ in range(n_envs)]
    episode, step_in_episode, episode_first_t = [0] * n_envs, [0] * n_envs, [0] * n_envs
    starts = np.ones(n_envs, dtype=bool)
    for t in range(n_steps):
        obs = np.array([[e, t, episode[e]] for e in range(n_envs)], np.float32)
        next_obs = obs + np.array([0, 0.5, 0], np.float32)
        dones, infos = np.zeros(n_envs, dtype=bool), []
        reset_without_done = np.zeros(n_envs, dtype=bool)
        for e in range(n_envs):
            k = episode[e]
            length = episode_lengths[e][k % len(episode_lengths[e])]
            end = ends[e][k % len(ends[e])] if explicit_starts else "terminated"
            last = step_in_episode[e] == length - 1
            dones[e] = last and end != "reset"
            reset_without_done[e] = last and end == "reset"
            infos.append({"TimeLimit.truncated": bool(last and end == "truncated")})
            steps[e].append(Step(k, episode_first_t[e], -1, bool(last and end == "terminated")))
        hidden = np.stack([state_code(e, t, episode[e]) for e in range(n_envs)])
        actions = rng.uniform(-1, 1, (n_envs, 2)).astype(np.float32)
        rewards = obs[:, 1] * 10 + obs[:, 0]
        buffer.add(
            obs, next_obs, actions, rewards, dones, infos,
            episode_start=starts.copy() if explicit_starts else None, hidden_state=hidden,
        )
        starts = dones | reset_without_done
        for e in range(n_envs):
            if starts[e]:
                for step in steps[e][episode_first_t[e]:]:
                    step.last_t = t
                episode[e] += 1
                step_in_episode[e], episode_first_t[e] = 0, t + 1
            else:
                step_in_episode[e] += 1
    for e in range(n_envs):
        for step in steps[e][episode_first_t[e]:]:
            step.last_t = n_steps - 1
    return steps


@settings(max_examples=60, deadline=None)
@given(
    n_envs=st.integers(1, 4),
    rows=st.integers(1, 25),
    n_steps=st.integers(1, 70),
    episode_lengths=st.lists(st.lists(st.integers(1, 12), min_size=1, max_size=6), min_size=4, max_size=4),
    ends=st.lists(
        st.lists(st.sampled_from(["terminated", "truncated", "reset"]), min_size=1, max_size=5), min_size=4, max_size=4
    ),
    sequence_length=st.integers(1, 8),
    burn_in=st.integers(0, 5),
    explicit_starts=st.booleans(),
    seed=st.integers(0, 2**16),
)
def test_windows_respect_episodes_and_the_write_head(
    n_envs, rows, n_steps, episode_lengths, ends, sequence_length, burn_in, explicit_starts, seed
):
    buffer = SequenceReplayBuffer(
        rows * n_envs, OBS_SPACE, ACTION_SPACE, device="cpu", n_envs=n_envs, sequence_length=sequence_length, burn_in=burn_in
    )
    steps = simulate(buffer, n_steps, episode_lengths, ends, explicit_starts, np.random.default_rng(seed))
    oldest_t = max(0, n_steps - rows)  # older steps were overwritten (wrap-around)
    assert buffer.size() == n_steps - oldest_t

    # Every possible window: each stored row as a start, in each env.
    starts = np.repeat(np.arange(buffer.size()), n_envs)
    envs = np.tile(np.arange(n_envs), buffer.size())
    batch = buffer.get_windows(starts, envs)
    obs, next_obs, mask = batch.observations.numpy(), batch.next_observations.numpy(), batch.mask.numpy()

    for i, (env, start_obs) in enumerate(zip(envs, obs[:, 0])):
        t0 = int(start_obs[1])
        step = steps[env][t0]
        assert start_obs[0] == env and start_obs[2] == step.episode
        # The window runs to the end of its episode or the newest step, at most sequence_length steps.
        n_valid = min(sequence_length, step.last_t - t0 + 1)
        np.testing.assert_array_equal(mask[i], np.arange(sequence_length) < n_valid)
        expected = np.array([[env, t, step.episode] for t in range(t0, t0 + n_valid)], np.float32)
        np.testing.assert_array_equal(obs[i, :n_valid], expected)
        np.testing.assert_array_equal(next_obs[i, :n_valid, 1], expected[:, 1] + 0.5)
        assert not obs[i, n_valid:].any() and not next_obs[i, n_valid:].any() and not batch.actions[i, n_valid:].any()
        terminated = [steps[env][t].terminated for t in range(t0, t0 + n_valid)]
        np.testing.assert_array_equal(batch.dones[i, :n_valid].numpy(), terminated)
        np.testing.assert_allclose(batch.rewards[i, :n_valid].numpy(), expected[:, 1] * 10 + env)

        # Burn-in: the retained steps of the same episode just before the window, at most burn_in of them.
        n_burn_in = min(burn_in, t0 - max(step.first_t, oldest_t))
        assert batch.burn_in_lengths[i] == n_burn_in
        burn_in_obs = batch.burn_in_observations[i].numpy()
        np.testing.assert_array_equal(burn_in_obs[:n_burn_in, 1], np.arange(t0 - n_burn_in, t0))
        assert (burn_in_obs[:n_burn_in, 2] == step.episode).all() and not burn_in_obs[n_burn_in:].any()
        # The stored state is the one the policy entered the first step (of burn-in, or window) with.
        np.testing.assert_array_equal(batch.hidden_states[i].numpy(), state_code(env, t0 - n_burn_in, step.episode))


def make_buffer(rows=10, n_envs=1, **kwargs):
    return SequenceReplayBuffer(rows * n_envs, OBS_SPACE, ACTION_SPACE, device="cpu", n_envs=n_envs, **kwargs)


def test_sample_draws_batch_size_transitions_as_windows():
    buffer = make_buffer(rows=50, n_envs=2, sequence_length=4, burn_in=2)
    simulate(buffer, 80, [[7, 3]] * 2, [["terminated"]] * 2, False, np.random.default_rng(0))
    batch = buffer.sample(32)
    assert batch.observations.shape == (8, 4, 3) and batch.actions.shape == (8, 4, 2)
    assert batch.mask.shape == batch.rewards.shape == batch.dones.shape == (8, 4)
    assert batch.burn_in_observations.shape == (8, 2, 3) and batch.hidden_states.shape == (8, *STATE_SHAPE)


def test_sample_transitions_draws_single_stored_transitions_of_any_count():
    """Flat transitions for a discriminator: any count, each a stored (obs, action, next obs) of one env,
    from the stored rows only (here the buffer has wrapped once), normalised when an env is given."""
    buffer = make_buffer(rows=30, n_envs=2, sequence_length=4)
    simulate(buffer, 45, [[7, 3]] * 2, [["terminated"]] * 2, False, np.random.default_rng(0))
    np.random.seed(0)
    batch = buffer.sample_transitions(101)
    assert batch.observations.shape == (101, 3) and batch.actions.shape == (101, 2) and batch.dones.shape == (101, 1)
    obs = batch.observations.numpy()
    env, t = obs[:, 0].astype(int), obs[:, 1].astype(int)
    assert set(env) == {0, 1} and t.min() >= 45 - 30 and t.max() <= 44  # only what the buffer still holds
    rows = t % 30
    np.testing.assert_array_equal(batch.actions.numpy(), buffer.actions[rows, env])
    np.testing.assert_array_equal(batch.next_observations.numpy(), obs + [0, 0.5, 0])
    venv = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]), clip_obs=100.0)
    venv.obs_rms.mean, venv.obs_rms.var = np.array([1.0, 2.0, 3.0]), np.array([4.0, 9.0, 16.0])
    np.random.seed(0)
    normalised = buffer.sample_transitions(101, env=venv).observations.numpy()
    np.testing.assert_allclose(normalised, (obs - [1.0, 2.0, 3.0]) / np.sqrt(np.array([4.0, 9.0, 16.0]) + venv.epsilon), rtol=1e-5)
    with pytest.raises(ValueError, match="empty"):
        make_buffer().sample_transitions(4)


def test_zero_seeding_stores_no_states_and_samples_none():
    buffer = make_buffer(sequence_length=2, store_hidden_states=False)
    simulate(buffer, 12, [[3]], [["terminated"]], False, np.random.default_rng(0))
    assert buffer.hidden_states is None and buffer.sample(4).hidden_states is None


def test_observations_and_rewards_are_normalised_at_sample_time():
    buffer = make_buffer(rows=20, sequence_length=5)
    simulate(buffer, 20, [[5]], [["terminated"]], False, np.random.default_rng(0))
    venv = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]), clip_obs=100.0, clip_reward=1e6)  # obs of size 3
    venv.obs_rms.mean, venv.obs_rms.var = np.array([1.0, 2.0, 3.0]), np.array([4.0, 9.0, 16.0])
    venv.ret_rms.var = np.array(25.0)
    batch = buffer.get_windows(np.array([0, 7]), np.array([0, 0]), env=venv)
    raw = buffer.get_windows(np.array([0, 7]), np.array([0, 0]))
    valid = raw.mask.numpy().astype(bool)
    expected_obs = (raw.observations.numpy() - [1.0, 2.0, 3.0]) / np.sqrt(np.array([4.0, 9.0, 16.0]) + venv.epsilon)
    np.testing.assert_allclose(batch.observations.numpy()[valid], expected_obs[valid], rtol=1e-5)
    np.testing.assert_allclose(
        batch.rewards.numpy()[valid], raw.rewards.numpy()[valid] / np.sqrt(25.0 + venv.epsilon), rtol=1e-5
    )


def test_memory_is_preallocated_and_linear_in_buffer_size():
    def nbytes(rows):
        buffer = make_buffer(rows=rows, n_envs=2)
        simulate(buffer, 1, [[3]] * 2, [["terminated"]] * 2, False, np.random.default_rng(0))
        arrays = ["observations", "next_observations", "actions", "rewards", "dones", "timeouts", "episode_starts", "hidden_states"]
        return sum(getattr(buffer, name).nbytes for name in arrays)

    per_step = 8 * 3 + 4 * 2 + 13 + 4 * int(np.prod(STATE_SHAPE))  # the docstring's formula
    assert nbytes(100) == 100 * 2 * per_step and nbytes(1000) == 10 * nbytes(100)


def test_bad_arguments_raise_clear_errors():
    with pytest.raises(ValueError, match="optimize_memory_usage"):
        make_buffer(optimize_memory_usage=True, handle_timeout_termination=False)
    with pytest.raises(ValueError, match="sequence_length"):
        make_buffer(sequence_length=0)
    with pytest.raises(ValueError, match="burn_in"):
        make_buffer(burn_in=-1)
    with pytest.raises(ValueError, match="Box observation"):
        SequenceReplayBuffer(10, spaces.Discrete(3), ACTION_SPACE, device="cpu")
    buffer = make_buffer(sequence_length=4)
    with pytest.raises(ValueError, match="empty"):
        buffer.sample(8)
    simulate(buffer, 5, [[3]], [["terminated"]], False, np.random.default_rng(0))
    with pytest.raises(ValueError, match="multiple of sequence_length"):
        buffer.sample(10)
    with pytest.raises(ValueError, match="hidden_state"):
        obs = np.zeros((1, 3), np.float32)
        buffer.add(obs, obs, np.zeros((1, 2)), np.zeros(1), np.zeros(1), [{}], hidden_state=np.zeros((1, 4, 1, 3)))
