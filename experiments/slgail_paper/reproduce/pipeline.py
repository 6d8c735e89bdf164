"""The training stages of the reproduce pipeline, run through the zoo, resumable, with progress.

Per seed: SAC and SAC-LSTM (``recurrent_sac``) are trained with the zoo's ``train`` and the
``sb3_slgail/zoo_configs/`` entries; demonstrations are collected from that seed's SAC-LSTM (the paper's
expert); SAC-GAIL and SL-GAIL are trained on them. Every training is its own process
(``OMP_NUM_THREADS=1``), up to ``jobs`` at once, its output in ``logs/<stage>.log``. A stage whose result
exists is skipped; an interrupted training resumes from its newest atomic checkpoint (the zoo's
``--save-freq`` and ``-i rl_model_<N>_steps.zip``: model, replay buffer, statistics, step counter), its
old folder kept beside the new one as ``<env>_1.interrupted<k>`` (the learning curve is read from both);
one without a checkpoint starts again. A training counts as done only with its whole final save
(statistics, then the model zip, written last); what a killed save left in the folder a stage resumes from
is removed. Every child dies with the pipeline and holds ``logs/<stage>.lock`` while it runs
(:mod:`slgail_paper.reproduce.processes`): a pipeline started again while one still runs refuses to start
that stage.

Layout under the run folder::

    runs/seed<S>/<algo>/PhantomOmniTracking-v0_1/   the zoo's run folder (model, config, evaluations.npz, monitor)
    demos/seed<S>/                                  the SAC-LSTM demonstrations (imitation format)
    logs/<stage>.log                                each process's output
    logs/<stage>.lock                               held by the stage's process while it runs (its pid)
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

from sb3_slgail.checkpoints import latest_checkpoint
from sb3_slgail.runs import clean_leftovers, run_complete
from slgail_paper.reproduce.budgets import ALGORITHMS, GAIL_ALGORITHMS, Budget
from slgail_paper.reproduce.processes import StageBusyError, StageLock
from slgail_paper.zoo import TRAIN_COMMAND

__all__ = ["ENV_ID", "Stage", "plan", "run_stages", "run_folder", "stage_wall_times", "StageError"]

ENV_ID = "PhantomOmniTracking-v0"


class StageError(RuntimeError):
    """A stage's process failed; the message names the stage and its log."""


def run_folder(root: Path, algo: str, seed: int) -> Path:
    """The zoo run folder of ``algo`` trained with ``seed`` under the run folder ``root``."""
    return root / "runs" / f"seed{seed}" / algo / f"{ENV_ID}_1"


@dataclass
class Stage:
    """One unit of work: a command, the file written last when it is done, what it waits for.

    A training stage (``env_name`` set) is done when its zoo run folder holds the whole final save
    (:func:`sb3_slgail.runs.run_complete`: statistics, replay buffer if any, and ``done_file``, the model
    zip, written last); another stage when ``done_file`` exists (written atomically, last).
    """

    name: str
    command: list[str]
    done_file: Path
    work_folder: Path | None
    total_steps: int | None = None
    monitor: Path | None = None
    after: list[str] = field(default_factory=list)
    resumed_from: int = 0
    env_name: str | None = None
    cleaned: list[Path] = field(default_factory=list)

    def resume_command(self) -> list[str] | None:
        """Move an interrupted run folder aside; the command that resumes its newest checkpoint (or ``None``)."""

        if self.work_folder is None or not self.work_folder.exists():
            return None
        checkpoint = latest_checkpoint(self.work_folder)
        if checkpoint is None or self.total_steps is None:
            shutil.rmtree(self.work_folder)
            return None
        k = 1
        while (aside := self.work_folder.with_name(f"{self.work_folder.name}.interrupted{k}")).exists():
            k += 1
        self.work_folder.rename(aside)
        self.cleaned = clean_leftovers(aside)
        self.resumed_from = checkpoint.num_timesteps
        return [*self.command, "-i", str(aside / Path(checkpoint.model).name)]

    def done(self) -> bool:
        if self.env_name is not None and self.work_folder is not None:
            return run_complete(self.work_folder, self.env_name)
        return self.done_file.exists()

    def log_name(self) -> str:
        """The stage's name as a file name (its log ``logs/<log_name>.log``, its lock ``logs/<log_name>.lock``)."""
        return self.name.replace("/", "_")

    def steps_done(self) -> int:
        """Env steps of the episodes finished so far (the zoo's ``0.monitor.csv``)."""
        if self.monitor is None or not self.monitor.exists():
            return 0
        with self.monitor.open() as handle:
            rows = [line for line in handle if not line.startswith("#")]
        return self.resumed_from + sum(int(float(row["l"])) for row in csv.DictReader(rows) if row.get("l"))


