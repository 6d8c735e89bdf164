"""Expert demonstrations: collect with ``imitation.data.rollout``, save/load in imitation's format, safely.

Demonstrations are imitation ``Trajectory`` sequences (``obs`` of length T + 1, ``acts`` of length T,
env-scale actions, the observations the env emitted). They are saved with
``imitation.data.serialize.save`` (a HuggingFace ``datasets`` folder) **without infos**, plus a small
``sb3_slgail_meta.json`` describing the env they came from.

Loading never decodes pickled or jsonpickled content: :func:`load_demonstrations` reads only the
numeric ``obs``/``acts``/``rews``/``terminal`` columns with ``datasets.load_from_disk`` and ignores
``infos`` (imitation's own ``serialize.load`` decodes infos with jsonpickle, which can execute code,
and ``np.load(allow_pickle=True)`` on files). A set whose spaces do not match the env, a missing or
corrupt folder, or non-finite values fail with a :class:`DemonstrationError` naming the problem.

From the command line, for the paper's env: ``python -m slgail_paper.demonstrations``.
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import gymnasium as gym
import numpy as np
from imitation.data import rollout
from imitation.data.wrappers import RolloutInfoWrapper
from stable_baselines3.common.preprocessing import is_image_space, is_image_space_channels_first
from stable_baselines3.common.vec_env import DummyVecEnv

from sb3_slgail.common.env_spec import make_kwargs, reward_wrappers, spec_of
from sb3_slgail.common.vec_normalize import frozen_vec_normalize

__all__ = ["DemonstrationError", "collect_demonstrations", "save_demonstrations", "load_demonstrations",
           "validate_demonstrations", "flatten_transitions", "demonstration_meta", "recorded_reward_mismatch",
           "META_FILE"]

META_FILE = "sb3_slgail_meta.json"


class DemonstrationError(ValueError):
    """A demonstration set that cannot be used: missing, corrupt, or not matching the env."""


def collect_demonstrations(
    policy: Any,
    env_id: str = "PhantomOmniTracking-v0",
    n_episodes: int = 5,
    seed: int = 0,
    env_kwargs: Mapping[str, Any] | None = None,
    vec_normalize: Any = None,
    deterministic: bool = True,
    env_wrapper: Callable[[gym.Env], gym.Env] | None = None,
) -> list:
    """Roll out ``policy`` (SB3 model, recurrent or not, or anything with SB3's ``predict``).

    :param policy: the expert
    :param env_id: gym id of the env to demonstrate in
    :param n_episodes: number of complete episodes
    :param seed: seed of the env (and of imitation's rollout RNG)
    :param env_kwargs: env options (e.g. those the expert was trained with)
    :param vec_normalize: VecNormalize stats (object or path) the expert was trained with; the
        demonstrations keep the env's own (unnormalised) observations
    :param deterministic: use the expert's deterministic action
    :param env_wrapper: applied to each env after ``gym.make`` (e.g. a training-start wrapper), as rl-zoo's
        ``env_wrapper``
    :return: a list of ``imitation.data.types.TrajectoryWithRew`` without infos; ``terminal`` is ``False`` for an
        episode cut by a time limit (``truncated``), so its last step bootstraps like any other
    """
    if n_episodes < 1:
        raise ValueError(f"n_episodes must be >= 1, got {n_episodes}")
    wrap = env_wrapper or (lambda env: env)
    venv = DummyVecEnv([lambda: RolloutInfoWrapper(wrap(gym.make(env_id, **(env_kwargs or {}))))])
    venv.seed(seed)
    normalizer = frozen_vec_normalize(vec_normalize, DummyVecEnv([lambda: gym.make(env_id, **(env_kwargs or {}))])) \
        if vec_normalize is not None else None

    def act(obs: np.ndarray, state: Any, episode_start: np.ndarray):
        seen = normalizer.normalize_obs(obs) if normalizer is not None else obs
        return policy.predict(seen, state=state, episode_start=episode_start, deterministic=deterministic)

    trajectories = rollout.rollout(
        act, venv, rollout.make_sample_until(min_timesteps=None, min_episodes=n_episodes),
        rng=np.random.default_rng(seed), unwrap=True, exclude_infos=False, verbose=False,
    )
    venv.close()
    return [t.__class__(obs=t.obs, acts=t.acts, infos=None, terminal=_ended_terminal(t), rews=t.rews)
            for t in trajectories[:n_episodes]]


def _ended_terminal(trajectory: Any) -> bool:
    """Whether an episode of imitation's ``rollout`` ended in a terminal state: imitation marks every episode end
    terminal, a time-limit truncation too; SB3's VecEnv says which in the last step's ``TimeLimit.truncated``."""
    last_info = trajectory.infos[-1] if trajectory.infos is not None and len(trajectory.infos) else {}
    return bool(trajectory.terminal) and not last_info.get("TimeLimit.truncated", False)


def save_demonstrations(trajectories: Sequence, path: str | os.PathLike, env: gym.Env | None = None,
                        env_id: str | None = None, env_kwargs: Mapping[str, Any] | None = None,
                        provenance: Mapping[str, Any] | None = None) -> Path:
    """Save with ``imitation.data.serialize.save`` (infos dropped) atomically, plus a metadata file.

    The folder is written next to ``path`` and renamed into place, so an interrupted save never
    leaves a half-written set under ``path``; an existing set at ``path`` is replaced only then.

    :param trajectories: imitation ``Trajectory`` / ``TrajectoryWithRew`` sequence
    :param path: the folder to write
    :param env: the env the set was recorded in, wrappers included (gym env or VecEnv): the set is checked
        against its spaces, and the wrappers that change its reward (``sb3_slgail.common.env_spec.reward_wrappers``)
        are recorded in the metadata, so that a training env whose reward differs can be told apart
    :param env_id: gym id of the recording env (default: ``env``'s)
    :param env_kwargs: the options the recording env was made with
    :param provenance: what made the set, e.g. ``{"command": "python -m ... --episodes 300"}`` (JSON-serialisable),
        stored as the metadata's ``provenance`` so that an agent trained on the set can say how to make it again
    """
    import datasets
    from imitation.data import serialize
    from imitation.data.types import Trajectory, TrajectoryWithRew

    datasets.disable_progress_bars()
    trajectories = list(trajectories)
    validate_demonstrations(trajectories, env)
    stripped = [
        TrajectoryWithRew(obs=t.obs, acts=t.acts, infos=None, terminal=t.terminal, rews=t.rews)
        if isinstance(t, TrajectoryWithRew) else Trajectory(obs=t.obs, acts=t.acts, infos=None, terminal=t.terminal)
        for t in trajectories
    ]
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.parent))
    try:
        serialize.save(tmp / "data", stripped)
        meta = {
            "format": "imitation-1.0 huggingface dataset, no infos",
            "n_trajectories": len(stripped),
            "n_transitions": int(sum(len(t.acts) for t in stripped)),
            "observation_shape": list(np.asarray(stripped[0].obs).shape[1:]),
            "action_shape": list(np.asarray(stripped[0].acts).shape[1:]),
            "env_id": env_id or (env.spec.id if env is not None and env.spec is not None else None),
            "env_kwargs": dict(env_kwargs or {}),
        }
        if env is not None:
            meta["reward_wrappers"] = reward_wrappers(env)
        if provenance:
            meta["provenance"] = dict(provenance)
        (tmp / "data" / META_FILE).write_text(json.dumps(meta, indent=1, default=str))
        if target.exists():
            backup = target.with_name(f".{target.name}.old")
            shutil.rmtree(backup, ignore_errors=True)
            target.rename(backup)
            (tmp / "data").rename(target)
            shutil.rmtree(backup, ignore_errors=True)
        else:
            (tmp / "data").rename(target)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return target


def load_demonstrations(source: str | os.PathLike | Sequence, env: gym.Env | Any | None = None,
                        transpose_images: bool = False) -> list:
    """Load demonstrations from a folder (safely, see module docstring) or pass a sequence through.

    :param source: a folder written by :func:`save_demonstrations` / ``imitation.data.serialize.save``,
        or a sequence of ``Trajectory``
    :param env: if given (gym env or VecEnv), the set is checked against its spaces
    :param transpose_images: when ``env``'s observations are channel-first images ``(C, H, W)`` (SB3's
        ``VecTransposeImage``) and the demonstrations' are the channel-last ``(H, W, C)`` of the env they
        were recorded on, transpose them to channel-first (what the SB3 model sees)
    :raises DemonstrationError: missing/corrupt folder, wrong shapes or spaces, non-finite values
    """
    if isinstance(source, (str, os.PathLike)):
        trajectories = _read_folder(Path(source))
    else:
        trajectories = list(source)
    if transpose_images:
        trajectories = [_channel_first(t, getattr(env, "observation_space", None)) for t in trajectories]
    validate_demonstrations(trajectories, env, name=str(source) if isinstance(source, (str, os.PathLike)) else "demonstrations")
    return trajectories


def demonstration_meta(source: str | os.PathLike | Sequence) -> dict[str, Any]:
    """The metadata :func:`save_demonstrations` wrote beside a set (``env_id``, ``env_kwargs``, shapes).

    :param source: a demonstration folder, or a sequence of ``Trajectory`` (which has none)
    :return: the parsed ``sb3_slgail_meta.json``; ``{}`` for a sequence or a folder saved without one
    :raises DemonstrationError: the metadata file exists but is not a JSON object
    """
    if not isinstance(source, (str, os.PathLike)):
        return {}
    path = Path(source) / META_FILE
    if not path.is_file():
        return {}
    try:
        meta = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DemonstrationError(f"demonstration metadata {path} is corrupt: {type(exc).__name__}: {exc}") from exc
    if not isinstance(meta, dict):
        raise DemonstrationError(f"demonstration metadata {path} holds a {type(meta).__name__}, expected a JSON object")
    return meta


def recorded_reward_mismatch(meta: Mapping[str, Any], env: Any) -> dict[str, tuple[Any, Any]]:
    """Where the demonstrations' recording env and ``env`` choose their reward differently, as
    ``{what: (recorded, env's)}``.

    Two things are compared:

    - the env options whose name contains ``reward``, those both name: the recording env's from
      ``meta["env_kwargs"]``, ``env``'s from its ``spec.kwargs`` (what ``gymnasium.make`` was given);
    - the wrappers that change the reward (key ``"reward_wrappers"``, lists of ``{"entry_point", "kwargs"}``,
      see ``sb3_slgail.common.env_spec.reward_wrappers``), when the metadata records them (sets saved with
      their recording env do) and ``env`` has a spec.

    A VecEnv's first env stands for all.

    :param meta: :func:`demonstration_meta` of the set
    :param env: a gym env or SB3 VecEnv (``None``: nothing to compare)
    """
    recorded = meta.get("env_kwargs") or {}
    mismatch: dict[str, tuple[Any, Any]] = {}
    if isinstance(recorded, Mapping):
        current = make_kwargs(env)  # {} for an env not made by gymnasium.make: nothing to compare
        mismatch = {key: (recorded[key], current[key]) for key in sorted(recorded.keys() & current.keys())
                    if "reward" in key and recorded[key] != current[key]}
    recorded_wrappers = meta.get("reward_wrappers")
    if isinstance(recorded_wrappers, list) and spec_of(env) is not None:
        current_wrappers = reward_wrappers(env)
        if recorded_wrappers != current_wrappers:
            mismatch["reward_wrappers"] = (recorded_wrappers, current_wrappers)
    return mismatch


def _channel_first(trajectory: Any, observation_space: Any) -> Any:
    """``trajectory`` with channel-last image observations ``(T + 1, H, W, C)`` transposed to the channel-first
    ``(T + 1, C, H, W)`` of ``observation_space`` (as ``VecTransposeImage`` does); unchanged otherwise."""
    obs = np.asarray(trajectory.obs)
    if not (isinstance(observation_space, gym.spaces.Box) and is_image_space(observation_space, check_channels=True)
            and is_image_space_channels_first(observation_space)):
        return trajectory
    channels, height, width = observation_space.shape
    if obs.shape[1:] != (height, width, channels) or obs.shape[1:] == observation_space.shape:
        return trajectory
    return dataclasses.replace(trajectory, obs=np.ascontiguousarray(np.transpose(obs, (0, 3, 1, 2))))


def _read_folder(path: Path) -> list:
    import datasets
    from imitation.data.types import Trajectory, TrajectoryWithRew

    if not path.exists():
        raise DemonstrationError(f"demonstration folder {path} does not exist")
    if not path.is_dir():
        raise DemonstrationError(f"{path} is not a demonstration folder (expected a folder written by "
                                 "imitation.data.serialize.save); pickled or .npz files are not loaded, for safety")
    try:
        dataset = datasets.load_from_disk(str(path))
    except Exception as exc:  # datasets raises FileNotFoundError, ArrowInvalid, JSONDecodeError, ...
        raise DemonstrationError(f"cannot read demonstration folder {path}: {type(exc).__name__}: {exc}") from exc
    if not isinstance(dataset, datasets.Dataset):
        raise DemonstrationError(f"{path} holds a {type(dataset).__name__}, expected a single datasets.Dataset")
    missing = {"obs", "acts", "terminal"} - set(dataset.column_names)
    if missing:
        raise DemonstrationError(f"demonstration folder {path} lacks the columns {sorted(missing)}")
    columns = ["obs", "acts", "terminal"] + (["rews"] if "rews" in dataset.column_names else [])
    try:
        numeric = dataset.select_columns(columns).with_format("numpy")  # infos are never read, let alone decoded
        trajectories = []
        for row in numeric:
            obs = np.asarray(row["obs"], dtype=np.float32)
            acts = np.asarray(row["acts"], dtype=np.float32)
            kwargs = dict(obs=obs, acts=acts, infos=None, terminal=bool(row["terminal"]))
            trajectories.append(TrajectoryWithRew(rews=np.asarray(row["rews"], dtype=np.float32), **kwargs)
                                if "rews" in row else Trajectory(**kwargs))
    except DemonstrationError:
        raise
    except Exception as exc:
        raise DemonstrationError(f"demonstration folder {path} is corrupt: {type(exc).__name__}: {exc}") from exc
    if not trajectories:
        raise DemonstrationError(f"demonstration folder {path} holds no trajectories")
    return trajectories


def validate_demonstrations(trajectories: Sequence, env: Any | None = None, name: str = "demonstrations") -> None:
    """Check shapes, finiteness and (with ``env``) the observation/action spaces; raise clearly."""
    if len(trajectories) == 0:
        raise DemonstrationError(f"{name}: no trajectories")
    obs_space = getattr(env, "observation_space", None)
    act_space = getattr(env, "action_space", None)
    for i, t in enumerate(trajectories):
        obs, acts = np.asarray(t.obs), np.asarray(t.acts)
        if obs.ndim < 2 or acts.ndim < 2 or len(obs) != len(acts) + 1:
            raise DemonstrationError(
                f"{name}: trajectory {i} must have len(obs) == len(acts) + 1, got obs {obs.shape}, acts {acts.shape}")
        if not (np.isfinite(obs).all() and np.isfinite(acts).all()):
            raise DemonstrationError(f"{name}: trajectory {i} contains NaN or inf")
        if obs_space is not None and obs.shape[1:] != obs_space.shape:
            raise DemonstrationError(f"{name}: observations have shape {obs.shape[1:]} but the env's observation space "
                                     f"is {obs_space} — a demonstration set for another env?")
        if act_space is not None:
            if acts.shape[1:] != act_space.shape:
                raise DemonstrationError(f"{name}: actions have shape {acts.shape[1:]} but the env's action space is {act_space}")
            if isinstance(act_space, gym.spaces.Box):
                tol = 1e-5 * (1 + np.abs(act_space.high))
                if np.any(acts < act_space.low - tol) or np.any(acts > act_space.high + tol):
                    raise DemonstrationError(
                        f"{name}: trajectory {i} has actions outside the env's action space {act_space} "
                        f"(range [{acts.min():.3g}, {acts.max():.3g}]) — demonstrations must hold env-scale actions")


def flatten_transitions(trajectories: Sequence) -> dict[str, np.ndarray]:
    """Stack all transitions: ``obs``, ``acts``, ``next_obs``, ``dones`` (terminal only at true ends)."""
    obs = np.concatenate([np.asarray(t.obs[:-1]) for t in trajectories]).astype(np.float32)
    next_obs = np.concatenate([np.asarray(t.obs[1:]) for t in trajectories]).astype(np.float32)
    acts = np.concatenate([np.asarray(t.acts) for t in trajectories]).astype(np.float32)
    dones = np.concatenate([np.eye(1, len(t.acts), len(t.acts) - 1)[0] * float(t.terminal) for t in trajectories])
    return {"obs": obs, "acts": acts, "next_obs": next_obs, "dones": dones.astype(np.float32)}
