"""FreezeParametersCallback: the named parts of the policy stay as they are, the rest learns, on a resume too."""

import pytest
import torch as th
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.env_util import make_vec_env

from pendulum_expert import PendulumExpert
from sb3_slgail import SLGAIL, RecurrentSAC
from sb3_slgail.callbacks import BehaviorCloningCallback, FreezeParametersCallback
from sb3_slgail.demonstrations import collect_demonstrations


def _model(**kwargs):
    return RecurrentSAC("MlpLstmPolicy", make_vec_env("Pendulum-v1", n_envs=1, seed=1), seed=1, buffer_size=1000,
                        learning_starts=50, batch_size=8, sequence_length=4,
                        policy_kwargs=dict(net_arch=[16], lstm_hidden_size=8), **kwargs)


def _vector(module):
    return th.cat([p.detach().flatten().clone() for p in module.parameters()])


def test_the_frozen_lstm_stays_and_the_head_and_critic_learn():
    model = _model()
    lstm, head, critic = _vector(model.actor.lstm), _vector(model.actor.mu), _vector(model.critic)
    callback = FreezeParametersCallback(["actor.lstm"], verbose=0)
    model.learn(150, callback=callback)
    assert callback.n_frozen == sum(p.numel() for p in model.actor.lstm.parameters())
    assert th.equal(lstm, _vector(model.actor.lstm))
    assert not th.allclose(head, _vector(model.actor.mu))
    assert not th.allclose(critic, _vector(model.critic))


def test_the_parameters_are_trainable_again_after_the_training():
    """No hidden state is left on the model: a later learn() without the callback trains the LSTM, and a part that
    was frozen by the user before stays frozen."""
    model = _model()
    model.actor.mu.bias.requires_grad_(False)
    model.learn(100, callback=FreezeParametersCallback(["actor.lstm", "actor.mu"], verbose=0))
    assert all(p.requires_grad for p in model.actor.lstm.parameters()) and model.actor.mu.weight.requires_grad
    assert not model.actor.mu.bias.requires_grad
    lstm = _vector(model.actor.lstm)
    model.learn(100, reset_num_timesteps=False)
    assert not th.allclose(lstm, _vector(model.actor.lstm))


def test_without_the_callback_the_lstm_learns():
    """The control of the test above: the same training moves the LSTM."""
    model = _model()
    lstm = _vector(model.actor.lstm)
    model.learn(150)
    assert not th.allclose(lstm, _vector(model.actor.lstm))


def test_a_loaded_model_resumed_with_the_callback_stays_frozen(tmp_path):
    model = _model()
    model.learn(100, callback=FreezeParametersCallback(["actor.lstm"], verbose=0))
    model.save(tmp_path / "model")
    loaded = RecurrentSAC.load(tmp_path / "model", env=model.get_env())
    assert all(p.requires_grad for p in loaded.actor.lstm.parameters())  # requires_grad is not saved
    lstm = _vector(loaded.actor.lstm)
    loaded.learn(100, callback=FreezeParametersCallback(["actor.lstm"], verbose=0), reset_num_timesteps=False)
    assert th.equal(lstm, _vector(loaded.actor.lstm))


class _Snapshot(BaseCallback):
    def _on_training_start(self):
        self.lstm = _vector(self.model.actor.lstm)

    def _on_step(self):
        return True


def test_listed_after_behaviour_cloning_it_holds_the_cloned_lstm():
    demos = collect_demonstrations(PendulumExpert(), "Pendulum-v1", n_episodes=3, seed=0)
    model = SLGAIL("MlpLstmPolicy", make_vec_env("Pendulum-v1", n_envs=1, seed=1), demonstrations=demos, seed=1,
                   buffer_size=1000, learning_starts=50, batch_size=8, sequence_length=4,
                   policy_kwargs=dict(net_arch=[16], lstm_hidden_size=8))
    initial = _vector(model.actor.lstm)
    snapshot = _Snapshot()
    model.learn(150, callback=CallbackList([BehaviorCloningCallback(epochs=3, verbose=0),
                                            FreezeParametersCallback(["actor.lstm"], verbose=0), snapshot]))
    assert not th.allclose(initial, snapshot.lstm)  # the cloning trained it
    assert th.equal(snapshot.lstm, _vector(model.actor.lstm))  # and SL-GAIL did not


def test_overlapping_paths_count_each_parameter_once():
    model = _model()
    callback = FreezeParametersCallback(["actor.lstm", "actor.latent_pi", "actor.lstm.weight_ih_l0"], verbose=0)
    model.learn(60, callback=callback)
    assert callback.n_frozen == sum(p.numel() for m in (model.actor.lstm, model.actor.latent_pi) for p in m.parameters())


def test_freezing_everything_an_optimizer_trains_is_refused_and_undone():
    model = _model()
    with pytest.raises(ValueError, match=r"optimizer of 'actor' nothing to train"):
        model.learn(60, callback=FreezeParametersCallback(["actor"], verbose=0))
    assert all(p.requires_grad for p in model.policy.parameters())


def test_a_single_parameter_can_be_frozen():
    model = _model()
    bias = model.actor.mu.bias.detach().clone()
    model.learn(150, callback=FreezeParametersCallback(["actor.mu.bias"], verbose=0))
    assert th.equal(bias, model.actor.mu.bias.detach())


@pytest.mark.parametrize("modules, match", [
    (["actor.lstmm"], r"'actor.lstmm'.*'actor' has no 'lstmm'.*'lstm'"),
    (["critic.nothing.here"], r"'critic' has no 'nothing'"),
    (["actor.lstm_hidden_size"], r"not a module or parameter"),
])
def test_a_wrong_path_is_named_before_any_training(modules, match):
    model = _model()
    with pytest.raises(ValueError, match=match):
        model.learn(10, callback=FreezeParametersCallback(modules, verbose=0))
    assert model.num_timesteps == 0


@pytest.mark.parametrize("modules", ["actor.lstm", [], [""], [3]])
def test_modules_must_be_a_list_of_paths(modules):
    with pytest.raises(ValueError, match="non-empty list of attribute paths"):
        FreezeParametersCallback(modules)
