"""Stop training at the first NaN/inf, naming where it appeared, instead of training on garbage.

The checks live here; two places call them. :class:`~sb3_slgail.callbacks.DivergenceCallback` checks,
for any SB3 algorithm, the reset observation, then at every env step the action, the observation (and
a terminal observation) and the reward before the algorithm stores them, and the losses each ``train``
call logged. RecurrentSAC, SACGAIL and SLGAIL add that callback to every ``learn`` (unless their
``check_divergence`` is ``False``) and check each of their own losses with :func:`check_tensor` before
its optimizer step, so a NaN loss never reaches the weights. The first non-finite value raises
:class:`TrainingDivergedError` with the step (``num_timesteps``), the quantity and, for arrays, the env
and the position. (SB3's ``VecCheckNan`` wrapper checks the env side only.)
"""

from __future__ import annotations

from typing import Any, Dict, List, Mapping, Optional, Sequence

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback

__all__ = [
    "DivergenceCallback",
    "LOGGED_QUANTITIES",
    "TrainingDivergedError",
    "check_array",
    "check_logged_values",
    "check_tensor",
    "check_transition",
]

LOGGED_QUANTITIES: Dict[str, str] = {
    "train/ent_coef_loss": "entropy coefficient loss",
    "train/ent_coef": "entropy coefficient",
    "train/critic_loss": "critic loss",
    "train/actor_loss": "actor loss",
    "train/loss": "loss",
    "train/value_loss": "value loss",
    "train/policy_gradient_loss": "policy gradient loss",
    "train/entropy_loss": "entropy loss",
    "disc/loss": "discriminator loss",
}
"""Logger keys checked after a ``train`` call, in the order SB3 computes them, and their names in errors."""


class TrainingDivergedError(RuntimeError):
    """A NaN or inf appeared in training; the message names the step and the quantity.

    :param quantity: what held it ("observation", "reward", "critic loss", ...)
    :param step: the model's ``num_timesteps`` when it was found
    :param detail: where exactly (env, position, gradient step), appended to the message
    """

    def __init__(self, quantity: str, step: int, detail: str = ""):
        self.quantity, self.step = quantity, step
        hint = (
            "the env produced it" if quantity in ("observation", "terminal observation", "reward")
            else "lower the learning rates, check the reward scale or normalise observations"
            if "loss" in quantity or "coefficient" in quantity or "discriminator" in quantity
            else "the policy produced it"
        )
        super().__init__(
            f"training diverged at step {step}: the {quantity} is not finite{detail} — the first NaN/inf; "
            f"training stopped before using it ({hint})"
        )


def _first_bad(values: np.ndarray) -> Optional[str]:
    """``None`` if all finite, else a description of the first non-finite entry."""
    finite = np.isfinite(values)
    if finite.all():
        return None
    if values.ndim == 0:
        return str(values)
    index = np.unravel_index(np.argmin(finite), values.shape)
    return f"{values[index]} at index {list(map(int, index))}"


def check_array(quantity: str, values: Any, step: int, env: Optional[int] = None) -> None:
    """Raise :class:`TrainingDivergedError` if ``values`` (an array, or a dict of arrays) has a NaN/inf.

    :param quantity: its name in the error
    :param values: one value per env along the first axis (``env=None``), or the value of env ``env``
    :param step: the model's ``num_timesteps``
    :param env: the env ``values`` belong to, if they are not batched over envs
    """
    if isinstance(values, Mapping):
        for key, value in values.items():
            check_array(f"{quantity} {key!r}", value, step, env)
        return
    array = np.asarray(values)
    if not np.issubdtype(array.dtype, np.floating):
        return
    bad = _first_bad(array)
    if bad is None:
        return
    if env is None and array.ndim >= 1:
        env = int(np.argmin(np.isfinite(array.reshape(len(array), -1)).all(axis=1)))
    raise TrainingDivergedError(quantity, step, f"{'' if env is None else f' in env {env}'} ({bad})")


def check_transition(
    step: int, actions: Any, observations: Any, rewards: Any, dones: Sequence[bool], infos: Sequence[Dict[str, Any]]
) -> None:
    """Check one env step of every env, in the order the values arose: action, observation, reward.

    A done env's ``terminal_observation`` (the next observation SB3 stores for it) is checked too.
    """
    check_array("action", actions, step)
    check_array("observation", observations, step)
    for env, (done, info) in enumerate(zip(dones, infos)):
        if done and info.get("terminal_observation") is not None:
            check_array("terminal observation", info["terminal_observation"], step, env)
    check_array("reward", rewards, step)


def check_logged_values(values: Mapping[str, Any], step: int, detail: str = "") -> None:
    """Check the losses an algorithm logged (SB3 logger keys, see :data:`LOGGED_QUANTITIES`)."""
    keys: List[str] = [key for key in LOGGED_QUANTITIES if key in values]
    keys += sorted(key for key in values if key not in LOGGED_QUANTITIES and key.endswith("loss"))
    for key in keys:
        value = values[key]
        if isinstance(value, (float, int, np.floating, np.integer)) and not np.isfinite(value):
            raise TrainingDivergedError(LOGGED_QUANTITIES.get(key, key), step, f" ({key} = {value}{detail})")


def check_tensor(quantity: str, values: th.Tensor, step: int) -> None:
    """Raise :class:`TrainingDivergedError` if ``values`` (a loss, α, a batch of rewards) is not finite.

    :param quantity: its name in the error
    :param values: the tensor, checked before it is used (e.g. before its optimizer step)
    :param step: the model's ``num_timesteps``
    """
    if not bool(th.isfinite(values).all()):
        raise TrainingDivergedError(quantity, step, f" ({_first_bad(values.detach().cpu().numpy())})")


class DivergenceCallback(BaseCallback):
    """Raise :class:`~sb3_slgail.common.divergence.TrainingDivergedError` at the first NaN/inf.

    For any SB3 algorithm (RecurrentSAC, SACGAIL and SLGAIL add it to every ``learn`` themselves, and
    also check their losses before each optimizer step). At the start of training: the reset
    observation. At every env step: the action (the buffer's scaled action for off-policy
    algorithms), the new observation, a done env's terminal observation and the reward, before the
    algorithm stores them; before each rollout and at the end of training: the losses the last
    ``train`` call logged (actor, critic, entropy coefficient, value and policy losses, ...). A loss
    of SB3's own ``train`` is thus found after the update that produced it. From an rl-zoo
    hyperparameter file::

        callback:
          - sb3_slgail.callbacks.DivergenceCallback
    """

    def _on_training_start(self) -> None:
        last_obs = getattr(self.model, "_last_obs", None)
        if last_obs is not None:
            check_array("observation", last_obs, self.model.num_timesteps)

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
