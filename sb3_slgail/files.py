"""Reading and writing the files a training leaves: one clear error per bad file, atomic writes.

Every loader here raises :class:`BadFileError` (a ``ValueError``) whose message names the file and the
problem — missing, truncated or corrupt, made for another env (other spaces) or by another algorithm —
instead of the zip, pickle or torch error underneath:

* :func:`load_model` — an SB3 model zip. Before SB3 unpickles anything it checks the zip (CRC of
  every entry), its ``data`` entry and, from the zip's metadata only, which algorithm saved it (the
  policy class, read by *disassembling* its pickled reference with ``pickletools``, never executing it,
  and whether the zip holds a discriminator). Loading itself then runs SB3's ``load``, which unpickles
  the ``data`` entry with cloudpickle: **only load model zips you trust** (as with SB3 itself). SB3's
  ``.pth`` entries are read by ``torch.load`` with torch's default ``weights_only=True`` (torch ≥ 2.6).
* :func:`load_replay_buffer` — a replay buffer ``.pkl`` (SB3 pickles buffers: trusted files only),
  checked against the model's buffer class, spaces and number of envs.
* :func:`load_vecnormalize` — a ``vecnormalize.pkl`` (a pickle too), checked against the env.

:func:`atomic_write` writes a file so that a kill at any moment leaves either the old file or the
complete new one: a temporary file in the same folder, ``fsync``, ``os.replace``, ``fsync`` of the folder.
The algorithms' own ``load`` and ``load_replay_buffer`` are SB3's; the loaders and command lines of
this package (rl-zoo integration, checkpoints, the paper experiment) call the functions here.
"""

from __future__ import annotations

import base64
import io
import json
import os
import pickle
import pickletools
import re
import zipfile
import zlib
from pathlib import Path
from typing import Any, Callable, Dict, Iterator, Optional, Type, Union

from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.her.her_replay_buffer import HerReplayBuffer
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

from sb3_slgail.registry import ALGORITHMS, algorithm_class
from sb3_slgail.slgail.off_policy_gail import AdversarialImitationMixin

__all__ = [
    "BadFileError",
    "atomic_write",
    "check_model_file",
    "load_model",
    "load_replay_buffer",
    "load_vecnormalize",
    "read_vecnormalize",
    "saved_policy_name",
]

PathLike = Union[str, os.PathLike]
PathOrFile = Union[str, os.PathLike, io.BufferedIOBase]
"""A path, or a file open for binary reading (SB3's ``load`` accepts both)."""

DISCRIMINATOR_ENTRY = "adversarial.reward_net.pth"
"""The zip entry only the GAIL algorithms (SACGAIL, SLGAIL) write."""


class BadFileError(ValueError):
    """A file that cannot be used: missing, truncated or corrupt, or made for another env or algorithm.

    The message starts with the file's path and says what is wrong with it.
    """


# ------------------------------------------------------------------------------------------ writing


def atomic_write(path: PathLike, write: Callable[[Path], Any]) -> Path:
    """Write ``path`` with ``write(temporary_path)`` so that a kill at any moment leaves the old file intact.

    ``write`` writes the whole file at the temporary path ``.<name>.<pid>.tmp`` in the same folder (same
    file system); it is then flushed to disk and renamed over ``path`` (atomic on POSIX), and the folder
    is flushed so the rename survives a power loss too. On an exception the temporary file is removed.

    :param path: the file to write
    :param write: writes the complete file to the path it is given (e.g. ``model.save``)
    :return: ``path``
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        write(tmp)
        _fsync(tmp, os.O_RDONLY)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync(path.parent, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    return path


def _fsync(path: Path, flags: int) -> None:
    fd = os.open(path, flags)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def temporary_files(folder: PathLike, name_prefix: str) -> Iterator[Path]:
    """The temporary files :func:`atomic_write` leaves when killed, for files named ``<name_prefix>*``."""
    return Path(folder).glob(f".{name_prefix}*.tmp")


_TEMPORARY_NAME = re.compile(r"^\..+\.(?P<pid>\d+)\.tmp$")


def temporary_owner(path: PathLike) -> Optional[int]:
    """The pid of the process whose :func:`atomic_write` made the temporary file ``path`` (``None``: not one)."""
    match = _TEMPORARY_NAME.match(Path(path).name)
    return None if match is None else int(match["pid"])


# ------------------------------------------------------------------------------------------ model zips


def _require_file(path: Path, what: str) -> None:
    if not path.exists():
        raise BadFileError(f"{path}: {what} file does not exist")
    if not path.is_file():
        raise BadFileError(f"{path}: {what} path is not a file")


def _is_file_object(source: Any) -> bool:
    return isinstance(source, io.IOBase) or (hasattr(source, "read") and hasattr(source, "seek"))


def _name(source: Any) -> Any:
    """How an error names ``source``: its path, or an open file's name (``repr`` if it has none)."""
    if not _is_file_object(source):
        return source
    name = getattr(source, "name", None)
    return name if isinstance(name, str) else repr(source)


