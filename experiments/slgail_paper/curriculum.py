"""A curriculum over the general task distribution: its shares moved linearly during training.

:class:`TaskCurriculumCallback` changes parameters of the training env's
:class:`~phantom_omni.wrappers.RandomTasks` distribution with the training step, e.g. all starts near the
reference and no disturbance at first, widening to the full distribution by step 100k::

    callback:
      - slgail_paper.curriculum.TaskCurriculumCallback:
          steps: 100000
          schedule: {near_start_share: [1.0, 0.3], disturbance_share: [0.0, 0.3]}

Each value goes linearly from its first number (step 0) to its second (step ``steps``) and stays there.
The values follow ``model.num_timesteps``, so a run resumed with ``-i`` continues the schedule where it
stopped. They apply from each env's next reset and are recorded on the logger as ``curriculum/<name>``.

:class:`TorqueRatePenaltyScheduleCallback` does the same for the weight of
:class:`~phantom_omni.wrappers.TorqueRatePenalty`, between two steps: e.g. no penalty while the policy learns
to reach the curve, then a linear rise to 0.1 between steps 100k and 200k::

    callback:
      - slgail_paper.curriculum.TorqueRatePenaltyScheduleCallback: {weight: [0.0, 0.1], start: 100000, end: 200000}

The weight applies from the next step.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Mapping, Sequence

from stable_baselines3.common.callbacks import BaseCallback

from phantom_omni.tasks import TaskDistribution

__all__ = ["TaskCurriculumCallback", "TorqueRatePenaltyScheduleCallback", "SCHEDULABLE"]

SCHEDULABLE = tuple(f.name for f in dataclasses.fields(TaskDistribution) if f.name != "reference_seeds")
"""The :class:`~phantom_omni.tasks.TaskDistribution` parameters a schedule may move (the numeric ones)."""


def ramp(step: int, start: int, end: int, first: float, last: float) -> float:
    """``first`` up to ``start``, linear to ``last`` at ``end``, ``last`` after (``end > start``)."""
    frac = min(max((step - start) / (end - start), 0.0), 1.0)
    return first + (last - first) * frac


def _check_step(name: str, value: object, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ValueError(f"{name} must be an int >= {minimum}, got {value!r}")
    return value


class _ScheduleCallback(BaseCallback):
    """Set scheduled values on the training envs at training start and every ``update_every`` env steps.

    Subclasses give :meth:`values` (by ``num_timesteps``, so that a resumed run continues its schedule),
    :meth:`_set` (how the values reach the envs) and ``wrapper``, the env wrapper :meth:`_set` needs.
    """

    wrapper: str

    def __init__(self, update_every: int, verbose: int):
        super().__init__(verbose)
        self.update_every = _check_step(f"{type(self).__name__}: update_every", update_every, 1)
        self._last_update: int | None = None

    def values(self, step: int) -> dict[str, float]:
        raise NotImplementedError

    def _set(self, values: dict[str, float]) -> None:
        raise NotImplementedError

    def _apply(self) -> None:
        step = int(self.model.num_timesteps)
        values = self.values(step)
        self._set(values)
        self._last_update = step
        for name, value in values.items():
            self.logger.record(f"curriculum/{name}", value)
        if self.verbose:
            print(f"Curriculum at step {step}: " + ", ".join(f"{k}={v:.3f}" for k, v in values.items()))

    def _on_training_start(self) -> None:
        try:
            self._apply()
        except AttributeError as exc:
            raise ValueError(f"{type(self).__name__} needs the training env wrapped in {self.wrapper} (env_wrapper): "
                             f"{exc}") from None

    def _on_step(self) -> bool:
        if self.num_timesteps // self.update_every != self._last_update // self.update_every:
            self._apply()
        return True


class TaskCurriculumCallback(_ScheduleCallback):
    """Move parameters of the training env's task distribution linearly with the training step.

    :param schedule: per :data:`SCHEDULABLE` parameter, ``[value at step 0, value at step steps]``
    :param steps: env steps (``num_timesteps``) over which the values move; constant after
    :param update_every: set the values on the envs every this many env steps (and at training start)
    :param verbose: 1: print the values at each update
    """

    wrapper = "phantom_omni.wrappers.RandomTasks"

    def __init__(self, schedule: Mapping[str, Sequence[float]], steps: int, update_every: int = 1000, verbose: int = 0):
        super().__init__(update_every, verbose)
        if not schedule:
            raise ValueError("TaskCurriculumCallback: the schedule is empty")
        unknown = sorted(set(schedule) - set(SCHEDULABLE))
        if unknown:
            raise ValueError(f"TaskCurriculumCallback: cannot schedule {unknown}; schedulable: {list(SCHEDULABLE)}")
        ends = {}
        for name, pair in schedule.items():
            if isinstance(pair, (str, bytes)) or len(pair) != 2:
                raise ValueError(f"TaskCurriculumCallback: {name} needs [start, end], got {pair!r}")
            ends[name] = (pair[0], pair[1])
        for which in (0, 1):  # both ends must be valid distributions (the ranges of TaskDistribution)
            TaskDistribution(**{name: pair[which] for name, pair in ends.items()})
        self.steps = _check_step("TaskCurriculumCallback: steps", steps, 1)
        self.schedule = {name: (float(a), float(b)) for name, (a, b) in ends.items()}

    def values(self, step: int) -> dict[str, float]:
        """The scheduled values at env step ``step``."""
        return {name: ramp(step, 0, self.steps, a, b) for name, (a, b) in self.schedule.items()}

    def _set(self, values: dict[str, float]) -> None:
        self.training_env.env_method("set_distribution", **values)


class TorqueRatePenaltyScheduleCallback(_ScheduleCallback):
    """Move the weight of the training env's :class:`~phantom_omni.wrappers.TorqueRatePenalty` with the step.

    The weight is ``weight[0]`` up to env step ``start``, rises linearly to ``weight[1]`` at ``end`` and stays
    there; it is recorded as ``curriculum/torque_rate_penalty_weight``.

    :param weight: ``[w before start, w from end on]``, each a finite number ≥ 0
    :param start: env step (``num_timesteps``) at which the weight starts to move
    :param end: env step at which it reaches ``weight[1]`` (> ``start``)
    :param update_every: set the weight on the envs every this many env steps (and at training start)
    :param verbose: 1: print the weight at each update
    """

    wrapper = "phantom_omni.wrappers.TorqueRatePenalty"

    def __init__(self, weight: Sequence[float], start: int, end: int, update_every: int = 1000, verbose: int = 0):
        super().__init__(update_every, verbose)
        if isinstance(weight, (str, bytes)) or len(weight) != 2:
            raise ValueError(f"TorqueRatePenaltyScheduleCallback: weight needs [before, after], got {weight!r}")
        for w in weight:
            if isinstance(w, bool) or not isinstance(w, (int, float)) or not math.isfinite(w) or w < 0:
                raise ValueError(f"TorqueRatePenaltyScheduleCallback: weights must be finite numbers >= 0, got {w!r}")
        self.start = _check_step("TorqueRatePenaltyScheduleCallback: start", start, 0)
        self.end = _check_step("TorqueRatePenaltyScheduleCallback: end", end, 0)
        if self.end <= self.start:
            raise ValueError(f"TorqueRatePenaltyScheduleCallback: end ({end}) must come after start ({start})")
        self.weight = (float(weight[0]), float(weight[1]))

    def values(self, step: int) -> dict[str, float]:
        """``{"torque_rate_penalty_weight": w}`` at env step ``step``."""
        return {"torque_rate_penalty_weight": ramp(step, self.start, self.end, *self.weight)}

    def _set(self, values: dict[str, float]) -> None:
        self.training_env.env_method("set_weight", values["torque_rate_penalty_weight"])
