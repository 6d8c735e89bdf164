"""Behaviour cloning of a SAC-family actor from demonstrations: a supervised warm start before RL or GAIL.

:func:`clone_behavior` fits the actor of a SAC, RecurrentSAC, SACGAIL or SLGAIL model to an expert's
demonstrations (Pomerleau 1991; the pre-training that Ho & Ermon 2016 and imitation's GAIL examples use
to start the generator near the expert): the squashed mean action ``tanh(μ(s))`` regresses on the
expert's action rescaled to [-1, 1] (mean squared error). Then the log-std head is set to the
maximum-likelihood constant given that mean: zero weights, and per action dimension the bias
``log σ_d``, ``σ_d² = mean_t (atanh(a_t,d) − μ_t,d)²`` over the training steps (the Gaussian likelihood of
the expert's pre-squash action). The cloned policy's exploration noise is then its own cloning error, not a
freshly initialised head's σ ≈ 1, which would make the first rollouts of RL or GAIL after the warm start
mostly noise; SAC makes it state-dependent again as it trains. A recurrent actor
(:class:`~sb3_slgail.recurrent_sac.policies.LstmActor`) reads every demonstration episode whole, from the
zero state an episode starts from, as it runs; a feed-forward actor reads shuffled transitions. A share
of the episodes is held out and its loss reported.

With ``VecNormalize`` observation statistics on the model's env, the statistics are first updated with
the demonstrations' observations (the expert's episodes cover the task distribution the model will
train on) and the actor learns on the observations normalised by them; then they are frozen
(``training = False``), so the cloned actor goes on reading its inputs as it learnt them. Left running, the
statistics would take in the first rollouts of RL or GAIL (SB3's uniform random actions before
``learning_starts``, far from the expert's states) and rescale the clone's inputs under it.

:class:`~sb3_slgail.callbacks.BehaviorCloningCallback` runs it at the start of a fresh training (rl-zoo:
``callback:`` in the hyperparameters).
"""

from __future__ import annotations

import dataclasses
import os
import time
from typing import Any, Sequence

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.sac.policies import LOG_STD_MAX, LOG_STD_MIN

from sb3_slgail.common.advantage_weighted import ATANH_CLIP  # expert actions clipped before atanh in the log-std fit
from sb3_slgail.common.recurrent_types import LSTMStates
from sb3_slgail.demonstrations import load_demonstrations
from sb3_slgail.recurrent_sac.policies import LstmActor

__all__ = ["BehaviorCloningResult", "clone_behavior", "cloning_error"]


@dataclasses.dataclass
class BehaviorCloningResult:
    """What :func:`clone_behavior` did.

    :param train_loss: mean squared error on the training episodes, after each epoch
    :param validation_loss: the same on the held-out episodes (empty when none are held out)
    :param n_train_episodes: episodes trained on
    :param n_validation_episodes: episodes held out
    :param seconds: wall time
    :param action_std: the σ per action dimension the log-std head was set to (pre-squash), or ``None`` when
        it was left as it was
    """

    train_loss: list[float]
    validation_loss: list[float]
    n_train_episodes: int
    n_validation_episodes: int
    seconds: float
    action_std: list[float] | None = None


