"""Re-save shipped model zips whose pickled ``replay_buffer_class`` no longer exists, weights unchanged.

    python benchmarks/migrate_shipped_zips.py                      # every zip under trained-agents/
    python benchmarks/migrate_shipped_zips.py --check              # only report what would change
    python benchmarks/migrate_shipped_zips.py trained-agents/slgail/PhantomOmniTracking-v0_3

The GAIL zips saved before the restructure pickle ``RelabellingReplayBuffer`` (SAC-GAIL) or
``RelabellingSequenceReplayBuffer`` (SL-GAIL) as their ``replay_buffer_class``; those classes are gone
(the relabelling is a step of ``train()`` now), so loading warns "Could not deserialize object
replay_buffer_class" and falls back to the algorithm's default buffer. For each such zip this loads the
model with its class (the missing entry replaced by the buffer class the current algorithm builds by
default, ``ReplayBuffer`` or ``SequenceReplayBuffer``) and saves it again, then checks before replacing
the file:

* every saved tensor (policy, optimisers, entropy coefficient, discriminator and its optimiser) is
  bit-identical (``torch.equal`` and same dtype) in the old and the new zip;
* every ``data`` entry other than ``replay_buffer_class`` unpickles to the same value as before (classes
  the same object, arrays, spaces and tensors equal, schedules equal at progress 1, 0.5 and 0; the
  JSON text itself differs in memory addresses and pickle framing);
* the new zip loads without a deserialisation warning;
* a deterministic DFENV evaluation (paper protocol, evaluation seed 0) gives identical numbers
  (AAE, RMSE, AAT, return: exactly equal) for the old and the new zip.

The old file is replaced atomically only if all of these hold. A zip that loads cleanly is left alone,
so running the script again changes nothing.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import warnings
import zipfile
from collections import deque
from pathlib import Path
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import torch as th  # noqa: E402
from stable_baselines3.common.save_util import json_to_data, load_from_zip_file  # noqa: E402

from sb3_slgail.files import atomic_write, load_model  # noqa: E402
from sb3_slgail.registry import algorithm_class  # noqa: E402
from slgail_paper.agents import load_agent  # noqa: E402
from slgail_paper.evaluation import evaluate_tracking  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
ENV_ID = "PhantomOmniTracking-v0"
MIGRATED_KEY = "replay_buffer_class"


def _undeserializable(zip_path: Path, algo: str) -> list[str]:
    """Names of the ``data`` entries SB3 cannot unpickle when loading ``zip_path`` (from its warnings)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        load_model(algorithm_class(algo), zip_path, device="cpu", custom_objects={"buffer_size": 1})
    names = []
    for warning in caught:
        text = str(warning.message)
        if text.startswith("Could not deserialize object "):
            names.append(text[len("Could not deserialize object "):].split(".", 1)[0])
    return names


def _data_json(zip_path: Path) -> dict[str, Any]:
    with zipfile.ZipFile(zip_path) as archive:
        return json.loads(archive.read("data"))


def _data_values(zip_path: Path) -> dict[str, Any]:
    """The zip's ``data`` entries unpickled as SB3 does (the migrated entry is left out)."""
    with zipfile.ZipFile(zip_path) as archive:
        text = archive.read("data").decode()
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=f"Could not deserialize object {MIGRATED_KEY}")
        values = json_to_data(text)
    values.pop(MIGRATED_KEY, None)
    return values


