"""The adversarial reward of GAIL, off-policy: a discriminator on an imitation ``RewardNet``.

Discriminator (paper §3.3, Algorithm 2; imitation's GAIL convention): a reward net ``f(s, a, s', d)``
gives the logit of "this transition is the expert's", ``D = σ(f)``. It is trained to minimise the
binary cross-entropy (expert label 1, generator label 0)::

    L_D = −E_expert[log D] − E_gen[log(1 − D)]  (+ λ E_x̂[(‖∇_x̂ f(x̂)‖ − 1)²] with x̂ between expert and gen)

The generator's surrogate reward (the paper's Eq. 24, whose sign the PDF lost) is one of::

    "logit":   log D − log(1 − D) = f          (default; AIRL's form, unbiased in sign)
    "gail":    −log(1 − D)        = softplus(f)   (imitation's GAIL reward, always > 0)
    "log_d":   log D              = −softplus(−f) (always < 0)

Off-policy (Discriminator-Actor-Critic, Kostrikov et al. 2019): generator batches for the
discriminator come from the replay buffer, and rewards are **recomputed with the current
discriminator each time a batch is sampled** (the algorithm's ``_sample_replay``, see
:class:`~sb3_slgail.slgail.off_policy_gail.AdversarialImitationMixin`), so no reward in the buffer is
ever stale and the env's own reward is never used for learning.
"""

from __future__ import annotations

import math
from typing import Callable, NamedTuple

import numpy as np
import torch as th
import torch.nn.functional as F

__all__ = ["REWARD_FORMS", "AdversarialReward", "ExpertBatch"]

REWARD_FORMS: dict[str, Callable[[th.Tensor], th.Tensor]] = {
    "logit": lambda logits: logits,
    "gail": F.softplus,
    "log_d": lambda logits: -F.softplus(-logits),
}


class ExpertBatch(NamedTuple):
    """Transitions as the discriminator sees them: normalised observations, actions in [−1, 1]."""

    observations: th.Tensor
    actions: th.Tensor
    next_observations: th.Tensor
    dones: th.Tensor


