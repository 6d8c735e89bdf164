"""An SB3 callback that scores the policy on the paper's protocol during training: the learning curve.

Every ``eval_freq`` env steps the deterministic policy runs the protocol (the paper's Section 5: paper
reference, θ(0) = (0.3, 0.3, 0.8), 3000 steps, :func:`slgail_paper.evaluation.evaluate_tracking`) and the
tracking metrics of Eqs. 27–29 are appended to ``<log_path>/protocol_curve.json`` (and recorded on the
model's logger as ``protocol/aae_x`` …); when training ends, the final model is evaluated once more on
``final_seeds`` in ``final_environments`` and the file gets ``"final"`` and ``"complete": true``.

In an rl-zoo config (``train.py``; the run folder becomes ``log_path``)::

    callback:
      - slgail_paper.protocol_callback.ProtocolEvalCallback:
          eval_freq: 10000

The file is rewritten atomically after every evaluation, so a killed run keeps its curve so far.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any, Optional, Sequence

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from sb3_slgail.common.env_spec import make_kwargs
from sb3_slgail.files import atomic_write
from phantom_omni.metrics import METRICS
from slgail_paper.evaluation import ENVIRONMENTS, evaluate_tracking

__all__ = ["ProtocolEvalCallback", "CURVE_FILE", "read_curve", "join_curves"]

CURVE_FILE = "protocol_curve.json"
"""The file name of the learning curve in ``log_path``."""



class ProtocolEvalCallback(BaseCallback):
    """Evaluate the policy on the paper's protocol every ``eval_freq`` steps and at the end of training.

    An evaluation due at step ``k`` runs before that step's gradient update (as SB3's ``EvalCallback``);
    the final one runs after the last update, on the model that is saved.

    :param eval_freq: evaluate every ``eval_freq`` env steps (counted over all envs, ``num_timesteps``)
    :param log_path: folder of ``protocol_curve.json``; ``None``: the run folder when launched by
        ``train.py`` (see :meth:`set_run_folder`), else nothing is written and only the logger records
    :param seeds: evaluation seeds of the curve's points (DFENV: only the policy's start matters)
    :param final_seeds: seeds of the final evaluation
    :param final_environments: ``"DFENV"`` and/or ``"DENV"`` for the final evaluation
    :param initial_theta: start joint angles (rad) instead of the protocol's, for a run trained from
        another reading of the paper's θ(0)
    :param env_kwargs: env options of the evaluation (e.g. ``reward``, which sets the logged return);
        ``None``: those the training env was made with (curricula and disturbance never apply)
    :param verbose: 1: print each evaluation's AAE
    """

    def __init__(
        self,
        eval_freq: int = 10_000,
        log_path: Optional[str] = None,
        seeds: Sequence[int] = (0,),
        final_seeds: Sequence[int] = (0, 1, 2),
        final_environments: Sequence[str] = ("DFENV", "DENV"),
        initial_theta: Optional[Sequence[float]] = None,
        env_kwargs: Optional[dict[str, Any]] = None,
        verbose: int = 1,
    ):
        super().__init__(verbose)
        if not isinstance(eval_freq, int) or isinstance(eval_freq, bool) or eval_freq < 1:
            raise ValueError(f"eval_freq must be a positive integer number of env steps, got {eval_freq!r}")
        unknown = [name for name in final_environments if name not in ENVIRONMENTS]
        if unknown:
            raise ValueError(f"unknown final_environments {unknown}; choose from {sorted(ENVIRONMENTS)}")
        if not seeds or not final_seeds:
            raise ValueError("seeds and final_seeds need at least one seed each")
        self.eval_freq = eval_freq
        self.log_path = log_path
        self.seeds = [int(s) for s in seeds]
        self.final_seeds = [int(s) for s in final_seeds]
        self.final_environments = list(final_environments)
        self.initial_theta = None if initial_theta is None else [float(v) for v in initial_theta]
        self.env_kwargs = env_kwargs
        self.curve: list[dict[str, Any]] = []
        self.final: Optional[dict[str, Any]] = None
        self.start_step = 0
        self._start = 0.0
        self._last_eval = -1

    def set_run_folder(self, path: str) -> None:
        """Called by ``train.py`` (:class:`sb3_slgail.zoo.ZooExperimentManager`): write into the run folder
        unless ``log_path`` was given."""
        if self.log_path is None:
            self.log_path = path

    # ------------------------------------------------------------------------------------------- SB3 hooks

    def _init_callback(self) -> None:
        self._start = time.time()
        self.start_step = int(self.model.num_timesteps)  # > 0 when resuming a checkpoint
        self._last_eval = self.start_step - self.start_step % self.eval_freq
        if self.env_kwargs is None:
            self.env_kwargs = make_kwargs(self.training_env)  # the time limit is the protocol's

    def _on_step(self) -> bool:
        due = self.num_timesteps - self.num_timesteps % self.eval_freq
        if due > self._last_eval:
            self._last_eval = due
            point = self._evaluate_point()
            self.curve.append(point)
            self._write()
        return True

    def _on_training_end(self) -> None:
        if not self.curve or self.curve[-1]["step"] != self.num_timesteps:
            self.curve.append(self._evaluate_point())
        self.final = self._evaluate(self.final_seeds, self.final_environments)
        self._write(complete=True)

    # ------------------------------------------------------------------------------------------- evaluation

    def _evaluate(self, seeds: Sequence[int], environments: Sequence[str]) -> dict[str, Any]:
        return evaluate_tracking(self.model, seeds=seeds, environments=environments, env_kwargs=self.env_kwargs,
                                 vec_normalize=self.model.get_vec_normalize_env(), initial_theta=self.initial_theta)

    def _evaluate_point(self) -> dict[str, Any]:
        result = self._evaluate(self.seeds, ["DFENV"])["DFENV"]
        point = {"step": int(self.num_timesteps), "wall_time": time.time() - self._start,
                 **{key: result[key]["mean"] for key in METRICS}, "return": result["return"]["mean"]}
        for axis, value in zip("xyz", point["aae"]):
            self.logger.record(f"protocol/aae_{axis}", value)
        for axis, value in zip("xyz", point["rmse"]):
            self.logger.record(f"protocol/rmse_{axis}", value)
        self.logger.record("protocol/return", point["return"])
        if self.verbose >= 1:
            aae = np.round(np.asarray(point["aae"]) * 1e3, 1).tolist()
            print(f"Protocol evaluation at step {point['step']}: DFENV AAE (mm) {aae} ({point['wall_time']:.0f} s)")
        return point

    def _write(self, complete: bool = False) -> None:
        if self.log_path is None:
            return
        record = {"eval_freq": self.eval_freq, "start_step": self.start_step, "seeds": self.seeds, "initial_theta": self.initial_theta,
                  "env_kwargs": self.env_kwargs, "curve": self.curve, "final": self.final, "complete": complete}
        path = Path(self.log_path) / CURVE_FILE
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(path, lambda tmp: tmp.write_text(json.dumps(record, indent=1)))


def read_curve(run_folder: str | Path) -> dict[str, Any]:
    """The ``protocol_curve.json`` of a run folder, checked: a clear error names a missing or corrupt file."""
    path = Path(run_folder) / CURVE_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{path} does not exist: was the run trained with ProtocolEvalCallback?")
    try:
        record = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path} is not a protocol curve (invalid JSON: {exc})") from exc
    if not isinstance(record, dict) or not isinstance(record.get("curve"), list):
        raise ValueError(f"{path} is not a protocol curve (no 'curve' list)")
    return record


def join_curves(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """One protocol curve of a run trained in several run folders (resumed with ``train.py -i``), oldest first.

    A resumed folder's points replace the older folder's from its ``start_step`` on, and its wall time runs
    on from the older folder's at that step. The result has the format of ``protocol_curve.json`` with
    ``start_step`` 0, the newest folder's settings, ``final`` and ``complete``, and ``resumed_at`` (the
    resumed folders' start steps).
    """
    if not records:
        raise ValueError("no protocol curves to join")
    curve: list[dict[str, Any]] = []
    resumed_at: list[int] = []
    for record in records:
        start = int(record.get("start_step", 0))
        if start > 0:
            resumed_at.append(start)
        curve = [p for p in curve if p["step"] <= start]
        offset = curve[-1]["wall_time"] if curve else 0.0
        curve += [{**p, "wall_time": p["wall_time"] + offset} for p in record["curve"] if p["step"] > start]
    newest = records[-1]
    return {**newest, "start_step": 0, "curve": curve, "complete": bool(newest.get("complete")), "resumed_at": resumed_at}
