"""The gym env follows the paper's plant and MDP (SPEC §2–3) exactly, and rejects bad input clearly."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from phantom_omni import DENV_ID, DFENV_ID, PhantomOmniTrackingEnv
from phantom_omni import dynamics as dyn
from phantom_omni.env import OBSERVATION_LABELS, RESET_OPTIONS
from phantom_omni.references import make_reference
from phantom_omni.rewards import REWARD_FUNCTIONS


@pytest.mark.parametrize(
    "code",
    [
        "import gymnasium as gym; e = gym.make('phantom_omni:PhantomOmniTrackingDisturbed-v0')",
        "import gymnasium as gym, phantom_omni; e = gym.make('PhantomOmniTrackingDisturbed-v0')",
    ],
    ids=["module-prefix", "import"],
)
def test_registered_in_a_fresh_interpreter(code):
    """gymnasium 1.x has no plugin entry points: ``phantom_omni:`` in the id, or the import, registers."""
    import subprocess
    import sys

    code += "; print(e.unwrapped.disturbance_probability)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "0.2"


@pytest.mark.parametrize("env_id", [DFENV_ID, DENV_ID])
def test_checkers_pass(env_id):
    env = gym.make(env_id)
    gym_check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(env.unwrapped, warn=False)


def test_spaces_and_initial_observation():
    env = PhantomOmniTrackingEnv()
    assert env.action_space.shape == (3,) and env.action_space.high.tolist() == [5.0] * 3
    assert env.observation_space.shape == (24,) and len(OBSERVATION_LABELS) == 24
    obs, info = env.reset(seed=0)
    np.testing.assert_allclose(obs[0:3], [0.3, 0.3, 0.8], rtol=1e-6)
    np.testing.assert_array_equal(obs[3:6], 0.0)
    x0 = dyn.forward_kinematics(np.array([0.3, 0.3, 0.8]))
    np.testing.assert_allclose(obs[6:9], x0, rtol=1e-6)
    np.testing.assert_allclose(obs[12:15], [0.12, 0.22, 0.0], atol=1e-7)  # x_d(0) of Eq. 25
    np.testing.assert_allclose(obs[15:18], [0.1, 0.0, 0.1], atol=1e-7)
    np.testing.assert_allclose(obs[18:21], x0 - [0.12, 0.22, 0.0], atol=1e-6)
    np.testing.assert_allclose(info["tracking_error"], obs[18:21], atol=1e-6)


def test_truncates_exactly_at_3000_steps_and_never_terminates():
    env = gym.make(DFENV_ID)
    assert isinstance(env, gym.wrappers.TimeLimit) and env.spec.max_episode_steps == 3000
    env.reset(seed=0)
    for k in range(1, 3001):
        _, _, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
        assert not terminated
        assert truncated == (k == 3000)
    assert info["time"] == pytest.approx(30.0)


@pytest.mark.parametrize("env_id", [DFENV_ID, DENV_ID])
def test_time_limit_follows_gym_make(env_id):
    env = gym.make(env_id, max_episode_steps=70)
    assert env.spec.max_episode_steps == 70
    env.reset(seed=0)
    assert [env.step(np.zeros(3))[3] for _ in range(70)] == [False] * 69 + [True]


@pytest.mark.parametrize("bad", [0, -5, 2.5, 500.0, "500", True])
def test_bad_time_limits_are_rejected_wherever_they_come_in(bad):
    from stable_baselines3.common.env_util import make_vec_env

    # gymnasium 1.x's TimeLimit names the argument itself (ValueError / TypeError); a bool, which it would take
    # as 1, is refused by the registered specs' check.
    with pytest.raises((ValueError, TypeError), match="max_episode_steps"):
        gym.make(DFENV_ID, max_episode_steps=bad)
    with pytest.raises((ValueError, TypeError), match="max_episode_steps"):
        make_vec_env(DENV_ID, env_kwargs={"max_episode_steps": bad})  # rl-zoo's env_kwargs path
    with pytest.raises(TypeError, match="max_episode_steps"):
        PhantomOmniTrackingEnv(max_episode_steps=500)  # not a constructor argument: the time limit is a wrapper


def _episode(env, seed, n=3000, action_seed=0, options=None):
    rng = np.random.default_rng(action_seed)
    obs, _ = env.reset(seed=seed, options=options)
    out = [obs]
    dist = []
    for _ in range(n):
        obs, _, _, _, info = env.step(rng.uniform(-5, 5, 3))
        out.append(obs)
        dist.append(np.any(info["disturbance"] != 0))
    return np.array(out), np.array(dist)


def test_same_seed_same_episode_different_seed_different_disturbance():
    env = gym.make(DENV_ID)
    a, da = _episode(env, 3, 500)
    b, db = _episode(env, 3, 500)
    c, dc = _episode(env, 4, 500)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(da, db)
    assert not np.array_equal(da, dc)


def test_disturbance_fires_on_twenty_percent_of_steps():
    env = gym.make(DENV_ID)
    rates = []
    for seed in range(3):
        env.reset(seed=seed)
        fired = 0
        for k in range(3000):
            _, _, _, _, info = env.step(np.zeros(3))
            t = k * 0.01
            if np.any(info["disturbance"] != 0):
                fired += 1
                np.testing.assert_allclose(info["disturbance"], 5 * np.array([np.sin(t), np.cos(t), np.sin(t)]))
        rates.append(fired / 3000)
    assert all(0.18 <= r <= 0.22 for r in rates), rates
    env = gym.make(DFENV_ID)
    env.reset(seed=0)
    assert all(not np.any(env.step(np.zeros(3))[4]["disturbance"]) for _ in range(200))


def test_torque_and_joint_saturation():
    env = PhantomOmniTrackingEnv()
    env.reset(seed=0)
    for _ in range(300):
        obs, _, _, _, info = env.step(np.array([100.0, -100.0, 7.0]))
        np.testing.assert_array_equal(info["torque"], [5.0, -5.0, 5.0])
        assert np.all(np.abs(obs[0:3]) <= np.pi + 1e-6)
    theta, _ = env.state
    assert np.isclose(np.abs(theta), np.pi).any()  # it did hit a stop


@pytest.mark.parametrize("policy", ["random", "bang_bang"])
def test_long_runs_stay_finite(policy):
    env = gym.make(DENV_ID)
    rng = np.random.default_rng(0)
    for episode in range(10):
        env.reset(seed=episode)
        for _ in range(3000):
            action = rng.uniform(-5, 5, 3) if policy == "random" else 5.0 * rng.choice([-1.0, 1.0], 3)
            obs, reward, _, _, _ = env.step(action)
            assert np.isfinite(obs).all() and np.isfinite(reward)


@pytest.mark.parametrize(
    "action, message",
    [(np.array([np.nan, 0, 0]), "finite"), (np.array([np.inf, 0, 0]), "finite"), (np.zeros(2), "shape"), (np.zeros((1, 3)), "shape")],
)
def test_bad_actions_raise(action, message):
    env = PhantomOmniTrackingEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        env.step(action)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"dt": -0.01}, "dt"),
        ({"dt": 0.0}, "dt"),
        ({"disturbance_probability": 1.5}, "disturbance_probability"),
        ({"disturbance_probability": -0.1}, "disturbance_probability"),
        ({"torque_limit": 0.0}, "torque_limit"),
        ({"torque_limit": -5.0}, "torque_limit"),
        ({"substeps": 0}, "substeps"),
        ({"reward": "nope"}, "unknown reward"),
        ({"reference": "nope"}, "unknown reference"),
        ({"reward_threshold": 0.0}, "reward_threshold"),
        ({"max_joint_velocity": 0.0}, "max_joint_velocity"),
        ({"disturbance_probability": float("nan")}, "disturbance_probability"),
        ({"substeps": 1.5}, "substeps"),
    ],
)
def test_bad_constructor_arguments_raise(kwargs, message):
    with pytest.raises(ValueError, match=message):
        PhantomOmniTrackingEnv(**kwargs)


@pytest.mark.parametrize("removed", ["initial_theta", "initial_noise", "start_near_reference", "random_reference_phase",
                                     "protocol_start_probability", "torque_penalty", "observation_scale"])
def test_curricula_and_lost_options_are_not_constructor_arguments(removed):
    with pytest.raises(TypeError, match=removed):
        PhantomOmniTrackingEnv(**{removed: 0})


@pytest.mark.parametrize(
    "options, message",
    [
        ({"theta0": (0.3, 0.3, 0.8)}, "unknown reset option.*'theta0'"),
        ({"initial_noise": 0.1, "nosie": 1, "zz": 2}, "unknown reset option.*'nosie', 'zz'"),
        ({"initial_theta": (0.0, 0.0, 4.0)}, "initial_theta"),
        ({"initial_theta": (0.0, 0.0)}, "initial_theta"),
        ({"initial_theta": (0.0, np.nan, 0.0)}, "initial_theta"),
        ({"initial_theta": (0.0, 0.0, 0.0), "start_near_reference": True}, "exclude each other"),
        ({"start_near_reference": 1}, "start_near_reference"),
        ({"initial_noise": -0.1}, "initial_noise"),
        ({"initial_noise": float("nan")}, "initial_noise"),
        ({"reference_time": float("inf")}, "reference_time"),
        ({"reference_time": "0"}, "reference_time"),
        ({"disturbance_probability": 1.5}, "disturbance_probability"),
        ({"disturbance_probability": True}, "disturbance_probability"),
        ({"reference": "nope"}, "reference.*unknown reference"),
        ({"reference": 3}, "reference"),
    ],
)
def test_bad_reset_options_raise_naming_them(options, message):
    env = PhantomOmniTrackingEnv()
    with pytest.raises(ValueError, match=message):
        env.reset(seed=0, options=options)
    assert "initial_theta" in RESET_OPTIONS


def test_reset_options_set_one_episode():
    env = PhantomOmniTrackingEnv()
    obs, _ = env.reset(seed=0, options={"initial_theta": (0.1, -0.2, 1.0), "reference_time": np.pi / 2})
    np.testing.assert_allclose(obs[0:3], [0.1, -0.2, 1.0], rtol=1e-6)
    np.testing.assert_allclose(obs[12:15], [0.22, 0.12, 0.1], atol=1e-7)  # x_d(π/2) of Eq. 25
    assert env.reference_time == pytest.approx(np.pi / 2)
    figure = make_reference("figure_eight")
    obs, _ = env.reset(options={"reference": figure, "start_near_reference": True})
    assert env.episode_reference is figure and np.linalg.norm(obs[18:21]) < 1e-6
    obs, _ = env.reset()  # options do not persist
    np.testing.assert_allclose(obs[0:3], [0.3, 0.3, 0.8], rtol=1e-6)
    assert env.episode_reference is env.reference and env.reference_time == 0.0


def test_disturbance_option_switches_eq26_per_episode():
    dfenv, denv = gym.make(DFENV_ID), gym.make(DENV_ID)
    on, _ = _episode(dfenv, 3, 300, options={"disturbance_probability": 0.2})
    reference, _ = _episode(denv, 3, 300)
    np.testing.assert_array_equal(on, reference)  # DFENV switched on is DENV: one code path
    off, dist = _episode(denv, 3, 300, options={"disturbance_probability": 0.0})
    np.testing.assert_array_equal(off, _episode(dfenv, 3, 300)[0])
    assert not dist.any()


def test_reference_samples_continue_past_any_horizon():
    env = PhantomOmniTrackingEnv(reference="random")
    env.reset(seed=0, options={"reference_time": 2.0})
    targets = [env.step(np.zeros(3))[4]["target_position"].copy() for _ in range(2600)]
    times = 2.0 + 0.01 * np.arange(1, 2601)
    np.testing.assert_allclose(targets, env.reference.position(times), atol=1e-12)


@pytest.mark.parametrize("name", sorted(REWARD_FUNCTIONS))
def test_reward_forms_give_their_formula(name):
    env = PhantomOmniTrackingEnv(reward=name)
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.array([1.0, -2.0, 0.5]))
    d = np.linalg.norm(info["tracking_error"])
    base = {
        "exp": np.exp(-2 * d / 0.02),
        "reciprocal": 1 / (1 + 2 * d / 0.02),
        "negative_log": -np.log1p(2 * d / 0.02),
        "negative_distance": -d / 0.02,
    }[name]
    assert reward == pytest.approx(base, rel=1e-9)


def test_exp_reward_is_one_at_zero_error_and_e_minus_two_at_threshold():
    f = REWARD_FUNCTIONS["exp"]
    assert f(0.0, 2.0, 0.02) == 1.0
    assert f(0.02, 2.0, 0.02) == pytest.approx(np.exp(-2))


def test_random_phase_near_reference_starts_inside_workspace():
    env = PhantomOmniTrackingEnv()
    phases = []
    for seed in range(30):
        t0 = np.random.default_rng(seed).uniform(0, 2 * np.pi)
        obs, info = env.reset(seed=seed, options={"reference_time": t0, "start_near_reference": True, "initial_noise": 0.02})
        phases.append(obs[12:15].copy())
        assert np.linalg.norm(obs[6:9]) <= 0.265 + 1e-9
        # The start is the IK of the (projected) first target, up to the small start noise.
        assert np.linalg.norm(info["tracking_error"]) < 0.03 + max(0.0, np.linalg.norm(obs[12:15]) - 0.265)
    assert np.std(np.array(phases), axis=0).min() > 0.01  # phases really differ


@pytest.mark.parametrize("name", ["paper", "figure_eight", "random"])
def test_references_have_consistent_derivatives(name):
    ref = make_reference(name)
    t = np.linspace(0, 30, 3001)
    pos, vel, acc = ref.evaluate(t)
    h = 1e-5
    np.testing.assert_allclose(vel, (ref.position(t + h) - ref.position(t - h)) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(acc, (ref.velocity(t + h) - ref.velocity(t - h)) / (2 * h), atol=1e-6)
    if name != "paper":
        radius = np.linalg.norm(pos, axis=1)
        assert radius.max() < 0.265 and radius.min() > 0.005


def test_random_reference_is_seeded():
    t = np.linspace(0, 5, 50)
    a = make_reference("random", seed=1).position(t)
    np.testing.assert_array_equal(a, make_reference("random", seed=1).position(t))
    assert not np.allclose(a, make_reference("random", seed=2).position(t))


def test_rgb_array_render_shows_the_arm_moving():
    env = gym.make(DFENV_ID, render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    for _ in range(50):
        env.step(np.array([2.0, 2.0, 2.0]))
    later = env.render()
    assert first.shape == (240, 480, 3) and first.dtype == np.uint8
    assert (first == [220, 40, 40]).all(-1).any()  # the tip is drawn
    assert not np.array_equal(first, later)
    assert PhantomOmniTrackingEnv().render() is None
    with pytest.raises(ValueError, match="render_mode"):
        PhantomOmniTrackingEnv(render_mode="human")