class AdversarialReward:
    """Discriminator, its optimiser and the surrogate reward, shared by SLGAIL and SACGAIL.

    :param reward_net: any ``imitation.rewards.reward_nets.RewardNet`` (its output is the logit f)
    :param expert: flat expert transitions (``obs``, ``acts``, ``next_obs``, ``dones``), actions
        already on the generator's scale (``policy.scale_action``), observations as the env emits them
    :param learning_rate: discriminator learning rate (Table A2: 1e-3)
    :param batch_size: expert and generator transitions per discriminator update (each)
    :param reward_form: ``"logit"``, ``"gail"`` or ``"log_d"`` (see module docstring)
    :param gradient_penalty: λ of the gradient penalty (0 disables it)
    :param normalize_obs: function applied to expert observations at every batch (the training
        VecNormalize's ``normalize_obs``, so expert and generator are normalised alike), or ``None``
    :param device: torch device
    :param seed: seed of the expert-batch sampler

    ``check_loss(name, loss)``, if set (the algorithm sets it), sees the loss before each optimizer step.
    """

    def __init__(
        self,
        reward_net: th.nn.Module,
        expert: dict[str, np.ndarray] | None,
        learning_rate: float = 1e-3,
        batch_size: int = 256,
        reward_form: str = "logit",
        gradient_penalty: float = 0.0,
        normalize_obs: Callable[[np.ndarray], np.ndarray] | None = None,
        device: th.device | str = "cpu",
        seed: int | None = None,
    ):
        if reward_form not in REWARD_FORMS:
            raise ValueError(f"unknown reward_form {reward_form!r}; choose one of {sorted(REWARD_FORMS)}")
        if batch_size < 1:
            raise ValueError(f"disc_batch_size must be >= 1, got {batch_size}")
        if gradient_penalty < 0:
            raise ValueError(f"gradient_penalty must be >= 0, got {gradient_penalty}")
        self.reward_net = reward_net.to(device)
        # The fused Adam kernel is exact Adam in one call instead of one per parameter (CPU and CUDA).
        fused = {"fused": True} if self.device_type_supports_fused(device) else {}
        self.optimizer = th.optim.Adam(self.reward_net.parameters(), lr=learning_rate, **fused)
        self._label_cache: th.Tensor | None = None
        self.batch_size = int(batch_size)
        self.reward_form = reward_form
        self.gradient_penalty = float(gradient_penalty)
        self.normalize_obs = normalize_obs
        self.device = th.device(device)
        self.rng = np.random.default_rng(seed)
        self.expert = expert
        self.check_loss: Callable[[str, th.Tensor], None] | None = None

    @staticmethod
    def device_type_supports_fused(device: th.device | str) -> bool:
        return th.device(device).type in ("cpu", "cuda")

    # ---------------------------------------------------------------- forward passes
    def logits(self, obs: th.Tensor, acts: th.Tensor, next_obs: th.Tensor, dones: th.Tensor) -> th.Tensor:
        """f(s, a, s', d) for a flat batch (B, ...) → (B,), observations as the generator sees them."""
        return self.reward_net(obs, acts, next_obs, dones.reshape(-1).float())

    @th.no_grad()
    def rewards(self, obs: th.Tensor, acts: th.Tensor, next_obs: th.Tensor, dones: th.Tensor) -> th.Tensor:
        """Surrogate rewards of a batch with any leading shape: actions ``(*lead, action_dim)``, observations
        ``(*lead, *observation_shape)`` → rewards ``(*lead)``."""
        lead = acts.shape[:-1]
        n = math.prod(lead)
        flat = self.logits(obs.reshape(n, *obs.shape[len(lead):]), acts.reshape(n, acts.shape[-1]),
                           next_obs.reshape(n, *next_obs.shape[len(lead):]), dones.reshape(n))
        return REWARD_FORMS[self.reward_form](flat).reshape(lead)

    # ---------------------------------------------------------------- training
    def sample_expert(self, n: int) -> ExpertBatch:
        """``n`` expert transitions, uniformly, normalised like the generator's."""
        if self.expert is None:
            raise RuntimeError("no demonstrations: pass demonstrations=... to train the discriminator")
        idx = self.rng.integers(0, len(self.expert["acts"]), size=n)
        obs, next_obs = self.expert["obs"][idx], self.expert["next_obs"][idx]
        if self.normalize_obs is not None:
            obs, next_obs = self.normalize_obs(obs), self.normalize_obs(next_obs)
        as_t = lambda a: th.as_tensor(np.asarray(a, dtype=np.float32), device=self.device)  # noqa: E731
        return ExpertBatch(as_t(obs), as_t(self.expert["acts"][idx]), as_t(next_obs), as_t(self.expert["dones"][idx]))

    def update(self, generator: ExpertBatch) -> dict[str, float]:
        """One discriminator step on an expert batch vs the given generator batch; returns stats."""
        return self.update_with_rewards(generator)[0]

    def update_with_rewards(self, generator: ExpertBatch) -> tuple[dict[str, float], th.Tensor]:
        """One discriminator step; also returns the generator batch's surrogate rewards (B,).

        The rewards come from the forward pass of the step itself, i.e. from the discriminator as it
        was *before* the step — the current one when the batch was sampled. An algorithm that both
        relabels a replay batch and trains the discriminator on it thus pays one forward pass, not two.
        Expert and generator rows go through the net in one batch (the loss is the mean of the two
        halves' binary cross-entropies, as they have the same size).
        """
        n = len(generator.actions)
        expert = self.sample_expert(n)
        logits = self.logits(*(th.cat([e, g.reshape(e.shape).to(e.dtype)]) for e, g in zip(expert, generator)))
        loss = F.binary_cross_entropy_with_logits(logits, self._labels(n))
        penalty = None
        if self.gradient_penalty > 0:
            penalty = self._gradient_penalty(expert, generator)
            loss = loss + self.gradient_penalty * penalty
        if self.check_loss is not None:
            self.check_loss("discriminator loss", loss)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.optimizer.step()
        with th.no_grad():
            expert_logits, gen_logits = logits[:n].detach(), logits[n:].detach()
            rewards = REWARD_FORMS[self.reward_form](gen_logits)
            values = [loss.detach(), (expert_logits > 0).float().mean(), (gen_logits < 0).float().mean(),
                      expert_logits.mean(), gen_logits.mean(), rewards.mean()]
            if penalty is not None:
                values.append(penalty.detach())
            numbers = th.stack(values).tolist()  # one conversion instead of one per statistic
        return dict(zip(self._STAT_KEYS, numbers)), rewards

    _STAT_KEYS = ("disc/loss", "disc/acc_expert", "disc/acc_gen", "disc/logit_expert", "disc/logit_gen",
                  "disc/reward_mean", "disc/grad_penalty")

    def _labels(self, n: int) -> th.Tensor:
        """Targets of the joint batch: n ones (expert) then n zeros (generator), cached per size."""
        if self._label_cache is None or len(self._label_cache) != 2 * n:
            self._label_cache = th.cat([th.ones(n, device=self.device), th.zeros(n, device=self.device)])
        return self._label_cache

    def _gradient_penalty(self, expert: ExpertBatch, generator: ExpertBatch) -> th.Tensor:
        """(‖∇f‖ − 1)² at random interpolates of the expert and generator (s, a, s') (WGAN-GP / DAC)."""
        mix = th.rand(len(expert.actions), device=self.device)
        parts = [(_per_row(mix, e) * e + (1 - _per_row(mix, e)) * g.reshape(e.shape)).requires_grad_(True)
                 for e, g in zip(expert[:3], generator[:3])]
        logits = self.logits(*parts, generator.dones)
        grads = th.autograd.grad(logits.sum(), parts, create_graph=True, allow_unused=True)
        # ‖∇f‖ over every input dimension of a row: observations of any shape, actions, next observations.
        norm = th.cat([g.flatten(start_dim=1) for g in grads if g is not None], dim=1).norm(dim=1)
        return ((norm - 1.0) ** 2).mean()


def _per_row(weights: th.Tensor, like: th.Tensor) -> th.Tensor:
    """``weights`` ``(B,)`` shaped ``(B, 1, …, 1)`` to broadcast over the rows of ``like`` (any number of dims)."""
    return weights.reshape(-1, *([1] * (like.ndim - 1)))
