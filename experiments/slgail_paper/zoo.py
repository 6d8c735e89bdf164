"""The rl-zoo commands of this project: ``sb3_slgail.zoo``'s ``train`` and ``enjoy`` with the Phantom Omni
envs registered (``train.py`` / ``enjoy.py`` at the repository root and the ``sb3-slgail-train`` /
``sb3-slgail-enjoy`` console scripts).

Gymnasium 1.x registers an env package's ids only when the package is imported (or through the
``package:EnvId`` form of an id); the library itself imports no env, so this module does it.
"""

from __future__ import annotations

from typing import Optional, Sequence

import phantom_omni  # noqa: F401  (registers PhantomOmniTracking-v0 and PhantomOmniTrackingDisturbed-v0)
from sb3_slgail import zoo

__all__ = ["train", "enjoy"]


def train(argv: Optional[Sequence[str]] = None) -> None:
    """``python train.py ...``: rl_zoo3's trainer with our algorithms (see :func:`sb3_slgail.zoo.train`)."""
    zoo.train(argv)


def enjoy(argv: Optional[Sequence[str]] = None) -> None:
    """``python enjoy.py ...``: rl_zoo3's enjoy with our algorithms (see :func:`sb3_slgail.zoo.enjoy`)."""
    zoo.enjoy(argv)
