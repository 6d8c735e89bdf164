"""rl-baselines3-zoo integration: our algorithms in rl_zoo3's own ``train.py`` and ``enjoy.py``.

:func:`register` adds ``recurrent_sac``, ``slgail`` and ``sac_gail`` (every name of
:data:`sb3_slgail.registry.ALGORITHMS` the zoo lacks) to rl_zoo3's ``ALGOS``, their Optuna samplers
to ``HYPERPARAMS_SAMPLER`` (envs register through gymnasium's entry point). :func:`train` and :func:`enjoy` then
hand over to ``rl_zoo3.train.train()`` / ``rl_zoo3.enjoy.enjoy()`` — same flags, same ``logs/`` layout —
with these extensions (rl_zoo3 2.2.1 lacks them):

* :class:`ZooExperimentManager` reads the package's ``zoo_configs/<algo>.yml`` (:data:`ZOO_CONFIGS`) by default
  (``-conf PATH`` overrides), takes
  ``env_kwargs`` from the YAML entry (``--env-kwargs`` overrides single keys), turns ``lin_<x>`` strings
  of ``qf_learning_rate`` / ``ent_coef_learning_rate`` into schedules and ``reward_net_class`` /
  ``reward_net_kwargs`` strings into objects (as the zoo does for ``policy_kwargs``), and rejects an
  unknown hyperparameter or a missing demonstration folder by name before any env or model is built;
* ``--optimize --storage URL`` first creates the Optuna tables (:func:`~sb3_slgail.sweeps.prepare_storage`),
  so workers started together on a fresh database do not race on its schema; on a database URL (not a
  ``.log`` journal) the study runs on :func:`~sb3_slgail.sweeps.sweep_storage`, with Optuna's heartbeat: the
  trial of a killed worker is marked failed and retried by the others, even when the survivors have filled
  ``--max-total-trials`` before its heartbeat went stale (:class:`~sb3_slgail.sweeps.SweepStudy`), and each
  trial records its ``worker`` (host:pid);
* ``enjoy`` loads every off-policy algorithm with a one-slot replay buffer (rl_zoo3 does so only for
  its own names), and checks the model and ``vecnormalize.pkl`` files;
* ``--save-freq`` checkpoints are written by :class:`~sb3_slgail.callbacks.AtomicCheckpointCallback`:
  model, replay buffer and VecNormalize statistics together, atomically (a kill at any moment leaves
  the previous checkpoint whole), the replay buffer of the newest checkpoint only;
* a callback of the config's ``callback:`` list with a ``set_run_folder(path)`` method is given the run
  folder before training (to write its files, e.g. a learning curve, there);
* ``-i logs/<algo>/<env>_<n>/rl_model_<N>_steps.zip`` *resumes* that run: the checkpoint's model,
  replay buffer and VecNormalize statistics, the step counter continued (``reset_num_timesteps=False``)
  up to the run's ``n_timesteps`` (``-n``) in all, so learning-rate schedules go on where they were.
  ``-i`` with any other zip continues training as the zoo does (``n_timesteps`` more steps, counter
  restarted, ``replay_buffer.pkl`` of its folder if there is one). The new run gets a new folder; the
  folder ``-i`` reads from is first cleaned of what killed saves left there (:func:`sb3_slgail.runs.clean_leftovers`);
* the final ``replay_buffer.pkl``, ``vecnormalize.pkl`` and, last, the model zip are written atomically
  too: the zip marks a complete run (:func:`sb3_slgail.runs.run_complete`);
* hyperparameter values are checked before any env is built (:func:`sb3_slgail.zoo_hyperparameters.check_values`:
  types, schedule strings, the off-policy ranges of
  :func:`~sb3_slgail.common.sac_base.check_off_policy_arguments`), ``reward_net_kwargs`` strings are read
  as literals (never run), a ``-n`` that does not exceed ``learning_starts`` warns;
* every error — a missing ``-i`` file, a corrupt or mismatched model, replay buffer or statistics file
  (:class:`~sb3_slgail.files.BadFileError`), a bad hyperparameter, an unparsable ``-conf``, env options
  the env refuses, an unknown env id, a bad option, a NaN/inf in training
  (:class:`~sb3_slgail.common.divergence.TrainingDivergedError`) — ends the command with one line
  (:mod:`sb3_slgail.cli`; ``SB3_SLGAIL_TRACEBACK=1`` for the traceback), and a run that fails before
  training began removes the run folder it made.

The ``env_kwargs`` a run used are written to its ``args.yml`` (which enjoy.py reads) and ``config.yml``.
"""

