"""The adversarial reward: forms, discriminator training, sample-time relabelling, persistence, bad input."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from imitation.rewards.reward_nets import BasicRewardNet, BasicShapedRewardNet

import phantom_omni  # noqa: F401  (registers PhantomOmniTracking-v0, which one test names)
from pendulum_expert import PendulumExpert
from sb3_slgail.demonstrations import DemonstrationError, collect_demonstrations, flatten_transitions
from sb3_slgail.slgail import REWARD_FORMS, SACGAIL, SLGAIL, AdversarialReward
from sb3_slgail.slgail.adversarial import ExpertBatch

ALGOS = {"SACGAIL": (SACGAIL, "MlpPolicy"), "SLGAIL": (SLGAIL, "MlpLstmPolicy")}


class RandomPolicy:
    def __init__(self):
        self.rng = np.random.default_rng(0)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return self.rng.uniform(-2, 2, (len(obs), 1)).astype(np.float32), state


@pytest.fixture(scope="module")
def demos():
    return collect_demonstrations(PendulumExpert(), "Pendulum-v1", n_episodes=4, seed=0)


def test_reward_forms():
    logits = th.tensor([-2.0, 0.0, 3.0])
    d = th.sigmoid(logits)
    th.testing.assert_close(REWARD_FORMS["logit"](logits), th.log(d) - th.log(1 - d))
    th.testing.assert_close(REWARD_FORMS["gail"](logits), -th.log(1 - d))
    th.testing.assert_close(REWARD_FORMS["log_d"](logits), th.log(d))


def _as_batch(flat, idx):
    t = lambda a: th.as_tensor(a[idx])  # noqa: E731
    return ExpertBatch(t(flat["obs"]), t(flat["acts"]), t(flat["next_obs"]), t(flat["dones"]))


@pytest.mark.parametrize("gradient_penalty", [0.0, 1.0])
def test_discriminator_separates_expert_from_random(demos, gradient_penalty):
    env = gym.make("Pendulum-v1")
    expert = flatten_transitions(demos)
    expert["acts"] = expert["acts"] / 2.0  # generator scale [-1, 1]
    random_flat = flatten_transitions(collect_demonstrations(RandomPolicy(), "Pendulum-v1", n_episodes=4, seed=1))
    random_flat["acts"] = random_flat["acts"] / 2.0
    rng = np.random.default_rng(0)
    adv = AdversarialReward(BasicRewardNet(env.observation_space, env.action_space, hid_sizes=(64,)), expert,
                            gradient_penalty=gradient_penalty, seed=0)
    th.manual_seed(0)
    n = len(expert["acts"])
    for _ in range(400):
        stats = adv.update(_as_batch(random_flat, rng.integers(0, n, 256)))
    assert "disc/grad_penalty" in stats if gradient_penalty else "disc/grad_penalty" not in stats
    held = rng.integers(0, n, 2000)
    with th.no_grad():
        acc_expert = (adv.logits(*_as_batch(expert, held)) > 0).float().mean()
        acc_random = (adv.logits(*_as_batch(random_flat, held)) < 0).float().mean()
    assert 0.5 * (acc_expert + acc_random) > 0.9, (acc_expert, acc_random)


@pytest.fixture(params=sorted(ALGOS))
def trained_gail(request, demos):
    cls, policy = ALGOS[request.param]
    model = cls(policy, "Pendulum-v1", demonstrations=demos, learning_starts=100, buffer_size=2000,
                policy_kwargs=dict(net_arch=[32, 32]), seed=0)
    model.learn(300)
    return model


def test_rewards_are_relabelled_with_the_current_discriminator(trained_gail):
    model = trained_gail
    model.disc_train_freq = 10**9  # sampling below does not train the discriminator
    np.random.seed(123)
    before = model._sample_replay(64).rewards.clone()
    np.random.seed(123)
    raw = model.replay_buffer.sample(64)
    assert not th.allclose(before, raw.rewards)  # not the env's reward
    for _ in range(20):
        model.adversarial.update(model._generator_batch(256))
    np.random.seed(123)
    after = model._sample_replay(64)
    assert not th.allclose(before, after.rewards)  # a stale reward would not have moved
    expected = model.adversarial.rewards(raw.observations, raw.actions, raw.next_observations, raw.dones)
    th.testing.assert_close(after.rewards.reshape(-1), expected.reshape(-1))


@pytest.mark.parametrize("weight", [0.0, 0.5])
def test_hybrid_reward_adds_the_weighted_env_reward(trained_gail, weight):
    """``env_reward_weight`` w: the batch's reward is r_D + w · r_env (the env's stored reward); w = 0: r_D alone."""
    model = trained_gail
    model.disc_train_freq = 10**9  # sampling below does not train the discriminator
    model.env_reward_weight = weight
    np.random.seed(7)
    hybrid = model._sample_replay(64).rewards
    np.random.seed(7)
    raw = model.replay_buffer.sample(64)
    disc = model.adversarial.rewards(raw.observations, raw.actions, raw.next_observations, raw.dones)
    assert th.count_nonzero(raw.rewards) > 0  # Pendulum's rewards are negative: the sum is not the discriminator's
    th.testing.assert_close(hybrid, disc.reshape(raw.rewards.shape) + weight * raw.rewards)


@pytest.mark.parametrize("algo", sorted(ALGOS))
def test_hybrid_reward_weight_is_saved(tmp_path, demos, algo):
    cls, policy = ALGOS[algo]
    model = cls(policy, "Pendulum-v1", demonstrations=demos, buffer_size=100, env_reward_weight=0.25,
                policy_kwargs=dict(net_arch=[16]))
    model.save(tmp_path / "gail.zip")
    assert cls.load(tmp_path / "gail.zip", demonstrations=demos).env_reward_weight == 0.25


@pytest.mark.parametrize("algo", sorted(ALGOS))
def test_bc_weight_is_saved_and_its_expert_index_is_not(tmp_path, demos, algo):
    cls, policy = ALGOS[algo]
    model = cls(policy, "Pendulum-v1", demonstrations=demos, buffer_size=100, bc_weight=0.4,
                policy_kwargs=dict(net_arch=[16]))
    model.save(tmp_path / "gail.zip")
    loaded = cls.load(tmp_path / "gail.zip", demonstrations=demos)
    assert loaded.bc_weight == 0.4 and "_bc_expert" in model._excluded_save_params()
    assert np.isfinite(loaded._bc_loss().item())


@pytest.mark.parametrize("algo", sorted(ALGOS))
def test_bc_term_is_weight_times_q_scale_times_the_cloning_error(demos, algo):
    cls, policy = ALGOS[algo]
    model = cls(policy, "Pendulum-v1", demonstrations=demos, buffer_size=100, bc_weight=0.5, seed=3,
                policy_kwargs=dict(net_arch=[16]))
    assert cls(policy, "Pendulum-v1", demonstrations=demos, buffer_size=100)._actor_regularization(th.tensor(2.0)) == 0.0
    state = model.adversarial.rng.bit_generator.state
    term = model._actor_regularization(th.tensor(3.0))
    model.adversarial.rng.bit_generator.state = state
    th.testing.assert_close(term, 0.5 * 3.0 * model._bc_loss())
    assert term.requires_grad  # the gradient reaches the actor
    assert len(model._disc_stats["train/bc_loss"]) == 1


@pytest.mark.parametrize("algo", sorted(ALGOS))
def test_replay_bc_term_clones_the_replay_batchs_own_actions(tmp_path, demos, algo):
    cls, policy = ALGOS[algo]
    model = cls(policy, "Pendulum-v1", demonstrations=demos, buffer_size=500, learning_starts=60, replay_bc_weight=0.3,
                bc_weight=0.5, seed=3, policy_kwargs=dict(net_arch=[16]))
    model.learn(70)  # ten gradient steps with both terms, each logged by its train call
    assert {"train/replay_bc_loss", "train/bc_loss"} <= set(model.logger.name_to_value)
    batch = model._sample_replay(model.batch_size)
    assert model._replay_batch is batch
    state = model.adversarial.rng.bit_generator.state
    term = model._actor_regularization(th.tensor(2.0))
    model.adversarial.rng.bit_generator.state = state
    replay = model._replay_bc_loss()
    th.testing.assert_close(term, 2.0 * (0.5 * model._bc_loss() + 0.3 * replay))
    assert term.requires_grad
    # it is the actor's squashed-mean error on exactly that batch's stored actions (padding excluded)
    if isinstance(model, SLGAIL):
        states = model._window_states(batch).actor
        mean, _, _ = model.actor.get_action_dist_params(batch.observations, states)
        errors = ((th.tanh(mean) - batch.actions) ** 2).mean(dim=-1)
        expected = (errors * batch.mask).sum() / batch.mask.sum()
    else:
        mean, _, _ = model.actor.get_action_dist_params(batch.observations)
        expected = ((th.tanh(mean) - batch.actions) ** 2).mean()
    th.testing.assert_close(replay, expected)
    assert "_replay_batch" in model._excluded_save_params()
    model.save(tmp_path / "gail.zip")
    loaded = cls.load(tmp_path / "gail.zip", demonstrations=demos)
    assert loaded.replay_bc_weight == 0.3 and loaded._replay_batch is None


def test_expert_actions_are_put_on_the_generator_scale(demos):
    model = SACGAIL("MlpPolicy", "Pendulum-v1", demonstrations=demos, buffer_size=100)
    np.testing.assert_allclose(model.adversarial.expert["acts"], flatten_transitions(demos)["acts"] / 2.0, atol=1e-6)


@pytest.mark.parametrize("algo", sorted(ALGOS))
def test_discriminator_trained_on_schedule_and_logged(demos, algo):
    cls, policy = ALGOS[algo]
    model = cls(policy, "Pendulum-v1", demonstrations=demos, learning_starts=50, buffer_size=500,
                disc_train_freq=4, n_disc_updates=2, train_freq=1, gradient_steps=1,
                policy_kwargs=dict(net_arch=[16]), seed=0)
    calls = []
    original = model.adversarial.update_with_rewards
    model.adversarial.update_with_rewards = lambda batch: calls.append(1) or original(batch)
    model.learn(150)
    assert len(calls) == 2 * ((150 - 50) // 4)
    assert {"disc/loss", "disc/acc_expert", "disc/acc_gen", "disc/reward_mean"} <= set(model.logger.name_to_value)


def test_save_load_round_trip_and_resume(tmp_path, trained_gail, demos):
    model = trained_gail
    path = tmp_path / "gail.zip"
    model.save(path)
    loaded = type(model).load(path, env=gym.make("Pendulum-v1"), demonstrations=demos)
    for a, b in zip(model.adversarial.reward_net.state_dict().values(), loaded.adversarial.reward_net.state_dict().values()):
        th.testing.assert_close(a, b)
    assert loaded.adversarial.optimizer.state_dict()["state"]  # optimiser moments restored
    obs = np.array([[1.0, 0.0, 0.5], [0.0, 1.0, -1.0]], dtype=np.float32)
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], loaded.predict(obs, deterministic=True)[0])
    np.testing.assert_allclose(model.discriminator_logits(obs, [[0.5], [-1.0]]), loaded.discriminator_logits(obs, [[0.5], [-1.0]]))
    loaded.learn(120, reset_num_timesteps=False)
    assert loaded.num_timesteps == 420


def test_demonstration_path_is_saved_and_reread(tmp_path, demos):
    from sb3_slgail.demonstrations import save_demonstrations

    folder = save_demonstrations(demos, tmp_path / "demos")
    model = SACGAIL("MlpPolicy", "Pendulum-v1", demonstrations=folder, buffer_size=100)
    model.save(tmp_path / "m.zip")
    loaded = SACGAIL.load(tmp_path / "m.zip", env=gym.make("Pendulum-v1"))
    assert loaded.demonstrations == str(folder)
    loaded.learn(10)
    assert loaded.adversarial.expert is not None


def test_shaped_reward_net_works(demos):
    model = SACGAIL("MlpPolicy", "Pendulum-v1", demonstrations=demos, reward_net_class=BasicShapedRewardNet,
                    reward_net_kwargs={}, learning_starts=50, buffer_size=500, policy_kwargs=dict(net_arch=[16]))
    model.learn(80)
    assert np.isfinite(model.logger.name_to_value["disc/loss"])


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        ({"demonstrations": None}, DemonstrationError, "needs demonstrations"),
        ({"reward_form": "nope"}, ValueError, "reward_form"),
        ({"disc_train_freq": 0}, ValueError, "disc_train_freq"),
        ({"disc_batch_size": 0}, ValueError, "disc_batch_size"),
        ({"reward_net_class": th.nn.Linear}, ValueError, "RewardNet"),
        ({"env_reward_weight": -1.0}, ValueError, "env_reward_weight must be a finite number >= 0"),
        ({"env_reward_weight": float("nan")}, ValueError, "env_reward_weight must be a finite number >= 0"),
        ({"env_reward_weight": "1"}, ValueError, "env_reward_weight"),
        ({"bc_weight": -0.1}, ValueError, "bc_weight must be a finite number >= 0"),
        ({"bc_weight": float("inf")}, ValueError, "bc_weight must be a finite number >= 0"),
        ({"bc_weight": True}, ValueError, "bc_weight"),
        ({"replay_bc_weight": -1.0}, ValueError, "replay_bc_weight must be a finite number >= 0"),
        ({"replay_bc_weight": float("nan")}, ValueError, "replay_bc_weight must be a finite number >= 0"),
    ],
)
@pytest.mark.parametrize("algo", sorted(ALGOS))
def test_bad_arguments(demos, kwargs, error, message, algo):
    cls, policy = ALGOS[algo]
    with pytest.raises(error, match=message):
        model = cls(policy, "Pendulum-v1", **{"demonstrations": demos, "buffer_size": 100, **kwargs})
        model.learn(10)


def test_slgail_generator_batches_are_single_stored_transitions(demos):
    """The discriminator's generator side: exactly ``disc_batch_size`` transitions (any size, not whole
    windows), each one the buffer holds, with its own next observation."""
    model = SLGAIL("MlpLstmPolicy", "Pendulum-v1", demonstrations=demos, learning_starts=10, buffer_size=1000,
                   disc_batch_size=100, policy_kwargs=dict(net_arch=[16]), seed=0)
    model.learn(230)  # one 200-step episode plus 30 steps
    batch = model._generator_batch(100)
    assert batch.observations.shape == (100, 3) and batch.actions.shape == (100, 1) and batch.dones.shape == (100,)
    buffer = model.replay_buffer
    stored = {tuple(np.round(row, 5)): i for i, row in enumerate(buffer.observations[: buffer.pos, 0])}
    for obs, act, next_obs in zip(batch.observations.numpy(), batch.actions.numpy(), batch.next_observations.numpy()):
        i = stored[tuple(np.round(obs, 5))]
        np.testing.assert_allclose(act, buffer.actions[i, 0], atol=1e-6)
        np.testing.assert_allclose(next_obs, buffer.next_observations[i, 0], atol=1e-6)


def test_demonstrations_for_another_env_fail_before_training():
    demos = collect_demonstrations(PendulumExpert(), "Pendulum-v1", n_episodes=1)
    with pytest.raises(DemonstrationError, match="another env"):
        SACGAIL("MlpPolicy", "PhantomOmniTracking-v0", demonstrations=demos, buffer_size=100)


def test_discriminator_logits_pass_the_next_observation_to_shaped_nets(demos):
    model = SACGAIL("MlpPolicy", "Pendulum-v1", demonstrations=demos, reward_net_class=BasicShapedRewardNet,
                    reward_net_kwargs={"reward_hid_sizes": (8,), "potential_hid_sizes": (8,)},
                    learning_starts=10, buffer_size=100, policy_kwargs=dict(net_arch=[8]), seed=0)
    obs = np.array([[1.0, 0.0, 0.5], [0.0, 1.0, -1.0]], dtype=np.float32)
    next_obs = obs[::-1].copy()
    acts = [[0.5], [-1.0]]
    with pytest.raises(ValueError, match="reads the next observation"):
        model.discriminator_logits(obs, acts)
    net = model.adversarial.reward_net
    as_t = lambda a: th.as_tensor(np.asarray(a, dtype=np.float32))  # noqa: E731
    with th.no_grad():
        scaled = as_t(model.policy.scale_action(np.asarray(acts, dtype=np.float32)))
        expected = net(as_t(obs), scaled, as_t(next_obs), th.zeros(2)).numpy()
    np.testing.assert_allclose(model.discriminator_logits(obs, acts, next_obs), expected, rtol=1e-5)
    assert not np.allclose(model.discriminator_logits(obs, acts, next_obs), model.discriminator_logits(obs, acts, obs))
    with pytest.raises(ValueError, match="dones must have one entry"):
        model.discriminator_logits(obs, acts, next_obs, dones=[0.0])


def test_update_returns_the_rewards_of_the_discriminator_before_its_step(demos):
    model = SACGAIL("MlpPolicy", "Pendulum-v1", demonstrations=demos, learning_starts=50, buffer_size=500,
                    policy_kwargs=dict(net_arch=[16]), seed=0)
    model.learn(80)
    batch = model._generator_batch(64)
    before = model.adversarial.rewards(*batch)
    stats, rewards = model.adversarial.update_with_rewards(batch)
    th.testing.assert_close(rewards, before)
    assert stats["disc/reward_mean"] == pytest.approx(float(before.mean()), rel=1e-5)
    assert not th.allclose(model.adversarial.rewards(*batch), before)  # the step changed the discriminator


@pytest.mark.parametrize("disc_batch_size, shares", [(64, True), (32, False)])
def test_sac_batch_doubles_as_the_generator_sample_when_sizes_match(demos, disc_batch_size, shares):
    model = SACGAIL("MlpPolicy", "Pendulum-v1", demonstrations=demos, learning_starts=50, buffer_size=500, batch_size=64,
                    disc_batch_size=disc_batch_size, policy_kwargs=dict(net_arch=[16]), seed=0)
    fresh, seen = [], []
    original_fresh, original_update = model._generator_batch, model.adversarial.update_with_rewards
    model._generator_batch = lambda n: fresh.append(n) or original_fresh(n)
    model.adversarial.update_with_rewards = lambda batch: seen.append(len(batch.actions)) or original_update(batch)
    model.learn(70)
    assert len(seen) == 20 and set(seen) == {disc_batch_size}
    assert (len(fresh) == 0) == shares


def test_sampling_outside_train_does_not_train_the_discriminator(trained_gail):
    model = trained_gail
    weights = [p.detach().clone() for p in model.adversarial.reward_net.parameters()]
    steps = model._gen_steps_since_disc
    for _ in range(5):
        model.replay_buffer.sample(32)
    for before, after in zip(weights, model.adversarial.reward_net.parameters()):
        th.testing.assert_close(before, after)
    assert model._gen_steps_since_disc == steps


def test_discriminator_logits_of_a_loaded_model_use_the_given_vecnormalize(tmp_path, demos):
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    venv = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]), norm_reward=False)
    model = SACGAIL("MlpPolicy", venv, demonstrations=demos, learning_starts=50, buffer_size=300,
                    policy_kwargs=dict(net_arch=[16]), seed=0)
    model.learn(120)
    model.save(tmp_path / "gail.zip")
    venv.save(tmp_path / "vecnormalize.pkl")
    loaded = SACGAIL.load(tmp_path / "gail.zip", device="cpu")
    statistics = VecNormalize.load(str(tmp_path / "vecnormalize.pkl"), DummyVecEnv([lambda: gym.make("Pendulum-v1")]))
    obs = np.array([[1.0, 0.0, 0.5], [0.0, 1.0, -1.0]], dtype=np.float32)
    expected = model.discriminator_logits(obs, [[0.5], [-1.0]])
    np.testing.assert_allclose(loaded.discriminator_logits(obs, [[0.5], [-1.0]], vec_normalize=statistics), expected, rtol=1e-5)
    assert not np.allclose(loaded.discriminator_logits(obs, [[0.5], [-1.0]]), expected)  # unnormalised without it
    with pytest.raises(ValueError, match="vec_normalize must be VecNormalize statistics"):
        loaded.discriminator_logits(obs, [[0.5], [-1.0]], vec_normalize="vecnormalize.pkl")


def test_slgail_next_state_reward_scores_each_windows_successor_states(demos):
    """A state-only discriminator on s' (imitation's ``BasicRewardNet(use_state=False, use_action=False,
    use_next_state=True)``): each window step's reward is f of that step's own next observation, which
    is the following step's observation inside the window."""
    kwargs = {"hid_sizes": (16,), "use_state": False, "use_action": False, "use_next_state": True}
    model = SLGAIL("MlpLstmPolicy", "Pendulum-v1", demonstrations=demos, reward_net_kwargs=kwargs, learning_starts=50,
                   buffer_size=1000, gradient_penalty=1.0, policy_kwargs=dict(net_arch=[16]), seed=0)
    model.learn(150)
    assert np.isfinite(model.logger.name_to_value["disc/grad_penalty"])
    model.disc_train_freq = 10**9
    batch = model._sample_replay(16)
    n, steps = batch.mask.shape
    flat_next = batch.next_observations.reshape(n * steps, -1)
    with th.no_grad():
        expected = model.adversarial.reward_net(th.zeros_like(flat_next), th.zeros(n * steps, 1), flat_next, th.zeros(n * steps))
    th.testing.assert_close(batch.rewards.reshape(-1), expected)
    inside = (batch.mask[:, 1:] > 0) & (batch.dones[:, :-1] == 0)
    th.testing.assert_close(batch.next_observations[:, :-1][inside], batch.observations[:, 1:][inside])
