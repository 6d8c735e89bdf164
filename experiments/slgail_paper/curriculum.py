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
"""

from __future__ import annotations

import dataclasses
from typing import Mapping, Sequence

from stable_baselines3.common.callbacks import BaseCallback

from phantom_omni.tasks import TaskDistribution

__all__ = ["TaskCurriculumCallback", "SCHEDULABLE"]

SCHEDULABLE = tuple(f.name for f in dataclasses.fields(TaskDistribution) if f.name != "reference_seeds")
"""The :class:`~phantom_omni.tasks.TaskDistribution` parameters a schedule may move (the numeric ones)."""


class TaskCurriculumCallback(BaseCallback):
    """Move parameters of the training env's task distribution linearly with the training step.

    :param schedule: per :data:`SCHEDULABLE` parameter, ``[value at step 0, value at step steps]``
    :param steps: env steps (``num_timesteps``) over which the values move; constant after
    :param update_every: set the values on the envs every this many env steps (and at training start)
    :param verbose: 1: print the values at each update
    """

    def __init__(self, schedule: Mapping[str, Sequence[float]], steps: int, update_every: int = 1000, verbose: int = 0):
        super().__init__(verbose)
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
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
            raise ValueError(f"TaskCurriculumCallback: steps must be an int >= 1, got {steps!r}")
        if isinstance(update_every, bool) or not isinstance(update_every, int) or update_every < 1:
            raise ValueError(f"TaskCurriculumCallback: update_every must be an int >= 1, got {update_every!r}")
        self.schedule = {name: (float(a), float(b)) for name, (a, b) in ends.items()}
        self.steps = steps
        self.update_every = update_every
        self._last_update: int | None = None

    def values(self, step: int) -> dict[str, float]:
        """The scheduled values at env step ``step``."""
        frac = min(max(step / self.steps, 0.0), 1.0)
        return {name: a + (b - a) * frac for name, (a, b) in self.schedule.items()}

    def _apply(self) -> None:
        step = int(self.model.num_timesteps)
        values = self.values(step)
        self.training_env.env_method("set_distribution", **values)
        self._last_update = step
        for name, value in values.items():
            self.logger.record(f"curriculum/{name}", value)
        if self.verbose:
            print(f"Curriculum at step {step}: " + ", ".join(f"{k}={v:.3f}" for k, v in values.items()))

    def _on_training_start(self) -> None:
        try:
            self._apply()
        except AttributeError as exc:
            raise ValueError("TaskCurriculumCallback needs the training env wrapped in "
                             f"phantom_omni.wrappers.RandomTasks (env_wrapper): {exc}") from None

    def _on_step(self) -> bool:
        if self.num_timesteps // self.update_every != self._last_update // self.update_every:
            self._apply()
        return True
