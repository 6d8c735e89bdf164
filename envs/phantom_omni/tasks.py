"""A distribution of tracking tasks for training one controller on any reachable curve, from any start.

A *task* is one episode's reset options of :class:`~phantom_omni.env.PhantomOmniTrackingEnv`: the
reference curve, the time at which it is entered, the start angles and whether the Eq. 26 disturbance
acts. The observation stays Eq. 20's, so one policy runs on every task.

References are indexed by an integer *reference seed*: :func:`task_reference` builds the same curve for
the same seed, so a held-out set of seeds is a held-out set of curves. :data:`HELD_OUT_REFERENCE_SEEDS`
and :data:`HELD_OUT_STARTS` are reserved for evaluation; :class:`TaskDistribution`, the training
sampler, refuses them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterable, Sequence

import numpy as np

from phantom_omni.dynamics import inverse_kinematics
from phantom_omni.env import PROTOCOL_INITIAL_THETA
from phantom_omni.references import FigureEightReference, Reference, SumOfSinesReference, TimeScaledReference

__all__ = [
    "HELD_OUT_REFERENCE_SEEDS",
    "HELD_OUT_STARTS",
    "WORKING_RANGE",
    "TASK_WORKSPACE",
    "PAPER_PEAK_SPEED",
    "task_reference",
    "TaskDistribution",
    "HeldOutError",
]

HELD_OUT_REFERENCE_SEEDS: tuple[int, ...] = tuple(range(12))
"""Reference seeds kept for evaluation: never drawn in training, refused by :class:`TaskDistribution`."""

HELD_OUT_STARTS: tuple[tuple[float, float, float], ...] = (
    (0.3, 0.3, -0.8),
    (-1.2, 0.8, 1.5),
    (1.0, -0.6, 2.0),
    (0.0, 1.0, 0.3),
    (-0.5, -0.8, 2.3),
)
"""Start angles θ(0) (rad) kept for evaluation; training starts keep :data:`HELD_OUT_START_RADIUS` away."""

HELD_OUT_START_RADIUS = 0.15
"""Training starts differ from every held-out start by more than this in some joint (rad, max-norm)."""

WORKING_RANGE: tuple[tuple[float, float], ...] = ((-2.0, 2.0), (-1.0, 1.4), (-1.0, 2.6))
"""Box of joint angles (rad) random starts are drawn from: every joint configuration the task
references need (elbow up), plus elbow-down configurations down to θ3 = −1."""

TASK_WORKSPACE: tuple[float, float] = (0.05, 0.245)
"""Radii (m) every task reference stays within: the reachable shell 0.005–0.265 m less margins."""

PAPER_PEAK_SPEED = 0.1 * np.sqrt(2.0)
"""Peak tip speed of the paper's curve (Eq. 25), m/s: ‖ẋ_d‖ = 0.1 √(1 + cos² t) ≤ 0.1 √2."""

_CENTRE_RADIUS = (0.12, 0.19)  # m, distance of a curve's centre from the shoulder
_MIN_EXCURSION, _MAX_EXCURSION = 0.015, 0.08  # m, distance of a curve's points from its centre
_AZIMUTH = (-np.pi / 2, np.pi / 2)  # rad, direction of the centre (in front of the arm)
_ELEVATION = (-0.4, 0.6)
_SPEED = (0.25 * PAPER_PEAK_SPEED, 2.5 * PAPER_PEAK_SPEED)  # m/s, drawn peak tip speed
_MAX_ANGULAR_FREQUENCY = 8.0  # rad/s, fastest sinusoid after time scaling


class HeldOutError(ValueError):
    """A held-out reference seed or start was asked of the training sampler."""


