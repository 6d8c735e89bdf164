"""Sweeps of zoo-config variants: train each (algorithm, variant, seed) with ``train.py``, score it on the
paper's protocol while it trains, and collect the learning curves.

A *variant* is an algorithm's packaged zoo entry (``sb3_slgail/zoo_configs/<algo>.yml``) with some keys
replaced (:func:`apply_variant`); the sweep writes it as a zoo config file, adds
:class:`~slgail_paper.protocol_callback.ProtocolEvalCallback` to its ``callback:`` list and runs the zoo's
trainer on it, one process per run, with atomic checkpoints at every evaluation. Each run has its own
``-f`` folder, ``<logs>/<algo><tag>__<variant>__seed<S>/``, under which the zoo makes its usual run
folders; a run that was interrupted resumes from its newest checkpoint (``-i``, a new run folder), and
the curves of its run folders are joined into one record, ``<results>/<algo><tag>__<variant>__seed<S>.json``::

    {"algo", "config", "seed", "budget", "settings": {"zoo_config", "params"}, "demonstrations",
     "curve": [{"step", "wall_time", "aae", "rmse", "aat", "return"}, ...], "final", "complete",
     "wall_time", "resumed_at", "command"}

:func:`report` tables and plots every record of a results folder (the final model's DFENV metrics,
median over seeds, and the learning curves).
"""

from __future__ import annotations

import copy
import json
import os
import shlex
import shutil
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Optional, Sequence

import numpy as np
import yaml

from phantom_omni.registration import DFENV_ID
from sb3_slgail.checkpoints import Checkpoint, latest_checkpoint
from sb3_slgail.demonstrations import DemonstrationError, demonstration_meta
from sb3_slgail.files import atomic_write
from sb3_slgail.runs import clean_leftovers, differing_keys
from sb3_slgail.zoo import ZOO_CONFIGS
from slgail_paper.protocol_callback import CURVE_FILE, join_curves, read_curve
from slgail_paper.zoo import TRAIN_COMMAND

__all__ = [
    "TRAINING_STARTS",
    "SweepRun",
    "load_variants",
    "zoo_entry",
    "apply_variant",
    "variant_config",
    "run_sweep",
    "write_record",
    "sweep_settings",
    "check_same_config",
    "report",
    "export",
    "snapshot",
]

TRAINING_STARTS = "phantom_omni.wrappers.TrainingStarts"
"""The wrapper whose options a variant's ``training_starts`` key changes."""

GAIL_ALGOS = ("sac_gail", "slgail")

BC_CALLBACK = "sb3_slgail.callbacks.BehaviorCloningCallback"
"""A variant's behaviour-cloning warm start: a GAIL model clones its own demonstrations; any other algorithm's
callback is given the sweep's ``--demonstrations`` when it names none."""


# ----------------------------------------------------------------------------------------------- variants


def load_variants(path: str | os.PathLike) -> dict[str, dict[str, dict[str, Any]]]:
    """``{algo: {variant: changes}}`` from a variants YAML file, checked."""
    path = Path(path)
    try:
        variants = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ValueError(f"{path}: not valid YAML ({exc})") from exc
    if not isinstance(variants, dict):
        raise ValueError(f"{path}: expected a mapping algo -> variant -> changes")
    for algo, entries in variants.items():
        if not isinstance(entries, dict) or not all(isinstance(c, dict) for c in entries.values()):
            raise ValueError(f"{path}: {algo!r} must map each variant name to a mapping of changes")
    return variants


def zoo_entry(algo: str, env_id: str = DFENV_ID, base: Optional[str] = None) -> dict[str, Any]:
    """The ``env_id`` entry of the packaged ``zoo_configs/[<base>/]<algo>.yml`` (YAML merge keys resolved)."""
    path = ZOO_CONFIGS / (base or "") / f"{algo}.yml"
    if not path.is_file():
        raise ValueError(f"no packaged zoo config for {algo!r} ({path})")
    entries = yaml.safe_load(path.read_text())
    if env_id not in entries:
        raise ValueError(f"{path} has no entry for {env_id}")
    return copy.deepcopy(entries[env_id])