def _same_value(a: Any, b: Any, where: str) -> list[str]:
    """Differences between two unpickled ``data`` values (classes by identity, schedules by value)."""
    if isinstance(a, type) or isinstance(b, type):
        return [] if a is b else [f"{where}: class {a!r} != {b!r}"]
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        same = isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.dtype == b.dtype and np.array_equal(a, b)
        return [] if same else [f"{where}: arrays differ"]
    if callable(a) and callable(b) and not isinstance(a, th.nn.Module):
        points = [(p, a(p), b(p)) for p in (1.0, 0.5, 0.0)]
        return [] if all(x == y for _, x, y in points) else [f"{where}: schedules differ ({points})"]
    if isinstance(a, (list, tuple, deque)) and isinstance(b, (list, tuple, deque)) and not isinstance(a, th.Tensor):
        if type(a) is not type(b) or len(a) != len(b):
            return [f"{where}: {type(a).__name__}[{len(a)}] vs {type(b).__name__}[{len(b)}]"]
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in _same_value(x, y, f"{where}[{i}]")]
    if isinstance(a, dict) and isinstance(b, dict):
        if set(a) != set(b):
            return [f"{where}: keys {sorted(map(str, set(a) ^ set(b)))} differ"]
        return [d for k in a for d in _same_value(a[k], b[k], f"{where}.{k}")]
    return _same_tree(a, b, where)


def _same_tree(a: Any, b: Any, where: str) -> list[str]:
    """Differences between two nested state dicts (tensors must be bit-identical)."""
    if isinstance(a, th.Tensor) or isinstance(b, th.Tensor):
        if not (isinstance(a, th.Tensor) and isinstance(b, th.Tensor)):
            return [f"{where}: tensor vs {type(b).__name__}"]
        if a.dtype != b.dtype or a.shape != b.shape or not th.equal(a, b):
            return [f"{where}: tensors differ"]
        return []
    if isinstance(a, dict) and isinstance(b, dict):
        if set(a) != set(b):
            return [f"{where}: keys {sorted(map(str, set(a) ^ set(b)))} differ"]
        return [d for k in a for d in _same_tree(a[k], b[k], f"{where}.{k}")]
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        if len(a) != len(b):
            return [f"{where}: lengths differ"]
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in _same_tree(x, y, f"{where}[{i}]")]
    return [] if a == b else [f"{where}: {a!r} != {b!r}"]


ADDED_DEFAULTS: dict[str, Any] = {"qf_learning_rate": None, "ent_coef_learning_rate": None, "n_steps": 1}
"""Entries newer code sets that older zips lack, at the values that keep the old behaviour: SACBase's learning
rate per optimiser (``None``: ``learning_rate``; the old SAC-GAIL used SB3's one learning rate for all) and
SB3 2.9's n-step returns (1: the one-step TD target of SB3 2.2)."""


def _check_added(values: dict[str, Any], added: list[str]) -> list[str]:
    """Entries the current classes set that the old zip lacks must be their defaults (no behaviour change).

    The per-optimiser schedules (``qf_lr_schedule``, ``ent_coef_lr_schedule``) must then equal ``lr_schedule``.
    """
    problems = []
    for key in added:
        if key in ADDED_DEFAULTS:
            if values[key] != ADDED_DEFAULTS[key]:
                problems.append(f"new data entry {key} = {values[key]!r}, not {ADDED_DEFAULTS[key]!r}")
        elif key in ("qf_lr_schedule", "ent_coef_lr_schedule"):
            problems += _same_value(values[key], values["lr_schedule"], f"data.{key} vs lr_schedule")
        else:
            problems.append(f"unexpected new data entry {key!r}")
    return problems