def clone_behavior(
    model: Any,
    demonstrations: str | os.PathLike | Sequence,
    epochs: int = 100,
    batch_size: int | None = None,
    learning_rate: float = 1e-3,
    validation_share: float = 0.1,
    update_normalization: bool = True,
    seed: int | None = None,
    fit_log_std: bool = True,
    freeze_normalization: bool = True,
) -> BehaviorCloningResult:
    """Fit ``model.actor`` to the demonstrations by behaviour cloning (see the module docstring).

    :param model: a SAC-family model (``model.actor`` an SB3 SAC ``Actor`` or an ``LstmActor``) with Box
        observations and actions
    :param demonstrations: a demonstration folder or a sequence of imitation ``Trajectory``
        (:func:`sb3_slgail.demonstrations.load_demonstrations`), checked against the model's spaces
    :param epochs: passes over the training episodes
    :param batch_size: per gradient step, whole episodes for a recurrent actor (default 10), transitions for
        a feed-forward one (default 256)
    :param learning_rate: Adam's learning rate (a fresh optimiser: the model's own optimisers are untouched)
    :param validation_share: share of the episodes held out (at least one when > 0 and there are two or more)
    :param update_normalization: update the model env's ``VecNormalize`` observation statistics with the
        demonstrations' observations before cloning (no effect without them)
    :param seed: seed of the episode split and the batch order (default: the model's seed)
    :param fit_log_std: set the log-std head to the cloning error's maximum-likelihood constant after the mean
        (``False``: leave it as it is; a gSDE actor's noise, not a log-std head, is always left as it is)
    :param freeze_normalization: stop the env's ``VecNormalize`` from updating its statistics afterwards
        (``training = False``, saved with them, so a resumed run keeps them too; ``False``: they go on updating
        with the model's rollouts; no effect without them)
    :raises ValueError: a model without a SAC actor, non-Box spaces, bad arguments
    :raises DemonstrationError: demonstrations that do not fit the model's spaces, are corrupt or empty
    """
    actor = getattr(model, "actor", None)
    if actor is None or not hasattr(actor, "get_action_dist_params"):
        raise ValueError(f"clone_behavior needs a SAC-family model (with a Gaussian actor), got {type(model).__name__}")
    if not isinstance(model.observation_space, spaces.Box) or not isinstance(model.action_space, spaces.Box):
        raise ValueError("clone_behavior takes Box observations and actions, got "
                         f"{model.observation_space} and {model.action_space}")
    if isinstance(epochs, bool) or not isinstance(epochs, (int, np.integer)) or epochs < 1:
        raise ValueError(f"epochs must be a positive integer, got {epochs!r}")
    if batch_size is not None and (isinstance(batch_size, bool) or not isinstance(batch_size, (int, np.integer))
                                   or batch_size < 1):
        raise ValueError(f"batch_size must be a positive integer or None, got {batch_size!r}")
    if not (isinstance(learning_rate, (int, float)) and np.isfinite(learning_rate) and learning_rate > 0):
        raise ValueError(f"learning_rate must be a positive number, got {learning_rate!r}")
    if not (isinstance(validation_share, (int, float)) and 0.0 <= validation_share < 1.0):
        raise ValueError(f"validation_share must be in [0, 1), got {validation_share!r}")
    for name, flag in (("fit_log_std", fit_log_std), ("freeze_normalization", freeze_normalization)):
        if not isinstance(flag, (bool, np.bool_)):
            raise ValueError(f"{name} must be True or False, got {flag!r}")

    started = time.perf_counter()
    trajectories = load_demonstrations(demonstrations, model, transpose_images=True)
    vec_normalize = model.get_vec_normalize_env()
    normalizes = vec_normalize is not None and vec_normalize.norm_obs
    if normalizes and update_normalization:
        vec_normalize.obs_rms.update(np.concatenate([np.asarray(t.obs, dtype=np.float64) for t in trajectories]))
        last_original = getattr(model, "_last_original_obs", None)
        if last_original is not None:  # the observation the next rollout step acts on, under the new statistics
            model._last_obs = vec_normalize.normalize_obs(last_original)

    def observations(t: Any) -> np.ndarray:
        obs = np.asarray(t.obs[:-1], dtype=np.float32)
        return vec_normalize.normalize_obs(obs).astype(np.float32) if normalizes else obs

    low, high = model.action_space.low, model.action_space.high
    episodes = [(observations(t), model.policy.scale_action(np.clip(np.asarray(t.acts), low, high)).astype(np.float32))
                for t in trajectories]

    rng = np.random.default_rng(model.seed if seed is None else seed)
    order = rng.permutation(len(episodes))
    n_validation = 0
    if validation_share > 0 and len(episodes) > 1:
        n_validation = min(len(episodes) - 1, max(1, int(round(validation_share * len(episodes)))))
    validation = [episodes[i] for i in order[:n_validation]]
    train = [episodes[i] for i in order[n_validation:]]

    recurrent = isinstance(actor, LstmActor)
    loss_of = _sequence_loss if recurrent else _transition_loss
    if recurrent:
        batches = _episode_batches
        batch_size = 10 if batch_size is None else int(batch_size)
    else:
        batches = _transition_batches
        batch_size = 256 if batch_size is None else int(batch_size)
        train = [_stack(train)]
        validation = [_stack(validation)] if validation else []

    optimizer = th.optim.Adam(actor.parameters(), lr=float(learning_rate))
    was_training = actor.training
    actor.set_training_mode(True)
    train_losses: list[float] = []
    validation_losses: list[float] = []
    action_std: list[float] | None = None
    try:
        for _ in range(int(epochs)):
            total, weight = 0.0, 0
            for batch in batches(train, batch_size, rng):
                loss, n = loss_of(actor, batch)
                if not th.isfinite(loss):
                    raise ValueError(f"behaviour cloning loss became {loss.item()} (demonstrations or learning_rate)")
                optimizer.zero_grad()
                loss.backward()
                optimizer.step()
                total, weight = total + loss.item() * n, weight + n
            train_losses.append(total / weight)
            if validation:
                with th.no_grad():
                    parts = [loss_of(actor, batch) for batch in batches(validation, batch_size, None)]
                validation_losses.append(sum(l.item() * n for l, n in parts) / sum(n for _, n in parts))
        if fit_log_std and isinstance(getattr(actor, "log_std", None), th.nn.Linear):
            action_std = _set_log_std(actor, batches(train, batch_size, None))
    finally:
        actor.set_training_mode(was_training)
    if vec_normalize is not None and freeze_normalization:
        vec_normalize.training = False
    return BehaviorCloningResult(train_losses, validation_losses, len(order) - n_validation, n_validation,
                                 time.perf_counter() - started, action_std)