def _merged(base: Mapping[str, Any], changes: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` with ``changes``: a ``None`` value removes the key."""
    out = dict(base)
    for key, value in changes.items():
        if value is None:
            out.pop(key, None)
        else:
            out[key] = value
    return out


def apply_variant(entry: Mapping[str, Any], changes: Mapping[str, Any]) -> dict[str, Any]:
    """A zoo entry with a variant's changes (see ``benchmarks/recipe_variants.yml``).

    ``env_kwargs`` and ``training_starts`` (the options of the :data:`TRAINING_STARTS` wrapper in
    ``env_wrapper``) are merged key by key, a ``None`` value removing a key; ``training_starts: None``
    removes the wrapper. Any other key replaces the entry's (``None``: removes it).
    """
    entry = copy.deepcopy(dict(entry))
    changes = copy.deepcopy(dict(changes))
    if "env_kwargs" in changes:
        env_changes = changes.pop("env_kwargs")
        entry["env_kwargs"] = {} if env_changes is None else _merged(entry.get("env_kwargs") or {}, env_changes)
    if "training_starts" in changes:
        entry["env_wrapper"] = _with_training_starts(entry.get("env_wrapper"), changes.pop("training_starts"))
        if not entry["env_wrapper"]:
            del entry["env_wrapper"]
    return _merged(entry, changes)


def _wrapper_list(wrappers: Any) -> list[Any]:
    """A zoo ``env_wrapper`` value (``None``, one entry or a list of them) as a list."""
    return [] if wrappers is None else list(wrappers if isinstance(wrappers, list) else [wrappers])


def _with_training_starts(wrappers: Any, changes: Optional[Mapping[str, Any]]) -> list[Any]:
    wrappers = _wrapper_list(wrappers)
    index = next((i for i, w in enumerate(wrappers) if _wrapper_name(w) == TRAINING_STARTS), None)
    if changes is None:
        return [w for i, w in enumerate(wrappers) if i != index]
    if not isinstance(changes, Mapping):
        raise ValueError(f"training_starts must be a mapping of {TRAINING_STARTS} options or null, got {changes!r}")
    options = {} if index is None or isinstance(wrappers[index], str) else dict(wrappers[index][TRAINING_STARTS] or {})
    options = _merged(options, changes)
    if index is None:
        wrappers.append({TRAINING_STARTS: options})
    else:
        wrappers[index] = {TRAINING_STARTS: options}
    return wrappers


def _wrapper_name(wrapper: Any) -> Optional[str]:
    if isinstance(wrapper, str):
        return wrapper
    return next(iter(wrapper)) if isinstance(wrapper, Mapping) and len(wrapper) == 1 else None


def training_starts_options(entry: Mapping[str, Any]) -> Optional[dict[str, Any]]:
    """The :data:`TRAINING_STARTS` options of a zoo entry (``None``: no such wrapper)."""
    for wrapper in _wrapper_list(entry.get("env_wrapper")):
        if _wrapper_name(wrapper) == TRAINING_STARTS:
            return {} if isinstance(wrapper, str) else dict(wrapper[TRAINING_STARTS] or {})
    return None


def variant_config(algo: str, variant: str, variants: Mapping[str, Mapping[str, Any]], eval_freq: int,
                   env_id: str = DFENV_ID) -> dict[str, Any]:
    """The zoo entry a variant trains with, its protocol learning curve added.

    A variant's ``base`` key picks another packaged config folder (``base: general``:
    ``zoo_configs/general/<algo>.yml``) for :func:`apply_variant`'s changes, and its ``config`` key another
    algorithm's file in it (``config: sac``: ``zoo_configs/[<base>/]sac.yml``, for an algorithm that takes
    SAC's hyperparameters and more, as ``caps_sac``).

    The curve is evaluated from the training's protocol start (``training_starts.initial_theta``) when
    the variant changes it, else from the paper's.
    """
    if algo not in variants:
        raise ValueError(f"no variants for algorithm {algo!r}; known: {sorted(variants)}")
    if variant not in variants[algo]:
        raise ValueError(f"unknown variant {variant!r} of {algo}; known: {sorted(variants[algo])}")
    changes = dict(variants[algo][variant])
    base, config = changes.pop("base", None), changes.pop("config", algo)
    entry = apply_variant(zoo_entry(config, env_id, base), changes)
    starts = training_starts_options(entry) or {}
    curve: dict[str, Any] = {"eval_freq": int(eval_freq)}
    if "initial_theta" in starts:
        curve["initial_theta"] = [float(v) for v in starts["initial_theta"]]
    callbacks = entry.get("callback") or []
    callbacks = list(callbacks if isinstance(callbacks, list) else [callbacks])
    entry["callback"] = [*callbacks, {"slgail_paper.protocol_callback.ProtocolEvalCallback": curve}]
    return entry


# ----------------------------------------------------------------------------------------------- runs


@dataclass
class SweepRun:
    """One (algorithm, variant, seed) of a sweep and its folders.

    :param algo: the zoo's algorithm name (``sac``, ``recurrent_sac``, ``sac_gail``, ``slgail``)
    :param variant: the variant's name
    :param seed: the training seed (``train.py --seed``)
    :param logs: the sweep's log folder; the run's is ``logs/<name>``
    :param tag: suffix of the algorithm's name in the results (runs with extra ``params``)
    :param env_id: the env trained on
    """

    algo: str
    variant: str
    seed: int
    logs: Path
    tag: str = ""
    env_id: str = DFENV_ID
    params: list[str] = field(default_factory=list)

    @property
    def name(self) -> str:
        return f"{self.algo}{self.tag}__{self.variant}__seed{self.seed}"

    @property
    def folder(self) -> Path:
        return Path(self.logs) / self.name

    @property
    def config_path(self) -> Path:
        return self.folder / "zoo_config.yml"

    def run_folders(self) -> list[Path]:
        """The zoo's run folders of this run, oldest first."""
        parent = self.folder / self.algo
        found = [p for p in parent.glob(f"{self.env_id}_*") if p.is_dir() and p.name.rsplit("_", 1)[-1].isdigit()]
        return sorted(found, key=lambda p: int(p.name.rsplit("_", 1)[-1]))

    def curves(self) -> list[tuple[Path, dict[str, Any]]]:
        """``(run folder, protocol curve)`` of every run folder that has one, oldest first."""
        return [(folder, read_curve(folder)) for folder in self.run_folders() if (folder / CURVE_FILE).is_file()]

    def is_complete(self, steps: int) -> bool:
        return any(rec.get("complete") and rec["curve"] and rec["curve"][-1]["step"] >= steps for _, rec in self.curves())

    def latest_checkpoint(self) -> Optional[Checkpoint]:
        found = [c for c in (latest_checkpoint(folder) for folder in self.run_folders()) if c is not None]
        return max(found, key=lambda c: c.num_timesteps, default=None)

    def command(self, steps: int, eval_every: int, resume: Optional[Checkpoint] = None) -> list[str]:
        """The ``train.py`` arguments of this run (after :data:`slgail_paper.zoo.TRAIN_COMMAND`)."""
        argv = ["--algo", self.algo, "--env", self.env_id, "-conf", str(self.config_path), "--seed", str(self.seed),
                "-n", str(steps), "-f", str(self.folder), "--num-threads", "1", "--eval-freq", "-1",
                "--save-freq", str(eval_every), "--log-interval", "-1"]
        if resume is not None:
            argv += ["-i", str(resume.model)]
        if self.params:
            argv += ["-params", *self.params]
        return argv

    def record(self, steps: int, settings: dict[str, Any], demonstrations: Optional[str], command: str) -> dict[str, Any]:
        """The run's result: the curves of its run folders joined (a resumed folder's points replace
        the older folder's from its start step on; wall time runs on across them)."""
        records = [rec for _, rec in self.curves()]
        joined = join_curves(records) if records else {"curve": [], "final": None, "complete": False, "resumed_at": []}
        curve, final, complete, resumed_at = joined["curve"], joined["final"], joined["complete"], joined["resumed_at"]
        return {
            "algo": self.algo + self.tag, "config": self.variant, "seed": self.seed, "budget": steps,
            "settings": settings, "demonstrations": demonstrations, "curve": curve, "final": final,
            "complete": complete and bool(curve) and curve[-1]["step"] >= steps,
            "wall_time": curve[-1]["wall_time"] if curve else 0.0, "resumed_at": resumed_at, "command": command,
        }


def _write_json(path: Path, record: Any) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, lambda tmp: tmp.write_text(json.dumps(record, indent=1)))


def user_command(argv: Sequence[str]) -> str:
    """How a user runs the same training from the repository root."""
    return "python train.py " + " ".join(shlex.quote(a) for a in argv)


def run_sweep(runs: Sequence[SweepRun], variants: Mapping[str, Mapping[str, Any]], steps: int, eval_every: int,
              results: Path, demonstrations: Optional[str] = None, jobs: int = 1,
              poll_seconds: float = 5.0) -> list[dict[str, Any]]:
    """Train every run not yet complete (``jobs`` at a time), resuming interrupted ones; write their records.

    :return: the records of all ``runs``
    :raises RuntimeError: naming the runs whose training failed (their logs: ``<run folder>/train.log``)
    """
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")
    if any(needs_demonstrations(run, variants) for run in runs):
        if demonstrations is None or not Path(demonstrations).is_dir():
            raise ValueError("the GAIL algorithms and behaviour-cloning warm starts need --demonstrations FOLDER "
                             f"(got {demonstrations!r})")
        demonstrations = str(Path(demonstrations).resolve())
    todo = [sweep_settings(run, variants, eval_every, demonstrations) for run in runs]
    for run, settings in todo:
        check_same_config(run, settings["zoo_config"])
    pending = []
    for run, settings in todo:
        if run.is_complete(steps):
            print(f"[{run.name}] complete at {steps} steps", flush=True)
            continue
        run.folder.mkdir(parents=True, exist_ok=True)
        _write_text_atomic(run.config_path, yaml.safe_dump({run.env_id: settings["zoo_config"]}, sort_keys=False))
        pending.append(run)
    settings_of = {run.name: settings for run, settings in todo}
    written: dict[str, dict[str, Any]] = {}
    running: list[tuple[SweepRun, subprocess.Popen, Any]] = []
    failed: list[str] = []
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    while pending or running:
        while pending and len(running) < jobs:
            run = pending.pop(0)
            checkpoint = run.latest_checkpoint()
            argv = run.command(steps, eval_every, checkpoint)
            how = f"resuming step {checkpoint.num_timesteps}" if checkpoint else "starting"
            print(f"[{run.name}] {how}: {user_command(argv)}", flush=True)
            log = (run.folder / "train.log").open("a")
            running.append((run, subprocess.Popen([*TRAIN_COMMAND, *argv], stdout=log, stderr=subprocess.STDOUT, env=env), log))
        if running:
            time.sleep(poll_seconds)
        for run, _, _ in running:  # the records grow as the runs do: a killed sweep keeps its curves so far
            written[run.name] = write_record(run, settings_of[run.name], steps, eval_every, results, demonstrations,
                                             unless=written.get(run.name))
        for item in list(running):
            run, process, log = item
            if process.poll() is None:
                continue
            running.remove(item)
            log.close()
            if process.returncode != 0:
                failed.append(run.name)
                tail = (run.folder / "train.log").read_text().splitlines()[-3:]
                print(f"[{run.name}] failed (exit {process.returncode}): {' | '.join(tail)}", flush=True)
            else:
                print(f"[{run.name}] done", flush=True)
    records = [write_record(run, settings, steps, eval_every, results, demonstrations) for run, settings in todo]
    if failed:
        raise RuntimeError(f"training failed for {', '.join(failed)} (see <logs>/<run>/train.log)")
    return records


def check_same_config(run: SweepRun, zoo_config: Mapping[str, Any]) -> None:
    """Refuse to go on with a run whose folder holds training under another zoo config.

    A run's folder keeps the ``zoo_config.yml`` it was trained with. If its variant (or the packaged config
    under it) has changed since, resuming would train the rest of the run with other settings and join both
    parts into one record as if they were one configuration.

    :raises ValueError: naming the run, the keys that differ and the ways out
    """
    if not run.config_path.is_file() or not run.run_folders():
        return
    try:
        before = (yaml.safe_load(run.config_path.read_text()) or {}).get(run.env_id)
    except yaml.YAMLError as exc:
        raise ValueError(f"{run.config_path}: not valid YAML ({exc}); it is the config run {run.name} was "
                         "trained with") from exc
    keys = differing_keys(before, dict(zoo_config))
    if keys:
        raise ValueError(f"run {run.name} was trained with another config than its variant gives now (differs: "
                         f"{', '.join(keys)}; was: {run.config_path}): resuming it would join two configurations "
                         f"in one record. Give the changed variant a new name, or move {run.folder} away to "
                         "start it again")


def write_record(run: SweepRun, settings: dict[str, Any], steps: int, eval_every: int, results: Path,
                 demonstrations: Optional[str] = None, unless: Optional[dict[str, Any]] = None) -> dict[str, Any]:
    """Write ``<results>/<run name>.json`` from the run's folders as they are now (nothing if it has no curve yet,
    or if the record equals ``unless``, the one written last)."""
    rec = run.record(steps, settings, demonstrations, user_command(run.command(steps, eval_every)))
    if rec["curve"] and rec != unless:
        _write_json(Path(results) / f"{run.name}.json", rec)
    return rec


def sweep_settings(run: SweepRun, variants: Mapping[str, Mapping[str, Any]], eval_every: int,
                   demonstrations: Optional[str] = None) -> tuple[SweepRun, dict[str, Any]]:
    """The run with its ``-params`` completed (the GAIL demonstrations) and its settings record (the zoo entry,
    a behaviour-cloning callback of a non-GAIL algorithm given the demonstrations when it names none)."""
    entry = variant_config(run.algo, run.variant, variants, eval_every, run.env_id)
    params = list(run.params)
    if run.algo in GAIL_ALGOS:
        params.append(f"demonstrations:'{demonstrations}'")
    elif demonstrations is not None:
        entry["callback"] = [_with_demonstrations(callback, demonstrations) for callback in entry["callback"]]
    return SweepRun(**{**run.__dict__, "params": params}), {"zoo_config": entry, "params": params}


def needs_demonstrations(run: SweepRun, variants: Mapping[str, Mapping[str, Any]]) -> bool:
    """Whether the run trains on demonstrations the sweep must give: a GAIL algorithm, or a behaviour-cloning
    callback that names none."""
    if run.algo in GAIL_ALGOS:
        return True
    entry = variant_config(run.algo, run.variant, variants, 1, run.env_id)
    return any(_with_demonstrations(callback, "") != callback for callback in entry["callback"])


def _with_demonstrations(callback: Any, demonstrations: str) -> Any:
    """``callback`` (a zoo ``callback:`` item) with ``demonstrations`` if it is a behaviour-cloning callback naming
    none, else as it is."""
    if callback == BC_CALLBACK:  # named without options
        callback = {BC_CALLBACK: None}
    if not (isinstance(callback, dict) and BC_CALLBACK in callback):
        return callback
    kwargs = callback[BC_CALLBACK] or {}
    return callback if "demonstrations" in kwargs else {BC_CALLBACK: {**kwargs, "demonstrations": demonstrations}}


def _write_text_atomic(path: Path, text: str) -> None:
    atomic_write(path, lambda tmp: tmp.write_text(text))


# ----------------------------------------------------------------------------------------------- report


def _final_point(record: dict[str, Any]) -> dict[str, Any]:
    """A run's result for the summary: its final model's DFENV evaluation if it finished, else its last curve point."""
    last = record["curve"][-1]
    dfenv = (record.get("final") or {}).get("DFENV")
    if not dfenv:
        return last
    return {**last, **{k: dfenv[k]["mean"] for k in ("aae", "rmse", "aat")}}


def report(results: Path, title: str = "Training-recipe ablation", command: str = "") -> str:
    """Aggregate every record of ``results`` into ``summary.md`` and ``curves.png``; returns the markdown."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    results = Path(results)
    records = [json.loads(p.read_text()) for p in sorted(results.glob("*__*__seed*.json"))]
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in records:
        groups.setdefault((r["algo"], r["config"]), []).append(r)
    lines = [
        f"# {title}",
        "",
        "Evaluation: deterministic policy, paper protocol (fixed start, 3000 steps, paper reference).",
        "Final AAE/RMSE in mm per axis (X, Y, Z) and AAT in N·m per joint, DFENV, median over seeds",
        "(each seed's value is the evaluation of its final, saved model; a run stopped early: its last",
        f"evaluation). Made by {command or 'the sweep'}; the per-run JSONs beside this file hold every curve",
        "and the command of each run.",
        "",
        "| algo | config | budget | seeds | AAE X | AAE Y | AAE Z | RMSE X | RMSE Y | RMSE Z | AAT 1 | AAT 2 | AAT 3 | DENV AAE (X, Y, Z) | wall time/seed (s) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for (algo, name), runs in sorted(groups.items()):
        last = [_final_point(r) for r in runs if r["curve"]]
        if not last:
            continue
        aae = np.median([p["aae"] for p in last], axis=0) * 1e3
        rmse = np.median([p["rmse"] for p in last], axis=0) * 1e3
        aat = np.median([p["aat"] for p in last], axis=0)
        denv = [r["final"]["DENV"]["aae"]["mean"] for r in runs if (r.get("final") or {}).get("DENV")]
        denv_s = ", ".join(f"{v:.1f}" for v in np.median(denv, axis=0) * 1e3) if denv else "–"
        budget = max(p["step"] for p in last)
        complete = sum(bool(r.get("complete", False)) for r in runs)
        wall = np.median([p["wall_time"] for p in last])
        seeds_s = f"{len(runs)}" + ("" if complete == len(runs) else f" ({complete} complete)")
        cells = [f"{v:.1f}" for v in (*aae, *rmse)] + [f"{v:.2f}" for v in aat]
        lines.append(f"| {algo} | {name} | {budget} | {seeds_s} | " + " | ".join(cells) + f" | {denv_s} | {wall:.0f} |")
    lines += ["", "## Learning curves (DFENV AAE X / Y / Z in mm, median over the seeds that reached each step)", ""]
    for (algo, name), runs in sorted(groups.items()):
        steps_seen = sorted({p["step"] for r in runs for p in r["curve"]})
        cells = []
        for step in steps_seen:
            at = [p["aae"] for r in runs for p in r["curve"] if p["step"] == step]
            med = np.median(at, axis=0) * 1e3
            cells.append(f"{step / 1000:g}k: {med[0]:.1f} / {med[1]:.1f} / {med[2]:.1f} (n={len(at)})")
        lines.append(f"- {algo}/{name}: " + "; ".join(cells))
    text = "\n".join(lines) + "\n"
    (results / "summary.md").write_text(text)

    # One row per algorithm family, so that each row's curves get distinct colours and a readable legend.
    def family(algo: str) -> str:
        return "GAIL" if algo.startswith(GAIL_ALGOS) else algo

    order = ["sac", "recurrent_sac", "GAIL"]
    families = sorted({family(algo) for algo, _ in groups}, key=lambda f: (order.index(f) if f in order else len(order), f))
    if not families:
        return text
    fig, axes = plt.subplots(len(families), 3, figsize=(19, 3.6 * len(families)), squeeze=False)
    for (algo, name), runs in sorted(groups.items()):
        row = axes[families.index(family(algo))]
        for k, ax in enumerate(row):
            curves = [([p["step"] for p in r["curve"]], [p["aae"][k] * 1e3 for p in r["curve"]]) for r in runs]
            n = min(len(c[0]) for c in curves)
            if n == 0:
                continue
            med = np.median([c[1][:n] for c in curves], axis=0)
            ax.plot(curves[0][0][:n], med, marker="o", markersize=3, label=f"{algo}/{name} ({len(runs)} seed{'s' * (len(runs) > 1)})")
    for fam, row in zip(families, axes):
        for k, ax in enumerate(row):
            ax.set_title(f"{fam}: AAE {'XYZ'[k]} (DFENV, median over seeds)")
            ax.set_xlabel("training steps")
            ax.set_ylabel("AAE (mm)")
            ax.set_yscale("log")
            ax.grid(True, which="both", alpha=0.3)
        row[-1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    fig.tight_layout()
    fig.savefig(results / "curves.png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    return text


# ----------------------------------------------------------------------------------------------- export

_RUN_FILES = ("{env}/config.yml", "{env}/args.yml", "0.monitor.csv")
_AGENT_FILES = ("{env}.zip", "{env}/vecnormalize.pkl", *_RUN_FILES)


def export(run: SweepRun, to: Path, steps: int, results: Path, checkpoint: Optional[int] = None) -> Path:
    """Copy a finished run's agent into the zoo layout under ``to``: ``<algo>/<env>_<seed + 1>/``.

    The run folder's model, ``config.yml`` / ``args.yml`` / ``vecnormalize.pkl`` and monitor file, the
    protocol curve of the whole run (its run folders' joined, :func:`join_curves`) and ``command.txt``: the
    training command and the final DFENV AAE. Checkpoints and replay buffers stay behind.

    With ``checkpoint`` N the agent is the run's ``--save-freq`` checkpoint at N steps instead of its final model
    (e.g. when the final model was lost): its model and VecNormalize statistics, the curve of the run folders up to
    the one that saved it, cut at N (``complete`` false, ``exported_checkpoint`` N), and ``command.txt`` says so.
    The run need not be complete then.
    """
    curves = run.curves()
    if checkpoint is None:
        if not run.is_complete(steps):
            raise ValueError(f"{run.name} has no run completed at {steps} steps under {run.folder}")
        upto = max(i for i, (_, rec) in enumerate(curves) if rec.get("complete")) + 1  # later, unfinished folders are not this agent's
        source = curves[upto - 1][0]
        files = {name.format(env=run.env_id): name.format(env=run.env_id) for name in _AGENT_FILES}
    else:
        saved = [i for i, (folder, _) in enumerate(curves) if (folder / f"rl_model_{checkpoint}_steps.zip").is_file()]
        if not saved:
            raise ValueError(f"{run.name} has no checkpoint rl_model_{checkpoint}_steps.zip in a run folder with a "
                             f"protocol curve under {run.folder}")
        upto = saved[-1] + 1
        source = curves[upto - 1][0]
        files = {f"rl_model_{checkpoint}_steps.zip": f"{run.env_id}.zip",
                 f"rl_model_vecnormalize_{checkpoint}_steps.pkl": f"{run.env_id}/vecnormalize.pkl",
                 **{name.format(env=run.env_id): name.format(env=run.env_id) for name in _RUN_FILES}}
    target = Path(to) / run.algo / f"{run.env_id}_{run.seed + 1}"
    if target.exists():
        raise ValueError(f"{target} exists: remove it first (nothing was copied)")
    (target / run.env_id).mkdir(parents=True)
    for name, copy_as in files.items():
        if (source / name).exists():
            shutil.copy2(source / name, target / copy_as)
    curve = join_curves([rec for _, rec in curves[:upto]])
    if checkpoint is not None:
        curve = {**curve, "curve": [p for p in curve["curve"] if p["step"] <= checkpoint], "complete": False,
                 "final": None, "exported_checkpoint": checkpoint}
    _write_json(target / CURVE_FILE, curve)
    record_path = Path(results) / f"{run.name}.json"
    record = json.loads(record_path.read_text()) if record_path.is_file() else {}
    command = record.get("command", "(training command not recorded)")
    if checkpoint is None:
        aae = np.round(np.asarray(((record.get("final") or {}).get("DFENV") or {}).get("aae", {}).get("mean", [np.nan] * 3)) * 1e3, 1)
        trained = f"trained {steps} steps in {record.get('wall_time', float('nan')):.0f} s; DFENV AAE (mm, eval seeds 0-2): {aae.tolist()}"
    else:
        point = next((p for p in curve["curve"] if p["step"] == checkpoint), {})
        aae = np.round(np.asarray(point.get("aae", [np.nan] * 3)) * 1e3, 1)
        trained = (f"the checkpoint at {checkpoint} steps (not the final model), {point.get('wall_time', float('nan')):.0f} s "
                   f"into the training; DFENV AAE at it (mm, the training's protocol evaluation): {aae.tolist()}")
    lines = [command, f"copied from LOGS/{Path(source).relative_to(run.logs)}", trained,
             f"{CURVE_FILE}: the deterministic paper-protocol evaluations during training"]
    if record.get("demonstrations"):
        lines.append(_demonstrations_line(record["demonstrations"]))
    (target / "command.txt").write_text("\n".join(lines) + "\n")
    return target


def _demonstrations_line(folder: str) -> str:
    """``command.txt``'s line on the demonstrations a run learnt from: the command that recorded them, from the
    set's metadata (:func:`sb3_slgail.demonstrations.save_demonstrations`'s ``provenance``), so that the exported
    agent can be trained again without the sweep's folders."""
    try:
        made_by = (demonstration_meta(folder).get("provenance") or {}).get("command")
    except DemonstrationError as exc:
        return f"demonstrations ({folder}): their metadata is unreadable ({exc})"
    if not made_by:
        return f"demonstrations ({folder}): the set does not record the command that made it"
    return f"demonstrations ({folder}): {made_by}"


_RUN_FOLDER_FILES = (CURVE_FILE, "0.monitor.csv", "{env}/config.yml", "{env}/args.yml", "{env}/command.txt")


def _copy_atomic(source: Path, target: Path) -> None:
    """Copy ``source`` to ``target`` with :func:`~sb3_slgail.files.atomic_write`: a killed copy leaves no half file."""
    target.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(target, lambda temporary: shutil.copy2(source, temporary))


def snapshot(run: SweepRun, to: Path) -> Optional[Checkpoint]:
    """Copy what resumes ``run`` on another machine, without its replay buffer, to ``to/<run name>/``.

    The run's ``zoo_config.yml``; for every run folder its protocol curve, monitor file and the zoo's
    ``<env>/`` files (``config.yml``, ``args.yml``, ``command.txt``); and the run's newest checkpoint (model and
    VecNormalize statistics) in its run folder. The replay buffer (for RecurrentSAC ~1.2 GB at 1M transitions)
    stays behind: copied back into ``<logs>``, the same ``recipe.py run`` command resumes the run from the
    checkpoint with an empty replay buffer (the zoo warns; the record's ``resumed_at`` shows the break).
    Once the new checkpoint is in place, the snapshot's older checkpoints of this run are removed, so a
    snapshot holds one. Every file is copied through a temporary name (a killed snapshot leaves the
    previous one whole; its leftovers are removed by the next one, :func:`sb3_slgail.runs.clean_leftovers`).

    :return: the checkpoint copied, or ``None`` if the snapshot already held it
    :raises ValueError: the run has no checkpoint under ``<logs>``, or the snapshot holds a newer one than
        the run (e.g. ``<logs>`` was lost and the run started again): nothing is overwritten
    """
    newest = run.latest_checkpoint()
    if newest is None:
        raise ValueError(f"{run.name}: no checkpoint under {run.folder} (nothing to snapshot)")
    target = Path(to) / run.name
    held = [c for c in map(Checkpoint.from_model_path, target.glob(f"{run.algo}/{run.env_id}_*/*_steps.zip"))
            if c is not None]
    if any(c.num_timesteps > newest.num_timesteps for c in held):
        raise ValueError(f"{run.name}: the snapshot in {target} holds step {max(c.num_timesteps for c in held)}, newer "
                         f"than the run's newest checkpoint (step {newest.num_timesteps}) under {run.folder}; "
                         "nothing was copied (resume the run from the snapshot first, or remove it)")
    for folder in [target, *target.glob(f"{run.algo}/{run.env_id}_*")]:  # what a killed snapshot left
        clean_leftovers(folder)
    _copy_atomic(run.config_path, target / "zoo_config.yml")
    for folder in run.run_folders():
        for pattern in _RUN_FOLDER_FILES:
            name = pattern.format(env=run.env_id)
            if (folder / name).is_file():
                _copy_atomic(folder / name, target / run.algo / folder.name / name)
    if any(c.num_timesteps == newest.num_timesteps and c.model.parent.name == newest.model.parent.name for c in held):
        return None
    home = target / run.algo / newest.model.parent.name
    if newest.vecnormalize.is_file():
        _copy_atomic(newest.vecnormalize, home / newest.vecnormalize.name)
    _copy_atomic(newest.model, home / newest.model.name)  # last: its presence marks the checkpoint whole
    for old in held:
        for path in (old.model, old.vecnormalize, old.replay_buffer):
            path.unlink(missing_ok=True)
    return newest