def _train_stage(root: Path, algo: str, seed: int, budget: Budget) -> Stage:
    folder = run_folder(root, algo, seed)
    params = budget.zoo_params(algo)
    if algo in GAIL_ALGORITHMS:
        params.append(f"demonstrations:'{(root / 'demos' / f'seed{seed}').resolve()}'")
    command = [*TRAIN_COMMAND, "--algo", algo, "--env", ENV_ID, "-n", str(budget.timesteps[algo]),
               "--seed", str(seed), "-f", str((root / "runs" / f"seed{seed}").resolve()), "--num-threads", "1",
               "--eval-freq", str(budget.eval_freq), "--eval-episodes", str(budget.eval_episodes),
               "--log-interval", "-1", "--save-freq", str(budget.save_freq)]
    if params:
        command += ["-params", *params]
    if budget.env_kwargs:
        command += ["--env-kwargs", *budget.env_kwargs]
    after = [f"demonstrations/seed{seed}"] if algo in GAIL_ALGORITHMS else []
    return Stage(f"{algo}/seed{seed}", command, folder / f"{ENV_ID}.zip", folder, budget.timesteps[algo],
                 folder / "0.monitor.csv", after, env_name=ENV_ID)


def _demonstration_stage(root: Path, seed: int, budget: Budget) -> Stage:
    out = root / "demos" / f"seed{seed}"
    expert = run_folder(root, "recurrent_sac", seed)
    command = [sys.executable, "-m", "slgail_paper.demonstrations", "--agent", f"recurrent_sac:{expert.resolve()}",
               "--env", ENV_ID, "--episodes", str(budget.demo_episodes), "--seed", str(10_000 + seed),
               "--output", str(out.resolve())]
    return Stage(f"demonstrations/seed{seed}", command, out / "sb3_slgail_meta.json", out,
                 after=[f"recurrent_sac/seed{seed}"])


def plan(root: Path, budget: Budget, seeds: Sequence[int], algorithms: Sequence[str] = ALGORITHMS) -> list[Stage]:
    """Every stage of the pipeline for ``seeds``, in an order that respects their dependencies."""
    stages: list[Stage] = []
    for seed in seeds:
        stages += [_train_stage(root, algo, seed, budget) for algo in ("sac", "recurrent_sac") if algo in algorithms]
        if any(algo in GAIL_ALGORITHMS for algo in algorithms):
            if "recurrent_sac" not in algorithms:
                raise ValueError("the GAIL stages learn from SAC-LSTM's demonstrations: include recurrent_sac")
            stages.append(_demonstration_stage(root, seed, budget))
            stages += [_train_stage(root, algo, seed, budget) for algo in GAIL_ALGORITHMS if algo in algorithms]
    return stages


def _fmt_duration(seconds: float) -> str:
    seconds = int(max(seconds, 0))
    return f"{seconds // 3600}h{seconds % 3600 // 60:02d}m" if seconds >= 3600 else f"{seconds // 60}m{seconds % 60:02d}s"


STAGE_TIMES = "stage_times.json"
"""Wall time of every stage that ran, kept in the run folder across invocations (skipped stages keep theirs)."""


def _record_wall_time(root: Path, name: str, seconds: float) -> None:
    path = root / STAGE_TIMES
    times = json.loads(path.read_text()) if path.exists() else {}
    times[name] = round(seconds, 1)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(times, indent=1))
    tmp.replace(path)


