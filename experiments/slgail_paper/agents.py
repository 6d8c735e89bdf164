"""Load trained agents (SB3 ``.zip`` files or rl-zoo run folders) and the yardstick controller by spec.

An agent spec is one of:

* ``computed_torque`` — :class:`phantom_omni.controllers.ComputedTorqueController` (exact model);
* ``ALGO:PATH`` — an SB3 zip, e.g. ``sac:logs/sac/PhantomOmniTracking-v0_1/PhantomOmniTracking-v0.zip``;
  a ``vecnormalize.pkl`` next to it (or in its ``<env>/`` sub-folder, the zoo's layout) is picked up;
* ``ALGO:FOLDER/rl_model_N_steps.zip`` — a ``--save-freq`` checkpoint of a zoo run: its own
  ``rl_model_vecnormalize_N_steps.pkl`` (not the run's final statistics) and the run's ``env_kwargs``;
* ``ALGO:FOLDER`` — an rl-zoo run folder ``logs/<algo>/<env>_<n>/``: its ``<env>.zip`` (or
  ``best_model.zip`` with ``--best``), ``<env>/vecnormalize.pkl`` and the ``env_kwargs`` and
  ``env_wrapper`` of ``<env>/config.yml`` (the training episodes: the evaluation protocol never applies
  them, demonstrations are recorded in them).

A zoo run whose ``config.yml`` says ``normalize`` must have its statistics file (the checkpoint's own for a
checkpoint): a missing one is a :class:`~sb3_slgail.files.BadFileError` naming it, never an evaluation
on raw observations.

Algorithm names follow rl-zoo (``sac``, ``td3``, ``ppo``, ``tqc``, ``ppo_lstm``, ...) plus ours.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import gymnasium as gym
from phantom_omni.controllers import ComputedTorqueController
from rl_zoo3.utils import get_wrapper_class

from sb3_slgail.checkpoints import Checkpoint
from sb3_slgail.files import BadFileError, load_model, read_vecnormalize
from sb3_slgail.registry import algorithm_class
from sb3_slgail.runs import normalizes, read_zoo_yaml

__all__ = ["LoadedAgent", "load_agent", "read_zoo_yaml", "zoo_env_kwargs", "make_env_wrapper"]

@dataclass
class LoadedAgent:
    """A policy with what evaluating it needs: the env options and VecNormalize stats it was trained with."""

    policy: Any
    label: str
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    vec_normalize_path: Path | None = None
    source: str = ""
    env_wrapper: Any = None
    """The run's ``env_wrapper`` (rl-zoo's syntax: a class path, a ``{path: kwargs}`` mapping or a list of them;
    ``None``: none), e.g. its training-start or task-distribution wrapper; :func:`make_env_wrapper` builds it."""


def load_agent(spec: str, label: str | None = None, env_id: str = "PhantomOmniTracking-v0", best: bool = False) -> LoadedAgent:
    """Load an agent from a spec (see module docstring).

    :raises ValueError: a bad spec; :class:`~sb3_slgail.files.BadFileError` (a ``ValueError``) naming a
        missing, corrupt or mismatched model zip or ``vecnormalize.pkl`` and its problem
    """
    if spec == "computed_torque":
        return LoadedAgent(ComputedTorqueController(), label or "computed-torque", source=spec)
    if ":" not in spec:
        raise ValueError(f"agent spec {spec!r} must be 'computed_torque' or 'ALGO:PATH' (e.g. 'sac:model.zip')")
    algo, raw_path = spec.split(":", 1)
    cls = algorithm_class(algo)
    path = Path(raw_path)
    env_kwargs: dict[str, Any] = {}
    env_wrapper: Any = None
    if path.is_dir():
        zip_name = "best_model.zip" if best else f"{env_id}.zip"
        run_dir, zip_path = path, path / zip_name
    else:
        run_dir, zip_path = path.parent, path
    checkpoint = Checkpoint.from_model_path(zip_path)
    config = run_dir / env_id / "config.yml"
    if (path.is_dir() or checkpoint is not None) and config.exists():
        entries = read_zoo_yaml(config)
        env_kwargs, env_wrapper = _env_kwargs(entries, config), entries.get("env_wrapper")
    if not zip_path.exists():
        raise BadFileError(f"model file {zip_path} does not exist")
    try:
        model = load_model(cls, zip_path, device="cpu", custom_objects={"buffer_size": 1})
    except BadFileError as exc:
        raise BadFileError(f"cannot load {algo} model from {exc}") from exc
    vecnorm = _statistics(run_dir, env_id, checkpoint)
    if vecnorm is not None:
        _check_vecnormalize(vecnorm, model)
    return LoadedAgent(model, label or algo, env_kwargs, vecnorm, source=str(zip_path), env_wrapper=env_wrapper)


def _statistics(run_dir: Path, env_id: str, checkpoint: Checkpoint | None) -> Path | None:
    """The VecNormalize file of the model: a checkpoint's own first (the run's final statistics, written at its
    end, belong to another model), then ``<env>/vecnormalize.pkl``, then ``vecnormalize.pkl`` beside the zip;
    in a run whose ``config.yml`` says ``normalize``, only the first of these (no stand-in).

    :raises BadFileError: the run's ``config.yml`` says ``normalize`` and that file is missing (the policy
        would read raw observations)
    """
    candidates = ([checkpoint.vecnormalize] if checkpoint is not None else []) + [
        run_dir / env_id / "vecnormalize.pkl", run_dir / "vecnormalize.pkl"]
    config = run_dir / env_id / "config.yml"
    if config.exists() and normalizes(read_zoo_yaml(config)):
        candidates = candidates[:1]  # a zoo run's own file, no stand-in
        if not candidates[0].exists():
            raise BadFileError(f"{candidates[0]}: VecNormalize statistics file does not exist; {config} says the run "
                               "normalises its observations, so the policy cannot be run without them")
    return next((p for p in candidates if p.exists()), None)


def _check_vecnormalize(path: Path, model: Any) -> None:
    """The statistics must be readable and fit the model's observations (BadFileError naming the file)."""
    statistics = read_vecnormalize(path)
    if statistics.observation_space != model.observation_space:
        raise BadFileError(
            f"{path}: VecNormalize statistics of another env (observation space {statistics.observation_space}, "
            f"the model's {model.observation_space})"
        )


def zoo_env_kwargs(config_path: Path) -> dict[str, Any]:
    """``env_kwargs`` from an rl-zoo ``config.yml``, read without executing any YAML python tag."""
    return _env_kwargs(read_zoo_yaml(config_path), config_path)


def _env_kwargs(entries: dict[str, Any], config_path: Path) -> dict[str, Any]:
    env_kwargs = entries.get("env_kwargs") or {}
    if not isinstance(env_kwargs, dict):
        raise ValueError(f"env_kwargs in {config_path} must be a mapping, got {type(env_kwargs).__name__}")
    return env_kwargs


def make_env_wrapper(spec: Any) -> Callable[[gym.Env], gym.Env] | None:
    """The wrapper an ``env_wrapper`` entry of a zoo config names (rl-zoo's own reading of it), or ``None``.

    :raises ValueError: the entry names no importable wrapper class
    """
    if spec is None or spec == []:
        return None
    try:
        return get_wrapper_class({"env_wrapper": spec})
    except (ImportError, AttributeError, AssertionError, ValueError, TypeError) as exc:
        raise ValueError(f"env_wrapper {spec!r} names no wrapper class: {exc}") from None