from __future__ import annotations

import argparse
import difflib
import os
import shutil
import socket
import sys
import warnings
from collections import OrderedDict
from contextlib import contextmanager
from importlib import resources
from pathlib import Path
from typing import Any, Callable, Dict, Iterator, Optional, Sequence, Set, Tuple, Type

import optuna
import yaml
import rl_zoo3.exp_manager
from rl_zoo3.exp_manager import ExperimentManager
from rl_zoo3.hyperparams_opt import HYPERPARAMS_CONVERTER, HYPERPARAMS_SAMPLER
from rl_zoo3.utils import ALGOS, get_class_by_name
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.vec_env import VecEnv

from sb3_slgail.registry import ALGORITHMS, algorithm_class
from sb3_slgail.callbacks.checkpoint_callback import AtomicCheckpointCallback
from sb3_slgail.checkpoints import Checkpoint, restore_replay_buffer
from sb3_slgail.cli import ARGPARSE_WITH_ONE_LINE_ERRORS, one_line, one_line_errors
from sb3_slgail.demonstrations import DemonstrationError
from sb3_slgail.files import BadFileError, atomic_write, load_model, load_replay_buffer, load_vecnormalize
from sb3_slgail.runs import clean_leftovers
from sb3_slgail.slgail.off_policy_gail import AdversarialImitationMixin
from sb3_slgail.sweeps import SweepStudy, prepare_storage, sweep_storage
from sb3_slgail.zoo_hyperparameters import ZooConfigError, check_values, constructor_parameters, literal_kwargs

__all__ = [
    "ZOO_CONFIGS",
    "ZooConfigError",
    "ZooExperimentManager",
    "ReplayFreeLoader",
    "constructor_arguments",
    "HYPERPARAMETERS_OF",
    "default_config",
    "prepare_storage",
    "register",
    "replay_free_algorithms",
    "sweep_storage",
    "train",
    "enjoy",
    "sample_caps_sac_params",
    "sample_recurrent_sac_params",
    "sample_sac_gail_params",
    "sample_slgail_params",
]

ZOO_CONFIGS = Path(os.fspath(resources.files("sb3_slgail") / "zoo_configs"))
"""Default config folder: ``sb3_slgail/zoo_configs/``, package data (``<algo>.yml``, ``general/sac.yml``). A path,
because rl_zoo3 opens the config by file name: the package is installed as files (a wheel, editable or not)."""

ZOO_KEYS = frozenset(
    {"n_timesteps", "n_envs", "normalize", "env_kwargs", "env_wrapper", "vec_env_wrapper", "frame_stack",
     "callback", "monitor_kwargs", "noise_type", "noise_std"}
)
"""Hyperparameter keys the zoo (or :class:`ZooExperimentManager`) consumes instead of the algorithm."""

SCHEDULE_KEYS = ("qf_learning_rate", "ent_coef_learning_rate")
"""Our learning rates that take the zoo's schedule strings (``lin_3e-3``) besides numbers."""


# ------------------------------------------------------------------------------------------ samplers


def _sample_sac_core(trial: optuna.Trial) -> Dict[str, Any]:
    """SAC's search space around Table A2 (every Table A2 value lies inside its range).

    ``buffer_size`` and ``learning_starts`` are not sampled: the config's values are kept.
    """
    train_freq = trial.suggest_categorical("train_freq", [1, 4, 8, 16])
    return {
        "gamma": trial.suggest_categorical("gamma", [0.95, 0.98, 0.99, 0.995]),
        "learning_rate": trial.suggest_float("learning_rate", 1e-5, 3e-3, log=True),
        "batch_size": trial.suggest_categorical("batch_size", [64, 128, 256, 512]),
        "tau": trial.suggest_categorical("tau", [0.001, 0.005, 0.01, 0.02]),
        "train_freq": train_freq,
        "gradient_steps": train_freq,
    }


def _sample_net_arch(trial: optuna.Trial) -> list:
    return {"small": [64, 64], "medium": [256, 256], "big": [400, 300]}[
        trial.suggest_categorical("net_arch", ["small", "medium", "big"])
    ]


def _sample_sac_mlp(trial: optuna.Trial) -> Dict[str, Any]:
    """SAC's core settings and the MLP's width (the flat SAC algorithms' shared space)."""
    return {**_sample_sac_core(trial), "policy_kwargs": dict(net_arch=_sample_net_arch(trial))}


