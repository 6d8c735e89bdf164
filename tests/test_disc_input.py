"""The discriminator's expert-standardised observation scale (``disc_obs_scale="expert"``)."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from imitation.rewards.reward_nets import BasicRewardNet
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from pendulum_expert import PendulumExpert
from sb3_slgail.demonstrations import collect_demonstrations, flatten_transitions
from sb3_slgail.slgail import SACGAIL, SLGAIL, AdversarialReward
from sb3_slgail.slgail.adversarial import ExpertBatch
from sb3_slgail.slgail.disc_input import RELATIVE_STD_FLOOR, ExpertObsStandardizer, expert_obs_statistics


@pytest.fixture(scope="module")
def demos():
    return collect_demonstrations(PendulumExpert(), "Pendulum-v1", n_episodes=3, seed=0)


def _vec_normalize(seed=0, steps=50):
    venv = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]), norm_reward=False)
    venv.seed(seed)
    venv.reset()
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        venv.step(rng.uniform(-2, 2, (1, 1)).astype(np.float32))
    return venv


def test_statistics_are_the_experts_spread_with_a_floor_for_constant_dimensions():
    rng = np.random.default_rng(0)
    obs = np.column_stack([rng.normal(3.0, 0.5, 5000), np.full(5000, 2.0), np.zeros(5000)])
    mean, std = expert_obs_statistics(obs)
    np.testing.assert_allclose(mean, [3.0, 2.0, 0.0], atol=0.03)
    assert abs(std[0] - 0.5) < 0.02
    assert std[1] == pytest.approx(RELATIVE_STD_FLOOR * 2.0, rel=1e-4)  # held constant: floored, not 0
    assert 0 < std[2] < 1e-6
    with pytest.raises(ValueError, match="NaN"):
        expert_obs_statistics(np.array([[0.0], [np.nan]]))
    with pytest.raises(ValueError, match="shape"):
        expert_obs_statistics(np.zeros(5))


def test_standardizer_undoes_the_current_vecnormalize():
    venv = _vec_normalize()
    raw = np.random.default_rng(1).normal(size=(20, 3)).astype(np.float32)
    mean, std = np.array([0.1, -0.2, 0.3]), np.array([0.5, 0.2, 2.0])
    standardizer = ExpertObsStandardizer(mean, std, lambda: venv)
    expected = (raw - mean) / std
    np.testing.assert_allclose(standardizer(th.as_tensor(venv.normalize_obs(raw))).numpy(), expected, atol=1e-5)
    np.testing.assert_allclose(standardizer.from_raw(raw), expected, atol=1e-6)
    for _ in range(30):  # the statistics move while training: the affine map follows them
        venv.step(np.array([[2.0]], dtype=np.float32))
    np.testing.assert_allclose(standardizer(th.as_tensor(venv.normalize_obs(raw))).numpy(), expected, atol=1e-5)
    no_normalisation = ExpertObsStandardizer(mean, std, lambda: None)
    np.testing.assert_allclose(no_normalisation(th.as_tensor(raw)).numpy(), expected, atol=1e-6)
    with pytest.raises(ValueError, match="shape"):
        ExpertObsStandardizer(np.zeros(2), np.ones(2), lambda: venv).affine()
    with pytest.raises(ValueError, match="> 0"):
        ExpertObsStandardizer(np.zeros(3), np.array([1.0, 0.0, 1.0]), lambda: None)


def test_gradient_penalty_acts_in_the_discriminators_input_space(demos):
    """The penalty interpolates and differentiates *after* the transform: ‖∇f‖ = 1 in expert units."""
    env = gym.make("Pendulum-v1")
    flat = flatten_transitions(demos)
    flat["acts"] = flat["acts"] / 2.0
    scale = th.tensor([10.0, 0.1, 3.0])
    transform = lambda obs: obs * scale  # noqa: E731

    def penalty(obs_transform, expert_obs_scale):
        th.manual_seed(0)
        net = BasicRewardNet(env.observation_space, env.action_space, hid_sizes=(16,))
        with th.no_grad():  # gradients of order 1, so that where they are taken shows in the penalty
            for parameter in net.parameters():
                parameter.mul_(3.0)
        expert = {**flat, "obs": flat["obs"] * expert_obs_scale, "next_obs": flat["next_obs"] * expert_obs_scale}
        adv = AdversarialReward(net, expert, gradient_penalty=1.0, obs_transform=obs_transform, seed=0)
        idx = np.arange(64)
        s = expert_obs_scale
        gen = ExpertBatch(th.as_tensor(flat["obs"][idx] * s + 0.3 * s), th.as_tensor(flat["acts"][idx]),
                          th.as_tensor(flat["next_obs"][idx] * s + 0.3 * s), th.as_tensor(flat["dones"][idx]))
        th.manual_seed(1)
        return adv.update(gen)["disc/grad_penalty"]

    in_disc_space = penalty(None, scale.numpy())  # the batches handed over already transformed
    assert penalty(transform, np.ones(3, dtype=np.float32)) == pytest.approx(in_disc_space, rel=1e-4)
    assert penalty(None, np.ones(3, dtype=np.float32)) != pytest.approx(in_disc_space, rel=1e-2)


@pytest.mark.parametrize("cls,policy", [(SACGAIL, "MlpPolicy"), (SLGAIL, "MlpLstmPolicy")])
def test_expert_scale_trains_saves_and_reloads(tmp_path, demos, cls, policy):
    venv = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]), norm_reward=False)
    model = cls(policy, venv, demonstrations=demos, disc_obs_scale="expert", gradient_penalty=10.0,
                learning_starts=50, buffer_size=400, policy_kwargs=dict(net_arch=[16]), seed=0)
    mean, std = expert_obs_statistics(flatten_transitions(demos)["obs"])
    np.testing.assert_allclose(model.disc_obs_stats[0], mean)
    np.testing.assert_allclose(model.disc_obs_stats[1], std)
    model.learn(150)
    obs = flatten_transitions(demos)["obs"][:40]
    acts = np.clip(np.asarray(demos[0].acts[:40]), -2, 2)
    logits = model.discriminator_logits(obs, acts)
    # The same as the training-time path: VecNormalize first, then the standardiser inside the reward.
    normalised = th.as_tensor(venv.normalize_obs(obs))
    with th.no_grad():
        inside = model.adversarial.logits(normalised, th.as_tensor(acts / 2.0), normalised, th.zeros(40)).numpy()
    np.testing.assert_allclose(logits, inside, atol=1e-5)
    model.save(tmp_path / "gail.zip")
    loaded = cls.load(tmp_path / "gail.zip", device="cpu")  # no env, no VecNormalize: logits from raw obs
    assert loaded.disc_obs_scale == "expert"
    np.testing.assert_allclose(loaded.discriminator_logits(obs, acts), logits, atol=1e-5)
    # New demonstrations do not move the geometry the discriminator was trained in.
    loaded.set_demonstrations(collect_demonstrations(PendulumExpert(), "Pendulum-v1", n_episodes=1, seed=5))
    np.testing.assert_allclose(loaded.disc_obs_stats[1], std)
    loaded.set_env(venv)
    loaded.learn(60, reset_num_timesteps=False)


def test_training_scale_is_the_default_and_bad_scales_are_rejected(demos):
    model = SACGAIL("MlpPolicy", "Pendulum-v1", demonstrations=demos, buffer_size=100)
    assert model.disc_obs_scale == "training" and model.adversarial.obs_transform is None
    with pytest.raises(ValueError, match="disc_obs_scale"):
        SACGAIL("MlpPolicy", "Pendulum-v1", demonstrations=demos, buffer_size=100, disc_obs_scale="buffer")
