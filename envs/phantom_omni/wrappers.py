"""Wrappers for training: curricula and task distributions that choose each episode's reset options, and
reward shaping.

Each wrapper draws the options of :meth:`PhantomOmniTrackingEnv.reset` from the env's own seeded
``np_random`` at every reset, so ``reset(seed=s)`` gives the same sequence of episodes every time.
Options passed to ``reset`` by the caller override the drawn ones. They are plain gymnasium wrappers,
usable from rl-zoo's YAML::

    env_wrapper:
      - phantom_omni.wrappers.TrainingStarts:
          start_near_reference: true
          random_reference_phase: true
          initial_noise: 0.05

* :class:`ResetOptions` — the same options at every reset (e.g. other start angles for evaluation).
* :class:`TrainingStarts` — short training episodes on the env's reference: random phase, start near
  the reference, a share of protocol starts.
* :class:`RandomTasks` — a general task distribution (:class:`~phantom_omni.tasks.TaskDistribution`):
  random reachable references and starts, the disturbance in a share of the episodes.
* :class:`TorqueRatePenalty` — the reward minus a cost on the change of the applied torque from step to step,
  against chattering policies.

:func:`split_legacy_env_kwargs` converts the ``env_kwargs`` of run folders made when these curricula
were constructor arguments.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Mapping, Sequence

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding

from phantom_omni.env import PROTOCOL_INITIAL_THETA, _is_number
from phantom_omni.registration import MAX_EPISODE_STEPS, validate_max_episode_steps
from phantom_omni.tasks import TaskDistribution

__all__ = ["ResetOptions", "TrainingStarts", "RandomTasks", "TorqueRatePenalty", "split_legacy_env_kwargs",
           "LEGACY_CURRICULUM_KEYS"]

_START_KEYS = ("initial_theta", "start_near_reference")


class _DrawnOptions(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Base: at each reset, seed the env's RNG if asked, draw options from it, reset with them."""

    def __init__(self, env: gym.Env, **recorded: Any):
        gym.utils.RecordConstructorArgs.__init__(self, **recorded)
        gym.Wrapper.__init__(self, env)

    def draw_options(self, rng: np.random.Generator) -> dict[str, Any]:
        raise NotImplementedError

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        if seed is not None:
            # Seed here, as Env.reset would, so that the draws below come from the seeded generator.
            self.np_random, _ = seeding.np_random(seed)
        drawn = self.draw_options(self.np_random)
        options = dict(options or {})
        if any(key in options for key in _START_KEYS):  # the caller's start replaces the drawn one
            drawn = {k: v for k, v in drawn.items() if k not in _START_KEYS}
        return self.env.reset(options={**drawn, **options})


class ResetOptions(_DrawnOptions):
    """Reset with the same ``options`` every time (see :class:`PhantomOmniTrackingEnv` for the keys).

    :param env: the environment
    :param options: reset options, e.g. ``initial_theta=(0.3, 0.3, -0.8)``
    """

    def __init__(self, env: gym.Env, **options: Any):
        super().__init__(env, **options)
        self.options = dict(options)
        env.unwrapped.parse_reset_options(self.options)  # reject bad options now, not at the first reset

    def draw_options(self, rng: np.random.Generator) -> dict[str, Any]:
        return dict(self.options)


