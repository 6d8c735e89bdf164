"""RecurrentSAC: recurrent predict, rollout states, a memory task only a recurrent agent solves, save/load,
learning rates, determinism and clear errors."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3 import SAC
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.logger import configure

from sb3_slgail import RecurrentSAC
from sb3_slgail.common import LSTMStates, RecurrentStates
from sb3_slgail.recurrent_sac import MlpLstmPolicy

th.set_num_threads(1)

SMALL_POLICY = dict(net_arch=[32, 32], lstm_hidden_size=16)


class CueEnv(gym.Env):
    """A cue ±1 is shown only at the first step; only the last step's action pays, ``cue · a``.

    Observation ``(cue at step 0 else 0, t / (length − 1))``: the last step is visible, the cue is not,
    so a feed-forward policy earns 0 in expectation and a recurrent one up to 1 per episode."""

    def __init__(self, length: int = 4):
        self.length = length
        self.observation_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)

    def _obs(self) -> np.ndarray:
        return np.array([self.cue if self.t == 0 else 0.0, self.t / (self.length - 1)], np.float32)

    def reset(self, seed=None, options=None):
        super().reset(seed=seed)
        self.cue, self.t = float(self.np_random.choice([-1.0, 1.0])), 0
        return self._obs(), {}

    def step(self, action):
        reward = self.cue * float(action[0]) if self.t == self.length - 1 else 0.0
        self.t += 1
        return self._obs(), reward, self.t == self.length, False, {}


def small_model(env="Pendulum-v1", **kwargs) -> RecurrentSAC:
    defaults = dict(learning_starts=50, batch_size=32, sequence_length=8, policy_kwargs=SMALL_POLICY, seed=0)
    return RecurrentSAC("MlpLstmPolicy", env, **{**defaults, **kwargs})


def step_predict(model, observations, deterministic=True):
    """Actions and states of ``predict`` stepped over a batch of sequences ``(n_envs, T, obs_dim)``."""
    actions, states, state = [], [], None
    for t in range(observations.shape[1]):
        starts = np.full(observations.shape[0], t == 0)
        action, state = model.predict(observations[:, t], state=state, episode_start=starts, deterministic=deterministic)
        actions.append(action)
        states.append(state)
    return np.stack(actions, axis=1), states


# ------------------------------------------------------------------------------------------------ predict


def test_stepping_predict_equals_one_lstm_pass_over_the_episode():
    model = small_model()
    observations = np.random.default_rng(0).normal(size=(3, 25, 3)).astype(np.float32)
    stepped, states = step_predict(model, observations)
    with th.no_grad():
        zeros = LSTMStates.zeros(1, 3, 16, model.device)
        actions, last_state = model.actor(th.as_tensor(observations), zeros, deterministic=True)
    np.testing.assert_allclose(stepped, model.policy.unscale_action(actions.numpy()), atol=1e-5)
    np.testing.assert_allclose(states[-1][0], last_state.hidden.numpy(), atol=1e-5)
    assert states[-1][0].shape == (1, 3, 16)  # (n_lstm_layers, n_envs, lstm_hidden_size), as RecurrentPPO


def test_predict_of_a_single_unbatched_observation():
    model = small_model()
    action, (hidden, cell) = model.predict(np.zeros(3, np.float32), deterministic=True)
    assert action.shape == (1,) and hidden.shape == cell.shape == (1, 1, 16)


def test_episode_start_resets_the_state():
    model = small_model()
    observations = np.random.default_rng(1).normal(size=(2, 6, 3)).astype(np.float32)
    _, states = step_predict(model, observations)
    obs = observations[:, 0]
    fresh, fresh_state = model.predict(obs, state=None, deterministic=True)
    reset, reset_state = model.predict(obs, state=states[-1], episode_start=np.array([True, False]), deterministic=True)
    carried, _ = model.predict(obs, state=states[-1], episode_start=np.array([False, False]), deterministic=True)
    np.testing.assert_allclose(reset[0], fresh[0], atol=1e-6)
    np.testing.assert_allclose(reset[1], carried[1], atol=1e-6)
    assert not np.allclose(carried[0], fresh[0])
    np.testing.assert_allclose(reset_state[1][:, 0], fresh_state[1][:, 0], atol=1e-6)


def test_bad_input_gives_clear_value_errors():
    model = small_model()
    with pytest.raises(ValueError, match="observation shape"):
        model.predict(np.zeros(4, np.float32))
    with pytest.raises(ValueError, match="state must be"):
        model.predict(np.zeros((2, 3), np.float32), state=(np.zeros((1, 1, 16)), np.zeros((1, 1, 16))))
    with pytest.raises(ValueError, match="episode_start"):
        model.predict(np.zeros((2, 3), np.float32), episode_start=np.array([True, False, True]))
    with pytest.raises(ValueError, match="multiple of sequence_length"):
        small_model(batch_size=30)
    with pytest.raises(ValueError, match="hidden_state_init"):
        small_model(hidden_state_init="random")
    with pytest.raises(ValueError, match="replay_buffer_kwargs"):
        small_model(replay_buffer_kwargs=dict(burn_in=3))
    box = spaces.Box(-1, 1, (1,))
    with pytest.raises(ValueError, match="gSDE"):
        MlpLstmPolicy(box, box, lambda _: 1e-3, use_sde=True)
    with pytest.raises(ValueError, match="unknown"):
        RecurrentSAC("MlpPolicy", "Pendulum-v1")
    with pytest.raises(ValueError, match="Box observation"):
        MlpLstmPolicy(spaces.Discrete(3), box, lambda _: 1e-3)


# ------------------------------------------------------------------------------------------------ rollouts


@pytest.mark.parametrize("enable_critic_lstm", [False, True])
def test_rollout_states_follow_each_episode_and_reset_at_its_start(enable_critic_lstm):
    """Every stored state equals one LSTM pass over that env's episode so far: the state is carried
    per env, also before learning_starts (random actions), and reset at episode starts."""
    env = make_vec_env(CueEnv, n_envs=3, env_kwargs=dict(length=5), seed=0)
    policy_kwargs = {**SMALL_POLICY, "enable_critic_lstm": enable_critic_lstm}
    model = small_model(env, learning_starts=1000, policy_kwargs=policy_kwargs)
    model.learn(60)  # 20 steps per env, random actions, no training
    buffer = model.replay_buffer
    assert buffer.size() == 20 and buffer.episode_starts[:20:5].all() and not buffer.episode_starts[1:5].any()
    for env_index in range(3):
        observations = th.as_tensor(buffer.observations[:20, env_index]).reshape(4, 5, 2)  # 4 episodes of 5 steps
        zeros = model.policy.initial_state(4)
        with th.no_grad():
            expected = [zeros.actor.hidden]
            for t in range(1, 5):
                expected.append(model.actor(observations[:, :t], zeros.actor)[1].hidden)
        stored = RecurrentStates.unpack(th.as_tensor(buffer.hidden_states[:20, env_index]))
        stored_hidden = stored.actor.hidden.reshape(1, 4, 5, 16)
        for t in range(5):
            np.testing.assert_allclose(stored_hidden[:, :, t], expected[t], atol=1e-5)
        assert (stored.critic is not None) == enable_critic_lstm


# ------------------------------------------------------------------------------------------------ learning


@pytest.mark.slow
def test_memory_task_recurrent_sac_solves_it_and_sac_does_not():
    common = dict(learning_starts=200, batch_size=64, learning_rate=3e-3, gamma=0.9, seed=0)
    recurrent = RecurrentSAC(
        "MlpLstmPolicy",
        CueEnv(),
        sequence_length=4,
        policy_kwargs=dict(net_arch=[64, 64], lstm_hidden_size=32, enable_critic_lstm=True),
        **common,
    ).learn(1200)
    feed_forward = SAC("MlpPolicy", CueEnv(), policy_kwargs=dict(net_arch=[64, 64]), **common).learn(1200)
    recurrent_return, _ = evaluate_policy(recurrent, CueEnv(), n_eval_episodes=100, warn=False)
    feed_forward_return, _ = evaluate_policy(feed_forward, CueEnv(), n_eval_episodes=100, warn=False)
    assert recurrent_return > 0.8, recurrent_return  # 1 is the optimum
    assert abs(feed_forward_return) < 0.5, feed_forward_return  # 0 in expectation without memory


def test_train_logs_sac_keys_and_each_optimizer_keeps_its_own_learning_rate():
    model = small_model(
        learning_rate=1e-3, qf_learning_rate=lambda progress: 2e-3 * progress, ent_coef_learning_rate=5e-4, learning_starts=40
    )
    model.learn(300)
    assert model._n_updates >= 250
    progress = model._current_progress_remaining
    assert [group["lr"] for group in model.actor.optimizer.param_groups] == [1e-3]
    assert [group["lr"] for group in model.critic.optimizer.param_groups] == [pytest.approx(2e-3 * progress)]
    assert [group["lr"] for group in model.ent_coef_optimizer.param_groups] == [5e-4]
    model.set_logger(configure(None, []))
    model._update_learning_rate([model.critic.optimizer, model.ent_coef_optimizer])  # SB3's call, per optimizer
    model.train(gradient_steps=3, batch_size=32)
    logged = model.logger.name_to_value
    for key in ["train/actor_loss", "train/critic_loss", "train/ent_coef", "train/ent_coef_loss", "train/n_updates"]:
        assert key in logged
    assert logged["train/learning_rate"] == 1e-3 and logged["train/ent_coef_learning_rate"] == 5e-4
    assert logged["train/qf_learning_rate"] == pytest.approx(2e-3 * progress)


@pytest.mark.parametrize("policy_kwargs", [SMALL_POLICY, {**SMALL_POLICY, "enable_critic_lstm": True}])
@pytest.mark.parametrize("hidden_state_init, burn_in", [("stored", 0), ("zeros", 3), ("stored", 3)])
def test_training_runs_with_every_seeding_and_critic(policy_kwargs, hidden_state_init, burn_in):
    model = small_model(
        make_vec_env("Pendulum-v1", n_envs=2, seed=0),
        policy_kwargs=policy_kwargs, hidden_state_init=hidden_state_init, burn_in=burn_in, learning_starts=30,
    )
    before = [p.detach().clone() for p in model.actor.parameters()]
    model.learn(100)
    assert model._n_updates > 0
    assert all(th.isfinite(p).all() for p in model.policy.parameters())
    assert any(not th.equal(b, p) for b, p in zip(before, model.actor.parameters()))


def test_same_seed_gives_the_same_result():
    def trained():
        return small_model(burn_in=2, learning_starts=30).learn(120)

    first, second = trained(), trained()
    for a, b in zip(first.policy.state_dict().values(), second.policy.state_dict().values()):
        assert th.equal(a, b)


def test_learn_with_callback_and_progress_bar():
    class CountSteps(BaseCallback):
        calls = 0

        def _on_step(self) -> bool:
            CountSteps.calls += 1
            return True

    small_model().learn(60, callback=CountSteps(), progress_bar=True)
    assert CountSteps.calls == 60


# ------------------------------------------------------------------------------------------------ save/load


def test_save_load_replay_buffer_and_resume(tmp_path):
    model = small_model(learning_starts=30)
    model.learn(100)
    model.save(tmp_path / "model")
    model.save_replay_buffer(tmp_path / "buffer")
    observations = np.random.default_rng(2).normal(size=(2, 12, 3)).astype(np.float32)

    loaded = RecurrentSAC.load(tmp_path / "model", env=gym.make("Pendulum-v1"))
    np.testing.assert_array_equal(step_predict(loaded, observations)[0], step_predict(model, observations)[0])
    assert loaded.qf_lr_schedule(1.0) == model.qf_lr_schedule(1.0)

    loaded.load_replay_buffer(tmp_path / "buffer")
    for name in ["observations", "actions", "episode_starts", "hidden_states"]:
        np.testing.assert_array_equal(getattr(loaded.replay_buffer, name), getattr(model.replay_buffer, name))
    np.random.seed(3)
    first = loaded.replay_buffer.sample(32)
    np.random.seed(3)
    second = model.replay_buffer.sample(32)
    assert all(th.equal(a, b) for a, b in zip(first, second))

    updates = loaded._n_updates
    loaded.learn(40, reset_num_timesteps=False)
    assert loaded.num_timesteps == 140 and loaded.replay_buffer.size() == 140
    assert loaded._n_updates == updates + 40