def cloning_error(actor: Any, obs: th.Tensor, actions: th.Tensor, lstm_states: LSTMStates | None = None) -> th.Tensor:
    """Squared error per step (the last axis averaged) between the actor's squashed mean action ``tanh μ`` and
    ``actions`` (rescaled to [-1, 1]): transitions ``(n, ...)`` for a feed-forward actor, sequences ``(n, T, ...)``
    from ``lstm_states`` for an :class:`~sb3_slgail.recurrent_sac.policies.LstmActor`."""
    if lstm_states is None:
        mean, _, _ = actor.get_action_dist_params(obs)
    else:
        mean, _, _ = actor.get_action_dist_params(obs, lstm_states)
    return ((th.tanh(mean) - actions) ** 2).mean(dim=-1)


def _set_log_std(actor: Any, batches: Any) -> list[float]:
    """Zero the log-std head's weights and set its bias to ``log σ_d``, the root mean square pre-squash residual
    ``atanh(a) − μ`` per action dimension over ``batches`` (padding excluded); returns σ."""
    device = actor.device
    total, count = None, 0.0
    with th.no_grad():
        for obs, acts, mask in batches:
            obs_t, acts_t = th.as_tensor(obs, device=device), th.as_tensor(acts, device=device)
            if mask is None:
                mean, _, _ = actor.get_action_dist_params(obs_t)
                weights = th.ones(mean.shape[:-1], device=device)
            else:
                states = LSTMStates.zeros(actor.n_lstm_layers, len(obs), actor.lstm_hidden_size, device)
                mean, _, _ = actor.get_action_dist_params(obs_t, states)
                weights = th.as_tensor(mask, device=device)
            squared = (th.atanh(acts_t.clamp(-ATANH_CLIP, ATANH_CLIP)) - mean) ** 2
            part = (squared * weights.unsqueeze(-1)).reshape(-1, squared.shape[-1]).sum(dim=0)
            total = part if total is None else total + part
            count += float(weights.sum())
        log_std = th.clamp(0.5 * th.log(total / count), LOG_STD_MIN, LOG_STD_MAX)
        actor.log_std.weight.zero_()
        actor.log_std.bias.copy_(log_std)
    return th.exp(log_std).tolist()


def _stack(episodes: Sequence[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    return np.concatenate([o for o, _ in episodes]), np.concatenate([a for _, a in episodes])


def _transition_batches(data: Sequence[tuple[np.ndarray, np.ndarray]], batch_size: int, rng: np.random.Generator | None):
    obs, acts = data[0]
    index = rng.permutation(len(obs)) if rng is not None else np.arange(len(obs))
    for start in range(0, len(obs), batch_size):
        chosen = index[start:start + batch_size]
        yield obs[chosen], acts[chosen], None


def _episode_batches(episodes: Sequence[tuple[np.ndarray, np.ndarray]], batch_size: int, rng: np.random.Generator | None):
    """Batches of whole episodes, padded to the longest with a mask of the real steps."""
    index = rng.permutation(len(episodes)) if rng is not None else np.arange(len(episodes))
    for start in range(0, len(episodes), batch_size):
        chosen = [episodes[i] for i in index[start:start + batch_size]]
        length = max(len(o) for o, _ in chosen)
        obs = np.zeros((len(chosen), length) + chosen[0][0].shape[1:], dtype=np.float32)
        acts = np.zeros((len(chosen), length) + chosen[0][1].shape[1:], dtype=np.float32)
        mask = np.zeros((len(chosen), length), dtype=np.float32)
        for row, (o, a) in enumerate(chosen):
            obs[row, :len(o)], acts[row, :len(a)], mask[row, :len(o)] = o, a, 1.0
        yield obs, acts, mask


def _transition_loss(actor: Any, batch: tuple) -> tuple[th.Tensor, int]:
    obs, acts, _ = batch
    device = actor.device
    return cloning_error(actor, th.as_tensor(obs, device=device), th.as_tensor(acts, device=device)).mean(), len(obs)


def _sequence_loss(actor: LstmActor, batch: tuple) -> tuple[th.Tensor, int]:
    obs, acts, mask = batch
    device = actor.device
    states = LSTMStates.zeros(actor.n_lstm_layers, len(obs), actor.lstm_hidden_size, device)
    squared = cloning_error(actor, th.as_tensor(obs, device=device), th.as_tensor(acts, device=device), states)
    n = int(mask.sum())
    return (squared * th.as_tensor(mask, device=device)).sum() / n, n