class TrainingStarts(_DrawnOptions):
    """Training episodes on the env's own reference, started away from the paper's protocol start.

    At each reset, from the env's ``np_random``:

    1. with probability ``protocol_start_probability`` the protocol start (``initial_theta``, t0 = 0),
       ignoring items 2 and 3;
    2. ``random_reference_phase``: the reference entered at ``t0 ~ U[0, phase_range)`` (default: the
       reference's period, or 3000 control periods for an aperiodic one), else t0 = 0;
    3. ``start_near_reference``: θ(0) = IK(x_d(t0)) (elbow up), else ``initial_theta``;
    4. ``initial_noise``: N(0, σ²) added to each start angle (all starts, drawn by the env).

    θ̇(0) = 0 always. With every argument at its default the episodes are the paper's protocol.

    :param env: the environment
    :param initial_theta: the start angles θ(0) (rad), the paper's (0.3, 0.3, 0.8) by default
    :param initial_noise: σ (rad) of the start noise
    :param start_near_reference: start at the inverse kinematics of the first target
    :param random_reference_phase: enter the reference at a random phase
    :param protocol_start_probability: share of resets that start as the protocol does
    :param phase_range: upper bound of t0 (s) for ``random_reference_phase``
    """

    def __init__(
        self,
        env: gym.Env,
        initial_theta: Sequence[float] = PROTOCOL_INITIAL_THETA,
        initial_noise: float = 0.0,
        start_near_reference: bool = False,
        random_reference_phase: bool = False,
        protocol_start_probability: float = 0.0,
        phase_range: float | None = None,
    ):
        super().__init__(env, initial_theta=tuple(initial_theta), initial_noise=initial_noise,
                         start_near_reference=start_near_reference, random_reference_phase=random_reference_phase,
                         protocol_start_probability=protocol_start_probability, phase_range=phase_range)
        for name, value in (("start_near_reference", start_near_reference), ("random_reference_phase", random_reference_phase)):
            if not isinstance(value, (bool, np.bool_)):
                raise ValueError(f"{name} must be a bool, got {value!r}")
        p = protocol_start_probability
        if isinstance(p, bool) or not isinstance(p, (int, float)) or not 0.0 <= p <= 1.0:
            raise ValueError(f"protocol_start_probability must lie in [0, 1], got {p!r}")
        base = env.unwrapped
        protocol = {"initial_theta": tuple(float(v) for v in initial_theta), "initial_noise": initial_noise}
        base.parse_reset_options(protocol)  # rejects bad start angles or noise now, naming them
        self.protocol_options = protocol
        self.initial_noise = float(initial_noise)
        self.start_near_reference = bool(start_near_reference)
        self.random_reference_phase = bool(random_reference_phase)
        self.protocol_start_probability = float(p)
        self.phase_range = self._phase_range(phase_range) if self.random_reference_phase else None

    def _phase_range(self, phase_range: float | None) -> float:
        if phase_range is None:
            base = self.env.unwrapped
            phase_range = base.reference.period or MAX_EPISODE_STEPS * base.dt
        if isinstance(phase_range, bool) or not isinstance(phase_range, (int, float)) or not 0 < phase_range < np.inf:
            raise ValueError(f"phase_range must be a positive number of seconds, got {phase_range!r}")
        return float(phase_range)

    def draw_options(self, rng: np.random.Generator) -> dict[str, Any]:
        # Draws only what is switched on, in this order, so seeded episodes stay the same when an unused
        # option is added (and as they were when these were constructor arguments).
        protocol = self.protocol_start_probability > 0 and bool(rng.random() < self.protocol_start_probability)
        if protocol:
            return dict(self.protocol_options)
        options: dict[str, Any] = {"initial_noise": self.initial_noise}
        if self.random_reference_phase:
            options["reference_time"] = float(rng.uniform(0.0, self.phase_range))
        if self.start_near_reference:
            options["start_near_reference"] = True
        else:
            options["initial_theta"] = self.protocol_options["initial_theta"]
        return options


