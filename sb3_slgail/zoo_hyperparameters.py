"""The values of a zoo hyperparameter entry (YAML or ``-params``), checked before any env or model is built.

:func:`check_values` refuses, in one line naming the key, the value and where it came from: a
value that is no number where the constructor's default is one (``batch_size: 'abc'``), a learning rate
(or clip range) that is neither a number nor a zoo schedule string (``lin_3e-4``), and out-of-range values of the
off-policy algorithms (:func:`sb3_slgail.common.sac_base.check_off_policy_arguments`, for SB3's own
off-policy algorithms too). :func:`literal_kwargs` reads a keyword-argument string (``reward_net_kwargs``)
without running it.
"""

from __future__ import annotations

import ast
import inspect
from typing import Any, Dict, Type

from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from sb3_slgail.common.sac_base import check_off_policy_arguments

__all__ = ["ZooConfigError", "check_values", "constructor_parameters", "literal_kwargs", "SCHEDULE_VALUE_KEYS"]

SCHEDULE_VALUE_KEYS = ("learning_rate", "qf_learning_rate", "ent_coef_learning_rate", "clip_range", "clip_range_vf",
                       "delta_std")
"""Keys that take a number or a zoo schedule string ``<name>_<initial value>`` (``lin_3e-3``)."""

OFF_POLICY_KEYS = ("buffer_size", "learning_starts", "batch_size", "tau", "gamma", "gradient_steps")
"""The arguments :func:`~sb3_slgail.common.sac_base.check_off_policy_arguments` checks."""


class ZooConfigError(ValueError):
    """A zoo hyperparameter entry that cannot be used (the key or value is named in the message)."""


def constructor_parameters(cls: Type[BaseAlgorithm]) -> Dict[str, inspect.Parameter]:
    """The keyword parameters of ``cls(...)``, following ``**kwargs`` up the MRO (SLGAIL → RecurrentSAC);
    the most derived class's wins."""
    found: Dict[str, inspect.Parameter] = {}
    for klass in cls.__mro__:
        if "__init__" not in vars(klass):
            continue
        parameters = inspect.signature(klass.__init__).parameters.values()
        for p in parameters:
            if p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD) and not p.name.startswith("_"):
                found.setdefault(p.name, p)
        if not any(p.kind is p.VAR_KEYWORD for p in parameters):
            break
    return {name: p for name, p in found.items() if name not in ("self", "env")}


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _is_schedule(value: Any) -> bool:
    if not isinstance(value, str) or value.count("_") != 1:
        return False
    try:
        float(value.split("_")[1])
    except ValueError:
        return False
    return True


def check_values(cls: Type[BaseAlgorithm], hyperparams: Dict[str, Any], source: str) -> None:
    """Check the values of ``hyperparams`` for ``cls`` (see the module docstring).

    :param cls: the algorithm class
    :param hyperparams: the entry (keys already known to be ``cls``'s or the zoo's)
    :param source: where the entry came from, for the message
    :raises ZooConfigError: naming the first bad key and its value
    """
    parameters = constructor_parameters(cls)
    for key in SCHEDULE_VALUE_KEYS:
        value = hyperparams.get(key)
        if key in hyperparams and not (_is_number(value) or _is_schedule(value) or callable(value) or value is None):
            raise ZooConfigError(f"{key} must be a number or a schedule 'lin_<number>', got {value!r} (from {source})")
    if issubclass(cls, OffPolicyAlgorithm):
        given = {key: hyperparams[key] for key in OFF_POLICY_KEYS if key in hyperparams}
        try:
            check_off_policy_arguments(**given)
        except ValueError as exc:
            raise ZooConfigError(f"{exc} (from {source})") from exc
    for key, value in sorted(hyperparams.items()):
        default = parameters[key].default if key in parameters else None
        if key in SCHEDULE_VALUE_KEYS or not _is_number(default):
            continue
        if isinstance(value, (list, tuple)) and "uple" in str(parameters[key].annotation):  # train_freq=(1, "episode")
            continue
        if not _is_number(value):
            raise ZooConfigError(f"{key} must be a number (default {default!r}), got {value!r} (from {source})")


def literal_kwargs(key: str, text: str, source: str) -> Dict[str, Any]:
    """Keyword arguments written as a Python literal, ``{'hid_sizes': [64]}`` or ``dict(hid_sizes=[64])``,
    read with :func:`ast.literal_eval` (nothing in it runs).

    :raises ZooConfigError: ``text`` is no such literal
    """
    problem = f"{key} must be a Python literal ({{'name': value}} or dict(name=value)), got {text!r} (from {source})"
    try:
        tree = ast.parse(text.strip(), mode="eval").body
        if isinstance(tree, ast.Call) and isinstance(tree.func, ast.Name) and tree.func.id == "dict" and not tree.args:
            value = {keyword.arg: ast.literal_eval(keyword.value) for keyword in tree.keywords}
            if None in value:
                raise ValueError("dict(**...)")
        else:
            value = ast.literal_eval(tree)
    except (ValueError, SyntaxError, TypeError) as exc:
        raise ZooConfigError(problem) from exc
    if not isinstance(value, dict):
        raise ZooConfigError(problem)
    return value
