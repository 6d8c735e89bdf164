"""The general task distribution: reachable references, seeded draws, held-out seeds and starts refused."""

import gymnasium as gym
import numpy as np
import pytest

from phantom_omni import DFENV_ID, PhantomOmniTrackingEnv, RandomTasks
from phantom_omni import dynamics as dyn
from phantom_omni.controllers import ComputedTorqueController
from phantom_omni.references import TimeScaledReference, make_reference
from phantom_omni.tasks import (
    HELD_OUT_REFERENCE_SEEDS,
    HELD_OUT_START_RADIUS,
    HELD_OUT_STARTS,
    PAPER_PEAK_SPEED,
    TASK_WORKSPACE,
    WORKING_RANGE,
    HeldOutError,
    TaskDistribution,
    task_reference,
)


def _draws(n, seed=0, **kwargs):
    rng = np.random.default_rng(seed)
    dist = TaskDistribution(**kwargs)
    return [dist.sample(rng) for _ in range(n)]


# ------------------------------------------------------------------------------------- held out


def test_held_out_sets_are_large_enough():
    assert len(set(HELD_OUT_REFERENCE_SEEDS)) >= 10 and len(set(HELD_OUT_STARTS)) >= 5


@pytest.mark.parametrize("seed", HELD_OUT_REFERENCE_SEEDS)
def test_sampler_refuses_held_out_reference_seeds(seed):
    with pytest.raises(HeldOutError, match="held out"):
        TaskDistribution().reference(seed)
    with pytest.raises(HeldOutError, match=str(seed)):
        TaskDistribution(reference_seeds=[100, seed, 101])
    task_reference(seed)  # the evaluation builds it with the neutral builder


@pytest.mark.parametrize("start", HELD_OUT_STARTS)
def test_sampler_refuses_held_out_starts(start):
    dist = TaskDistribution()
    with pytest.raises(HeldOutError, match="held-out start"):
        dist.check_start(start)
    with pytest.raises(HeldOutError):
        dist.check_start(np.add(start, 0.9 * HELD_OUT_START_RADIUS))


class _RiggedGenerator:
    """A generator whose integer draws are held-out seeds first: the sampler must skip them."""

    def __init__(self, first):
        self.first = list(first)
        self.rng = np.random.default_rng(0)

    def integers(self, *args, **kwargs):
        return self.first.pop(0) if self.first else self.rng.integers(*args, **kwargs)


def test_draws_skip_held_out_seeds_even_when_the_generator_produces_them():
    rigged = _RiggedGenerator(HELD_OUT_REFERENCE_SEEDS)
    seed = TaskDistribution().draw_reference_seed(rigged)
    assert seed not in HELD_OUT_REFERENCE_SEEDS and not rigged.first
    pool = TaskDistribution(reference_seeds=[12, 13])
    assert {pool.draw_reference_seed(np.random.default_rng(s)) for s in range(50)} == {12, 13}


def test_training_draws_never_produce_a_held_out_seed_or_start():
    # A small pool right next to the held-out seeds makes collisions likely if refusal failed.
    with pytest.raises(HeldOutError):
        TaskDistribution(reference_seeds=range(30))
    dist = TaskDistribution(reference_seeds=range(12, 30), near_start_share=0.5)
    rng = np.random.default_rng(0)
    held = np.array(HELD_OUT_STARTS)
    for _ in range(3000):
        options, task = dist.sample(rng)
        assert task["reference_seed"] not in HELD_OUT_REFERENCE_SEEDS
        distance = np.abs(held - np.asarray(options["initial_theta"])).max(axis=1).min()
        assert distance > HELD_OUT_START_RADIUS
    # Far starts are drawn right up to the held-out neighbourhoods (the box contains them all).
    low, high = np.array(WORKING_RANGE).T
    assert np.all((held >= low) & (held <= high))


# ------------------------------------------------------------------------------------- reachable


def test_every_drawn_reference_stays_in_the_workspace():
    """IK of every sample of 60 s of 400 drawn references is exact (no projection), inside the joint
    limits and continuous (no wrap of the base angle)."""
    rng = np.random.default_rng(3)
    dist = TaskDistribution(protocol_share=0.0)
    t = np.arange(0.0, 60.0, 0.02)
    peaks = []
    for _ in range(400):
        options, _ = dist.sample(rng)
        pos, vel, _ = options["reference"].evaluate(options["reference_time"] + t)
        radius = np.linalg.norm(pos, axis=1)
        assert TASK_WORKSPACE[0] <= radius.min() and radius.max() <= TASK_WORKSPACE[1]
        theta = dyn.inverse_kinematics(pos)
        np.testing.assert_allclose(dyn.forward_kinematics(theta), pos, atol=1e-12)
        assert np.all(np.abs(theta) < np.pi - 0.3)
        assert np.abs(np.diff(theta, axis=0)).max() < 0.2  # continuous at 50 Hz
        peaks.append(np.linalg.norm(vel, axis=1).max())
    peaks = np.array(peaks) / PAPER_PEAK_SPEED
    assert peaks.max() >= 2.0 and peaks.min() < 0.5  # speeds from slow to beyond twice the paper curve's
    assert 0.03 < np.mean(peaks >= 2.0)