class RandomTasks(_DrawnOptions):
    """A general task distribution: every episode a new reachable reference, start and disturbance.

    The tasks are those of :class:`~phantom_omni.tasks.TaskDistribution` (the keyword arguments are
    its parameters), drawn from the env's seeded ``np_random``:

    * the paper's protocol (Eq. 25 from θ(0) = (0.3, 0.3, 0.8)) in ``protocol_share`` of the episodes (0.1);
    * otherwise a reference from :func:`~phantom_omni.tasks.task_reference`: a sum of 1–4 sinusoids per
      axis or a figure-eight, centred 0.12–0.19 m from the shoulder in front of the arm, 1.5–8 cm in
      extent, every point within 0.05–0.245 m of the shoulder (reachable), peak tip speed 0.25–2.5 times
      the paper curve's (fastest sinusoid ≤ 8 rad/s), entered at a random time; the held-out reference
      seeds (:data:`~phantom_omni.tasks.HELD_OUT_REFERENCE_SEEDS`) never occur;
    * the start at rest: in ``near_start_share`` (0.3) of those episodes the inverse kinematics of the
      first target plus N(0, 0.05²) rad, otherwise uniform over the joint working range
      (:data:`~phantom_omni.tasks.WORKING_RANGE`), so mostly far from the curve; never within 0.15 rad
      of a held-out start (:data:`~phantom_omni.tasks.HELD_OUT_STARTS`);
    * the Eq. 26 disturbance (per-step probability 0.2) in ``disturbance_share`` (0.3) of all episodes,
      none in the others, whatever the wrapped env's own ``disturbance_probability``.

    :attr:`task` describes the current episode's draw (``kind``: protocol/near/far, ``reference_seed``,
    ``disturbed``). :meth:`set_distribution` changes the distribution from the next reset on (a curriculum,
    e.g. :class:`slgail_paper.curriculum.TaskCurriculumCallback` through ``VecEnv.env_method``).

    :param env: the environment (its observation, action, reward and time limit are unchanged)
    :param distribution_kwargs: parameters of :class:`~phantom_omni.tasks.TaskDistribution`
    """

    def __init__(self, env: gym.Env, **distribution_kwargs: Any):
        super().__init__(env, **distribution_kwargs)
        try:
            self.distribution = TaskDistribution(**distribution_kwargs)
        except TypeError as exc:
            raise ValueError(f"RandomTasks: {exc}") from None
        self.task: dict[str, Any] | None = None

    def draw_options(self, rng: np.random.Generator) -> dict[str, Any]:
        options, self.task = self.distribution.sample(rng)
        return options

    def set_distribution(self, **changes: Any) -> TaskDistribution:
        """Replace some parameters of the distribution (validated as at construction); the episodes from the
        next reset on are drawn from it. The draws stay those of the env's seeded generator.

        :param changes: :class:`~phantom_omni.tasks.TaskDistribution` parameters and their new values
        :returns: the new distribution
        :raises ValueError: for a parameter it does not have or a value out of its range
        """
        unknown = sorted(set(changes) - {f.name for f in dataclasses.fields(TaskDistribution)})
        if unknown:
            raise ValueError(f"RandomTasks.set_distribution: TaskDistribution has no parameter(s) {unknown}")
        self.distribution = dataclasses.replace(self.distribution, **changes)
        return self.distribution


