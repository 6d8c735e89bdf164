"""Behaviour cloning (sb3_slgail.behavior_cloning, BehaviorCloningCallback): it imitates, and fails clearly."""

import numpy as np
import pytest
import torch as th
from imitation.data.types import Trajectory
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import VecNormalize

from pendulum_expert import PendulumExpert
from sb3_slgail import SACGAIL, SLGAIL, RecurrentSAC
from sb3_slgail.behavior_cloning import clone_behavior
from sb3_slgail.callbacks import BehaviorCloningCallback
from sb3_slgail.common.sac_base import SACBase
from sb3_slgail.demonstrations import DemonstrationError, collect_demonstrations

RANDOM_RETURN = -1160.0


@pytest.fixture(scope="module")
def demos():
    return collect_demonstrations(PendulumExpert(), "Pendulum-v1", n_episodes=10, seed=0)


def _recurrent(env=None, **kwargs):
    env = env if env is not None else make_vec_env("Pendulum-v1", n_envs=1, seed=1)
    return RecurrentSAC("MlpLstmPolicy", env, seed=1, buffer_size=1000,
                        policy_kwargs=dict(net_arch=[64, 64], lstm_hidden_size=32), **kwargs)


def _actor_vector(model):
    return th.cat([p.detach().flatten().clone() for p in model.actor.parameters()])


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["recurrent", "feed-forward"])
def test_cloned_actor_swings_the_pendulum_up_like_the_expert(kind):
    # the swing-up is bang-bang energy pumping: 10 episodes clone to about a third of the expert, 40 to all of it
    demos = collect_demonstrations(PendulumExpert(), "Pendulum-v1", n_episodes=40, seed=0)
    expert_return = float(np.mean([t.rews.sum() for t in demos]))
    env = make_vec_env("Pendulum-v1", n_envs=1, seed=1)
    if kind == "recurrent":
        model, epochs, lr = _recurrent(env), 200, 3e-3
    else:
        model, epochs, lr = SACBase("MlpPolicy", env, seed=1, buffer_size=1000, policy_kwargs=dict(net_arch=[64, 64])), 100, 1e-3
    before = evaluate_policy(model, make_vec_env("Pendulum-v1", n_envs=1, seed=100), n_eval_episodes=5)[0]
    result = clone_behavior(model, demos, epochs=epochs, learning_rate=lr)
    after = evaluate_policy(model, make_vec_env("Pendulum-v1", n_envs=1, seed=100), n_eval_episodes=5)[0]
    assert result.n_train_episodes == 36 and result.n_validation_episodes == 4
    assert len(result.train_loss) == len(result.validation_loss) == epochs
    assert result.validation_loss[-1] < 0.5 * result.validation_loss[0]
    gap = (after - RANDOM_RETURN) / (expert_return - RANDOM_RETURN)
    assert gap >= 0.8, (before, after, expert_return)


def test_normalisation_statistics_take_the_demonstrations_observations(demos):
    env = VecNormalize(make_vec_env("Pendulum-v1", n_envs=1, seed=1), norm_obs=True, norm_reward=False)
    model = _recurrent(env)
    clone_behavior(model, demos, epochs=1)
    all_obs = np.concatenate([t.obs for t in demos])
    # fresh statistics (count ~1e-4) updated with every demonstration observation
    np.testing.assert_allclose(env.obs_rms.mean, all_obs.mean(axis=0), atol=1e-3)
    np.testing.assert_allclose(env.obs_rms.var, all_obs.var(axis=0), rtol=1e-2)
    env2 = VecNormalize(make_vec_env("Pendulum-v1", n_envs=1, seed=1), norm_obs=True, norm_reward=False)
    clone_behavior(_recurrent(env2), demos, epochs=1, update_normalization=False)
    np.testing.assert_allclose(env2.obs_rms.mean, 0.0)


