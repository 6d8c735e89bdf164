"""actor_update="awac": the actor follows the advantage-weighted likelihood of the batch's actions, not ∂Q/∂a."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3.common.distributions import SquashedDiagGaussianDistribution

from pendulum_expert import PendulumExpert
from sb3_slgail import SACGAIL, SLGAIL, RecurrentSAC
from sb3_slgail.common.advantage_weighted import ATANH_CLIP, advantage_weights, squashed_log_likelihood
from sb3_slgail.common.sac_base import SACBase
from sb3_slgail.demonstrations import collect_demonstrations

OBS = np.array([1.0, 0.0, 0.0], dtype=np.float32)  # one Pendulum state for every stored step


# ------------------------------------------------------------------------------------------ the two functions
def test_weights_average_one_and_follow_the_advantage():
    advantages = th.tensor([0.0, 1.0, 2.0, -1.0])
    weights = advantage_weights(advantages, temperature=1.0)
    assert weights.mean().item() == pytest.approx(1.0)
    assert th.equal(th.argsort(weights), th.argsort(advantages))
    assert th.allclose(weights, 4 * th.softmax(advantages, 0))
    assert th.allclose(advantage_weights(advantages, 1e6), th.ones(4), atol=1e-5)  # large λ: every action alike
    assert advantage_weights(advantages, 1e-3)[2].item() == pytest.approx(4.0)  # small λ: the best one only
    assert not advantage_weights(advantages.requires_grad_(), 1.0).requires_grad


def test_padding_gets_no_weight():
    advantages = th.tensor([[0.0, 5.0, 1.0], [1.0, 0.0, 9.0]])
    mask = th.tensor([[1.0, 0.0, 1.0], [1.0, 1.0, 0.0]])
    weights = advantage_weights(advantages, 1.0, mask)
    assert th.all(weights[mask == 0] == 0)
    assert weights[mask == 1].sum().item() == pytest.approx(4.0)  # the 4 valid steps average 1
    assert th.allclose(weights[mask == 1], 4 * th.softmax(advantages[mask == 1], 0))


def test_log_likelihood_is_the_squashed_gaussian_without_its_jacobian():
    th.manual_seed(0)
    mean, log_std = th.randn(5, 3), th.randn(5, 3) * 0.3
    actions = th.rand(5, 3) * 1.8 - 0.9
    sb3 = SquashedDiagGaussianDistribution(3).proba_distribution(mean, log_std).log_prob(actions)
    jacobian = th.log(1 - actions**2 + 1e-6).sum(dim=1)
    assert th.allclose(squashed_log_likelihood(mean, log_std, actions), sb3 + jacobian, atol=1e-4)
    saturated = squashed_log_likelihood(mean, log_std, th.ones(5, 3))  # ±1 is clipped, not infinite
    assert th.allclose(saturated, squashed_log_likelihood(mean, log_std, th.full((5, 3), ATANH_CLIP)))


# ------------------------------------------------------------------------------------------ the update
def _q_is_two_plus_first_action(critic, obs_features):
    """Every Q network of ``critic`` (net_arch qf=[1]) made ``Q(s, a) = 2 + a_0`` exactly (ReLU(2 + a_0) > 0)."""
    with th.no_grad():
        for q_net in critic.q_networks:
            first, last = q_net[0], q_net[2]
            first.weight.zero_()
            first.weight[0, obs_features] = 1.0
            first.bias.fill_(2.0)
            last.weight.fill_(1.0)
            last.bias.zero_()


def _flat_model(**kwargs):
    """SACBase whose replay holds one state with the actions a_0 = ±0.6 (half each); the critic, fixed (learning
    rate 0), says Q = 2 + a_0: the better stored action is +0.6, ∂Q/∂a_0 = 1 everywhere."""
    model = SACBase("MlpPolicy", "Pendulum-v1", learning_starts=20, batch_size=64, ent_coef=0.001, learning_rate=1e-3, qf_learning_rate=0.0,
                    policy_kwargs=dict(net_arch=dict(pi=[16], qf=[1])), seed=0, device="cpu", **kwargs)
    model.learn(20)  # the logger; no gradient step yet
    model.replay_buffer.reset()
    for i in range(200):
        action = np.array([[0.6 if i % 2 else -0.6]], dtype=np.float32)
        model.replay_buffer.add(OBS[None], OBS[None], action, np.zeros(1), np.zeros(1), [{}])
    for critic in (model.critic, model.critic_target):
        _q_is_two_plus_first_action(critic, obs_features=3)
    return model


def _flat_mean_action(model):
    with th.no_grad():
        mean, _, _ = model.actor.get_action_dist_params(th.as_tensor(OBS[None]))
    return th.tanh(mean)[0, 0].item()


def test_awac_imitates_the_better_stored_action_where_sac_follows_the_gradient():
    sharp = _flat_model(actor_update="awac", advantage_temperature=0.02)
    sharp.train(gradient_steps=400, batch_size=64)
    assert _flat_mean_action(sharp) == pytest.approx(0.6, abs=0.1)  # the best action in the data, no further

    flat = _flat_model(actor_update="awac", advantage_temperature=100.0)
    flat.train(gradient_steps=400, batch_size=64)
    assert abs(_flat_mean_action(flat)) < 0.15  # every action alike: the data's mean

    sac = _flat_model()
    sac.train(gradient_steps=400, batch_size=64)
    assert _flat_mean_action(sac) > 0.9  # along ∂Q/∂a, out of the data


def test_awac_loss_is_the_weighted_likelihood_plus_the_entropy_term():
    model = _flat_model(actor_update="awac", advantage_temperature=0.5)
    batch = model.replay_buffer.sample(64)
    th.manual_seed(3)
    records = model._gradient_step(batch)
    actor_after = [p.detach().clone() for p in model.actor.parameters()]

    reference = _flat_model(actor_update="awac", advantage_temperature=0.5)
    th.manual_seed(3)
    mean, log_std, _ = reference.actor.get_action_dist_params(batch.observations)
    actions_pi, log_prob = reference.actor.action_dist.log_prob_from_params(mean, log_std)
    q_data, q_pi = 2 + batch.actions[:, 0], 2 + actions_pi.detach()[:, 0]
    weights = 64 * th.softmax((q_data - q_pi) / 0.5, 0)
    pre_squash = th.atanh(batch.actions.clamp(-ATANH_CLIP, ATANH_CLIP))
    log_likelihood = th.distributions.Normal(mean, log_std.exp()).log_prob(pre_squash).sum(1)
    expected = (0.001 * log_prob).mean() - (weights * log_likelihood).mean()
    assert records["actor_loss"] == pytest.approx(expected.item(), rel=1e-5)
    assert records["awac_max_weight"] == pytest.approx(weights.max().item(), rel=1e-5)
    assert any(not th.equal(a, b) for a, b in zip(actor_after, reference.actor.parameters()))


def test_recurrent_awac_clones_the_windows_when_every_action_weighs_alike():
    """Uniformly random stored actions (SB3's before learning_starts), Q = 2 + a_0: a flat AWAC clones their mean
    (0); SAC's update goes to a_0 = +1; a sharp AWAC to the best actions of the windows."""
    means = {}
    for name, kwargs in {"flat": dict(actor_update="awac", advantage_temperature=100.0),
                         "sharp": dict(actor_update="awac", advantage_temperature=0.02), "sac": {}}.items():
        model = RecurrentSAC("MlpLstmPolicy", "Pendulum-v1", learning_starts=400, batch_size=64, sequence_length=8,
                             ent_coef=0.001, learning_rate=1e-3, qf_learning_rate=0.0, seed=0, device="cpu",
                             policy_kwargs=dict(net_arch=dict(pi=[16], qf=[1]), lstm_hidden_size=8), **kwargs)
        model.learn(400)
        for critic in (model.critic, model.critic_target):
            _q_is_two_plus_first_action(critic, obs_features=3)
        model.train(gradient_steps=300, batch_size=64)
        batch = model.replay_buffer.sample(64)
        with th.no_grad():
            mean, _, _ = model.actor.get_action_dist_params(batch.observations, model._window_states(batch).actor)
        means[name] = th.tanh(mean)[..., 0][batch.mask > 0].mean().item()
    assert abs(means["flat"]) < 0.2
    assert means["sac"] > 0.9
    assert means["sharp"] > 0.5


# ------------------------------------------------------------------------------------------ GAIL, persistence, errors
@pytest.fixture(scope="module")
def demos():
    return collect_demonstrations(PendulumExpert(), "Pendulum-v1", n_episodes=1, seed=0)


@pytest.mark.parametrize("algo", [SACGAIL, SLGAIL])
def test_gail_generators_learn_with_awac_and_keep_it_through_save_and_load(algo, demos, tmp_path):
    recurrent = dict(sequence_length=8, policy_kwargs=dict(net_arch=[16], lstm_hidden_size=8)) if algo is SLGAIL else \
        dict(policy_kwargs=dict(net_arch=[16]))
    policy = "MlpLstmPolicy" if algo is SLGAIL else "MlpPolicy"
    model = algo(policy, "Pendulum-v1", demonstrations=demos, disc_batch_size=32, batch_size=32, learning_starts=50,
                 expert_batch_fraction=0.5, actor_update="awac", advantage_temperature=2.0, seed=0, device="cpu",
                 **recurrent)
    before = [p.detach().clone() for p in model.actor.parameters()]
    model.learn(80)
    assert any(not th.equal(a, b) for a, b in zip(before, model.actor.parameters()))
    model.save(tmp_path / "model.zip")
    loaded = algo.load(tmp_path / "model.zip", env=gym.make("Pendulum-v1"), demonstrations=demos, device="cpu")
    assert (loaded.actor_update, loaded.advantage_temperature) == ("awac", 2.0)
    loaded.learn(10, reset_num_timesteps=False)


@pytest.mark.parametrize("kwargs, message", [
    (dict(actor_update="awr"), "actor_update must be one of 'sac', 'awac'"),
    (dict(actor_update="awac", advantage_temperature=0.0), "advantage_temperature must be a finite number > 0"),
    (dict(actor_update="awac", advantage_temperature=float("nan")), "advantage_temperature"),
    (dict(actor_update="awac", advantage_temperature=True), "advantage_temperature"),
    (dict(actor_update="awac", use_sde=True), "does not work with use_sde=True"),
])
def test_bad_actor_update_arguments_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        SACBase("MlpPolicy", "Pendulum-v1", device="cpu", **kwargs)


def test_recurrent_sac_refuses_an_unknown_actor_update():
    with pytest.raises(ValueError, match="actor_update"):
        RecurrentSAC("MlpLstmPolicy", "Pendulum-v1", device="cpu", actor_update="awr")


def test_recurrent_critic_weighs_the_windows_from_its_own_states():
    model = RecurrentSAC("MlpLstmPolicy", "Pendulum-v1", learning_starts=50, batch_size=32, sequence_length=8, seed=0,
                         device="cpu", actor_update="awac", advantage_temperature=1.0,
                         policy_kwargs=dict(net_arch=[16], lstm_hidden_size=8, enable_critic_lstm=True))
    before = [p.detach().clone() for p in model.actor.parameters()]
    model.learn(70)
    assert any(not th.equal(a, b) for a, b in zip(before, model.actor.parameters()))
    batch = model.replay_buffer.sample(32)
    records = model._gradient_step(batch)
    assert np.isfinite(records["actor_loss"]) and 1.0 <= records["awac_max_weight"] <= 32