def _zip_metadata(source: Union[Path, io.BufferedIOBase]) -> Dict[str, Any]:
    """The zip's entry names and its parsed ``data`` JSON (nothing unpickled); a BadFileError if corrupt.
    An open file is read from its current position and left there."""
    path = _name(source)
    if _is_file_object(source):
        start = source.tell()
    else:
        _require_file(source, "model")
    try:
        with zipfile.ZipFile(source) as archive:
            bad_entry = archive.testzip()
            if bad_entry is not None:
                raise BadFileError(f"{path}: corrupt model zip (entry {bad_entry!r} fails its CRC check)")
            names = archive.namelist()
            if min((info.header_offset for info in archive.infolist()), default=0) > 0:
                # What remains of a cut zip can end with an archive it contains (the .pth entries are zips)
                raise BadFileError(f"{path}: not a zip file, or a truncated one (it does not start with a zip entry)")
            if "data" not in names:
                raise BadFileError(f"{path}: not an SB3 model zip (no 'data' entry; it holds {names[:6]})")
            data = json.loads(archive.read("data"))
    except BadFileError:
        raise
    except zipfile.BadZipFile as exc:
        raise BadFileError(f"{path}: not a zip file, or a truncated one ({exc})") from exc
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise BadFileError(f"{path}: corrupt model zip (its 'data' entry is not valid JSON: {exc})") from exc
    except (OSError, EOFError, zipfile.LargeZipFile, ValueError, zlib.error) as exc:  # e.g. a zip cut inside an entry
        raise BadFileError(f"{path}: truncated or corrupt model zip ({type(exc).__name__}: {exc})") from exc
    finally:
        if _is_file_object(source):
            source.seek(start)  # SB3 reads the file next, from where its caller left it
    if not isinstance(data, dict):
        raise BadFileError(f"{path}: corrupt model zip (its 'data' entry is not a JSON object)")
    return {"names": names, "data": data}


def saved_policy_name(data: Dict[str, Any]) -> Optional[str]:
    """``module:qualname`` of the policy class in an SB3 zip's ``data``, without unpickling anything.

    SB3 stores the class as a base64 cloudpickle; a class importable by name is pickled as a bare
    reference (two strings and ``STACK_GLOBAL``), which ``pickletools`` disassembles without executing.
    Returns ``None`` for anything else (e.g. a class pickled by value).
    """
    entry = data.get("policy_class")
    serialized = entry.get(":serialized:") if isinstance(entry, dict) else None
    if not isinstance(serialized, str):
        return None
    try:
        ops = list(pickletools.genops(base64.b64decode(serialized)))
    except Exception:  # noqa: BLE001 - not a pickle we can read: the name stays unknown
        return None
    strings = [arg for op, arg, _ in ops if op.name in ("SHORT_BINUNICODE", "BINUNICODE", "UNICODE")]
    kinds = [op.name for op, _, _ in ops if op.name not in ("PROTO", "FRAME", "MEMOIZE", "STOP")]
    if kinds == ["SHORT_BINUNICODE", "SHORT_BINUNICODE", "STACK_GLOBAL"] or kinds == [
        "BINUNICODE", "BINUNICODE", "STACK_GLOBAL"
    ]:
        return f"{strings[0]}:{strings[1]}"
    if kinds == ["GLOBAL"]:
        module, name = next(arg for op, arg, _ in ops if op.name == "GLOBAL").split(" ", 1)
        return f"{module}:{name}"
    return None


def _policy_names(algorithm: Type[BaseAlgorithm], built_only: bool = False) -> set:
    """The policy classes ``algorithm`` builds (``policy_aliases``) and, unless ``built_only``, those its earlier
    versions saved (``compatible_policies``), as ``module:qualname``."""
    policies = [*getattr(algorithm, "policy_aliases", {}).values()]
    if not built_only:
        policies += [*getattr(algorithm, "compatible_policies", ())]
    return {f"{p.__module__}:{p.__qualname__}" for p in policies}


def _is_adversarial(algorithm: Type[BaseAlgorithm]) -> bool:
    return issubclass(algorithm, AdversarialImitationMixin)