def _dfenv(run: Path, algo: str, zip_path: Path) -> dict[str, Any]:
    """Deterministic DFENV evaluation (seed 0) of ``zip_path`` with the run's env options and statistics."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the old zip's deserialisation warning is the point of migrating
        agent = load_agent(f"{algo}:{run}", env_id=ENV_ID)
        if zip_path != run / f"{ENV_ID}.zip":
            agent.policy = load_model(algorithm_class(algo), zip_path, device="cpu", custom_objects={"buffer_size": 1})
    result = evaluate_tracking(agent.policy, [0], ["DFENV"], agent.env_kwargs, agent.vec_normalize_path)["DFENV"]
    return {k: result[k]["per_seed"] for k in ("aae", "rmse", "aat", "return")}


def migrate(run: Path, check_only: bool = False) -> str:
    """Migrate the zip of one zoo run folder ``trained-agents/<algo>/<env>_<n>``; returns what happened."""
    algo = run.parent.name
    zip_path = run / f"{ENV_ID}.zip"
    broken = _undeserializable(zip_path, algo)
    if not broken:
        return f"{zip_path}: loads cleanly, left alone"
    if set(broken) != {MIGRATED_KEY}:
        raise SystemExit(f"{zip_path}: cannot deserialize {broken}; this script only migrates {MIGRATED_KEY!r}")
    cls = algorithm_class(algo)
    if check_only:
        return f"{zip_path}: would migrate {MIGRATED_KEY} (it cannot be deserialized)"

    old_data = _data_json(zip_path)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=f"Could not deserialize object {MIGRATED_KEY}")
        model = load_model(cls, zip_path, device="cpu", custom_objects={"buffer_size": 1})
    # The entry SB3 could not unpickle is skipped, so the model keeps what its constructor set: the
    # buffer class the current algorithm builds by default (SequenceReplayBuffer for SL-GAIL, SB3's
    # ReplayBuffer for SAC-GAIL). Saving pickles that class.
    buffer_class = model.replay_buffer_class
    model.buffer_size = old_data["buffer_size"]  # loaded with a one-slot buffer; the zip keeps the real size
    with tempfile.TemporaryDirectory() as tmp:
        new_zip = Path(tmp) / f"{ENV_ID}.zip"
        model.save(new_zip)
        problems: list[str] = []
        old_values, new_values = _data_values(zip_path), _data_values(new_zip)
        removed = sorted(set(old_values) - set(new_values))
        added = sorted(set(new_values) - set(old_values))
        if removed:
            problems.append(f"data entries {removed} would be lost")
        problems += [d for key in sorted(set(old_values) & set(new_values))
                     for d in _same_value(old_values[key], new_values[key], f"data.{key}")]
        problems += _check_added(new_values, added)
        _, old_params, old_vars = load_from_zip_file(zip_path, device="cpu", custom_objects={MIGRATED_KEY: None})
        _, new_params, new_vars = load_from_zip_file(new_zip, device="cpu")
        problems += _same_tree(old_params, new_params, "params") + _same_tree(old_vars, new_vars, "pytorch_variables")
        if _undeserializable(new_zip, algo):
            problems.append("the new zip still has entries that cannot be deserialized")
        before, after = _dfenv(run, algo, zip_path), _dfenv(run, algo, new_zip)
        if before != after:
            problems.append(f"DFENV evaluation changed: {before} -> {after}")
        if problems:
            raise SystemExit(f"{zip_path}: not migrated:\n  " + "\n  ".join(problems))
        atomic_write(zip_path, lambda path: path.write_bytes(new_zip.read_bytes()))
    n_tensors = len(_flatten(old_params)) + len(_flatten(old_vars))
    aae = np.array(before["aae"][0]) * 1e3
    return (f"{zip_path}: migrated {MIGRATED_KEY} -> {buffer_class.__module__}.{buffer_class.__qualname__}; "
            f"{n_tensors} tensors bit-identical; other data entries unchanged"
            f"{'' if not added else ' (added with their defaults: ' + ', '.join(added) + ')'}; DFENV (seed 0) identical, AAE {aae[0]:.4f} / {aae[1]:.4f} / "
            f"{aae[2]:.4f} mm, return {before['return'][0]:.6f}")


def _flatten(tree: Any) -> list[Any]:
    if isinstance(tree, dict):
        return [leaf for value in tree.values() for leaf in _flatten(value)]
    if isinstance(tree, (list, tuple)):
        return [leaf for value in tree for leaf in _flatten(value)]
    return [tree] if isinstance(tree, th.Tensor) else []


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="*", type=Path,
                        help="zoo run folders <algo>/<env>_<n> (default: every one under trained-agents/)")
    parser.add_argument("--check", action="store_true", help="report what would be migrated, change nothing")
    args = parser.parse_args(argv)
    th.set_num_threads(1)
    runs = args.runs or sorted(p.parent for p in (REPO / "trained-agents").glob(f"*/{ENV_ID}_*/{ENV_ID}.zip"))
    for run in runs:
        print(migrate(run.resolve(), check_only=args.check), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