def _sample_adversarial(trial: optuna.Trial) -> Dict[str, Any]:
    """The discriminator's settings (``disc_batch_size`` is kept from the config)."""
    return {
        "disc_learning_rate": trial.suggest_float("disc_learning_rate", 1e-4, 1e-2, log=True),
        "n_disc_updates": trial.suggest_categorical("n_disc_updates", [1, 2, 4]),
        "disc_train_freq": trial.suggest_categorical("disc_train_freq", [1, 2, 4, 8]),
        "gradient_penalty": trial.suggest_categorical("gradient_penalty", [0.0, 1.0, 10.0]),
        "reward_form": trial.suggest_categorical("reward_form", ["logit", "gail", "log_d"]),
    }


def sample_recurrent_sac_params(trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict) -> Dict[str, Any]:
    """Optuna sampler for :class:`~sb3_slgail.RecurrentSAC` (rl_zoo3's sampler signature).

    SAC's core settings plus the separate critic and α learning rates, the window (``sequence_length``,
    ``burn_in``, ``hidden_state_init``) and the LSTM width; ``batch_size`` stays a multiple of
    ``sequence_length``.

    :param trial: the Optuna trial
    :param n_actions: action dimension (unused)
    :param n_envs: number of training envs (unused)
    :param additional_args: the zoo's extra arguments (unused)
    :return: constructor keyword arguments
    """
    hyperparams = _sample_sac_core(trial)
    hyperparams.update(
        qf_learning_rate=trial.suggest_float("qf_learning_rate", 1e-4, 1e-2, log=True),
        ent_coef_learning_rate=trial.suggest_float("ent_coef_learning_rate", 1e-5, 3e-3, log=True),
        sequence_length=trial.suggest_categorical("sequence_length", [8, 16, 32]),
        burn_in=trial.suggest_categorical("burn_in", [0, 4, 8]),
        hidden_state_init=trial.suggest_categorical("hidden_state_init", ["stored", "zeros"]),
        policy_kwargs=dict(
            net_arch=_sample_net_arch(trial),
            lstm_hidden_size=trial.suggest_categorical("lstm_hidden_size", [64, 128, 256]),
        ),
    )
    return hyperparams


def sample_sac_gail_params(trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict) -> Dict[str, Any]:
    """Optuna sampler for :class:`~sb3_slgail.SACGAIL`: SAC's core settings and the discriminator's.

    :param trial: the Optuna trial
    :param n_actions: action dimension (unused)
    :param n_envs: number of training envs (unused)
    :param additional_args: the zoo's extra arguments (unused)
    :return: constructor keyword arguments
    """
    return {**_sample_sac_mlp(trial), **_sample_adversarial(trial)}


def sample_caps_sac_params(trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict) -> Dict[str, Any]:
    """Optuna sampler for :class:`~sb3_slgail.CAPSSAC`: SAC's core settings and the two CAPS weights and σ.

    :param trial: the Optuna trial
    :param n_actions: action dimension (unused)
    :param n_envs: number of training envs (unused)
    :param additional_args: the zoo's extra arguments (unused)
    :return: constructor keyword arguments
    """
    return {
        **_sample_sac_mlp(trial),
        "temporal_smoothness": trial.suggest_float("temporal_smoothness", 0.01, 10.0, log=True),
        "spatial_smoothness": trial.suggest_float("spatial_smoothness", 0.01, 10.0, log=True),
        "smoothness_noise_std": trial.suggest_categorical("smoothness_noise_std", [0.01, 0.05, 0.1, 0.2]),
    }


def sample_slgail_params(trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict) -> Dict[str, Any]:
    """Optuna sampler for :class:`~sb3_slgail.SLGAIL`: RecurrentSAC's space and the discriminator's.

    :param trial: the Optuna trial
    :param n_actions: action dimension (unused)
    :param n_envs: number of training envs (unused)
    :param additional_args: the zoo's extra arguments (unused)
    :return: constructor keyword arguments
    """
    return {**sample_recurrent_sac_params(trial, n_actions, n_envs, additional_args), **_sample_adversarial(trial)}


SAMPLERS: Dict[str, Callable[..., Dict[str, Any]]] = {
    "recurrent_sac": sample_recurrent_sac_params,
    "sac_gail": sample_sac_gail_params,
    "slgail": sample_slgail_params,
    "caps_sac": sample_caps_sac_params,
}


# ------------------------------------------------------------------------------------------ registration


