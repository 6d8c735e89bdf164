"""The rl-zoo commands of this project: ``sb3_slgail.zoo``'s ``train`` and ``enjoy`` with the Phantom Omni
envs registered (``train.py`` / ``enjoy.py`` at the repository root and the ``sb3-slgail-train`` /
``sb3-slgail-enjoy`` console scripts).

Gymnasium 1.x registers an env package's ids only when the package is imported (or through the
``package:EnvId`` form of an id); the library itself imports no env, so this module does it.
"""

from __future__ import annotations

import sys
from typing import Any, Dict, Optional, Sequence

import rl_zoo3.utils
from stable_baselines3.common.vec_env import VecEnv

import phantom_omni  # noqa: F401  (registers PhantomOmniTracking-v0 and PhantomOmniTrackingDisturbed-v0)
from phantom_omni.registration import DENV_ID, DFENV_ID
from phantom_omni.wrappers import split_legacy_env_kwargs
from sb3_slgail import zoo

__all__ = ["train", "enjoy", "TRAIN_COMMAND"]

TRAIN_COMMAND = (sys.executable, "-c", "import sys; from slgail_paper.zoo import train; train(sys.argv[1:])")
"""The command line of :func:`train` in a child process (``python train.py`` without the file): append its arguments."""


def train(argv: Optional[Sequence[str]] = None) -> None:
    """``python train.py ...``: rl_zoo3's trainer with our algorithms (see :func:`sb3_slgail.zoo.train`)."""
    zoo.train(argv)


def enjoy(argv: Optional[Sequence[str]] = None) -> None:
    """``python enjoy.py ...``: rl_zoo3's enjoy with our algorithms (see :func:`sb3_slgail.zoo.enjoy`); run
    folders of 0.1.0, whose ``env_kwargs`` held the training curriculum, play with it as the wrapper it is now."""
    zoo.enjoy(argv, create_test_env=_create_test_env)


def _create_test_env(env_id: str, *args: Any, env_kwargs: Optional[Dict[str, Any]] = None,
                     hyperparams: Optional[Dict[str, Any]] = None, **kwargs: Any) -> VecEnv:
    """rl_zoo3's ``create_test_env``; a Phantom Omni run folder's former curriculum ``env_kwargs``
    (``random_reference_phase``, ...) become the ``TrainingStarts`` wrapper they now are."""
    if env_id in (DFENV_ID, DENV_ID):
        env_kwargs, starts = split_legacy_env_kwargs(env_kwargs)
        if starts:
            hyperparams = dict(hyperparams or {})
            wrappers = hyperparams.get("env_wrapper") or []
            hyperparams["env_wrapper"] = [*(wrappers if isinstance(wrappers, list) else [wrappers]),
                                          {"phantom_omni.wrappers.TrainingStarts": starts}]
    return rl_zoo3.utils.create_test_env(env_id, *args, env_kwargs=env_kwargs, hyperparams=hyperparams, **kwargs)