def _known_algorithms() -> Dict[str, Type[BaseAlgorithm]]:
    known = {}
    for name in ALGORITHMS:
        try:
            known[name] = algorithm_class(name)
        except ValueError:  # an optional package is missing: it cannot have saved the file either
            continue
    return known


def check_model_file(path: PathOrFile, algorithm: Type[BaseAlgorithm]) -> None:
    """Check an SB3 model zip before loading it as ``algorithm``, without unpickling anything.

    :param path: the ``.zip``, or a file open for binary reading (left at its position)
    :param algorithm: the class that will load it
    :raises BadFileError: missing, not a zip, truncated or corrupt (CRC), no or bad ``data`` entry, or
        saved by another algorithm: its policy class is not one of ``algorithm.policy_aliases`` (or of its
        ``compatible_policies``, those its earlier versions saved) but
        another registered algorithm's (:data:`sb3_slgail.registry.ALGORITHMS`), or it holds a
        discriminator and ``algorithm`` is no GAIL algorithm, or the other way round
    """
    source = path if _is_file_object(path) else Path(path)
    path = _name(source)
    metadata = _zip_metadata(source)
    policy = saved_policy_name(metadata["data"])
    adversarial = DISCRIMINATOR_ENTRY in metadata["names"]
    known = _known_algorithms()
    # Who saved it: the algorithms that build this policy today, else those that load it (an older save of theirs)
    kin = {name: cls for name, cls in known.items() if _is_adversarial(cls) == adversarial}
    owners = ([name for name, cls in kin.items() if policy in _policy_names(cls, built_only=True)]
              or [name for name, cls in kin.items() if policy in _policy_names(cls)])
    # A policy no registered algorithm uses (a custom one) is not judged; the discriminator always is.
    policy_fits = policy in _policy_names(algorithm) or not any(policy in _policy_names(cls) for cls in known.values())
    if policy_fits and _is_adversarial(algorithm) == adversarial:
        return
    unknown_owner = "a GAIL algorithm" if adversarial else "a non-GAIL algorithm"
    saved_by = " or ".join(sorted(owners)) if owners else unknown_owner
    what = "with a discriminator" if adversarial else "without a discriminator"
    raise BadFileError(
        f"{path}: a model saved by {saved_by} (policy {policy or 'unknown'}, {what}), "
        f"not by {algorithm.__name__}; load it with that algorithm"
    )


def _describe_load_error(path: Path, algorithm: Type[BaseAlgorithm], exc: Exception) -> BadFileError:
    message = str(exc)
    if "spaces do not match" in message:
        return BadFileError(f"{path}: a model for another env ({message})")
    if "Weights only load failed" in message:
        refused = re.search(r"(Unsupported global: GLOBAL \S+)|WeightsUnpickler error: ([^\n]+)", message)
        reason = (refused.group(1) or refused.group(2)).strip() if refused else "it holds more than tensors"
        return BadFileError(
            f"{path}: torch refuses a tensor file in it (weights_only=True: {reason}); SB3 model zips hold only "
            "tensors there, so this file was not written by SB3's save or was altered"
        )
    return BadFileError(f"{path}: cannot load as {algorithm.__name__} ({type(exc).__name__}: {message})")


def load_model(algorithm: Type[BaseAlgorithm], path: PathOrFile, env: Any = None, **kwargs: Any) -> BaseAlgorithm:
    """``algorithm.load(path, env, **kwargs)`` with :func:`check_model_file` first and clear errors after.

    A model whose spaces differ from ``env``'s gives "a model for another env" with both spaces.

    :param algorithm: the SB3 algorithm class
    :param path: the model ``.zip``, or a file open for binary reading (``io.BufferedIOBase``), as SB3's ``load``
    :param env: the env to attach (its spaces are checked against the model's), or ``None``
    :param kwargs: passed to ``algorithm.load`` (``device``, ``custom_objects``, hyperparameters, ...)
    :raises BadFileError: naming the file and the problem
    """
    if not _is_file_object(path):
        path = Path(path)
        if path.suffix == "" and not path.exists() and path.with_suffix(".zip").exists():
            path = path.with_suffix(".zip")  # SB3 adds the suffix too
    check_model_file(path, algorithm)
    try:
        return algorithm.load(path, env=env, **kwargs)
    except Exception as exc:  # SB3 raises many kinds on a bad file; name the file
        raise _describe_load_error(_name(path), algorithm, exc) from exc


# ------------------------------------------------------------------------------------------ pickles


