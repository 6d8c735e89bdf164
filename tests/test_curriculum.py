"""Curricula over training: RandomTasks.set_distribution and TaskCurriculumCallback; TorqueRatePenalty.set_weight and
TorqueRatePenaltyScheduleCallback."""

import gymnasium as gym
import pytest
from rl_zoo3.utils import get_callback_list
from stable_baselines3 import SAC
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from phantom_omni import DFENV_ID, RandomTasks
from phantom_omni.wrappers import TorqueRatePenalty
from slgail_paper.curriculum import SCHEDULABLE, TaskCurriculumCallback, TorqueRatePenaltyScheduleCallback


def _kinds(env, n=40, seed=0):
    env.reset(seed=seed)
    kinds = []
    for _ in range(n):
        env.reset()
        kinds.append(dict(env.task))
    return kinds


def test_set_distribution_changes_the_draws_from_the_next_reset():
    env = RandomTasks(gym.make(DFENV_ID, max_episode_steps=5), protocol_share=0.0, near_start_share=0.0,
                      disturbance_share=0.0)
    assert {t["kind"] for t in _kinds(env)} == {"far"} and not any(t["disturbed"] for t in _kinds(env))
    new = env.set_distribution(near_start_share=1.0, disturbance_share=1.0)
    assert env.distribution is new and new.near_start_share == 1.0 and new.protocol_share == 0.0
    tasks = _kinds(env)
    assert {t["kind"] for t in tasks} == {"near"} and all(t["disturbed"] for t in tasks)


def test_set_distribution_refuses_unknown_parameters_and_bad_values():
    env = RandomTasks(gym.make(DFENV_ID, max_episode_steps=5))
    with pytest.raises(ValueError, match=r"no parameter\(s\) \['near_share'\]"):
        env.set_distribution(near_share=0.5)
    with pytest.raises(ValueError, match="disturbance_share must lie in"):
        env.set_distribution(disturbance_share=1.5)
    assert env.distribution.disturbance_share == 0.3  # unchanged after a refusal


def test_the_schedule_moves_linearly_and_stays_at_its_end():
    cb = TaskCurriculumCallback({"near_start_share": [1.0, 0.2], "disturbance_share": [0.0, 0.4]}, steps=1000)
    assert cb.values(0) == {"near_start_share": 1.0, "disturbance_share": 0.0}
    assert cb.values(500) == pytest.approx({"near_start_share": 0.6, "disturbance_share": 0.2})
    assert cb.values(5000) == pytest.approx({"near_start_share": 0.2, "disturbance_share": 0.4})


@pytest.mark.parametrize("kwargs,match", [
    ({"schedule": {}, "steps": 10}, "schedule is empty"),
    ({"schedule": {"gamma": [0, 1]}, "steps": 10}, r"cannot schedule \['gamma'\]"),
    ({"schedule": {"reference_seeds": [[1], [2]]}, "steps": 10}, "cannot schedule"),
    ({"schedule": {"near_start_share": [1.0]}, "steps": 10}, r"needs \[start, end\]"),
    ({"schedule": {"near_start_share": [1.0, 1.3]}, "steps": 10}, "near_start_share must lie in"),
    ({"schedule": {"near_start_share": [1.0, 0.3]}, "steps": 0}, "steps must be an int >= 1"),
    ({"schedule": {"near_start_share": [1.0, 0.3]}, "steps": 10, "update_every": 0}, "update_every must be"),
])
def test_bad_schedules_are_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        TaskCurriculumCallback(**kwargs)
    assert "near_start_share" in SCHEDULABLE and "reference_seeds" not in SCHEDULABLE


def _model(wrapped=True, penalised=False, seed=0):
    def make():
        env = gym.make(DFENV_ID, max_episode_steps=20)
        env = RandomTasks(env) if wrapped else env
        return TorqueRatePenalty(env, weight=0.0) if penalised else env

    venv = VecNormalize(DummyVecEnv([make]), norm_reward=False)
    return SAC("MlpPolicy", venv, policy_kwargs={"net_arch": [8]}, learning_starts=10, buffer_size=500, seed=seed)


def test_the_callback_sets_the_training_envs_distribution_through_vecnormalize():
    model = _model()
    cb = TaskCurriculumCallback({"near_start_share": [1.0, 0.2]}, steps=100, update_every=25)
    seen = []
    model.learn(60, callback=[cb, _Spy(seen)])
    inner = model.get_env().venv.envs[0]
    # at each update: the value of that step; at the end (step 60, last update at 50) 1 - 0.8 * 0.5
    assert inner.get_wrapper_attr("distribution").near_start_share == pytest.approx(0.6)
    assert seen[0] == pytest.approx(1.0) and seen[-1] == pytest.approx(0.6)
    assert sorted(set(round(v, 6) for v in seen)) == [0.6, 0.8, 1.0]
    model.learn(100, callback=cb, reset_num_timesteps=False)  # a resumed run continues the schedule
    assert inner.get_wrapper_attr("distribution").near_start_share == pytest.approx(0.2)