def test_the_statistics_are_frozen_after_cloning_and_stay_frozen_in_training(demos, tmp_path):
    env = VecNormalize(make_vec_env("Pendulum-v1", n_envs=1, seed=1), norm_obs=True, norm_reward=False)
    model = _recurrent(env, learning_starts=20)
    clone_behavior(model, demos, epochs=1)
    assert env.training is False
    mean, var = env.obs_rms.mean.copy(), env.obs_rms.var.copy()
    model.learn(60)  # SB3's random actions, then SAC: none of it enters the statistics
    np.testing.assert_array_equal(env.obs_rms.mean, mean)
    np.testing.assert_array_equal(env.obs_rms.var, var)
    env.save(tmp_path / "vecnormalize.pkl")  # a resumed run loads them frozen
    assert VecNormalize.load(tmp_path / "vecnormalize.pkl", make_vec_env("Pendulum-v1", n_envs=1)).training is False

    running = VecNormalize(make_vec_env("Pendulum-v1", n_envs=1, seed=1), norm_obs=True, norm_reward=False)
    model = _recurrent(running, learning_starts=20)
    clone_behavior(model, demos, epochs=1, freeze_normalization=False)
    mean = running.obs_rms.mean.copy()
    model.learn(60)
    assert running.training is True and not np.array_equal(running.obs_rms.mean, mean)


def test_recurrent_batches_of_unequal_episodes_ignore_the_padding(demos):
    short = [Trajectory(obs=t.obs[:51], acts=t.acts[:50], infos=None, terminal=False) for t in demos[:3]]
    model = _recurrent()
    result = clone_behavior(model, list(demos[:3]) + short, epochs=2, validation_share=0.0, seed=0)
    assert result.validation_loss == [] and result.n_train_episodes == 6
    assert all(np.isfinite(result.train_loss))


def test_bad_arguments_and_demonstrations_are_named(demos):
    model = _recurrent()
    for kwargs, word in [(dict(epochs=0), "epochs"), (dict(epochs=True), "epochs"), (dict(batch_size=0), "batch_size"),
                         (dict(learning_rate=float("nan")), "learning_rate"), (dict(validation_share=1.0), "validation_share"),
                         (dict(fit_log_std=1), "fit_log_std"), (dict(fit_log_std="yes"), "fit_log_std"),
                         (dict(freeze_normalization=None), "freeze_normalization")]:
        with pytest.raises(ValueError, match=word):
            clone_behavior(model, demos, **kwargs)
    with pytest.raises(ValueError, match="SAC-family"):
        clone_behavior(PPO("MlpPolicy", "Pendulum-v1", n_steps=64), demos)
    wrong = [Trajectory(obs=np.zeros((11, 4), np.float32), acts=np.zeros((10, 1), np.float32), infos=None, terminal=True)]
    with pytest.raises(DemonstrationError, match="shape"):
        clone_behavior(model, wrong)
    nan = [Trajectory(obs=np.full((11, 3), np.nan, np.float32), acts=np.zeros((10, 1), np.float32), infos=None,
                      terminal=True)]
    with pytest.raises(DemonstrationError, match="NaN"):
        clone_behavior(model, nan)


def _dist_on_demos(model, demos):
    """The actor's pre-squash mean and std on every demonstration step, and the expert's pre-squash action."""
    means, stds, targets = [], [], []
    for t in demos:
        obs = th.as_tensor(np.asarray(t.obs[:-1], dtype=np.float32))
        with th.no_grad():
            if isinstance(model, RecurrentSAC):
                mean, log_std, _ = model.actor.get_action_dist_params(obs[None], model.policy.initial_state(1).actor)
                mean, log_std = mean[0], log_std[0]
            else:
                mean, log_std, _ = model.actor.get_action_dist_params(obs)
        means.append(mean.numpy()), stds.append(log_std.exp().numpy())
        targets.append(np.arctanh(np.clip(model.policy.scale_action(t.acts), -0.995, 0.995)))
    return np.concatenate(means), np.concatenate(stds), np.concatenate(targets)


def _smooth_demos(n_episodes=10, n_steps=100):
    """Episodes of a smooth expert (an action that is a smooth function of the observation), which clones well."""
    rng = np.random.default_rng(0)
    episodes = []
    for _ in range(n_episodes):
        obs = rng.uniform([-1.0, -1.0, -8.0], [1.0, 1.0, 8.0], size=(n_steps + 1, 3)).astype(np.float32)
        acts = (1.5 * np.tanh(obs[:-1, :1] + 0.1 * obs[:-1, 2:])).astype(np.float32)
        episodes.append(Trajectory(obs=obs, acts=acts, infos=None, terminal=True))
    return episodes


