"""Reset-option wrappers: seeded and reproducible, rl-zoo compatible, and the legacy env_kwargs still load."""

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

from phantom_omni import DENV_ID, DFENV_ID, PhantomOmniTrackingEnv
from legacy_episodes import LEGACY_CONFIGS, legacy_episodes
from phantom_omni.wrappers import ResetOptions, TrainingStarts, split_legacy_env_kwargs

ROOT = Path(__file__).resolve().parent.parent

def test_legacy_env_kwargs_reproduce_the_former_constructor_episodes():
    """The episodes the former constructor arguments gave (recorded with phantom_omni before the split)."""
    recorded = json.loads((ROOT / "tests" / "data" / "legacy_env_episodes.json").read_text())["episodes"]
    for (env_id, legacy), expected in zip(LEGACY_CONFIGS, recorded):
        env_kwargs, starts = split_legacy_env_kwargs(legacy)
        env = gym.make(env_id, **env_kwargs)
        got = legacy_episodes(TrainingStarts(env, **starts) if starts else env)
        assert len(got) == len(expected)
        for row, want in zip(got, expected):
            np.testing.assert_allclose(row, want, rtol=1e-6, atol=1e-7)


def test_split_legacy_env_kwargs():
    env_kwargs, starts = split_legacy_env_kwargs(LEGACY_CONFIGS[0][1])
    assert env_kwargs == {"reward": "negative_distance", "max_episode_steps": 500}
    assert starts == {"random_reference_phase": True, "start_near_reference": True, "initial_noise": 0.05,
                      "protocol_start_probability": 0.25}
    assert split_legacy_env_kwargs(None) == ({}, {})
    assert split_legacy_env_kwargs({"reward": "exp"}) == ({"reward": "exp"}, {})
    assert split_legacy_env_kwargs({"torque_penalty": 0, "observation_scale": "none"}) == ({}, {})
    with pytest.raises(ValueError, match="torque_penalty"):
        split_legacy_env_kwargs({"torque_penalty": 0.1})
    with pytest.raises(ValueError, match="observation_scale"):
        split_legacy_env_kwargs({"observation_scale": "physical"})
    with pytest.raises(ValueError, match="max_episode_steps"):
        split_legacy_env_kwargs({"max_episode_steps": 0})


@pytest.mark.parametrize("config", sorted((ROOT / "trained-agents").glob("*/*/PhantomOmniTracking-v0/config.yml")), ids=str)
def test_shipped_agents_env_kwargs_load(config):
    entries = dict(yaml.load(config.read_text(), Loader=yaml.UnsafeLoader))  # our own files
    env_kwargs, starts = split_legacy_env_kwargs(entries["env_kwargs"])
    env = TrainingStarts(gym.make(DFENV_ID, **env_kwargs), **starts)
    assert env.spec.max_episode_steps == 500
    obs, _ = env.reset(seed=0)
    assert np.isfinite(obs).all()


def _starts(env, seeds):
    return np.array([env.reset(seed=seed)[0] for seed in seeds])


def test_training_starts_are_seeded_and_reproducible():
    kwargs = dict(start_near_reference=True, random_reference_phase=True, initial_noise=0.05, protocol_start_probability=0.3)
    a = TrainingStarts(gym.make(DFENV_ID, max_episode_steps=50), **kwargs)
    b = TrainingStarts(gym.make(DFENV_ID, max_episode_steps=50), **kwargs)
    np.testing.assert_array_equal(_starts(a, [1, 2, 3]), _starts(b, [1, 2, 3]))
    # Unseeded resets continue the seeded generator: the same sequence after the same seed.
    a.reset(seed=7)
    b.reset(seed=7)
    np.testing.assert_array_equal(_starts(a, [None] * 5), _starts(b, [None] * 5))
    assert not np.array_equal(_starts(a, [1]), _starts(a, [2]))


def test_training_starts_mix_in_the_protocol_start():
    protocol = gym.make(DFENV_ID).reset(seed=0)[0]
    env = TrainingStarts(gym.make(DFENV_ID, max_episode_steps=500), start_near_reference=True,
                         random_reference_phase=True, protocol_start_probability=0.3)
    starts = _starts(env, range(200))
    from_protocol = np.array([np.allclose(obs, protocol) for obs in starts])
    assert 0.2 < from_protocol.mean() < 0.4
    assert max(np.linalg.norm(obs[18:21]) for obs in starts[~from_protocol]) < 0.05  # near the reference
    phases = starts[~from_protocol][:, 12:15]
    assert np.std(phases, axis=0).min() > 0.01  # random phases
    assert np.linalg.norm(protocol[18:21]) > 0.2


