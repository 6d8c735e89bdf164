"""Hold parts of the policy fixed while the rest trains, as an SB3 callback (usable from rl-zoo's ``callback:``)."""

from __future__ import annotations

from typing import Sequence

import torch as th
from stable_baselines3.common.callbacks import BaseCallback
from torch import nn

__all__ = ["FreezeParametersCallback"]


def _resolve(root: nn.Module, path: str) -> nn.Module | nn.Parameter:
    """The submodule or parameter at a dotted attribute ``path`` below ``root``, or a ValueError naming what is there."""
    target: object = root
    walked = []
    for name in path.split("."):
        child = getattr(target, name, None) if name else None
        if not isinstance(child, (nn.Module, nn.Parameter)):
            where = ".".join(walked) or type(root).__name__
            children = sorted(n for n, _ in target.named_children()) if isinstance(target, nn.Module) else []
            raise ValueError(f"FreezeParametersCallback: {path!r} is not a module or parameter of the policy "
                             f"({where!r} has no {name!r}; its submodules: {children})")
        walked.append(name)
        target = child
    return target  # type: ignore[return-value]


class FreezeParametersCallback(BaseCallback):
    """Freeze named parts of ``model.policy`` (``requires_grad = False``) when training starts, fresh or resumed,
    so that the optimizers leave them as they are and only the rest of the policy learns, and give them back their
    ``requires_grad`` when that training ends (as a saved and loaded model has it); e.g. the recurrent
    actor's LSTM after a behaviour-cloning warm start, so that fine-tuning moves only the actor's head and the
    hidden states stored in the replay buffer stay the ones the current actor computes.

    Callbacks run in their listed order: list it after a :class:`BehaviorCloningCallback` for the cloning to
    train the frozen part first. In an rl-zoo config::

        callback:
          - sb3_slgail.callbacks.BehaviorCloningCallback: {epochs: 100}
          - sb3_slgail.callbacks.FreezeParametersCallback: {modules: ['actor.lstm']}

    :param modules: dotted attribute paths below ``model.policy`` of submodules or parameters to freeze
        (``'actor.lstm'``, ``'actor.latent_pi'``, ``'critic.qf0'``, ...)
    :param verbose: 1: print how many parameters are frozen
    """

    def __init__(self, modules: Sequence[str], verbose: int = 1):
        super().__init__(verbose)
        if isinstance(modules, str) or not modules or not all(isinstance(m, str) and m for m in modules):
            raise ValueError(f"FreezeParametersCallback: modules must be a non-empty list of attribute paths, "
                             f"got {modules!r}")
        self.modules = list(modules)
        self.n_frozen = 0
        self._trainable: list[nn.Parameter] = []

    def _init_callback(self) -> None:
        for path in self.modules:  # a wrong path fails before any training, not after the warm start
            _resolve(self.model.policy, path)

    def _on_training_start(self) -> None:
        self.n_frozen = 0
        seen: set[int] = set()  # overlapping paths ('actor', 'actor.lstm') count each parameter once
        for path in self.modules:
            target = _resolve(self.model.policy, path)
            parameters = [target] if isinstance(target, nn.Parameter) else list(target.parameters())
            for parameter in parameters:
                if id(parameter) in seen:
                    continue
                seen.add(id(parameter))
                if parameter.requires_grad:
                    self._trainable.append(parameter)
                parameter.requires_grad_(False)
                parameter.grad = None
                self.n_frozen += parameter.numel()
        idle = [name or type(self.model.policy).__name__ for name, module in self.model.policy.named_modules()
                if isinstance(getattr(module, "optimizer", None), th.optim.Optimizer)
                and not any(p.requires_grad for group in module.optimizer.param_groups for p in group["params"])]
        if idle:
            self._on_training_end()
            raise ValueError(f"FreezeParametersCallback: freezing {self.modules} leaves the optimizer of "
                             f"{', '.join(map(repr, idle))} nothing to train; freeze a part of it, not all of it")
        self.logger.record("train/frozen_parameters", self.n_frozen)
        if self.verbose >= 1:
            print(f"Frozen {self.n_frozen} parameters of the policy: {', '.join(self.modules)}")

    def _on_training_end(self) -> None:
        for parameter in self._trainable:
            parameter.requires_grad_(True)
        self._trainable = []

    def _on_step(self) -> bool:
        return True