def task_reference(seed: int) -> Reference:
    """The task reference with this seed: a sum of sinusoids or a figure-eight, inside :data:`TASK_WORKSPACE`.

    Drawn from ``numpy.random.default_rng(seed)``:

    * the centre at radius ``U[0.12, 0.19]`` m from the shoulder, azimuth ``U[−π/2, π/2]``, elevation
      ``U[−0.4, 0.6]`` rad;
    * the excursion E (largest distance of the curve from its centre) ``U[0.015, E_max]`` m with
      ``E_max = min(0.08, centre − 0.05, 0.245 − centre)``, so every point lies within 0.05–0.245 m of
      the shoulder and within ±0.62 rad of the centre's direction;
    * the family, each with probability ½: a sum of 1–4 sinusoids per axis with angular frequencies
      ``U[0.2, ω_max]``, ``ω_max ~ U[0.5, 2]`` rad/s (:class:`SumOfSinesReference`), or a figure-eight of
      half-width ``E cos β`` and half-height ``E sin β``, ``β ~ U[0.2, 1.2]`` (:class:`FigureEightReference`);
    * the speed: the curve is time-scaled so that its peak tip speed is ``U[0.25, 2.5]`` times the paper
      curve's (0.141 m/s), the fastest sinusoid capped at 8 rad/s (:class:`TimeScaledReference`).

    Any seed works here; it is the training sampler that refuses :data:`HELD_OUT_REFERENCE_SEEDS`.
    """
    rng = np.random.default_rng(_check_seed(seed))
    centre_radius = rng.uniform(*_CENTRE_RADIUS)
    max_excursion = min(_MAX_EXCURSION, centre_radius - TASK_WORKSPACE[0], TASK_WORKSPACE[1] - centre_radius)
    excursion = rng.uniform(_MIN_EXCURSION, max_excursion)
    azimuth, elevation = rng.uniform(*_AZIMUTH), rng.uniform(*_ELEVATION)
    speed = rng.uniform(*_SPEED)
    if rng.random() < 0.5:
        base: Reference = SumOfSinesReference(
            seed=int(rng.integers(2**31)),
            n_components=int(rng.integers(1, 5)),
            max_frequency=rng.uniform(0.5, 2.0),
            centre_radius=centre_radius,
            max_excursion=excursion / np.sqrt(3.0),
        )
        peak_speed, fastest = base.peak_speed_bound(), float(base.omegas.max())
    else:
        beta = rng.uniform(0.2, 1.2)
        centre = centre_radius * np.array(
            [np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)]
        )
        width, height = excursion * np.cos(beta), excursion * np.sin(beta)
        base = FigureEightReference(centre=tuple(centre), width=width, height=height, omega=1.0)
        peak_speed, fastest = float(np.hypot(width, 2.0 * height)), 2.0
    return TimeScaledReference(base, min(speed / peak_speed, _MAX_ANGULAR_FREQUENCY / fastest))


def _check_seed(seed: Any) -> int:
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**31:
        raise ValueError(f"a reference seed must be an integer in [0, 2**31), got {seed!r}")
    return int(seed)