def test_training_starts_defaults_are_the_protocol():
    plain = gym.make(DFENV_ID)
    wrapped = TrainingStarts(gym.make(DFENV_ID))
    np.testing.assert_array_equal(plain.reset(seed=3)[0], wrapped.reset(seed=3)[0])


def test_callers_options_override_the_drawn_ones():
    env = TrainingStarts(gym.make(DFENV_ID), start_near_reference=True, random_reference_phase=True)
    obs, _ = env.reset(seed=0, options={"initial_theta": (0.1, 0.2, 0.3), "reference_time": 0.0})
    np.testing.assert_allclose(obs[0:3], [0.1, 0.2, 0.3], rtol=1e-6)
    np.testing.assert_allclose(obs[12:15], [0.12, 0.22, 0.0], atol=1e-7)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"initial_noise": -1.0}, "initial_noise"),
        ({"initial_theta": (0.0, 0.0, 4.0)}, "initial_theta"),
        ({"protocol_start_probability": 1.5}, "protocol_start_probability"),
        ({"start_near_reference": "yes"}, "start_near_reference"),
        ({"random_reference_phase": True, "phase_range": 0.0}, "phase_range"),
    ],
)
def test_training_starts_reject_bad_arguments(kwargs, message):
    with pytest.raises(ValueError, match=message):
        TrainingStarts(gym.make(DFENV_ID), **kwargs)


def test_reset_options_wrapper_fixes_options():
    env = ResetOptions(gym.make(DFENV_ID), initial_theta=(0.3, 0.3, -0.8))
    np.testing.assert_allclose(env.reset(seed=0)[0][0:3], [0.3, 0.3, -0.8], rtol=1e-6)
    with pytest.raises(ValueError, match="unknown reset option"):
        ResetOptions(gym.make(DFENV_ID), theta0=(0.3, 0.3, 0.8))


def test_wrappers_recreate_from_the_spec():
    env = TrainingStarts(gym.make(DFENV_ID, max_episode_steps=40), start_near_reference=True, initial_noise=0.01)
    again = gym.make(env.spec)
    assert isinstance(again, TrainingStarts) and again.spec.max_episode_steps == 40
    np.testing.assert_array_equal(env.reset(seed=2)[0], again.reset(seed=2)[0])


def test_zoo_configs_use_the_wrapper_not_env_kwargs():
    from rl_zoo3.utils import get_wrapper_class

    from sb3_slgail.zoo import ZOO_CONFIGS

    removed = {"initial_noise", "start_near_reference", "random_reference_phase", "protocol_start_probability", "initial_theta"}
    for path in sorted(ZOO_CONFIGS.glob("*.yml")):
        entry = yaml.safe_load(path.read_text())["PhantomOmniTracking-v0"]
        assert not removed & set(entry.get("env_kwargs", {})), path
        env = get_wrapper_class(entry)(gym.make(DFENV_ID, **entry["env_kwargs"]))
        assert isinstance(env, TrainingStarts) and env.spec.max_episode_steps == 500, path
        env.reset(seed=0)


def test_class_alone_has_no_time_limit():
    env = PhantomOmniTrackingEnv()
    env.reset(seed=0)
    for _ in range(3100):
        *_, terminated, truncated, info = env.step(np.zeros(3))
        assert not terminated and not truncated
    assert info["time"] == pytest.approx(31.0)


class _Alternating:
    def __init__(self, torque):
        self.torque, self.sign = np.asarray(torque, float), 1.0

    def __call__(self):
        self.sign = -self.sign
        return self.sign * self.torque


def _rewards(env, actions, seed=0):
    env.reset(seed=seed)
    out = []
    for action in actions:
        _, reward, _, _, info = env.step(action)
        out.append((reward, info))
    return out


def test_torque_rate_penalty_charges_the_change_of_the_applied_torque():
    from phantom_omni.wrappers import TorqueRatePenalty

    chatter = _Alternating([1.0, -0.5, 0.0])
    actions = [chatter() for _ in range(4)]
    plain = _rewards(gym.make(DFENV_ID), actions)
    shaped = _rewards(TorqueRatePenalty(gym.make(DFENV_ID), weight=0.5), actions)
    # from rest: |τ(0) − 0| = 1.5 N·m, then every switch |Δτ| = 2 · 1.5 = 3 N·m; τ_max 5 N·m
    expected = [0.5 * 1.5 / 5] + [0.5 * 3.0 / 5] * 3
    for (r, _), (r_shaped, info), cost in zip(plain, shaped, expected):
        assert info["torque_rate_penalty"] == pytest.approx(cost)
        assert r_shaped == pytest.approx(r - cost)
    # a constant torque costs only its first step; the observation and the tracking are untouched
    steady = _rewards(TorqueRatePenalty(gym.make(DFENV_ID), weight=0.5), [np.array([1.0, 0.0, 0.0])] * 3)
    assert [info["torque_rate_penalty"] for _, info in steady] == pytest.approx([0.1, 0.0, 0.0])


