"""SB3's SAC with its update written as explicit steps, the base of RecurrentSAC, SACGAIL and SLGAIL."""

from __future__ import annotations

from collections import defaultdict
from contextlib import contextmanager
from typing import Any, ClassVar, Dict, Iterator, List, Optional, Sequence, Tuple, Type, Union

import numpy as np
import torch as th
import torch.nn.functional as F
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, ReplayBufferSamples, Schedule
from stable_baselines3.common.utils import FloatSchedule, update_learning_rate
from stable_baselines3.sac import SAC
from stable_baselines3.sac.policies import CnnPolicy as SB3CnnPolicy
from stable_baselines3.sac.policies import MultiInputPolicy as SB3MultiInputPolicy
from stable_baselines3.sac.policies import SACPolicy

from sb3_slgail.common import critics
from sb3_slgail.common.advantage_weighted import advantage_weighted_terms, check_actor_update
from sb3_slgail.common.distributions import without_argument_checks
from sb3_slgail.common.divergence import DivergenceCallback, check_tensor

__all__ = ["SACBase", "check_off_policy_arguments", "frozen", "polyak_update", "prefer_fused_adam"]

FUSED_ADAM_DEVICE_TYPES = ("cpu", "cuda")
"""Devices whose fused Adam kernel this code uses (torch has one for both)."""


@contextmanager
def frozen(parameters: Sequence[th.nn.Parameter]) -> Iterator[None]:
    """Build the graph without gradients for ``parameters`` (each one's ``requires_grad`` restored on exit):
    the actor loss needs dQ/da, not the critic's weight gradients, which SB3 computes and then discards
    (the next critic step zeroes them before its backward pass)."""
    previous = [parameter.requires_grad for parameter in parameters]
    for parameter in parameters:
        parameter.requires_grad_(False)
    try:
        yield
    finally:
        for parameter, requires_grad in zip(parameters, previous):
            parameter.requires_grad_(requires_grad)


def polyak_update(params: Sequence[th.Tensor], target_params: Sequence[th.Tensor], tau: float) -> None:
    """SB3's ``polyak_update`` (``target ← (1 − τ) target + τ param``, the same two in-place operations in
    the same order) on all tensors at once (``torch._foreach_*``) instead of one Python iteration each."""
    if len(params) != len(target_params):
        raise ValueError(f"polyak_update: {len(params)} parameters for {len(target_params)} target parameters")
    if not params:
        return
    with th.no_grad():
        th._foreach_mul_(target_params, 1 - tau)
        th._foreach_add_(target_params, params, alpha=tau)


def prefer_fused_adam(optimizer: th.optim.Optimizer) -> None:
    """Let an ``Adam``/``AdamW`` whose parameter groups leave ``fused`` unset (``None``: torch's default, the
    one-kernel-per-parameter loop on CPU) use torch's fused kernel: the same update in one call per
    group. Its floating-point order differs, so parameters differ from the loop's in the last bits.
    An explicit ``fused=False`` or ``foreach=True`` is kept, as are
    ``differentiable`` groups and devices without the kernel. Optimizers are read at each ``step``, so
    this also applies to optimizers restored from a saved model."""
    if type(optimizer) not in (th.optim.Adam, th.optim.AdamW):
        return
    for group in optimizer.param_groups:
        supported = all(p.device.type in FUSED_ADAM_DEVICE_TYPES and p.is_floating_point() for p in group["params"])
        if group.get("fused") is None and not group.get("foreach") and not group.get("differentiable") and supported:
            group["fused"] = True