def stage_wall_times(root: Path) -> dict[str, float]:
    """Wall time (s) of every stage that has finished in the run folder ``root``."""
    path = root / STAGE_TIMES
    return json.loads(path.read_text()) if path.exists() else {}


def run_stages(stages: Sequence[Stage], root: Path, jobs: int = 1, poll_seconds: float = 20.0,
               echo: Callable[[str], None] = print) -> dict[str, float]:
    """Run the stages not yet done, up to ``jobs`` at once; returns each stage's wall time (s).

    Prints a line when a stage starts, ends or is skipped, and every ``poll_seconds`` the steps, rate
    and ETA of each running training. Raises :class:`StageError` (after stopping the others) if one fails.
    """
    logs = root / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    pending = [s for s in stages if not s.done()]
    for stage in stages:
        if stage.done():
            echo(f"[skip] {stage.name}: {stage.done_file} exists")
    finished = {s.name for s in stages if s.done()}
    running: dict[str, tuple[Stage, subprocess.Popen, float]] = {}
    walls: dict[str, float] = {}
    total = len(pending)
    last_report = time.time()
    seen: dict[str, tuple[int, float]] = {}
    try:
        while pending or running:
            ready = [s for s in pending if all(dep in finished for dep in s.after)]
            while ready and len(running) < jobs:
                stage = ready.pop(0)
                pending.remove(stage)
                lock = StageLock(logs / f"{stage.log_name()}.lock")
                try:
                    lock.acquire()  # before the stage's folder is touched: an orphan may still write there
                except StageBusyError as exc:
                    raise StageError(f"stage {stage.name} cannot start: {exc}") from exc
                command = stage.command
                if stage.work_folder is not None and stage.work_folder.exists():
                    command = stage.resume_command() or stage.command
                    if stage.resumed_from:
                        echo(f"[resume] {stage.name} from its checkpoint at step {stage.resumed_from}")
                    else:
                        echo(f"[restart] {stage.name}: no checkpoint in the unfinished run, starting again")
                    for path in stage.cleaned:
                        echo(f"  removed {path}, left by an interrupted save")
                log = (logs / f"{stage.log_name()}.log").open("a")
                try:
                    process = lock.start(command, stdout=log, stderr=subprocess.STDOUT, env=env)
                finally:
                    lock.release()
                    log.close()
                running[stage.name] = (stage, process, time.time())
                steps = f", {stage.total_steps} steps" if stage.total_steps else ""
                echo(f"[start {total - len(pending)}/{total}] {stage.name}{steps} (log: {log.name})")
            if running:
                time.sleep(1.0)
            for name, (stage, process, started) in list(running.items()):
                code = process.poll()
                if code is None:
                    continue
                del running[name]
                walls[name] = time.time() - started
                if code != 0 or not stage.done():
                    log_path = logs / f"{stage.log_name()}.log"
                    lines = [line for line in log_path.read_text(errors="replace").splitlines() if line.strip()]
                    last = lines[-1].strip() if lines else "(empty log)"
                    raise StageError(f"stage {name} failed (exit code {code}): {last} (its log: {log_path})")
                finished.add(name)
                echo(f"[done] {name} in {_fmt_duration(walls[name])}")
                _record_wall_time(root, name, walls[name])
            if running and time.time() - last_report >= poll_seconds:
                last_report = time.time()
                for stage, _, started in running.values():
                    if stage.total_steps:
                        # The rate since the previous report: the first steps (before learning starts) are fast.
                        steps, now = stage.steps_done(), time.time()
                        before_steps, before_time = seen.get(stage.name, (stage.resumed_from, started))
                        seen[stage.name] = (steps, now)
                        rate = (steps - before_steps) / max(now - before_time, 1e-9)
                        eta_s = _fmt_duration((stage.total_steps - steps) / rate) if rate > 0 else "?"
                        echo(f"  {stage.name}: {steps}/{stage.total_steps} steps, {rate:.1f} steps/s, ETA {eta_s}")
            if not running and pending and not any(all(d in finished for d in s.after) for s in pending):
                raise StageError(f"stages {[s.name for s in pending]} wait for stages that are not planned")
    finally:
        for _, process, _ in running.values():
            process.kill()
            process.wait()
    return walls
