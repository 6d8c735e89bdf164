"""SB3's CheckpointCallback, written so that a kill at any moment leaves a whole checkpoint to resume from."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

from stable_baselines3.common.callbacks import CheckpointCallback

from sb3_slgail.checkpoints import Checkpoint, checkpoint_paths
from sb3_slgail.files import atomic_write, temporary_files

__all__ = ["AtomicCheckpointCallback"]


class AtomicCheckpointCallback(CheckpointCallback):
    """Save model, replay buffer and VecNormalize statistics every ``save_freq`` steps, atomically.

    Same arguments and file names as SB3's ``CheckpointCallback`` (``<prefix>_<N>_steps.zip``,
    ``<prefix>_replay_buffer_<N>_steps.pkl``, ``<prefix>_vecnormalize_<N>_steps.pkl``), with two differences:

    * **Atomic.** Each file is written to a temporary file in the same folder, flushed to disk and renamed
      into place (:func:`sb3_slgail.files.atomic_write`), and the model zip comes last: a model file
      exists only when its replay buffer and statistics are complete, so a kill at any moment (also
      during a save) leaves the previous checkpoint, and every older one, intact. Temporary files a
      killed save left are removed when training starts.
    * **Between updates.** A checkpoint is due after ``save_freq`` calls (as SB3's) but written at the
      next rollout boundary (before the next rollout, or at the end of training): after the training
      update that followed the last stored step. Its model, buffer and counter then agree (the buffer holds
      every step the counter counts) and a resumed run goes on exactly as the uninterrupted one would,
      except that the episode that was running restarts. With ``train_freq=1`` that is the same step.

    :param save_freq: save every ``save_freq`` calls of the callback (env steps / ``n_envs``)
    :param save_path: folder of the checkpoints
    :param name_prefix: common prefix of the file names
    :param save_replay_buffer: also save the replay buffer (off-policy algorithms)
    :param save_vecnormalize: also save the ``VecNormalize`` statistics (if the env has them)
    :param keep_replay_buffers: keep the replay buffers of only this many newest checkpoints (each is as
        large as the buffer in memory); ``None`` keeps all. Older model zips are always kept.
    :param verbose: 1: print each checkpoint written; 2: also each file
    """

    def __init__(
        self,
        save_freq: int,
        save_path: str,
        name_prefix: str = "rl_model",
        save_replay_buffer: bool = False,
        save_vecnormalize: bool = False,
        keep_replay_buffers: Optional[int] = None,
        verbose: int = 0,
    ):
        if save_freq < 1:
            raise ValueError(f"save_freq must be >= 1, got {save_freq}")
        if keep_replay_buffers is not None and keep_replay_buffers < 1:
            raise ValueError(f"keep_replay_buffers must be >= 1 or None, got {keep_replay_buffers}")
        super().__init__(save_freq, save_path, name_prefix, save_replay_buffer, save_vecnormalize, verbose)
        self.keep_replay_buffers = keep_replay_buffers
        self._due = False
        self.last_checkpoint: Optional[Checkpoint] = None

    def _init_callback(self) -> None:
        super()._init_callback()
        for stale in temporary_files(self.save_path, self.name_prefix):
            stale.unlink(missing_ok=True)

    def _on_step(self) -> bool:
        if self.n_calls % self.save_freq == 0:
            self._due = True
        return True

    def _on_rollout_start(self) -> None:
        if self._due:
            self.save_checkpoint()

    def _on_training_end(self) -> None:
        if self._due:
            self.save_checkpoint()

    def save_checkpoint(self) -> Checkpoint:
        """Write the checkpoint of the model's current step now (companions first, the model zip last)."""
        self._due = False
        self.num_timesteps = self.model.num_timesteps
        checkpoint = checkpoint_paths(self.save_path, self.name_prefix, self.num_timesteps)
        written = []
        if self.save_replay_buffer and getattr(self.model, "replay_buffer", None) is not None:
            save = self.model.save_replay_buffer  # type: ignore[attr-defined]
            written.append(atomic_write(checkpoint.replay_buffer, save))
        vec_normalize = self.model.get_vec_normalize_env()
        if self.save_vecnormalize and vec_normalize is not None:
            written.append(atomic_write(checkpoint.vecnormalize, lambda path: vec_normalize.save(str(path))))
        written.append(atomic_write(checkpoint.model, self.model.save))
        if self.verbose >= 1:
            files = "" if self.verbose < 2 else f" ({', '.join(map(str, written))})"
            print(f"Saved checkpoint {checkpoint.model}{files}")
        self._prune_replay_buffers()
        self.last_checkpoint = checkpoint
        return checkpoint

    def _prune_replay_buffers(self) -> None:
        if self.keep_replay_buffers is None:
            return
        models = Path(self.save_path).glob(f"{self.name_prefix}_*_steps.zip")
        checkpoints = (Checkpoint.from_model_path(path) for path in models)
        with_buffers = sorted(
            (c for c in checkpoints if c is not None and c.prefix == self.name_prefix and c.replay_buffer.exists()),
            key=lambda c: c.num_timesteps,
        )
        for old in with_buffers[: -self.keep_replay_buffers]:
            old.replay_buffer.unlink(missing_ok=True)
