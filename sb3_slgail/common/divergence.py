"""Stop training at the first NaN/inf, naming where it appeared, instead of training on garbage.

:class:`DivergenceGuardMixin` (on by default in RecurrentSAC, SACGAIL and SLGAIL) checks, at every env
step, the action, the observation (and a terminal observation) and the reward before they are stored,
and every loss before its optimizer step (for SB3's own ``train``, such as SACGAIL's SAC generator, the
losses it logs right after each ``train`` call). The first non-finite value raises
:class:`TrainingDivergedError` with the step (``num_timesteps``), the quantity and, for arrays, the env
and the position. :class:`~sb3_slgail.callbacks.DivergenceCallback` does the env-side and logged-loss
checks for any SB3 algorithm. (SB3's ``VecCheckNan`` wrapper checks the env side only.)
"""

from __future__ import annotations

from typing import Any, Dict, List, Mapping, Optional, Sequence, Union

import numpy as np
import torch as th

__all__ = [
    "DivergenceGuardMixin",
    "LOGGED_QUANTITIES",
    "TrainingDivergedError",
    "check_array",
    "check_logged_values",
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


class DivergenceGuardMixin:
    """Mixin for an SB3 off-policy algorithm: raise :class:`TrainingDivergedError` at the first NaN/inf.

    Checked: the reset observation, then at every env step the action, observation, terminal
    observation and reward before they are stored (:func:`check_transition`); after every ``train``
    call, the losses SB3 logged (:func:`check_logged_values`). Subclasses that own their losses call
    :meth:`_check_tensor` on each loss before its optimizer step, so a NaN loss never reaches the weights. Costs a
    few ``isfinite`` calls on small arrays per step. Set ``check_divergence = False`` on the class or the
    model to turn it off.
    """

    check_divergence: bool = True
    num_timesteps: int

    def _setup_learn(self, *args: Any, **kwargs: Any):
        result = super()._setup_learn(*args, **kwargs)  # type: ignore[misc]
        if self.check_divergence and getattr(self, "_last_obs", None) is not None:
            check_array("observation", self._last_obs, self.num_timesteps)  # type: ignore[attr-defined]
        return result

    def _store_transition(
        self,
        replay_buffer: Any,
        buffer_action: np.ndarray,
        new_obs: Union[np.ndarray, Dict[str, np.ndarray]],
        reward: np.ndarray,
        dones: np.ndarray,
        infos: List[Dict[str, Any]],
    ) -> None:
        if self.check_divergence:
            check_transition(self.num_timesteps, buffer_action, new_obs, reward, dones, infos)
        super()._store_transition(replay_buffer, buffer_action, new_obs, reward, dones, infos)  # type: ignore[misc]

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        super().train(gradient_steps, batch_size)  # type: ignore[misc]
        if self.check_divergence:
            check_logged_values(self.logger.name_to_value, self.num_timesteps)  # type: ignore[attr-defined]

    def _check_tensor(self, quantity: str, values: th.Tensor) -> None:
        """Raise if ``values`` (a loss, α, a batch of rewards) is not finite; call it before it is used."""
        if self.check_divergence and not bool(th.isfinite(values).all()):
            raise TrainingDivergedError(quantity, self.num_timesteps, f" ({_first_bad(values.detach().cpu().numpy())})")
