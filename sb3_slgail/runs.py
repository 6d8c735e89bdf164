"""The files of an rl-zoo run folder: its config, its final save, and what a killed run leaves behind.

A run folder ``logs/<algo>/<env>_<n>/`` of :mod:`sb3_slgail.zoo` holds ``<env>/config.yml`` and
``<env>/args.yml`` (written when training starts), ``--save-freq`` checkpoints (see
:mod:`sb3_slgail.checkpoints`) and, when training has ended, the final save (:func:`final_files`):
``replay_buffer.pkl`` (with ``--save-replay-buffer``), ``<env>/vecnormalize.pkl`` (if ``config.yml`` says
``normalize``) and ``<env>.zip``, written in that order, each atomically, so the model zip is the
completion marker: :func:`run_complete` checks the whole set.

A kill during a save leaves temporary files (``.<name>.<pid>.tmp``, see :func:`sb3_slgail.files.atomic_write`)
and companion files whose model zip was never written; :func:`leftovers` finds them and
:func:`clean_leftovers` removes them (``train.py -i`` does, in the folder it resumes from).
"""

from __future__ import annotations

import ast
import os
import re
from pathlib import Path
from typing import Any, Dict, List, Mapping, Union

import yaml

from sb3_slgail.files import temporary_owner

__all__ = ["clean_leftovers", "differing_keys", "final_files", "leftovers", "normalizes", "read_zoo_yaml", "run_complete"]

PathLike = Union[str, os.PathLike]

_COMPANION = re.compile(r"^(?P<prefix>.+)_(replay_buffer|vecnormalize)_(?P<steps>\d+)_steps\.pkl$")


class _ZooLoader(yaml.SafeLoader):
    """SafeLoader that reads the zoo's ``OrderedDict`` tag as a plain mapping (and no other python tag)."""


def _ordered_dict(loader: yaml.SafeLoader, node: yaml.Node) -> dict:
    (pairs,) = loader.construct_sequence(node, deep=True)
    return dict(pairs)


_ZooLoader.add_constructor("tag:yaml.org,2002:python/object/apply:collections.OrderedDict", _ordered_dict)


def read_zoo_yaml(path: PathLike) -> Dict[str, Any]:
    """An rl-zoo ``config.yml`` or ``args.yml`` as a plain mapping, read without executing any YAML python tag.

    :raises ValueError: the file cannot be parsed (or holds another python tag)
    """
    try:
        entries = yaml.load(Path(path).read_text(), Loader=_ZooLoader)  # noqa: S506 - safe subclass
    except yaml.YAMLError as exc:
        raise ValueError(f"cannot parse zoo config {path}: {' '.join(str(exc).split())}") from exc
    return dict(entries) if isinstance(entries, list) else dict(entries or {})


def normalizes(config: Dict[str, Any]) -> bool:
    """Whether a zoo ``config.yml`` mapping trains with VecNormalize (``normalize``: a bool, or a string or
    mapping of VecNormalize options, as rl-zoo reads it)."""
    value = config.get("normalize", False)
    if isinstance(value, str):
        try:
            value = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            return bool(value.strip()) and value.strip().lower() not in ("false", "none", "0")
    return bool(value) or isinstance(value, dict)


def _config(folder: Path, env_name: str, name: str) -> Dict[str, Any]:
    path = folder / env_name / name
    return read_zoo_yaml(path) if path.is_file() else {}


def final_files(folder: PathLike, env_name: str) -> List[Path]:
    """The files of a run's final save, in the order they are written (the model zip last).

    :param folder: the run folder ``logs/<algo>/<env>_<n>``
    :param env_name: the env id (``<env>``)
    """
    folder = Path(folder)
    files = []
    try:
        if _config(folder, env_name, "args.yml").get("save_replay_buffer"):
            files.append(folder / "replay_buffer.pkl")
    except ValueError:  # an args.yml with python objects: the replay buffer is not part of the check
        pass
    if normalizes(_config(folder, env_name, "config.yml")):
        files.append(folder / env_name / "vecnormalize.pkl")
    return [*files, folder / f"{env_name}.zip"]


def run_complete(folder: PathLike, env_name: str) -> bool:
    """Whether the run in ``folder`` has ended with its whole final save (every file of :func:`final_files`)."""
    return all(path.is_file() for path in final_files(folder, env_name))


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def _temporary_files(folder: Path) -> List[Path]:
    folders = [folder, *(child for child in folder.iterdir() if child.is_dir())] if folder.is_dir() else []
    return [path for sub in folders for path in sub.iterdir() if temporary_owner(path) is not None]


def leftovers(folder: PathLike) -> List[Path]:
    """What killed saves left in ``folder`` (and its sub-folders' temporary files), safe to remove.

    Temporary files of :func:`~sb3_slgail.files.atomic_write` whose process is gone; checkpoint replay
    buffers and statistics whose ``<prefix>_<N>_steps.zip`` does not exist; ``replay_buffer.pkl`` and
    ``<env>/vecnormalize.pkl`` of a final save whose ``<env>.zip`` does not exist. Nothing at all while a
    live process has a temporary file in the folder (a training still writing there).
    """
    folder = Path(folder)
    temporary = _temporary_files(folder)
    if any(_alive(temporary_owner(path)) for path in temporary):  # type: ignore[arg-type]
        return []
    found = list(temporary)
    for path in folder.glob("*_steps.pkl") if folder.is_dir() else []:
        match = _COMPANION.match(path.name)
        if match and not (folder / f"{match['prefix']}_{match['steps']}_steps.zip").exists():
            found.append(path)
    for config in folder.glob("*/config.yml") if folder.is_dir() else []:
        env_name = config.parent.name
        if not (folder / f"{env_name}.zip").exists():
            found += [path for path in (folder / "replay_buffer.pkl", config.parent / "vecnormalize.pkl") if path.exists()]
    return sorted(set(found))


def clean_leftovers(folder: PathLike) -> List[Path]:
    """Remove :func:`leftovers` of ``folder``; returns what was removed."""
    removed = leftovers(folder)
    for path in removed:
        path.unlink(missing_ok=True)
    return removed


def differing_keys(a: Any, b: Any, prefix: str = "") -> List[str]:
    """The dotted keys whose values differ between two nested mappings, e.g. two runs' zoo configs (``prefix``
    names the whole if they are not mappings)."""
    if not (isinstance(a, Mapping) and isinstance(b, Mapping)):
        return [] if a == b else [prefix or "(the whole entry)"]
    keys = sorted(set(a) | set(b), key=str)
    return [k for key in keys for k in differing_keys(a.get(key), b.get(key), f"{prefix}.{key}" if prefix else str(key))]