class _Spy(BaseCallback):
    """Records the training env's near_start_share at every step."""

    def __init__(self, seen):
        super().__init__()
        self.seen = seen

    def _on_step(self):
        self.seen.append(self.training_env.get_attr("distribution")[0].near_start_share)
        return True


def test_the_callback_needs_the_task_distribution_wrapper():
    model = _model(wrapped=False)
    with pytest.raises(ValueError, match="needs the training env wrapped in phantom_omni.wrappers.RandomTasks"):
        model.learn(5, callback=TaskCurriculumCallback({"near_start_share": [1.0, 0.2]}, steps=100))


def test_the_zoo_builds_it_from_a_config_entry():
    (cb,) = get_callback_list({"callback": [{"slgail_paper.curriculum.TaskCurriculumCallback": {
        "steps": 1000, "schedule": {"near_start_share": [1.0, 0.3]}}}]})
    assert isinstance(cb, TaskCurriculumCallback) and cb.schedule == {"near_start_share": (1.0, 0.3)}


# --------------------------------------------------------------------- the torque-rate penalty's weight

def test_the_penalty_weight_is_constant_before_start_linear_to_end_and_constant_after():
    cb = TorqueRatePenaltyScheduleCallback(weight=[0.0, 0.1], start=100, end=300)
    w = lambda step: cb.values(step)["torque_rate_penalty_weight"]  # noqa: E731
    assert [w(0), w(100)] == [0.0, 0.0]
    assert w(200) == pytest.approx(0.05) and w(250) == pytest.approx(0.075)
    assert w(300) == pytest.approx(0.1) and w(10_000) == pytest.approx(0.1)
    assert TorqueRatePenaltyScheduleCallback(weight=[0.2, 0.0], start=0, end=10).values(5) == pytest.approx(
        {"torque_rate_penalty_weight": 0.1})


@pytest.mark.parametrize("kwargs,match", [
    ({"weight": [0.1], "start": 0, "end": 10}, r"weight needs \[before, after\]"),
    ({"weight": "0.1", "start": 0, "end": 10}, r"weight needs \[before, after\]"),
    ({"weight": [0.0, -0.1], "start": 0, "end": 10}, "finite numbers >= 0, got -0.1"),
    ({"weight": [0.0, float("nan")], "start": 0, "end": 10}, "finite numbers >= 0, got nan"),
    ({"weight": [0.0, 0.1], "start": -1, "end": 10}, "start must be an int >= 0"),
    ({"weight": [0.0, 0.1], "start": 10, "end": 10}, r"end \(10\) must come after start \(10\)"),
    ({"weight": [0.0, 0.1], "start": 0, "end": 2.5}, "end must be an int"),
    ({"weight": [0.0, 0.1], "start": 0, "end": 10, "update_every": 0}, "update_every must be an int >= 1"),
])
def test_bad_penalty_schedules_are_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        TorqueRatePenaltyScheduleCallback(**kwargs)


class _PenaltySpy(BaseCallback):
    """Records every step's charged penalty and the env's weight."""

    def __init__(self, seen):
        super().__init__()
        self.seen = seen

    def _on_step(self):
        info = self.locals["infos"][0]
        weight = self.training_env.get_attr("weight")[0]
        self.seen.append((self.num_timesteps, weight, info["torque_rate_penalty"]))
        return True


def test_the_penalty_callback_sets_the_weight_the_reward_is_charged_with_and_a_resume_continues_it():
    model = _model(penalised=True)
    cb = TorqueRatePenaltyScheduleCallback(weight=[0.0, 0.4], start=20, end=60, update_every=10)
    seen = []
    model.learn(50, callback=[cb, _PenaltySpy(seen)])
    # the weight of each update (every 10 steps) until the next: 0 up to step 29, then 0.1, 0.2, 0.3 at step 50
    weights = {step: round(weight, 6) for step, weight, _ in seen}
    assert [weights[s] for s in (1, 29, 30, 39, 40, 50)] == [0.0, 0.0, 0.1, 0.1, 0.2, 0.3]
    assert all(cost == 0.0 for step, _, cost in seen if step < 30)
    assert any(cost > 0.0 for step, _, cost in seen if step >= 30)
    model.learn(30, callback=cb, reset_num_timesteps=False)
    assert model.get_env().get_attr("weight")[0] == pytest.approx(0.4)


def test_the_penalty_callback_needs_the_penalty_wrapper():
    model = _model()  # the task distribution, no penalty
    with pytest.raises(ValueError, match="needs the training env wrapped in phantom_omni.wrappers.TorqueRatePenalty"):
        model.learn(5, callback=TorqueRatePenaltyScheduleCallback(weight=[0.0, 0.1], start=0, end=10))


def test_the_zoo_builds_the_penalty_schedule_from_a_config_entry():
    (cb,) = get_callback_list({"callback": [{"slgail_paper.curriculum.TorqueRatePenaltyScheduleCallback": {
        "weight": [0.0, 0.1], "start": 100000, "end": 200000}}]})
    assert isinstance(cb, TorqueRatePenaltyScheduleCallback) and (cb.start, cb.end, cb.weight) == (100000, 200000,
                                                                                                  (0.0, 0.1))