@dataclass
class TaskDistribution:
    """The training sampler: one task (a dict of reset options) per :meth:`sample` call.

    Per episode, from the generator passed to :meth:`sample` (the env's seeded ``np_random``):

    1. With probability ``protocol_share`` the paper's protocol: Eq. 25 from t0 = 0, θ(0) = (0.3, 0.3, 0.8).
    2. Otherwise a reference :func:`task_reference` (seed) with the seed uniform over ``[0, 2**31)`` (or
       over ``reference_seeds`` if given) less :data:`HELD_OUT_REFERENCE_SEEDS`, entered at
       ``t0 ~ U[0, 60)`` s; the start, at rest, is with probability ``near_start_share`` the inverse
       kinematics of x_d(t0) (elbow up) plus ``N(0, near_start_noise²)`` per joint, else uniform in
       :data:`WORKING_RANGE` (mostly far from the curve, so the start transient is learned). A start
       within :data:`HELD_OUT_START_RADIUS` of a :data:`HELD_OUT_STARTS` entry is drawn again.
    3. Independently, with probability ``disturbance_share`` the episode has the Eq. 26 disturbance with
       per-step probability ``disturbance_probability``; otherwise none.

    :param protocol_share: share of episodes that are the paper's protocol
    :param near_start_share: share of the other episodes that start near the reference
    :param near_start_noise: std (rad) of the start noise of near starts
    :param disturbance_share: share of episodes with the Eq. 26 disturbance
    :param disturbance_probability: per-step probability p of Eq. 26 in those episodes
    :param reference_seeds: a finite pool of training reference seeds (``None``: all but the held-out);
        a held-out seed in it raises :class:`HeldOutError`
    """

    protocol_share: float = 0.1
    near_start_share: float = 0.3
    near_start_noise: float = 0.05
    disturbance_share: float = 0.3
    disturbance_probability: float = 0.2
    reference_seeds: Sequence[int] | None = None

    def __post_init__(self) -> None:
        for name in ("protocol_share", "near_start_share", "disturbance_share", "disturbance_probability"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 <= value <= 1.0:
                raise ValueError(f"{name} must lie in [0, 1], got {value!r}")
        if isinstance(self.near_start_noise, bool) or not isinstance(self.near_start_noise, (int, float)) \
                or not 0.0 <= self.near_start_noise < np.inf:
            raise ValueError(f"near_start_noise must be a finite number >= 0 (rad), got {self.near_start_noise!r}")
        if self.reference_seeds is not None:
            seeds = [_check_seed(s) for s in self.reference_seeds]
            if not seeds:
                raise ValueError("reference_seeds must not be empty")
            self._refuse_seeds(seeds)
            self.reference_seeds = tuple(seeds)

    # ------------------------------------------------------------------ refusal
    @staticmethod
    def _refuse_seeds(seeds: Iterable[int]) -> None:
        held = sorted(set(seeds) & set(HELD_OUT_REFERENCE_SEEDS))
        if held:
            raise HeldOutError(f"reference seed(s) {held} are held out for evaluation (HELD_OUT_REFERENCE_SEEDS)")

    def reference(self, seed: int) -> Reference:
        """:func:`task_reference` for a training seed; :class:`HeldOutError` for a held-out one."""
        self._refuse_seeds([_check_seed(seed)])
        return task_reference(seed)

    def check_start(self, theta: Sequence[float]) -> np.ndarray:
        """``theta`` as an array if it may be a training start; :class:`HeldOutError` near a held-out start."""
        theta = np.asarray(theta, dtype=np.float64)
        for start in HELD_OUT_STARTS:
            if np.max(np.abs(theta - start)) <= HELD_OUT_START_RADIUS:
                raise HeldOutError(f"start {theta.tolist()} lies within {HELD_OUT_START_RADIUS} rad of the held-out "
                                   f"start {start} (HELD_OUT_STARTS)")
        return theta

    # ------------------------------------------------------------------ draws
    def draw_reference_seed(self, rng: np.random.Generator) -> int:
        """A training reference seed: uniform over the pool (or ``[0, 2**31)``), never a held-out one."""
        held = set(HELD_OUT_REFERENCE_SEEDS)
        while True:
            if self.reference_seeds is None:
                seed = int(rng.integers(2**31))
            else:
                seed = int(self.reference_seeds[rng.integers(len(self.reference_seeds))])
            if seed not in held:
                return seed

    def draw_start(self, rng: np.random.Generator) -> np.ndarray:
        """Start angles uniform in :data:`WORKING_RANGE`, away from every held-out start."""
        low, high = np.array(WORKING_RANGE).T
        while True:
            theta = rng.uniform(low, high)
            try:
                return self.check_start(theta)
            except HeldOutError:
                continue

    def sample(self, rng: np.random.Generator) -> tuple[dict[str, Any], dict[str, Any]]:
        """One task: ``(reset options, description)``; the description names the draw (for logs and tests)."""
        disturbed = bool(rng.random() < self.disturbance_share)
        options: dict[str, Any] = {"disturbance_probability": self.disturbance_probability if disturbed else 0.0}
        if rng.random() < self.protocol_share:
            options.update(reference="paper", reference_time=0.0, initial_theta=PROTOCOL_INITIAL_THETA)
            return options, {"kind": "protocol", "reference_seed": None, "disturbed": disturbed}
        seed = self.draw_reference_seed(rng)
        reference, t0 = self.reference(seed), float(rng.uniform(0.0, 60.0))
        near = bool(rng.random() < self.near_start_share)
        theta = self._near_start(reference, t0, rng) if near else self.draw_start(rng)
        options.update(reference=reference, reference_time=t0, initial_theta=theta)
        return options, {"kind": "near" if near else "far", "reference_seed": seed, "disturbed": disturbed}

    def _near_start(self, reference: Reference, t0: float, rng: np.random.Generator) -> np.ndarray:
        """IK of x_d(t0) plus the start noise, drawn again while near a held-out start."""
        ik = inverse_kinematics(reference.position(t0)[0], elbow=1.0, margin=1e-3)
        while True:
            theta = np.clip(ik + rng.normal(0.0, self.near_start_noise, 3), -np.pi, np.pi)
            try:
                return self.check_start(theta)
            except HeldOutError:
                if self.near_start_noise == 0:
                    return self.draw_start(rng)
