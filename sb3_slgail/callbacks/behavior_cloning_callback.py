"""Behaviour cloning at the start of a fresh training, as an SB3 callback (usable from rl-zoo's ``callback:``)."""

from __future__ import annotations

import os
from typing import Any, Sequence

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from sb3_slgail.behavior_cloning import BehaviorCloningResult, clone_behavior

__all__ = ["BehaviorCloningCallback"]


class BehaviorCloningCallback(BaseCallback):
    """Warm-start the actor by behaviour cloning (:func:`sb3_slgail.behavior_cloning.clone_behavior`) when
    training starts from step 0; a resumed training (``num_timesteps > 0``, e.g. rl-zoo's ``-i``) is left as
    it is.

    In an rl-zoo config::

        callback:
          - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100}

    :param demonstrations: a demonstration folder or a sequence of imitation ``Trajectory``; ``None``: the
        model's own ``demonstrations`` (SLGAIL / SACGAIL)
    :param epochs: passes over the demonstrations
    :param batch_size: episodes (recurrent actor) or transitions (feed-forward actor) per gradient step;
        ``None``: 10 / 256
    :param learning_rate: Adam's learning rate of the cloning
    :param validation_share: share of the episodes held out to report a validation loss
    :param update_normalization: update the env's ``VecNormalize`` observation statistics with the
        demonstrations first
    :param fit_log_std: set the log-std head to the cloning error's maximum-likelihood constant (``False``: leave it)
    :param freeze_normalization: stop the env's ``VecNormalize`` statistics from updating after the cloning
        (``False``: they go on updating with the rollouts)
    :param verbose: 1: print the final losses
    """

    def __init__(
        self,
        demonstrations: str | os.PathLike | Sequence | None = None,
        epochs: int = 100,
        batch_size: int | None = None,
        learning_rate: float = 1e-3,
        validation_share: float = 0.1,
        update_normalization: bool = True,
        fit_log_std: bool = True,
        freeze_normalization: bool = True,
        verbose: int = 1,
    ):
        super().__init__(verbose)
        self.demonstrations = demonstrations
        self.clone_kwargs: dict[str, Any] = dict(epochs=epochs, batch_size=batch_size, learning_rate=learning_rate,
                                                 validation_share=validation_share,
                                                 update_normalization=update_normalization,
                                                 fit_log_std=fit_log_std, freeze_normalization=freeze_normalization)
        self.result: BehaviorCloningResult | None = None

    def _on_training_start(self) -> None:
        if self.model.num_timesteps > 0:
            if self.verbose >= 1:
                print(f"Behaviour cloning skipped: training resumes at step {self.model.num_timesteps}")
            return
        demonstrations = self.demonstrations
        if demonstrations is None:
            demonstrations = getattr(self.model, "demonstrations", None)
            if demonstrations is None:
                raise ValueError(f"BehaviorCloningCallback needs demonstrations=...: {type(self.model).__name__} "
                                 "has no demonstrations of its own")
        self.result = clone_behavior(self.model, demonstrations, **self.clone_kwargs)
        self.logger.record("pretrain/bc_train_loss", self.result.train_loss[-1])
        if self.result.validation_loss:
            self.logger.record("pretrain/bc_validation_loss", self.result.validation_loss[-1])
        if self.result.action_std is not None:
            self.logger.record("pretrain/bc_action_std", float(np.mean(self.result.action_std)))
        self.logger.record("pretrain/bc_seconds", self.result.seconds)
        if self.verbose >= 1:
            held = f", held-out {self.result.validation_loss[-1]:.5f}" if self.result.validation_loss else ""
            print(f"Behaviour cloning: {len(self.result.train_loss)} epochs on {self.result.n_train_episodes} episodes, "
                  f"loss {self.result.train_loss[-1]:.5f}{held} ({self.result.seconds:.0f} s)")

    def _on_step(self) -> bool:
        return True