def test_torque_rate_penalty_uses_the_saturated_torque_and_restarts_at_rest():
    from phantom_omni.wrappers import TorqueRatePenalty

    env = TorqueRatePenalty(gym.make(DFENV_ID), weight=1.0)
    first = _rewards(env, [np.array([50.0, 0.0, 0.0]), np.array([-50.0, 0.0, 0.0])])
    # saturated at ±5 N·m: 5 from rest, then 10, over τ_max 5
    assert [info["torque_rate_penalty"] for _, info in first] == pytest.approx([1.0, 2.0])
    again = _rewards(env, [np.array([50.0, 0.0, 0.0])])
    assert again[0][1]["torque_rate_penalty"] == pytest.approx(1.0)  # reset forgot the last torque


def test_torque_rate_penalty_off_and_bad_weights():
    from phantom_omni.wrappers import TorqueRatePenalty

    actions = [np.array([0.3, -0.2, 0.1]), np.array([-0.3, 0.2, 0.0])]
    off = _rewards(TorqueRatePenalty(gym.make(DENV_ID), weight=0.0), actions, seed=3)
    assert [r for r, _ in off] == [r for r, _ in _rewards(gym.make(DENV_ID), actions, seed=3)]
    for bad in (-0.1, float("nan"), float("inf"), "0.1", True):
        with pytest.raises(ValueError, match="weight must be a finite number >= 0"):
            TorqueRatePenalty(gym.make(DFENV_ID), weight=bad)


def test_torque_rate_penalty_set_weight_charges_the_new_weight_from_the_next_step():
    from phantom_omni.wrappers import TorqueRatePenalty

    env = TorqueRatePenalty(gym.make(DFENV_ID), weight=0.0)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([1.0, 0.0, 0.0]))
    assert info["torque_rate_penalty"] == 0.0
    assert env.set_weight(0.5) == 0.5 and env.weight == 0.5
    _, _, _, _, info = env.step(np.array([-1.0, 0.0, 0.0]))
    assert info["torque_rate_penalty"] == pytest.approx(0.5 * 2.0 / 5)  # |Δτ| 2 N·m over τ_max 5 N·m
    for bad in (-0.1, float("nan"), "0.1", True):
        with pytest.raises(ValueError, match="weight must be a finite number >= 0"):
            env.set_weight(bad)
    assert env.weight == 0.5  # a refused weight leaves it unchanged
    assert gym.make(env.spec).weight == 0.0  # the spec keeps the weight the env was made with


def test_torque_rate_penalty_composes_with_the_task_distribution_from_zoo_yaml():
    from rl_zoo3.utils import get_wrapper_class

    from phantom_omni.wrappers import RandomTasks, TorqueRatePenalty

    entry = {"env_wrapper": [{"phantom_omni.wrappers.RandomTasks": {"protocol_share": 0.1}},
                             {"phantom_omni.wrappers.TorqueRatePenalty": {"weight": 0.2}}]}
    env = get_wrapper_class(entry)(gym.make(DFENV_ID, max_episode_steps=20))
    assert isinstance(env, TorqueRatePenalty) and isinstance(env.env, RandomTasks) and env.weight == 0.2
    again = gym.make(env.spec)
    assert isinstance(again, TorqueRatePenalty) and again.weight == 0.2
    a = _rewards(env, [np.array([1.0, 1.0, 1.0])] * 3, seed=4)
    b = _rewards(again, [np.array([1.0, 1.0, 1.0])] * 3, seed=4)
    assert [r for r, _ in a] == [r for r, _ in b]


def test_torque_rate_penalty_is_a_reward_wrapper_and_the_task_distribution_is_not():
    """Demonstrations record the wrappers that change the reward; the penalty is one, RandomTasks is not."""
    from sb3_slgail.common.env_spec import reward_wrappers

    from phantom_omni.wrappers import RandomTasks, TorqueRatePenalty

    env = TorqueRatePenalty(RandomTasks(gym.make(DFENV_ID, max_episode_steps=20)), weight=0.2)
    assert reward_wrappers(env) == [{"entry_point": "phantom_omni.wrappers:TorqueRatePenalty", "kwargs": {"weight": 0.2}}]
    assert reward_wrappers(RandomTasks(gym.make(DFENV_ID, max_episode_steps=20))) == []