def _unpickle(source: Union[Path, io.BufferedIOBase], what: str) -> Any:
    """Unpickle a file SB3 wrote (a trusted file: pickles can run code), naming it in any error; a path
    or a file open for binary reading."""
    path = _name(source)
    if not _is_file_object(source):
        _require_file(source, what)
    try:
        if _is_file_object(source):
            return pickle.load(source)
        with open(source, "rb") as file:
            return pickle.load(file)
    except (pickle.UnpicklingError, EOFError) as exc:
        raise BadFileError(f"{path}: truncated or corrupt {what} file ({type(exc).__name__}: {exc})") from exc
    except Exception as exc:  # noqa: BLE001 - e.g. a class that no longer exists; name the file
        raise BadFileError(f"{path}: cannot read the {what} file ({type(exc).__name__}: {exc})") from exc


def load_replay_buffer(model: OffPolicyAlgorithm, path: PathOrFile, truncate_last_traj: bool = True) -> None:
    """``model.load_replay_buffer(path)`` as SB3 does it, with the buffer checked against the model.

    :param model: the off-policy model that gets the buffer
    :param path: the replay buffer ``.pkl`` (a pickle: load only files you trust), or a file open for
        binary reading (``io.BufferedIOBase``), as SB3's ``load_replay_buffer``
    :param truncate_last_traj: passed to SB3 (``HerReplayBuffer`` only)
    :raises BadFileError: missing, truncated or corrupt, not a replay buffer, another buffer class than
        the model's ``replay_buffer_class``, or filled in another env (spaces or number of envs differ);
        the model then keeps its previous buffer
    """
    if not _is_file_object(path):
        path = Path(path)
        if path.suffix == "" and not path.exists():
            path = path.with_suffix(".pkl")  # SB3 adds the suffix too
    _load_checked_replay_buffer(model, path, truncate_last_traj)


def _load_checked_replay_buffer(
    model: OffPolicyAlgorithm, source: Union[Path, io.BufferedIOBase], truncate_last_traj: bool
) -> None:
    buffer = _unpickle(source, "replay buffer")
    path = _name(source)
    expected = getattr(model, "replay_buffer_class", None) or ReplayBuffer
    if not isinstance(buffer, ReplayBuffer):
        raise BadFileError(f"{path}: not a replay buffer (it holds a {type(buffer).__name__})")
    if not isinstance(buffer, expected):
        raise BadFileError(
            f"{path}: holds a {type(buffer).__name__}, but {type(model).__name__} needs a {expected.__name__} "
            f"(a replay buffer of another algorithm)"
        )
    for name, saved, wanted in (
        ("observation space", buffer.observation_space, model.observation_space),
        ("action space", buffer.action_space, model.action_space),
    ):
        if saved != wanted:
            raise BadFileError(f"{path}: a replay buffer of another env (its {name} is {saved}, the model's {wanted})")
    if buffer.n_envs != model.n_envs:
        raise BadFileError(f"{path}: a replay buffer of {buffer.n_envs} envs, but the model runs {model.n_envs}")
    # What SB3's load_replay_buffer does after unpickling (HER needs the env; the device may differ).
    if isinstance(buffer, HerReplayBuffer):
        if model.env is None:
            raise BadFileError(f"{path}: a HerReplayBuffer needs the model's env: load the model with env=...")
        buffer.set_env(model.env)
        if truncate_last_traj:
            buffer.truncate_last_trajectory()
    buffer.device = model.device
    model.replay_buffer = buffer


def read_vecnormalize(path: PathLike) -> VecNormalize:
    """The ``VecNormalize`` object of a ``vecnormalize.pkl`` (a pickle: load only files you trust).

    :raises BadFileError: missing, truncated or corrupt, or not VecNormalize statistics
    """
    path = Path(path)
    vec_normalize = _unpickle(path, "VecNormalize statistics")
    if not isinstance(vec_normalize, VecNormalize):
        raise BadFileError(f"{path}: not VecNormalize statistics (it holds a {type(vec_normalize).__name__})")
    return vec_normalize


def load_vecnormalize(path: PathLike, venv: VecEnv) -> VecNormalize:
    """``VecNormalize.load(path, venv)`` with clear errors.

    :raises BadFileError: as :func:`read_vecnormalize`, or statistics of another env (the observation
        shapes differ)
    """
    path = Path(path)
    vec_normalize = read_vecnormalize(path)
    try:
        vec_normalize.set_venv(venv)
    except (ValueError, AssertionError) as exc:
        raise BadFileError(
            f"{path}: VecNormalize statistics of another env (observation space {vec_normalize.observation_space}, "
            f"the env's {venv.observation_space})"
        ) from exc
    return vec_normalize
