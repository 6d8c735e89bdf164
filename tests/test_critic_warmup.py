"""critic_warmup_steps: the first gradient steps train the critic only; the actor and α move after them."""

import pytest
import torch as th

from pendulum_expert import PendulumExpert
from sb3_slgail import SACGAIL, SLGAIL, RecurrentSAC
from sb3_slgail.common.sac_base import SACBase
from sb3_slgail.demonstrations import collect_demonstrations

SMALL = dict(buffer_size=1000, learning_starts=50, batch_size=32, seed=0, device="cpu")
LEARNING_STARTS = SMALL["learning_starts"]


@pytest.fixture(scope="module")
def demos():
    return collect_demonstrations(PendulumExpert(), "Pendulum-v1", n_episodes=1, seed=0)


def _build(algo, demos, **kwargs):
    flat = dict(policy_kwargs=dict(net_arch=[16]))
    recurrent = dict(sequence_length=8, policy_kwargs=dict(net_arch=[16], lstm_hidden_size=16))
    gail = dict(demonstrations=demos, disc_batch_size=32)
    if algo == "sac":
        return SACBase("MlpPolicy", "Pendulum-v1", **flat, **SMALL, **kwargs)
    if algo == "sac_gail":
        return SACGAIL("MlpPolicy", "Pendulum-v1", **gail, **flat, **SMALL, **kwargs)
    if algo == "recurrent_sac":
        return RecurrentSAC("MlpLstmPolicy", "Pendulum-v1", **recurrent, **SMALL, **kwargs)
    return SLGAIL("MlpLstmPolicy", "Pendulum-v1", **gail, **recurrent, **SMALL, **kwargs)


def _vector(parameters):
    return th.cat([p.detach().flatten().clone() for p in parameters])


def _snapshot(model):
    return {"actor": _vector(model.actor.parameters()), "critic": _vector(model.critic.parameters()),
            "log_ent_coef": model.log_ent_coef.detach().clone()}


ALGOS = ["sac", "sac_gail", "recurrent_sac", "slgail"]


@pytest.mark.parametrize("algo", ALGOS)
def test_the_actor_and_alpha_wait_for_the_critic(demos, algo):
    model = _build(algo, demos, critic_warmup_steps=20)
    start = _snapshot(model)
    model.learn(LEARNING_STARTS + 20)  # SB3 trains after every step past learning_starts: 20 gradient steps
    assert model._n_updates == 20
    warmed = _snapshot(model)
    assert not th.equal(warmed["critic"], start["critic"])
    assert th.equal(warmed["actor"], start["actor"])
    assert th.equal(warmed["log_ent_coef"], start["log_ent_coef"])

    model.learn(5, reset_num_timesteps=False)
    moved = _snapshot(model)
    assert not th.equal(moved["actor"], warmed["actor"])
    assert not th.equal(moved["log_ent_coef"], warmed["log_ent_coef"])


@pytest.mark.parametrize("algo", ["sac", "slgail"])
def test_without_a_warmup_the_actor_moves_from_the_first_step(demos, algo):
    model = _build(algo, demos)
    start = _snapshot(model)
    model.learn(LEARNING_STARTS + 1)
    assert model._n_updates == 1
    assert not th.equal(_snapshot(model)["actor"], start["actor"])


@pytest.mark.parametrize("algo", ["sac", "recurrent_sac"])
def test_a_resumed_warmup_counts_on_from_the_saved_updates(demos, algo, tmp_path):
    model = _build(algo, demos, critic_warmup_steps=30)
    start = _snapshot(model)
    model.learn(LEARNING_STARTS + 20)
    model.save(tmp_path / "model")
    loaded = type(model).load(tmp_path / "model", env=model.get_env(), device="cpu")
    assert loaded.critic_warmup_steps == 30 and loaded._n_updates == 20
    loaded.set_logger(model.logger)
    loaded.replay_buffer = model.replay_buffer
    loaded.learn(10, reset_num_timesteps=False)  # updates 20 … 29: still warming up
    assert loaded._n_updates == 30
    assert th.equal(_snapshot(loaded)["actor"], start["actor"])
    loaded.learn(1, reset_num_timesteps=False)
    assert not th.equal(_snapshot(loaded)["actor"], start["actor"])


def test_a_gail_discriminator_trains_during_the_warmup(demos):
    model = _build("slgail", demos, critic_warmup_steps=20)
    before = _vector(model.adversarial.reward_net.parameters())
    model.learn(LEARNING_STARTS + 20)
    assert not th.equal(_vector(model.adversarial.reward_net.parameters()), before)
