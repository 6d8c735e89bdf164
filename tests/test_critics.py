"""``policy_kwargs=dict(layer_norm=True)``: LayerNorm critics for SACGAIL, SLGAIL and RecurrentSAC (RLPD)."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from imitation.data.types import Trajectory
from stable_baselines3 import SAC
from stable_baselines3.sac.policies import MlpPolicy as SB3MlpPolicy
from torch import nn

from sb3_slgail import RecurrentSAC
from sb3_slgail.common.critics import add_layer_norm
from sb3_slgail.slgail import SACGAIL, SLGAIL


@pytest.fixture(scope="module")
def demos():
    rng = np.random.default_rng(0)
    low, high = np.array([-1, -1, -8]), np.array([1, 1, 8])
    return [Trajectory(obs=rng.uniform(low, high, (41, 3)).astype(np.float32),
                       acts=rng.uniform(-2, 2, (40, 1)).astype(np.float32), infos=None, terminal=False) for _ in range(2)]


def _models(demos, **policy_kwargs):
    kwargs = dict(policy_kwargs=dict(net_arch=[16, 8], **policy_kwargs), buffer_size=500, learning_starts=50, seed=0)
    return {
        "SACGAIL": SACGAIL("MlpPolicy", "Pendulum-v1", demonstrations=demos, **kwargs),
        "SLGAIL": SLGAIL("MlpLstmPolicy", "Pendulum-v1", demonstrations=demos, **kwargs),
        "RecurrentSAC": RecurrentSAC("MlpLstmPolicy", "Pendulum-v1", **kwargs),
        "RecurrentSAC, recurrent critic": RecurrentSAC(
            "MlpLstmPolicy", "Pendulum-v1", **{**kwargs, "policy_kwargs": {**kwargs["policy_kwargs"], "enable_critic_lstm": True}}),
    }


def _layout(q_net):
    return [type(module).__name__ for module in q_net]


@pytest.mark.parametrize("name", ["SACGAIL", "SLGAIL", "RecurrentSAC", "RecurrentSAC, recurrent critic"])
def test_layer_norm_follows_every_hidden_linear_layer_of_critic_and_target(demos, name):
    model = _models(demos, layer_norm=True)[name]
    for critic in (model.policy.critic, model.policy.critic_target):
        assert len(critic.q_networks) == 2
        for index, q_net in enumerate(critic.q_networks):
            assert getattr(critic, f"qf{index}") is q_net  # registered: in state_dict, parameters(), .to()
            assert _layout(q_net) == ["Linear", "LayerNorm", "ReLU", "Linear", "LayerNorm", "ReLU", "Linear"]
            assert [m.normalized_shape for m in q_net if isinstance(m, nn.LayerNorm)] == [(16,), (8,)]
    optimized = {id(p) for group in model.critic.optimizer.param_groups for p in group["params"]}
    norms = [p for q_net in model.critic.q_networks for m in q_net if isinstance(m, nn.LayerNorm) for p in m.parameters()]
    assert norms and all(id(p) in optimized for p in norms)
    target_norms = [p.detach().clone() for q_net in model.critic_target.q_networks for m in q_net
                    if isinstance(m, nn.LayerNorm) for p in m.parameters()]
    model.learn(80)  # thirty gradient steps: the norms learn, the target's follow by Polyak averaging
    assert any(not th.equal(p, th.ones_like(p)) and not th.equal(p, th.zeros_like(p)) for p in norms)
    after = [p for q_net in model.critic_target.q_networks for m in q_net if isinstance(m, nn.LayerNorm) for p in m.parameters()]
    assert any(not th.equal(a, b) for a, b in zip(after, target_norms))
    assert model.policy.actor is not None and not any(isinstance(m, nn.LayerNorm) for m in model.actor.modules())


def test_default_critic_is_sb3s_so_saved_sb3_policies_still_load(demos):
    ours = SACGAIL("MlpPolicy", "Pendulum-v1", demonstrations=demos, buffer_size=100, policy_kwargs=dict(net_arch=[16]))
    theirs = SAC("MlpPolicy", "Pendulum-v1", buffer_size=100, policy_kwargs=dict(net_arch=[16]))
    assert isinstance(ours.policy, SB3MlpPolicy) and type(ours.policy) is not SB3MlpPolicy
    assert list(ours.policy.state_dict()) == list(theirs.policy.state_dict())
    ours.policy.load_state_dict(theirs.policy.state_dict())  # an SB3 SAC's weights load into the default policy
    for name, model in _models(demos).items():
        assert not any(isinstance(m, nn.LayerNorm) for m in model.policy.modules()), name


@pytest.mark.parametrize("name", ["SACGAIL", "SLGAIL", "RecurrentSAC"])
def test_layer_norm_is_saved_and_loaded(tmp_path, demos, name):
    model = _models(demos, layer_norm=True)[name]
    model.learn(60)
    model.save(tmp_path / "model.zip")
    extra = {"demonstrations": demos} if "GAIL" in name else {}
    loaded = type(model).load(tmp_path / "model.zip", env=gym.make("Pendulum-v1"), **extra)
    assert loaded.policy.layer_norm is True
    for a, b in zip(model.policy.state_dict().items(), loaded.policy.state_dict().items()):
        assert a[0] == b[0]
        th.testing.assert_close(a[1], b[1])
    obs = np.array([[1.0, 0.0, 0.5]], dtype=np.float32)
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], loaded.predict(obs, deterministic=True)[0])
    loaded.learn(20, reset_num_timesteps=False)


@pytest.mark.parametrize("algo, policy", [(SACGAIL, "MlpPolicy"), (RecurrentSAC, "MlpLstmPolicy")])
def test_layer_norm_must_be_a_bool(demos, algo, policy):
    extra = {"demonstrations": demos} if algo is SACGAIL else {}
    with pytest.raises(ValueError, match="layer_norm must be True or False, got 'yes'"):
        algo(policy, "Pendulum-v1", buffer_size=100, policy_kwargs=dict(layer_norm="yes"), **extra)


def test_add_layer_norm_refuses_a_critic_normalised_twice():
    model = SAC("MlpPolicy", "Pendulum-v1", buffer_size=100, policy_kwargs=dict(net_arch=[16]))
    add_layer_norm(model.policy.critic)
    with pytest.raises(ValueError, match="already hold LayerNorm"):
        add_layer_norm(model.policy.critic)


def test_zips_saved_with_sb3s_sac_policies_still_load_and_ours_are_not_taken_for_other_algorithms(tmp_path, demos):
    from stable_baselines3.sac.policies import SACPolicy

    from sb3_slgail.files import BadFileError, check_model_file, load_model

    legacy = SACGAIL(SACPolicy, "Pendulum-v1", demonstrations=demos, buffer_size=100, policy_kwargs=dict(net_arch=[16]))
    legacy.save(tmp_path / "legacy.zip")  # as SACGAIL saved before its aliases were sb3_slgail.common.critics'
    check_model_file(tmp_path / "legacy.zip", SACGAIL)
    assert type(load_model(SACGAIL, tmp_path / "legacy.zip", demonstrations=demos).policy) is SACPolicy
    ours = SACGAIL("MlpPolicy", "Pendulum-v1", demonstrations=demos, buffer_size=100,
                   policy_kwargs=dict(net_arch=[16], layer_norm=True))
    ours.save(tmp_path / "ours.zip")
    check_model_file(tmp_path / "ours.zip", SACGAIL)
    for other in (SAC, RecurrentSAC, SLGAIL):
        with pytest.raises(BadFileError, match="saved by sac_gail"):
            check_model_file(tmp_path / "ours.zip", other)
    sac = SAC("MlpPolicy", "Pendulum-v1", buffer_size=100, policy_kwargs=dict(net_arch=[16]))
    sac.save(tmp_path / "sac.zip")
    for other in (SACGAIL, RecurrentSAC):
        with pytest.raises(BadFileError, match="without a discriminator"):
            check_model_file(tmp_path / "sac.zip", other)