class TorqueRatePenalty(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """The reward minus a cost on how much the applied torque changes from one step to the next.

    ``r'_t = r_t − w · Σ_j |τ_j(t) − τ_j(t − 1)| / τ_max``, with τ the torque the plant applied (``info["torque"]``,
    after saturation), τ_max the env's ``torque_limit`` and τ(−1) = 0 (the arm starts at rest, unactuated).
    A policy that switches between opposite torques ±τ from step to step (chattering) pays about ``2 w |τ| / τ_max``
    per step; a smooth one almost nothing; a start transient's few large changes a bounded amount (at most
    2 w per joint and step). The penalty is linear, not squared, so that the small fast switching costs more
    than the few large steps a fast transient needs. The observation is unchanged (Eq. 20): the previous
    torque is not in it, so the critic learns the cost's expectation given the state, which is what makes
    the actor's torque a smooth function of the state. ``info["torque_rate_penalty"]`` is the cost subtracted.

    ``changes_reward`` is true, so demonstrations recorded without this wrapper (or with another weight) are
    told apart from a training env with it (``sb3_slgail.common.env_spec.reward_wrappers``).

    :meth:`set_weight` changes w during training (e.g. from a callback through ``VecEnv.env_method``, as
    :class:`slgail_paper.curriculum.TorqueRatePenaltyScheduleCallback` does); the recorded constructor argument
    stays the weight the env was made with.

    :param env: the environment (the Phantom Omni env or a wrapper of it)
    :param weight: w ≥ 0; 0 leaves the reward unchanged
    """

    changes_reward = True

    def __init__(self, env: gym.Env, weight: float = 0.1):
        weight = self._checked(weight)
        gym.utils.RecordConstructorArgs.__init__(self, weight=weight)
        gym.Wrapper.__init__(self, env)
        self.weight = weight
        self._scale = 1.0 / float(env.unwrapped.torque_limit)
        self._previous = np.zeros(3)

    @staticmethod
    def _checked(weight: Any) -> float:
        if not (_is_number(weight) and np.isfinite(weight) and weight >= 0):
            raise ValueError(f"TorqueRatePenalty: weight must be a finite number >= 0, got {weight!r}")
        return float(weight)

    def set_weight(self, weight: float) -> float:
        """Charge ``weight`` (w ≥ 0) from the next step on; returns it. A refused weight leaves w unchanged."""
        self.weight = self._checked(weight)
        return self.weight

    def reset(self, **kwargs: Any):
        self._previous = np.zeros(3)
        return self.env.reset(**kwargs)

    def step(self, action: np.ndarray):
        observation, reward, terminated, truncated, info = self.env.step(action)
        torque = np.asarray(info["torque"], dtype=np.float64)
        penalty = self.weight * self._scale * float(np.abs(torque - self._previous).sum())
        self._previous = torque.copy()
        return observation, float(reward) - penalty, terminated, truncated, {**info, "torque_rate_penalty": penalty}


# ---------------------------------------------------------------------------------------------- legacy

LEGACY_CURRICULUM_KEYS = ("initial_theta", "initial_noise", "start_near_reference", "random_reference_phase",
                          "protocol_start_probability")
"""Former constructor arguments that are now :class:`TrainingStarts` arguments (same names)."""

_REMOVED_KEYS = {"torque_penalty": 0.0, "observation_scale": "none"}
"""Former constructor arguments that are gone, with the value that meant "off"."""


def split_legacy_env_kwargs(env_kwargs: Mapping[str, Any] | None) -> tuple[dict[str, Any], dict[str, Any]]:
    """Split the ``env_kwargs`` of an older run folder into ``(env_kwargs, training_starts_kwargs)``.

    Older runs passed their training curriculum to the constructor (``initial_theta``, ``initial_noise``,
    ``start_near_reference``, ``random_reference_phase``, ``protocol_start_probability``). This returns
    the env's arguments (for ``gym.make``; ``max_episode_steps`` stays there, checked, as ``gym.make``
    applies it) and the :class:`TrainingStarts` arguments that reproduce the curriculum (empty if there
    was none)::

        env_kwargs, starts = split_legacy_env_kwargs(config["env_kwargs"])
        env = gym.make("PhantomOmniTracking-v0", **env_kwargs)
        env = TrainingStarts(env, **starts) if starts else env   # training; evaluation needs no wrapper

    ``torque_penalty`` and ``observation_scale`` were removed: at their "off" values (0, ``"none"``) they
    are dropped, any other value raises ``ValueError`` naming the key.
    """
    env_kwargs = dict(env_kwargs or {})
    starts = {key: env_kwargs.pop(key) for key in LEGACY_CURRICULUM_KEYS if key in env_kwargs}
    if "initial_theta" in starts:
        starts["initial_theta"] = tuple(starts["initial_theta"])
    for key, off in _REMOVED_KEYS.items():
        if key in env_kwargs:
            value = env_kwargs.pop(key)
            if not (value == off if isinstance(value, str) or isinstance(off, str) else float(value) == off):
                raise ValueError(f"env option {key}={value!r} is no longer supported (only {off!r}, its default)")
    if env_kwargs.get("max_episode_steps") is not None:
        env_kwargs["max_episode_steps"] = validate_max_episode_steps(env_kwargs["max_episode_steps"])
    return env_kwargs, starts
