"""SB3 callback that records training episodes of a manipulator tracking env and the training scalars to Rerun."""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import KVWriter

from sb3_slgail import rerun_logging

__all__ = ["INFO_KEYS", "RerunCallback"]

INFO_KEYS = ("tip_position", "target_position", "tracking_error", "torque", "disturbance", "time")
"""The info entries a recorded env must give at every step (``link_positions`` is optional)."""


class RerunCallback(BaseCallback):
    """Record every ``log_every_episodes``-th training episode and SB3's logged scalars to Rerun.

    Works with any SB3 algorithm on any env whose step ``info`` holds :data:`INFO_KEYS`
    (``tip_position``, ``target_position``, ``tracking_error`` (m, (3,)), ``torque`` and ``disturbance``
    (per joint), ``time`` (s)) and, to draw the arm, ``link_positions`` ((n_points, 3), base to tip),
    as the Phantom Omni env does; Monitor / VecNormalize wrappers are fine. While an episode of env
    ``env_index`` is recorded, each step appends these and the (unnormalised) reward to a buffer; at
    the episode's end the buffer is sent in columns by
    :func:`sb3_slgail.rerun_logging.log_rollout` under ``{root}/episode_{k:05d}`` (``k`` counts that
    env's episodes from 0), with the timelines ``step``, ``sim_time`` and ``training_step``
    (``model.num_timesteps``), and the default blueprint is re-sent to show that latest episode.
    Every value SB3's logger dumps (losses, entropy coefficient, discriminator metrics,
    ``rollout/ep_rew_mean``, ...) goes to ``{scalars_root}/<key>`` on ``training_step``; keys excluded
    for ``"rerun"`` are skipped. Episodes still running when training ends are not logged. The
    recording stays open across ``learn()`` calls; :meth:`close` finishes it.

    From an rl-zoo hyperparameter file::

        callback:
          - sb3_slgail.callbacks.RerunCallback:
              log_every_episodes: 10
              recording_path: logs/rerun/training.rrd

    :param log_every_episodes: record episodes 0, N, 2N, ... of env ``env_index``
    :param recording_path: ``.rrd`` file to write
    :param viewer_url: stream to a running viewer at this gRPC URL instead (e.g.
        ``rerun+http://127.0.0.1:9876/proxy``); ``recording_path`` is then ignored
    :param root: entity path under which the episodes are logged
    :param scalars_root: entity path under which the logger's scalars are logged
    :param env_index: which env of the training VecEnv to record
    :param trail_length: number of past tip positions drawn as the tip trail
    :param verbose: 1 prints a line per logged episode
    """

    def __init__(
        self,
        log_every_episodes: int = 10,
        recording_path: str = "rerun/training.rrd",
        viewer_url: str | None = None,
        root: str = "train",
        scalars_root: str = "sb3",
        env_index: int = 0,
        trail_length: int = 100,
        verbose: int = 0,
    ):
        super().__init__(verbose)
        if int(log_every_episodes) < 1:
            raise ValueError(f"log_every_episodes must be a positive integer, got {log_every_episodes!r}")
        if int(env_index) < 0:
            raise ValueError(f"env_index must be >= 0, got {env_index!r}")
        if int(trail_length) < 1:
            raise ValueError(f"trail_length must be a positive integer, got {trail_length!r}")
        self.log_every_episodes = int(log_every_episodes)
        self.recording_path = recording_path
        self.viewer_url = viewer_url
        self.root = root
        self.scalars_root = scalars_root
        self.env_index = int(env_index)
        self.trail_length = int(trail_length)
        self.logged_episodes: list[int] = []
        self.recording = None
        self._writer = _ScalarWriter(self)
        self._episode = 0
        self._episode_steps = 0
        self._buffer: list[tuple[Any, ...]] = []

    def _init_callback(self) -> None:
        if self.env_index >= self.training_env.num_envs:
            raise ValueError(f"env_index {self.env_index} is out of range for {self.training_env.num_envs} envs")
        if self.recording is None:
            path = None if self.viewer_url else self.recording_path
            self.recording = rerun_logging.open_recording(path, self.viewer_url)

    def _on_training_start(self) -> None:
        if self._writer not in self.model.logger.output_formats:
            self.model.logger.output_formats.append(self._writer)
        if self._episode_steps and self.locals.get("reset_num_timesteps", True):
            self._end_episode()  # learn() reset the env: the episode in progress is over, unlogged

    def _on_step(self) -> bool:
        i = self.env_index
        done = bool(self.locals["dones"][i])
        self._episode_steps += 1
        if self._episode % self.log_every_episodes == 0:
            self._record_step(i)
            if done:
                self._log_episode()
        if done:
            self._end_episode()
        return True

    def _end_episode(self) -> None:
        self._episode += 1
        self._episode_steps = 0
        self._buffer = []

    def _on_training_end(self) -> None:
        if self._writer in self.model.logger.output_formats:
            self.model.logger.output_formats.remove(self._writer)
        self.recording.flush()

    def close(self) -> None:
        """Finish the recording (an ``.rrd`` file gets its footer); also done at interpreter exit."""
        if self.recording is not None:
            self.recording.flush()
            self.recording.disconnect()
            self.recording = None

    def _record_step(self, i: int) -> None:
        info = self.locals["infos"][i]
        missing = [key for key in INFO_KEYS if key not in info]
        if missing:
            raise ValueError(f"RerunCallback needs the env's info to hold {list(INFO_KEYS)}; env {i} lacks {missing}")
        vec_normalize = self.model.get_vec_normalize_env()
        reward = vec_normalize.get_original_reward()[i] if vec_normalize is not None else self.locals["rewards"][i]
        self._buffer.append((*(info[k] for k in INFO_KEYS), info.get("link_positions"), float(reward), self.num_timesteps))

    def _log_episode(self) -> None:
        tip, target, errors, torques, disturbance, times, links, rewards, steps = zip(*self._buffer)
        episode = rerun_logging.TrackingEpisode(
            tip=np.asarray(tip), target=np.asarray(target), errors=np.asarray(errors), torques=np.asarray(torques),
            disturbance=np.asarray(disturbance), rewards=np.asarray(rewards), times=np.asarray(times),
            links=None if any(link is None for link in links) else np.asarray(links),
        )
        prefix = rerun_logging.entity_path(self.root, f"episode_{self._episode:05d}")
        rerun_logging.log_rollout(
            self.recording, prefix, episode, label=f"episode {self._episode}",
            extra_timelines={rerun_logging.TRAINING_STEP_TIMELINE: np.asarray(steps)},
            trail_length=self.trail_length,
        )
        self.recording.send_blueprint(rerun_logging.rollout_blueprint([prefix], sorted(self._writer.paths)))
        self.logged_episodes.append(self._episode)
        if self.verbose >= 1:
            print(f"RerunCallback: logged training episode {self._episode} ({len(self._buffer)} steps) to {prefix}")


class _ScalarWriter(KVWriter):
    """Logger output format that forwards each dump's numeric values to the callback's recording."""

    def __init__(self, callback: RerunCallback):
        self.callback = callback
        self.paths: set[str] = set()

    def write(self, key_values: dict[str, Any], key_excluded: dict[str, tuple[str, ...]], step: int = 0) -> None:
        values = {
            key: float(value)
            for key, value in key_values.items()
            if isinstance(value, (int, float, np.number)) and "rerun" not in (key_excluded.get(key) or ())
        }
        rerun_logging.log_scalars(self.callback.recording, self.callback.scalars_root, step, values)
        self.paths.update(rerun_logging.entity_path(self.callback.scalars_root, key) for key in values)

    def close(self) -> None:
        """Nothing to close: the callback owns the recording."""