def register() -> None:
    """Register our algorithms, their samplers and trial converters with rl_zoo3 (idempotent). Envs are
    registered by their own packages (gymnasium 1.x: on import, or with an ``package:EnvId`` id, or
    rl-zoo's ``--gym-packages``); the project's ``train.py`` imports the Phantom Omni envs."""
    for name in ALGORITHMS:
        if name not in ALGOS:
            ALGOS[name] = algorithm_class(name)
    for name, sampler in SAMPLERS.items():
        HYPERPARAMS_SAMPLER.setdefault(name, sampler)
        HYPERPARAMS_CONVERTER.setdefault(name, _trial_converter(sampler))


def _trial_converter(sampler: Callable[..., Dict[str, Any]]) -> Callable[[Dict[str, Any]], Dict[str, Any]]:
    """rl_zoo3's converter for ``train.py --trial-id``: a stored trial's params → constructor arguments,
    by running ``sampler`` on an ``optuna.trial.FixedTrial`` of them."""
    return lambda params: sampler(optuna.trial.FixedTrial(params), 0, 1, {})


HYPERPARAMETERS_OF: Dict[str, str] = {"caps_sac": "sac"}
"""Algorithms that take another one's hyperparameters (and add their own, with defaults): with no config file
of their own they read that one's, ours or rl_zoo3's (``--algo caps_sac --env HalfCheetah-v4`` trains with the
zoo's tuned SAC values)."""


def default_config(algo: str, env_id: str, zoo_default: str) -> str:
    """``ZOO_CONFIGS/<algo>.yml`` if it has an entry for ``env_id`` (or the zoo has no file for ``algo``),
    else rl_zoo3's own ``zoo_default``, so e.g. ``--algo sac --env HalfCheetah-v4`` keeps the zoo's values.
    An algorithm of :data:`HYPERPARAMETERS_OF` without a file of its own, here or in the zoo, reads the
    config its hyperparameters come from.

    :param algo: algorithm name
    :param env_id: gym id
    :param zoo_default: the path rl_zoo3 would read
    """
    source = HYPERPARAMETERS_OF.get(algo)
    if source is not None and not (ZOO_CONFIGS / f"{algo}.yml").is_file() and not Path(zoo_default).is_file():
        return default_config(source, env_id, str(Path(zoo_default).with_name(f"{source}.yml")))
    ours = ZOO_CONFIGS / f"{algo}.yml"
    if not ours.is_file():
        return zoo_default
    if not Path(zoo_default).is_file() or env_id in (yaml.safe_load(ours.read_text()) or {}):
        return str(ours)
    return zoo_default


def constructor_arguments(cls: Type[BaseAlgorithm]) -> Set[str]:
    """Keyword arguments ``cls(...)`` accepts, following ``**kwargs`` up the MRO (SLGAIL → RecurrentSAC)."""
    return set(constructor_parameters(cls))


# ------------------------------------------------------------------------------------------ experiment manager