@pytest.mark.parametrize("kind", ["recurrent", "feed-forward"])
def test_log_std_head_is_fitted_to_the_cloning_error_and_the_mean_is_untouched(kind):
    demos = _smooth_demos()
    def build():
        if kind == "recurrent":
            return _recurrent()
        return SACBase("MlpPolicy", make_vec_env("Pendulum-v1", n_envs=1, seed=1), seed=1, buffer_size=1000,
                       policy_kwargs=dict(net_arch=[64, 64]))

    plain, fitted = build(), build()
    head_before = th.cat([p.detach().flatten().clone() for p in fitted.actor.log_std.parameters()])
    none = clone_behavior(plain, demos, epochs=30, learning_rate=3e-3, validation_share=0.0, fit_log_std=False)
    result = clone_behavior(fitted, demos, epochs=30, learning_rate=3e-3, validation_share=0.0)
    assert none.action_std is None and len(result.action_std) == 1
    assert result.train_loss == none.train_loss  # the mean's fit is the same, step for step
    mean_plain, std_plain, _ = _dist_on_demos(plain, demos)
    mean, std, target = _dist_on_demos(fitted, demos)
    np.testing.assert_array_equal(mean, mean_plain)
    assert not th.equal(head_before, th.cat([p.detach().flatten() for p in fitted.actor.log_std.parameters()]))
    residual = float(np.sqrt(np.mean((target - mean) ** 2)))
    assert np.median(std_plain) > 0.5
    # the untouched head's σ is about 1; the fitted one is the cloning error's RMS, the same in every state
    assert residual < 0.2
    np.testing.assert_allclose(std, residual, rtol=1e-4)
    np.testing.assert_allclose(result.action_std, [residual], rtol=1e-4)


def test_callback_clones_a_fresh_training_and_leaves_a_resumed_one(demos):
    env = make_vec_env("Pendulum-v1", n_envs=1, seed=1)
    model = SLGAIL("MlpLstmPolicy", env, demonstrations=demos, seed=1, buffer_size=1000, learning_starts=50,
                   policy_kwargs=dict(net_arch=[16], lstm_hidden_size=8))
    untouched = _actor_vector(model)
    callback = BehaviorCloningCallback(epochs=3, verbose=0)  # the model's own demonstrations
    model.learn(10, callback=callback)
    assert callback.result is not None and len(callback.result.train_loss) == 3
    cloned = _actor_vector(model)
    assert not th.allclose(untouched, cloned)
    resumed = BehaviorCloningCallback(epochs=3, verbose=0)
    model.learn(10, callback=resumed, reset_num_timesteps=False)  # before learning_starts: no SAC update either
    assert resumed.result is None and th.allclose(cloned, _actor_vector(model))


def test_callback_without_demonstrations_is_refused():
    with pytest.raises(ValueError, match="demonstrations"):
        _recurrent().learn(10, callback=BehaviorCloningCallback(epochs=1, verbose=0))


def test_feed_forward_gail_generator_is_cloned_too(demos):
    model = SACGAIL("MlpPolicy", make_vec_env("Pendulum-v1", n_envs=1, seed=1), demonstrations=demos, seed=1,
                    buffer_size=1000, policy_kwargs=dict(net_arch=[16, 16]))
    result = clone_behavior(model, demos, epochs=3)
    assert result.train_loss[-1] < result.train_loss[0]


def _demo_error(model, demos):
    """Mean squared error of the deterministic actor on every demonstration step (episodes from the zero state)."""
    errors = []
    for t in demos:
        actions, state = [], None
        starts = np.ones(1, dtype=bool)
        for obs in t.obs[:-1]:
            action, state = model.predict(obs[None], state=state, episode_start=starts, deterministic=True)
            starts = np.zeros(1, dtype=bool)
            actions.append(model.policy.scale_action(action[0]))
        errors.append(np.mean((np.array(actions) - model.policy.scale_action(t.acts)) ** 2))
    return float(np.mean(errors))


@pytest.mark.slow
def test_bc_term_keeps_a_cloned_generator_near_the_expert(demos):
    """A cloned SL-GAIL generator drifts from the expert once SAC's updates start with an untrained critic; the
    behaviour-cloning term (``bc_weight``) holds it there."""
    errors = {}
    for weight in (0.0, 1.0):
        model = SLGAIL("MlpLstmPolicy", make_vec_env("Pendulum-v1", n_envs=1, seed=1), demonstrations=demos, seed=1,
                       buffer_size=5000, learning_starts=200, bc_weight=weight,
                       policy_kwargs=dict(net_arch=[64, 64], lstm_hidden_size=32))
        model.learn(1200, callback=BehaviorCloningCallback(epochs=100, learning_rate=3e-3, verbose=0))
        errors[weight] = _demo_error(model, demos)
    assert errors[1.0] < 0.5 * errors[0.0], errors
