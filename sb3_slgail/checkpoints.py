"""Checkpoints a training can be resumed from after a kill: find them, load them, continue the run.

A checkpoint is what :class:`~sb3_slgail.callbacks.AtomicCheckpointCallback` (and SB3's
``CheckpointCallback``) writes, in SB3's names::

    <prefix>_<N>_steps.zip                  the model (for SACGAIL/SLGAIL with the discriminator and its optimizer)
    <prefix>_replay_buffer_<N>_steps.pkl    its replay buffer (off-policy algorithms)
    <prefix>_vecnormalize_<N>_steps.pkl     its VecNormalize statistics (if the env is normalised)

Resuming (Python API)::

    from sb3_slgail.checkpoints import continue_learning, latest_checkpoint, resume

    model = resume(SLGAIL, latest_checkpoint("logs/run"), env=make_vec_env("PhantomOmniTracking-v0"))
    continue_learning(model, total_timesteps=300_000, callback=AtomicCheckpointCallback(10_000, "logs/run"))

``resume`` wraps the env in the checkpoint's VecNormalize statistics, loads the model (which resets
the env: the episode that was running is cut, the replay buffer keeps its steps) and its replay buffer;
``continue_learning`` trains the steps left to ``total_timesteps`` with the step counter continued, so
learning-rate schedules and ``learning_starts`` go on from the checkpoint. From the zoo:
``python train.py --algo ALGO --env ENV -i logs/ALGO/ENV_1/rl_model_N_steps.zip`` does the same.
"""

from __future__ import annotations

import os
import re
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional, Type, TypeVar, Union

from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecNormalize

from sb3_slgail.files import BadFileError, load_model, load_replay_buffer, load_vecnormalize

__all__ = [
    "Checkpoint", "checkpoint_paths", "continue_learning", "latest_checkpoint", "restore_replay_buffer", "resume",
]

SelfAlgorithm = TypeVar("SelfAlgorithm", bound=BaseAlgorithm)

_MODEL_NAME = re.compile(r"^(?P<prefix>.+)_(?P<steps>\d+)_steps\.zip$")


def checkpoint_paths(folder: Union[str, os.PathLike], prefix: str, num_timesteps: int) -> "Checkpoint":
    """The paths of the checkpoint at ``num_timesteps`` in ``folder`` (SB3's ``CheckpointCallback`` names)."""
    folder = Path(folder)
    return Checkpoint(
        model=folder / f"{prefix}_{num_timesteps}_steps.zip",
        replay_buffer=folder / f"{prefix}_replay_buffer_{num_timesteps}_steps.pkl",
        vecnormalize=folder / f"{prefix}_vecnormalize_{num_timesteps}_steps.pkl",
        num_timesteps=num_timesteps,
        prefix=prefix,
    )


@dataclass(frozen=True)
class Checkpoint:
    """The files of one checkpoint (the replay buffer and VecNormalize files may not exist)."""

    model: Path
    replay_buffer: Path
    vecnormalize: Path
    num_timesteps: int
    prefix: str = "rl_model"

    @classmethod
    def from_model_path(cls, path: Union[str, os.PathLike]) -> Optional["Checkpoint"]:
        """The checkpoint whose model is ``path`` (``<prefix>_<N>_steps.zip``), or ``None`` for another name."""
        path = Path(path)
        match = _MODEL_NAME.match(path.name)
        if match is None or "_replay_buffer_" in path.name or "_vecnormalize_" in path.name:
            return None
        return checkpoint_paths(path.parent, match["prefix"], int(match["steps"]))


def latest_checkpoint(folder: Union[str, os.PathLike], prefix: str = "rl_model") -> Optional[Checkpoint]:
    """The checkpoint with the most steps in ``folder`` whose model file exists (``None`` if there is none).

    With :class:`~sb3_slgail.callbacks.AtomicCheckpointCallback` a model file exists only once its
    replay buffer and VecNormalize files are complete, so the latest one is always whole.
    """
    found = [Checkpoint.from_model_path(path) for path in Path(folder).glob(f"{prefix}_*_steps.zip")]
    found = [c for c in found if c is not None and c.prefix == prefix]
    return max(found, key=lambda c: c.num_timesteps, default=None)