def check_off_policy_arguments(
    buffer_size: Any = 1, learning_starts: Any = 0, batch_size: Any = 1, tau: Any = 1.0, gamma: Any = 0.99,
    gradient_steps: Any = 1, critic_warmup_steps: Any = 0,
) -> None:
    """Refuse values SB3's off-policy algorithms would take silently (a 0 or negative ``buffer_size``
    becomes one slot, ``gradient_steps=0`` never trains, ...), in one line naming the argument.

    ``gradient_steps=-1`` (as many gradient steps as env steps) is SB3's and stays legal; ``train_freq`` is
    SB3's to check.

    :raises ValueError: ``buffer_size`` or ``batch_size`` below 1, ``learning_starts`` or ``critic_warmup_steps``
        below 0, ``gamma`` outside [0, 1], ``tau`` outside (0, 1], ``gradient_steps`` 0 or below -1 (or any of them
        not a number)
    """
    checks = [
        ("buffer_size", buffer_size, int, lambda v: v >= 1, ">= 1"),
        ("learning_starts", learning_starts, int, lambda v: v >= 0, ">= 0"),
        ("batch_size", batch_size, int, lambda v: v >= 1, ">= 1"),
        ("gamma", gamma, float, lambda v: 0.0 <= v <= 1.0, "in [0, 1]"),
        ("tau", tau, float, lambda v: 0.0 < v <= 1.0, "in (0, 1]"),
        ("gradient_steps", gradient_steps, int, lambda v: v >= 1 or v == -1, ">= 1 or -1 (as many as env steps)"),
        ("critic_warmup_steps", critic_warmup_steps, int, lambda v: v >= 0, ">= 0"),
    ]
    for name, value, kind, valid, rule in checks:
        number = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
        if number and kind is int and float(value) != int(value):
            number = False
        if not number:
            raise ValueError(f"{name} must be {'an integer' if kind is int else 'a number'} {rule}, got {value!r}")
        if not valid(value):
            raise ValueError(f"{name} must be {rule}, got {value!r}")


