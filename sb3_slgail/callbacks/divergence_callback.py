"""SB3 callback that stops any algorithm's training at the first NaN/inf, naming the step and the quantity."""

from __future__ import annotations

from stable_baselines3.common.callbacks import BaseCallback

from sb3_slgail.common.divergence import check_logged_values, check_transition

__all__ = ["DivergenceCallback"]


class DivergenceCallback(BaseCallback):
    """Raise :class:`~sb3_slgail.common.divergence.TrainingDivergedError` at the first NaN/inf.

    For SB3's own algorithms (``SAC``, ``TD3``, ``PPO``, ...; RecurrentSAC, SACGAIL and SLGAIL check
    themselves, more finely). At every env step: the action (the buffer's scaled action for
    off-policy algorithms), the new observation, a done env's terminal observation and the reward,
    before the algorithm stores them; before each rollout and at the end of training: the losses the
    last ``train`` call logged (actor, critic, entropy coefficient, value and policy losses, ...).
    A loss is thus found after the update that produced it. From an rl-zoo hyperparameter file::

        callback:
          - sb3_slgail.callbacks.DivergenceCallback
    """

    def _on_step(self) -> bool:
        actions = self.locals.get("buffer_actions", self.locals.get("actions"))
        check_transition(
            self.model.num_timesteps, actions, self.locals.get("new_obs"), self.locals.get("rewards"),
            self.locals.get("dones", ()), self.locals.get("infos", ()),
        )
        return True

    def _check_losses(self) -> None:
        check_logged_values(self.model.logger.name_to_value, self.model.num_timesteps, ", after the last update")

    def _on_rollout_start(self) -> None:
        self._check_losses()

    def _on_training_end(self) -> None:
        self._check_losses()