def test_computed_torque_tracks_drawn_references_from_far_starts():
    env = RandomTasks(gym.make(DFENV_ID, max_episode_steps=600), protocol_share=0.0, near_start_share=0.0,
                      disturbance_share=0.0)
    controller = ComputedTorqueController.for_env(env)
    for seed in range(4):
        obs, _ = env.reset(seed=seed)
        assert env.task["kind"] == "far"
        errors, state = [], None
        for k in range(600):
            action, state = controller.predict(obs, state, np.array([k == 0]))
            obs, *_, info = env.step(action)
            errors.append(np.abs(info["tracking_error"]))
        errors = np.array(errors)
        assert errors[:5].max() > 0.02  # it did start far away
        assert errors[300:].mean(axis=0).max() < 1e-3  # and then tracks within a millimetre


# ------------------------------------------------------------------------------------- the distribution


def test_shares_kinds_and_starts():
    draws = _draws(2000, protocol_share=0.1, near_start_share=0.3, disturbance_share=0.3)
    kinds = np.array([task["kind"] for _, task in draws])
    disturbed = np.array([task["disturbed"] for _, task in draws])
    assert 0.08 < np.mean(kinds == "protocol") < 0.12
    assert 0.25 < np.mean(kinds[kinds != "protocol"] == "near") < 0.35
    assert 0.27 < disturbed.mean() < 0.33
    for options, task in draws:
        assert options["disturbance_probability"] == (0.2 if task["disturbed"] else 0.0)
    far = np.array([options["initial_theta"] for options, task in draws if task["kind"] == "far"])
    low, high = np.array(WORKING_RANGE).T
    assert np.all((far >= low) & (far <= high))
    assert np.all(far.min(axis=0) < low + 0.1) and np.all(far.max(axis=0) > high - 0.1)  # the whole range
    families = {type(options["reference"].base).__name__ for options, task in draws if task["kind"] != "protocol"}
    assert families == {"SumOfSinesReference", "FigureEightReference"}


def test_random_tasks_are_reproducible_with_a_seed():
    def run(seed):
        env = RandomTasks(gym.make(DFENV_ID, max_episode_steps=30), disturbance_share=0.5)
        out = []
        obs, _ = env.reset(seed=seed)
        for _ in range(4):
            for _ in range(30):
                obs, _, _, truncated, info = env.step(np.full(3, 0.5))
            out.append((obs.copy(), info["disturbance"].copy(), dict(env.task)))
            obs, _ = env.reset()
        return out

    a, b, c = run(5), run(5), run(6)
    for (obs_a, d_a, task_a), (obs_b, d_b, task_b) in zip(a, b):
        np.testing.assert_array_equal(obs_a, obs_b)
        np.testing.assert_array_equal(d_a, d_b)
        assert task_a == task_b
    assert [t["reference_seed"] for *_, t in a] != [t["reference_seed"] for *_, t in c]


def test_random_tasks_keep_the_paper_observation_and_start_at_rest():
    env = RandomTasks(gym.make(DFENV_ID))
    assert env.observation_space == PhantomOmniTrackingEnv().observation_space
    for seed in range(20):
        obs, _ = env.reset(seed=seed)
        assert obs.shape == (24,) and np.all(obs[3:6] == 0.0)


def test_disturbance_share_overrides_the_wrapped_env():
    env = RandomTasks(gym.make("PhantomOmniTrackingDisturbed-v0"), disturbance_share=0.0)
    env.reset(seed=0)
    assert not any(np.any(env.step(np.zeros(3))[4]["disturbance"]) for _ in range(300))


@pytest.mark.parametrize(
    "kwargs, message",
    [({"protocol_share": 1.5}, "protocol_share"), ({"disturbance_share": -0.1}, "disturbance_share"),
     ({"near_start_noise": -1.0}, "near_start_noise"), ({"reference_seeds": []}, "reference_seeds"),
     ({"reference_seeds": [2**31]}, "reference seed"), ({"shares": 0.1}, "shares")],
)
def test_bad_distribution_arguments_raise(kwargs, message):
    with pytest.raises(ValueError, match=message):
        RandomTasks(gym.make(DFENV_ID), **kwargs)


def test_task_reference_is_a_function_of_its_seed():
    t = np.linspace(0, 20, 200)
    np.testing.assert_array_equal(task_reference(42).position(t), task_reference(42).position(t))
    assert not np.allclose(task_reference(42).position(t), task_reference(43).position(t))
    for bad in (-1, 1.5, True, "3"):
        with pytest.raises(ValueError, match="reference seed"):
            task_reference(bad)


def test_time_scaled_reference():
    base = make_reference("paper")
    fast = TimeScaledReference(base, 2.0)
    t = np.linspace(0, 10, 101)
    pos, vel, acc = fast.evaluate(t)
    p0, v0, a0 = base.evaluate(2.0 * t)
    np.testing.assert_allclose(pos, p0)
    np.testing.assert_allclose(vel, 2.0 * v0)
    np.testing.assert_allclose(acc, 4.0 * a0)
    assert fast.period == pytest.approx(np.pi)
    with pytest.raises(ValueError, match="speed"):
        TimeScaledReference(base, 0.0)


def test_general_zoo_variant_trains_on_the_distribution():
    import yaml
    from rl_zoo3.utils import get_wrapper_class

    from sb3_slgail.zoo import ZOO_CONFIGS

    config = ZOO_CONFIGS / "general" / "sac.yml"
    entries = yaml.safe_load(config.read_text())
    for env_id in (DFENV_ID, "PhantomOmniTrackingDisturbed-v0"):
        entry = entries[env_id]
        env = get_wrapper_class(entry)(gym.make(env_id, **entry["env_kwargs"]))
        assert isinstance(env, RandomTasks) and env.spec.max_episode_steps == 500
        env.reset(seed=0)
        assert env.task is not None