def _as_vec_env(env: Any) -> VecEnv:
    if isinstance(env, VecEnv):
        return env
    if isinstance(env, str):
        import gymnasium as gym

        return DummyVecEnv([lambda: gym.make(env)])
    return DummyVecEnv([lambda: env])


def resume(
    algorithm: Type[SelfAlgorithm], checkpoint: Union[Checkpoint, str, os.PathLike], env: Any, **load_kwargs: Any
) -> SelfAlgorithm:
    """Load a checkpoint to go on training it: model, replay buffer and VecNormalize statistics.

    :param algorithm: the algorithm class (``SAC``, ``RecurrentSAC``, ``SLGAIL``, ...)
    :param checkpoint: a :class:`Checkpoint` or the path of its model zip (``<prefix>_<N>_steps.zip``)
    :param env: the training env (gym id, env or VecEnv; a VecNormalize around it is replaced by the
        checkpoint's statistics)
    :param load_kwargs: passed to ``algorithm.load`` (``device``, ``demonstrations`` for GAIL, ...)
    :return: the model, at the checkpoint's step counter, with the checkpoint's replay buffer
    :raises BadFileError: a missing, corrupt or mismatched file (named); a replay buffer file that does
        not exist gives a warning instead (the model then starts with an empty buffer)
    """
    if not isinstance(checkpoint, Checkpoint):
        path = Path(checkpoint)
        found = Checkpoint.from_model_path(path)
        if found is None:
            raise BadFileError(f"{path}: not a checkpoint (its name must be <prefix>_<steps>_steps.zip)")
        checkpoint = found
    venv = _as_vec_env(env)
    if checkpoint.vecnormalize.exists():
        venv = load_vecnormalize(checkpoint.vecnormalize, venv.venv if isinstance(venv, VecNormalize) else venv)
    model = load_model(algorithm, checkpoint.model, env=venv, **load_kwargs)
    restore_replay_buffer(model, checkpoint)
    return model


def restore_replay_buffer(model: BaseAlgorithm, checkpoint: Checkpoint, truncate_last_traj: bool = True) -> None:
    """Give ``model``, loaded from ``checkpoint.model``, the checkpoint's replay buffer (if it has one).

    :raises BadFileError: the model's step counter is not the one in the checkpoint's name, or the
        replay buffer file is corrupt or mismatched; a missing replay buffer file (e.g. pruned by
        ``keep_replay_buffers``) only warns: the model then starts with an empty buffer
    """
    if model.num_timesteps != checkpoint.num_timesteps:
        raise BadFileError(
            f"{checkpoint.model}: its name says step {checkpoint.num_timesteps}, the model inside is at "
            f"step {model.num_timesteps}"
        )
    if getattr(model, "replay_buffer", None) is None:
        return
    if checkpoint.replay_buffer.exists():
        load_replay_buffer(model, checkpoint.replay_buffer, truncate_last_traj)  # type: ignore[arg-type]
    else:
        warnings.warn(f"{checkpoint.replay_buffer} does not exist: resuming with an empty replay buffer", stacklevel=2)


def continue_learning(model: SelfAlgorithm, total_timesteps: int, **learn_kwargs: Any) -> SelfAlgorithm:
    """Train ``model`` up to ``total_timesteps`` env steps in all, continuing its step counter.

    ``model.learn(total_timesteps - model.num_timesteps, reset_num_timesteps=False)``: the schedules'
    progress runs over the whole ``total_timesteps`` as in the run that was interrupted.

    :param model: e.g. from :func:`resume`
    :param total_timesteps: the run's total budget
    :param learn_kwargs: passed to ``learn`` (``callback``, ``log_interval``, ...)
    """
    return model.learn(max(total_timesteps - model.num_timesteps, 0), reset_num_timesteps=False, **learn_kwargs)