class SACBase(SAC):
    """
    Soft Actor-Critic (Haarnoja et al. 2018, arXiv:1812.05905) as SB3 computes it, with the update as
    explicit steps that subclasses replace one at a time, and its own learning rate for each optimizer.

    Each gradient step of :meth:`train` is: :meth:`_sample_replay` (the batch; GAIL relabels its rewards
    here) → :meth:`_gradient_step` (temperature, critic, actor) → Polyak update of the target critics
    every ``target_update_interval`` steps. The first ``critic_warmup_steps`` gradient steps update the critic
    only (the actor and α are held): a pretrained actor, e.g. by behaviour cloning
    (:func:`sb3_slgail.behavior_cloning.clone_behavior`), is then first evaluated by the critic instead of being
    moved by an untrained one (critic pre-training of offline-to-online RL). For a flat batch of transitions
    (SB3's ``ReplayBuffer``)::

        α loss      −log α · mean(log π(a|s) + H̄)
        critic      ½ Σ_k mean (Q_k(s, a) − y)²,  y = r + γ (1 − d)(min_k Q'_k(s', a') − α log π(a'|s')),  a' ~ π(·|s')
        actor       mean(α log π(ã|s) − min_k Q_k(s, ã)),  ã ~ π(·|s)

    With ``actor_update="awac"`` the actor follows the advantage-weighted likelihood of the batch's own actions
    instead of ∂Q/∂a (:mod:`sb3_slgail.common.advantage_weighted`): ``−mean(w log π(a|s)) + mean(α log π(ã|s))``,
    ``w = n · softmax((min_k Q_k(s, a) − min_k Q_k(s, ã)) / λ)``, λ = ``advantage_temperature``.

    The numbers are SB3's (``tests/test_sac_base_equivalence.py``), computed with less work: Adam optimizers
    left at torch's default use its fused kernel (:func:`prefer_fused_adam`; the only change in the numbers,
    in the last bits), the Polyak update runs on all tensors at once (:func:`polyak_update`), the actor loss
    builds no gradient for the critic's weights (:func:`frozen`), and SB3's squashed Gaussian builds its
    ``torch.distributions.Normal`` without torch's argument checks (:mod:`sb3_slgail.common.distributions`;
    a NaN is caught by the divergence checks below).

    Divergence: unless ``check_divergence`` is ``False`` (an attribute), every ``learn`` adds a
    :class:`~sb3_slgail.common.divergence.DivergenceCallback` (a NaN/inf action, observation or reward
    stops training before it is stored) and every loss is checked before its optimizer step
    (:class:`~sb3_slgail.common.divergence.TrainingDivergedError` names the step and the quantity).

    :param policy: The policy model to use (``"MlpPolicy"``, ``"CnnPolicy"``, ``"MultiInputPolicy"``: SB3's SAC
        policies, with ``policy_kwargs=dict(layer_norm=True)`` for LayerNorm critics, :mod:`sb3_slgail.common.critics`)
    :param env: The environment to learn from (if registered in Gym, can be str)
    :param learning_rate: Learning rate of the actor's optimizer (a float or a schedule of the progress
        remaining, from 1 to 0)
    :param qf_learning_rate: Learning rate (or schedule) of the critic's optimizer; ``None``: ``learning_rate``
    :param ent_coef_learning_rate: Learning rate (or schedule) of the entropy coefficient's optimizer;
        ``None``: ``learning_rate``
    :param buffer_size: Size of the replay buffer
    :param learning_starts: How many steps of the model to collect transitions for before learning starts
    :param batch_size: Minibatch size for each gradient update
    :param tau: The soft update coefficient ("Polyak update", between 0 and 1)
    :param gamma: The discount factor
    :param train_freq: Update the model every ``train_freq`` steps, or a tuple like ``(2, "episode")``
    :param gradient_steps: How many gradient steps to do after each rollout (-1: as many as env steps)
    :param critic_warmup_steps: How many gradient steps, from the first, train the critic only (the actor and the
        entropy coefficient stay as they are; 0: none)
    :param actor_update: ``"sac"`` (the reparameterised update along ∂Q/∂a) or ``"awac"`` (the advantage-weighted
        likelihood of the batch's actions, AWAC)
    :param advantage_temperature: λ of ``"awac"``, in the critic's units (unused by ``"sac"``)
    :param action_noise: Action noise added to the squashed actions (None by default)
    :param replay_buffer_class: Replay buffer class (``None``: SB3's choice for the observation space)
    :param replay_buffer_kwargs: Keyword arguments of the replay buffer
    :param optimize_memory_usage: SB3's memory-efficient replay buffer (see SB3's ``ReplayBuffer``)
    :param ent_coef: Entropy coefficient α; ``'auto'`` (or ``'auto_0.1'`` for 0.1 as initial value) learns it
    :param target_update_interval: Update the target networks every ``target_update_interval`` gradient steps
    :param target_entropy: Target entropy H̄ when learning α (``'auto'``: −dim(action))
    :param use_sde: Whether to use generalized State Dependent Exploration (gSDE)
    :param sde_sample_freq: Sample a new noise matrix every n steps when using gSDE (-1: only at rollout start)
    :param use_sde_at_warmup: Whether to use gSDE instead of uniform sampling during the warm up phase
    :param stats_window_size: Window size for the rollout logging (episodes)
    :param tensorboard_log: The log location for tensorboard (if None, no logging)
    :param policy_kwargs: Additional arguments of the policy
    :param verbose: Verbosity level: 0 none, 1 info, 2 debug
    :param seed: Seed for the pseudo random generators
    :param device: Device (cpu, cuda, ...) on which the code should be run
    :param _init_setup_model: Whether or not to build the network at the creation of the instance
    """

    check_divergence: ClassVar[bool] = True
    policy_aliases: ClassVar[Dict[str, Type[SACPolicy]]] = {  # type: ignore[assignment]
        "MlpPolicy": critics.MlpPolicy,
        "CnnPolicy": critics.CnnPolicy,
        "MultiInputPolicy": critics.MultiInputPolicy,
    }
    compatible_policies: ClassVar[Tuple[type, ...]] = (SACPolicy, SB3CnnPolicy, SB3MultiInputPolicy)
    """Policy classes of zips saved before the aliases were :mod:`sb3_slgail.common.critics`' (SB3's own): they
    load (:func:`sb3_slgail.files.check_model_file`)."""

    def __init__(
        self,
        policy: Union[str, Type[SACPolicy]],
        env: Union[GymEnv, str],
        learning_rate: Union[float, Schedule] = 3e-4,
        qf_learning_rate: Optional[Union[float, Schedule]] = None,
        ent_coef_learning_rate: Optional[Union[float, Schedule]] = None,
        buffer_size: int = 1_000_000,
        learning_starts: int = 100,
        batch_size: int = 256,
        tau: float = 0.005,
        gamma: float = 0.99,
        train_freq: Union[int, Tuple[int, str]] = 1,
        gradient_steps: int = 1,
        critic_warmup_steps: int = 0,
        actor_update: str = "sac",
        advantage_temperature: float = 1.0,
        action_noise: Optional[ActionNoise] = None,
        replay_buffer_class: Optional[Type[ReplayBuffer]] = None,
        replay_buffer_kwargs: Optional[Dict[str, Any]] = None,
        optimize_memory_usage: bool = False,
        ent_coef: Union[str, float] = "auto",
        target_update_interval: int = 1,
        target_entropy: Union[str, float] = "auto",
        use_sde: bool = False,
        sde_sample_freq: int = -1,
        use_sde_at_warmup: bool = False,
        stats_window_size: int = 100,
        tensorboard_log: Optional[str] = None,
        policy_kwargs: Optional[Dict[str, Any]] = None,
        verbose: int = 0,
        seed: Optional[int] = None,
        device: Union[th.device, str] = "auto",
        _init_setup_model: bool = True,
    ):
        check_off_policy_arguments(
            buffer_size, learning_starts, batch_size, tau, gamma, gradient_steps, critic_warmup_steps
        )
        check_actor_update(actor_update, advantage_temperature, use_sde)
        super().__init__(
            policy,
            env,
            learning_rate=learning_rate,
            buffer_size=buffer_size,
            learning_starts=learning_starts,
            batch_size=batch_size,
            tau=tau,
            gamma=gamma,
            train_freq=train_freq,
            gradient_steps=gradient_steps,
            action_noise=action_noise,
            replay_buffer_class=replay_buffer_class,
            replay_buffer_kwargs=replay_buffer_kwargs,
            optimize_memory_usage=optimize_memory_usage,
            ent_coef=ent_coef,
            target_update_interval=target_update_interval,
            target_entropy=target_entropy,
            use_sde=use_sde,
            sde_sample_freq=sde_sample_freq,
            use_sde_at_warmup=use_sde_at_warmup,
            stats_window_size=stats_window_size,
            tensorboard_log=tensorboard_log,
            policy_kwargs=policy_kwargs,
            verbose=verbose,
            seed=seed,
            device=device,
            _init_setup_model=False,
        )
        self.qf_learning_rate = qf_learning_rate
        self.ent_coef_learning_rate = ent_coef_learning_rate
        self.critic_warmup_steps = int(critic_warmup_steps)
        self.actor_update = actor_update
        self.advantage_temperature = float(advantage_temperature)
        if _init_setup_model:
            self._setup_model()

    # ----------------------------------------------------------------------------------------- learning rates

    def _setup_lr_schedule(self) -> None:
        super()._setup_lr_schedule()
        self.qf_lr_schedule = FloatSchedule(self.learning_rate if self.qf_learning_rate is None else self.qf_learning_rate)
        self.ent_coef_lr_schedule = FloatSchedule(
            self.learning_rate if self.ent_coef_learning_rate is None else self.ent_coef_learning_rate
        )

    def _setup_model(self) -> None:
        super()._setup_model()
        update_learning_rate(self.critic.optimizer, self.qf_lr_schedule(1))
        if self.ent_coef_optimizer is not None:
            update_learning_rate(self.ent_coef_optimizer, self.ent_coef_lr_schedule(1))
        self._prefer_fused_optimizers()
        # SB3's squashed Gaussian without torch's per-call argument checks: same numbers, rollouts and updates
        self.actor.action_dist = without_argument_checks(self.actor.action_dist)

    def set_parameters(self, *args: Any, **kwargs: Any) -> None:
        super().set_parameters(*args, **kwargs)
        self._prefer_fused_optimizers()  # a loaded optimizer state brings the saved groups' settings

    def _prefer_fused_optimizers(self) -> None:
        for optimizer in self._optimizers():
            prefer_fused_adam(optimizer)

    def _optimizers(self) -> List[th.optim.Optimizer]:
        return [self.actor.optimizer, self.critic.optimizer] + (
            [self.ent_coef_optimizer] if self.ent_coef_optimizer is not None else []
        )

    def _update_learning_rate(self, optimizers: Union[List[th.optim.Optimizer], th.optim.Optimizer]) -> None:
        """Set each optimizer's learning rate from its own schedule (actor, critic, α) and log it; SB3's
        version would give all of them ``learning_rate``."""
        own_schedules = {
            id(self.actor.optimizer): ("train/learning_rate", self.lr_schedule),
            id(self.critic.optimizer): ("train/qf_learning_rate", self.qf_lr_schedule),
        }
        if self.ent_coef_optimizer is not None:
            own_schedules[id(self.ent_coef_optimizer)] = ("train/ent_coef_learning_rate", self.ent_coef_lr_schedule)
        for optimizer in optimizers if isinstance(optimizers, list) else [optimizers]:
            key, schedule = own_schedules.get(id(optimizer), ("train/learning_rate", self.lr_schedule))
            learning_rate = schedule(self._current_progress_remaining)
            self.logger.record(key, learning_rate)
            update_learning_rate(optimizer, learning_rate)

    # ----------------------------------------------------------------------------------------- divergence

    def _init_callback(self, callback: MaybeCallback, progress_bar: bool = False) -> BaseCallback:
        if self.check_divergence:
            callback = [DivergenceCallback()] + (callback if isinstance(callback, list) else [] if callback is None else [callback])
        return super()._init_callback(callback, progress_bar)

    def _check_finite(self, quantity: str, values: th.Tensor) -> None:
        """Raise ``TrainingDivergedError`` if ``values`` is not finite (unless ``check_divergence`` is off)."""
        if self.check_divergence:
            check_tensor(quantity, values, self.num_timesteps)

    def _optimizer_step(self, optimizer: th.optim.Optimizer, loss: th.Tensor, quantity: str) -> float:
        """Check ``loss``, then one step of ``optimizer`` on it; returns the loss as a float."""
        self._check_finite(quantity, loss)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        return loss.item()

    # ----------------------------------------------------------------------------------------- training

    def _sample_replay(self, batch_size: int) -> Any:
        """The batch of one gradient step: every replay sample ``train`` uses comes from here."""
        return self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore[union-attr]

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        self.policy.set_training_mode(True)
        self._update_learning_rate(self._optimizers())
        records: Dict[str, List[float]] = defaultdict(list)

        for gradient_step in range(gradient_steps):
            batch = self._sample_replay(batch_size)
            for key, value in self._gradient_step(batch).items():
                records[key].append(value)
            if gradient_step % self.target_update_interval == 0:
                polyak_update(list(self.critic.parameters()), list(self.critic_target.parameters()), self.tau)
                polyak_update(self.batch_norm_stats, self.batch_norm_stats_target, 1.0)
            self._n_updates += 1

        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        for key, values in records.items():
            if values:
                self.logger.record(f"train/{key}", np.mean(values))

    def _actor_learns(self) -> bool:
        """Whether this gradient step updates the actor and α: not during the first ``critic_warmup_steps``."""
        return self._n_updates >= self.critic_warmup_steps

    def _critic_parameters(self) -> List[th.nn.Parameter]:
        """What the critic's optimizer trains (not a features extractor shared with the actor)."""
        return [parameter for group in self.critic.optimizer.param_groups for parameter in group["params"]]

    def _gradient_step(self, batch: ReplayBufferSamples) -> Dict[str, float]:
        """One SAC update on a flat batch: temperature, critic, actor (SB3's order and losses)."""
        if self.use_sde:
            self.actor.reset_noise()  # log_std may have changed since the last gradient step
        # SB3's Actor.action_log_prob, keeping the distribution's parameters (AWAC's likelihood needs them)
        mean_actions, log_std, kwargs = self.actor.get_action_dist_params(batch.observations)
        actions_pi, log_prob = self.actor.action_dist.log_prob_from_params(mean_actions, log_std, **kwargs)
        log_prob = log_prob.reshape(-1, 1)
        records: Dict[str, float] = {}

        actor_learns = self._actor_learns()
        if self.ent_coef_optimizer is not None and self.log_ent_coef is not None:
            ent_coef = th.exp(self.log_ent_coef.detach())
            self._check_finite("entropy coefficient", ent_coef)
            records["ent_coef"] = ent_coef.item()
            if actor_learns:
                ent_coef_loss = -(self.log_ent_coef * (log_prob + self.target_entropy).detach()).mean()
                records["ent_coef_loss"] = self._optimizer_step(self.ent_coef_optimizer, ent_coef_loss, "entropy coefficient loss")
        else:
            ent_coef = self.ent_coef_tensor
            records["ent_coef"] = ent_coef.item()

        with th.no_grad():
            next_actions, next_log_prob = self.actor.action_log_prob(batch.next_observations)
            next_q_values = th.cat(self.critic_target(batch.next_observations, next_actions), dim=1)
            next_q_values = next_q_values.min(dim=1, keepdim=True).values - ent_coef * next_log_prob.reshape(-1, 1)
            target_q_values = batch.rewards + (1 - batch.dones) * self.gamma * next_q_values

        current_q_values = self.critic(batch.observations, batch.actions)
        critic_loss = 0.5 * sum(F.mse_loss(current_q, target_q_values) for current_q in current_q_values)
        records["critic_loss"] = self._optimizer_step(self.critic.optimizer, critic_loss, "critic loss")  # type: ignore[arg-type]

        if not actor_learns:
            return records
        if self.actor_update == "awac":
            with th.no_grad():
                min_q_data = th.cat(self.critic(batch.observations, batch.actions), dim=1).min(dim=1).values
                min_q_pi = th.cat(self.critic(batch.observations, actions_pi.detach()), dim=1).min(dim=1).values
            terms, weights = advantage_weighted_terms(min_q_data, min_q_pi, mean_actions, log_std, batch.actions,
                                                      log_prob.reshape(-1), ent_coef, self.advantage_temperature)
            actor_loss = terms.mean() + self._actor_regularization(min_q_data.unsqueeze(1))
            records["awac_max_weight"] = weights.max().item()  # 1 when all are equal, n for a single step
        else:
            with frozen(self._critic_parameters()):
                min_q_pi = th.cat(self.critic(batch.observations, actions_pi), dim=1).min(dim=1, keepdim=True).values
            actor_loss = (ent_coef * log_prob - min_q_pi).mean() + self._actor_regularization(min_q_pi)
        smoothness, smoothness_records = self._action_smoothness(batch, mean_actions)
        actor_loss = actor_loss + smoothness
        records.update(smoothness_records)
        records["actor_loss"] = self._optimizer_step(self.actor.optimizer, actor_loss, "actor loss")
        return records

    def _action_smoothness(self, batch: ReplayBufferSamples, mean_actions: th.Tensor) -> Tuple[th.Tensor | float, Dict[str, float]]:
        """A smoothness term added to the actor's loss on a flat batch, and what it logs (none here; CAPS in
        :class:`~sb3_slgail.caps_sac.CAPSSAC`). ``mean_actions``: the actor's Gaussian mean at the batch's states."""
        return 0.0, {}

    def _actor_regularization(self, q_values: th.Tensor, mask: Optional[th.Tensor] = None) -> th.Tensor | float:
        """A term added to the actor's loss (none here; GAIL's behaviour-cloning term). ``q_values``: the batch's
        ``min_k Q_k(s, π(s))``; ``mask``: its valid steps (sequence batches)."""
        return 0.0