class ZooExperimentManager(ExperimentManager):
    """rl_zoo3's ``ExperimentManager`` with our defaults and checks (see the module docstring); same arguments."""

    def __init__(self, *args: Any, config: Optional[str] = None, **kwargs: Any):
        super().__init__(*args, config=config, **kwargs)
        if config is None:
            self.config = default_config(self.algo, self.env_name.gym_id, zoo_default=self.config)
        self.checkpoint = Checkpoint.from_model_path(self.trained_agent) if self.continue_training else None
        """The checkpoint ``-i`` resumes (``None``: not resuming a checkpoint)."""
        self.created_run_folder = False
        """Whether this manager made its run folder ``save_path`` (a failed run's folder is removed)."""
        self.learning_began = False
        """Whether ``learn`` was called (a run that fails later keeps its folder: logs, checkpoints)."""
        if self.continue_training:
            for path in clean_leftovers(Path(self.trained_agent).parent):
                print(f"Removed {path}, left by an interrupted save")

    def read_hyperparameters(self) -> Tuple[Dict[str, Any], Dict[str, Any]]:
        self._check_config_file()
        with _swapped(self, "env_kwargs", {}):  # rl_zoo3 >= 2.3 would replace the YAML's env_kwargs whole
            hyperparams, saved_hyperparams = super().read_hyperparameters()
        self._check_hyperparameters(hyperparams)
        env_kwargs = {**(hyperparams.pop("env_kwargs", None) or {}), **self.env_kwargs}
        if self.eval_env_kwargs is self.env_kwargs:  # no --eval-env-kwargs: evaluate like training
            self.eval_env_kwargs = env_kwargs
        self.env_kwargs = self.args.env_kwargs = env_kwargs  # args.yml records them for enjoy.py
        if env_kwargs:
            saved_hyperparams["env_kwargs"] = env_kwargs
            saved_hyperparams = OrderedDict(sorted(saved_hyperparams.items()))
        return hyperparams, saved_hyperparams

    def _check_config_file(self) -> None:
        """A YAML config that cannot be read or parsed fails here, naming the file (and the line)."""
        if not str(self.config).endswith((".yml", ".yaml")):
            return
        try:
            yaml.safe_load(Path(self.config).read_text())
        except OSError as exc:
            raise ZooConfigError(f"{self.config}: cannot read the config ({exc.strerror or exc})") from exc
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
            problem = getattr(exc, "problem", None) or one_line(exc)
            raise ZooConfigError(f"{self.config}: not valid YAML ({where}{problem})") from exc

    def _check_hyperparameters(self, hyperparams: Dict[str, Any]) -> None:
        """Unknown keys, bad values and a missing demonstration folder fail here, naming the key or the path."""
        cls = ALGOS[self.algo]
        source = f"{self.config} or -params"
        accepted = constructor_arguments(cls)
        for key in sorted(set(hyperparams) - accepted - ZOO_KEYS):
            close = difflib.get_close_matches(key, accepted | ZOO_KEYS, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ";"
            raise ZooConfigError(
                f"unknown hyperparameter {key!r} for {self.algo} ({cls.__name__}) on {self.env_name.gym_id} "
                f"(from {source}){hint} {cls.__name__} takes: {', '.join(sorted(accepted))}; "
                f"the zoo also reads: {', '.join(sorted(ZOO_KEYS))}"
            )
        check_values(cls, hyperparams, source)
        if issubclass(cls, AdversarialImitationMixin):
            self._check_demonstrations(hyperparams.get("demonstrations"), source)

    def _check_demonstrations(self, path: Any, source: str) -> None:
        make = f"python -m slgail_paper.demonstrations --agent <expert> --env {self.env_name.gym_id} --output <folder>"
        if path is None:
            raise DemonstrationError(
                f"{self.algo} on {self.env_name.gym_id} needs a demonstrations folder: set "
                f"'demonstrations: <folder>' in {self.config} or pass -params demonstrations:\"'<folder>'\" "
                f"(make one with `{make}`)"
            )
        if not isinstance(path, str) or not Path(path).is_dir():
            raise DemonstrationError(
                f"demonstrations folder {path!r} for {self.algo} on {self.env_name.gym_id} (from {source}) "
                f"does not exist; make it with `{make}` or pass -params demonstrations:\"'<folder>'\""
            )

    @staticmethod
    def _preprocess_schedules(hyperparams: Dict[str, Any]) -> Dict[str, Any]:
        hyperparams = ExperimentManager._preprocess_schedules(hyperparams)
        for key in SCHEDULE_KEYS:
            if hyperparams.get(key) is not None:
                try:
                    as_learning_rate = {"learning_rate": hyperparams[key]}
                    hyperparams[key] = ExperimentManager._preprocess_schedules(as_learning_rate)["learning_rate"]
                except ValueError as exc:
                    raise ZooConfigError(f"invalid value for {key}: {hyperparams[key]!r}") from exc
        return hyperparams

    def _preprocess_hyperparams(self, hyperparams: Dict[str, Any]) -> Tuple[Dict[str, Any], Any, Any, Any]:
        processed = super()._preprocess_hyperparams(hyperparams)
        kwargs = processed[0]
        if isinstance(kwargs.get("reward_net_class"), str):
            kwargs["reward_net_class"] = get_class_by_name(kwargs["reward_net_class"])
        if isinstance(kwargs.get("reward_net_kwargs"), str):
            kwargs["reward_net_kwargs"] = literal_kwargs("reward_net_kwargs", kwargs["reward_net_kwargs"],
                                                         f"{self.config} or -params")
        self._warn_if_no_training(kwargs)
        return processed

    def _warn_if_no_training(self, kwargs: Dict[str, Any]) -> None:
        """A budget that does not exceed ``learning_starts`` collects steps and makes no gradient step: say so."""
        default = getattr(constructor_parameters(ALGOS[self.algo]).get("learning_starts"), "default", None)
        learning_starts = kwargs.get("learning_starts", default)
        if isinstance(learning_starts, (int, float)) and 0 < self.n_timesteps <= learning_starts:
            warnings.warn(f"-n {self.n_timesteps} does not reach learning_starts {learning_starts:g}: {self.algo} "
                          "makes no gradient step in this run", UserWarning, stacklevel=2)

    def create_log_folder(self) -> None:
        self.created_run_folder = not os.path.exists(self.save_path)
        super().create_log_folder()

    def create_envs(self, n_envs: int, eval_env: bool = False, no_log: bool = False) -> VecEnv:
        """rl_zoo3's; an env that cannot be made with the run's ``env_kwargs`` fails in one line naming them."""
        try:
            return super().create_envs(n_envs, eval_env=eval_env, no_log=no_log)
        except (TypeError, ValueError) as exc:
            kwargs = self.eval_env_kwargs if eval_env else self.env_kwargs
            raise ZooConfigError(f"cannot make {self.env_name.gym_id} with env_kwargs {kwargs} "
                                 f"(from the config or --env-kwargs): {one_line(exc)}") from exc

    def remove_failed_run_folder(self) -> None:
        """Remove the run folder this manager made if the run failed before training began (the folder holds
        at most the zoo's config files and an empty monitor file, no model)."""
        folder = Path(self.save_path)
        if self.created_run_folder and not self.learning_began and folder.is_dir() and not any(folder.rglob("*.zip")):
            shutil.rmtree(folder, ignore_errors=True)


    # -------------------------------------------------------------------------------------- checkpoints, resume

    def create_callbacks(self) -> None:
        """rl_zoo3's callbacks, with :class:`AtomicCheckpointCallback` instead of SB3's CheckpointCallback.

        A callback of the config's ``callback:`` list with a ``set_run_folder(path)`` method is given the
        run folder (``logs/<algo>/<env>_<N>``) before training starts, to write its files there.
        """
        for callback in self.callbacks:
            if callable(getattr(callback, "set_run_folder", None)):
                callback.set_run_folder(self.save_path)
        save_freq = self.save_freq
        with _swapped(self, "save_freq", -1):
            super().create_callbacks()
        if save_freq > 0:
            self.save_freq = max(save_freq // self.n_envs, 1)  # per env.step() call, as rl_zoo3 counts
            self.callbacks.append(
                AtomicCheckpointCallback(
                    save_freq=self.save_freq, save_path=self.save_path, name_prefix="rl_model",
                    save_replay_buffer=True, save_vecnormalize=True, keep_replay_buffers=1, verbose=1,
                )
            )

    def _statistics_to_load(self) -> Optional[Path]:
        """The VecNormalize file ``-i`` brings: the checkpoint's, else the zoo's ``<folder>/<env>/vecnormalize.pkl``."""
        if self.checkpoint is not None and self.checkpoint.vecnormalize.exists():
            return self.checkpoint.vecnormalize
        zoo_path = Path(os.path.dirname(self.trained_agent)) / self.env_name / "vecnormalize.pkl"
        return zoo_path if self.trained_agent and zoo_path.exists() else None

    def _maybe_normalize(self, env: VecEnv, eval_env: bool) -> VecEnv:
        path = self._statistics_to_load()
        if path is None:
            return super()._maybe_normalize(env, eval_env)
        print("Loading saved VecNormalize stats")
        env = load_vecnormalize(path, env)
        if eval_env:  # as rl_zoo3: evaluate with frozen statistics and raw rewards
            env.training = False
            env.norm_reward = False
        return env

    def _load_pretrained_agent(self, hyperparams: Dict[str, Any], env: VecEnv) -> BaseAlgorithm:
        """rl_zoo3's loading (the YAML's hyperparameters but not the policy), with checked files; for a
        checkpoint, its own replay buffer."""
        print("Loading pretrained agent")
        kwargs = {key: value for key, value in hyperparams.items() if key not in ("policy", "policy_kwargs")}
        model = load_model(
            ALGOS[self.algo], self.trained_agent, env=env, seed=self.seed, tensorboard_log=self.tensorboard_log,
            verbose=self.verbose, device=self.device, **kwargs,
        )
        if self.checkpoint is not None:
            restore_replay_buffer(model, self.checkpoint, truncate_last_traj=self.truncate_last_trajectory)
            size = model.replay_buffer.size() if getattr(model, "replay_buffer", None) is not None else 0
            print(f"Resuming checkpoint {self.trained_agent} at step {model.num_timesteps} "
                  f"({size} replay transitions); training to step {self.n_timesteps}")
            return model
        buffer = Path(os.path.dirname(self.trained_agent)) / "replay_buffer.pkl"
        if buffer.exists():
            print("Loading replay buffer")
            load_replay_buffer(model, buffer, self.truncate_last_trajectory)  # type: ignore[arg-type]
        return model

    # -------------------------------------------------------------------------------------- sweeps

    def hyperparameters_optimization(self) -> None:
        """rl_zoo3's, on :func:`sweep_storage` for a database URL (rl_zoo3 hands Optuna the bare URL)."""
        if self.storage is None or self.storage.endswith(".log"):
            return super().hyperparameters_optimization()
        study_on = _StudyOn(sweep_storage(self.storage), self.max_total_trials, self.verbose > 0)
        with _swapped(rl_zoo3.exp_manager, "optuna", study_on):
            super().hyperparameters_optimization()

    def objective(self, trial: optuna.Trial) -> float:
        """rl_zoo3's, with the trial's ``worker`` (``host:pid``) recorded as a user attribute."""
        trial.set_user_attr("worker", f"{socket.gethostname()}:{os.getpid()}")
        return super().objective(trial)

    def learn(self, model: BaseAlgorithm) -> None:
        """rl_zoo3's ``learn``; resuming a checkpoint, only the steps left, with the step counter continued."""
        self.learning_began = True
        if self.checkpoint is None:
            return super().learn(model)
        with _swapped(self, "n_timesteps", max(self.n_timesteps - model.num_timesteps, 0)):
            super().learn(_CounterContinued(model))  # type: ignore[arg-type]

    def save_trained_model(self, model: BaseAlgorithm) -> None:
        """rl_zoo3's final save (optional replay buffer, VecNormalize statistics, model), each file atomically
        and the model zip last: it exists only once the others are whole (:func:`sb3_slgail.runs.run_complete`)."""
        print(f"Saving to {self.save_path}")
        if hasattr(model, "save_replay_buffer") and self.save_replay_buffer:
            print("Saving replay buffer")
            atomic_write(Path(self.save_path) / "replay_buffer.pkl", model.save_replay_buffer)
        if self.normalize:
            vec_normalize = model.get_vec_normalize_env()
            assert vec_normalize is not None
            atomic_write(Path(self.params_path) / "vecnormalize.pkl", lambda path: vec_normalize.save(str(path)))
        atomic_write(Path(self.save_path) / f"{self.env_name}.zip", model.save)


class _CounterContinued:
    """``model`` for rl_zoo3's ``learn``, whose ``learn`` keeps the step counter (rl_zoo3 restarts it)."""

    def __init__(self, model: BaseAlgorithm):
        self._model = model

    def learn(self, total_timesteps: int, **kwargs: Any) -> BaseAlgorithm:
        return self._model.learn(total_timesteps, reset_num_timesteps=False, **kwargs)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._model, name)


# ------------------------------------------------------------------------------------------ entry points


class ReplayFreeLoader:
    """Stands in for an off-policy class in enjoy.py's ``ALGOS``: ``load`` with a one-slot replay buffer.

    :param algorithm: the off-policy algorithm class
    """

    def __init__(self, algorithm: Type[OffPolicyAlgorithm]):
        self.algorithm = algorithm

    def load(self, path: str, **kwargs: Any) -> OffPolicyAlgorithm:
        """``algorithm.load(path, buffer_size=1, **kwargs)``, the file checked (:func:`sb3_slgail.files.load_model`)."""
        return load_model(self.algorithm, path, **{"buffer_size": 1, **kwargs})  # type: ignore[return-value]


def replay_free_algorithms() -> Dict[str, Any]:
    """rl_zoo3's ``ALGOS`` as enjoy.py sees it: every off-policy class behind a :class:`ReplayFreeLoader`."""
    return {
        name: ReplayFreeLoader(cls) if isinstance(cls, type) and issubclass(cls, OffPolicyAlgorithm) else cls
        for name, cls in ALGOS.items()
    }


@contextmanager
def _swapped(owner: Any, name: str, value: Any) -> Iterator[None]:
    """Set ``owner.name = value`` for the duration of the block."""
    previous = getattr(owner, name)
    setattr(owner, name, value)
    try:
        yield
    finally:
        setattr(owner, name, previous)


def _argv(prog: str, argv: Optional[Sequence[str]]) -> list:
    return sys.argv if argv is None else [prog, *argv]


class _StudyOn:
    """Stands in for the ``optuna`` module in ``rl_zoo3.exp_manager``: its ``create_study`` makes a
    :class:`~sb3_slgail.sweeps.SweepStudy` on ``storage`` with the sweep's trial ``budget``."""

    def __init__(self, storage: optuna.storages.BaseStorage, budget: Optional[int], verbose: bool):
        self._storage, self._budget, self._verbose = storage, budget, verbose

    def create_study(self, *, storage: Any = None, sampler: Any = None, pruner: Any = None, **kwargs: Any) -> optuna.Study:
        study = optuna.create_study(storage=self._storage, sampler=sampler, pruner=pruner, **kwargs)
        return SweepStudy(study.study_name, self._storage, sampler=sampler, pruner=pruner, budget=self._budget,
                          verbose=self._verbose)

    def __getattr__(self, name: str) -> Any:
        return getattr(optuna, name)


def _check_trained_agent(argv: Sequence[str]) -> None:
    """``-i`` must name an existing ``.zip`` (rl_zoo3 asserts it, with a traceback that names no file)."""
    parser = argparse.ArgumentParser(add_help=False)
    parser.add_argument("-i", "--trained-agent", default="")
    known, _ = parser.parse_known_args(argv)
    path = known.trained_agent
    if path and not (path.endswith(".zip") and os.path.isfile(path)):
        raise BadFileError(f"{path}: --trained-agent must be an existing .zip model file")


def _sweep_storage(argv: Sequence[str]) -> Optional[str]:
    """The ``--storage`` of an ``--optimize`` command line, else ``None``."""
    parser = argparse.ArgumentParser(add_help=False)
    parser.add_argument("-optimize", "--optimize-hyperparameters", action="store_true")
    parser.add_argument("--storage")
    known, _ = parser.parse_known_args(argv)
    return known.storage if known.optimize_hyperparameters else None


def train(argv: Optional[Sequence[str]] = None) -> None:
    """rl_zoo3's ``train.py`` with our algorithms, samplers, envs and :class:`ZooExperimentManager`.

    :param argv: command-line arguments (default: ``sys.argv[1:]``), exactly the zoo's
    :raises SystemExit: with the message of a configuration error (unknown hyperparameter, missing
        demonstrations), a bad file or a diverged training instead of a traceback
    """
    import rl_zoo3.train

    register()
    argv = _argv("train.py", argv)
    managers: list = []

    def manager(*args: Any, **kwargs: Any) -> ZooExperimentManager:
        managers.append(ZooExperimentManager(*args, **kwargs))
        return managers[-1]

    try:
        with one_line_errors():
            storage = _sweep_storage(argv[1:])
            if storage is not None:
                prepare_storage(storage)
            _check_trained_agent(argv[1:])
            with _swapped(sys, "argv", argv), _swapped(rl_zoo3.train, "ExperimentManager", manager), _swapped(
                rl_zoo3.train, "argparse", ARGPARSE_WITH_ONE_LINE_ERRORS
            ):
                rl_zoo3.train.train()
    except SystemExit as exc:
        if exc.code not in (None, 0):
            for failed in managers:
                failed.remove_failed_run_folder()
        raise


def enjoy(argv: Optional[Sequence[str]] = None, create_test_env: Optional[Callable[..., VecEnv]] = None) -> None:
    """rl_zoo3's ``enjoy.py`` with our algorithms; off-policy agents load without a replay buffer.

    :param argv: command-line arguments (default: ``sys.argv[1:]``), exactly the zoo's
    :param create_test_env: stands in for ``rl_zoo3.utils.create_test_env`` (same signature), e.g. to
        translate a run folder's older ``env_kwargs``; ``None``: rl_zoo3's own
    :raises SystemExit: with the message of a bad model or ``vecnormalize.pkl`` file instead of a traceback
    """
    import rl_zoo3.enjoy

    import rl_zoo3.utils

    register()
    with (
        one_line_errors(),
        _swapped(sys, "argv", _argv("enjoy.py", argv)),
        _swapped(rl_zoo3.enjoy, "argparse", ARGPARSE_WITH_ONE_LINE_ERRORS),
        _swapped(rl_zoo3.enjoy, "ALGOS", replay_free_algorithms()),
        _swapped(rl_zoo3.utils, "VecNormalize", _CheckedStatistics),
        _swapped(rl_zoo3.enjoy, "create_test_env", create_test_env or rl_zoo3.utils.create_test_env),
    ):
        rl_zoo3.enjoy.enjoy()


class _CheckedStatistics:
    """Stands in for ``VecNormalize`` in ``rl_zoo3.utils`` (which only calls its ``load``): checked loading."""

    load = staticmethod(load_vecnormalize)
