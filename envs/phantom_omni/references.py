"""Reference tip trajectories x_d(t) with analytic velocity and acceleration, selectable by name.

* ``"paper"`` — Eq. 25 of the paper: ``x_d(t) = [0.1 sin t + 0.12, 0.1 cos t + 0.12, 0.1 sin t]`` (m).
  Part of it lies outside the reachable sphere ``|x| ≤ l2 + l3 = 0.265 m``.
* ``"figure_eight"`` — a Lissajous figure-eight ``c + [0, a sin ωt, b sin 2ωt]`` rotated into a plane
  in front of the arm, entirely inside the workspace.
* ``"random"`` — a seeded smooth sum of sinusoids around a centre, kept inside the workspace by
  construction (centre distance ± total amplitude stays within the reachable shell).

:class:`TimeScaledReference` runs any of them faster or slower. Every reference maps an array of
times ``t`` of shape (T,) to arrays of shape (T, 3).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

__all__ = [
    "Reference",
    "PaperReference",
    "FigureEightReference",
    "SumOfSinesReference",
    "TimeScaledReference",
    "make_reference",
    "REFERENCES",
]


class Reference:
    """A smooth tip trajectory. Subclasses implement :meth:`evaluate`.

    :param period: a natural period (s) used to draw random phases; ``None`` means aperiodic.
    """

    name: str = "reference"
    period: float | None = None

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at times ``t``, each of shape (T, 3)."""
        raise NotImplementedError

    def position(self, t: np.ndarray) -> np.ndarray:
        return self.evaluate(np.atleast_1d(np.asarray(t, dtype=np.float64)))[0]

    def velocity(self, t: np.ndarray) -> np.ndarray:
        return self.evaluate(np.atleast_1d(np.asarray(t, dtype=np.float64)))[1]

    def acceleration(self, t: np.ndarray) -> np.ndarray:
        return self.evaluate(np.atleast_1d(np.asarray(t, dtype=np.float64)))[2]

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


class PaperReference(Reference):
    """The paper's curve (Eq. 25): ``[A sin t + cx, A cos t + cy, A sin t]`` with A = 0.1, c = 0.12.

    :param amplitude: A (m)
    :param offset_x: cx (m)
    :param offset_y: cy (m)
    :param omega: angular frequency (rad/s), 1 in the paper
    """

    name = "paper"

    def __init__(self, amplitude: float = 0.1, offset_x: float = 0.12, offset_y: float = 0.12, omega: float = 1.0):
        self.amplitude, self.offset_x, self.offset_y, self.omega = amplitude, offset_x, offset_y, omega
        self.period = 2.0 * np.pi / omega

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        a, w = self.amplitude, self.omega
        s, c = np.sin(w * t), np.cos(w * t)
        pos = np.stack([a * s + self.offset_x, a * c + self.offset_y, a * s], axis=-1)
        vel = np.stack([a * w * c, -a * w * s, a * w * c], axis=-1)
        acc = np.stack([-a * w * w * s, -a * w * w * c, -a * w * w * s], axis=-1)
        return pos, vel, acc


class FigureEightReference(Reference):
    """A figure-eight ``centre + R(yaw) [0, a sin ωt, b sin 2ωt]`` (m), vertical plane facing the base.

    :param centre: centre of the figure (m), default in front of the arm at 0.17 m
    :param width: half-width a (m)
    :param height: half-height b (m)
    :param omega: angular frequency ω (rad/s)
    """

    name = "figure_eight"

    def __init__(
        self,
        centre: tuple[float, float, float] = (0.12, 0.12, 0.0),
        width: float = 0.06,
        height: float = 0.04,
        omega: float = 0.8,
    ):
        self.centre = np.asarray(centre, dtype=np.float64)
        self.width, self.height, self.omega = width, height, omega
        yaw = np.arctan2(self.centre[1], self.centre[0])
        # The sideways axis of the figure is horizontal and perpendicular to the line to the base.
        self._side = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
        self._up = np.array([0.0, 0.0, 1.0])
        self.period = 2.0 * np.pi / omega

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        w, a, b = self.omega, self.width, self.height
        u = np.stack([a * np.sin(w * t), a * w * np.cos(w * t), -a * w * w * np.sin(w * t)])
        v = np.stack([b * np.sin(2 * w * t), 2 * b * w * np.cos(2 * w * t), -4 * b * w * w * np.sin(2 * w * t)])
        out = u[..., None] * self._side + v[..., None] * self._up
        pos = out[0] + self.centre
        return pos, out[1], out[2]


class SumOfSinesReference(Reference):
    """A seeded smooth random curve ``c + Σ_k A_k sin(ω_k t + φ_k)`` per axis, inside the workspace.

    The centre is drawn at distance ``centre_radius`` from the shoulder in front of the arm; the
    amplitudes are scaled so that ``‖Σ_k A_k‖ ≤ max_excursion`` along every axis, which keeps the curve
    inside ``centre_radius ± √3·max_excursion``.

    :param seed: seed of the draw (same seed, same curve)
    :param n_components: sinusoids per axis
    :param max_frequency: highest angular frequency (rad/s)
    :param centre_radius: distance of the centre from the shoulder (m)
    :param max_excursion: bound on the per-axis excursion from the centre (m)
    """

    name = "random"

    def __init__(
        self,
        seed: int | None = 0,
        n_components: int = 3,
        max_frequency: float = 1.5,
        centre_radius: float = 0.16,
        max_excursion: float = 0.05,
    ):
        rng = np.random.default_rng(seed)
        self.seed = seed
        azimuth = rng.uniform(-np.pi / 2, np.pi / 2)
        elevation = rng.uniform(-0.4, 0.6)
        self.centre = centre_radius * np.array(
            [np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)]
        )
        self.omegas = rng.uniform(0.2, max_frequency, size=(3, n_components))
        self.phases = rng.uniform(0, 2 * np.pi, size=(3, n_components))
        amplitudes = rng.uniform(0.2, 1.0, size=(3, n_components))
        self.amplitudes = amplitudes / amplitudes.sum(axis=1, keepdims=True) * max_excursion
        self.period = None

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        arg = t[:, None, None] * self.omegas + self.phases  # (T, 3, K)
        a, w = self.amplitudes, self.omegas
        pos = self.centre + (a * np.sin(arg)).sum(-1)
        vel = (a * w * np.cos(arg)).sum(-1)
        acc = (-a * w * w * np.sin(arg)).sum(-1)
        return pos, vel, acc

    def peak_speed_bound(self) -> float:
        """An upper bound on the tip speed ‖ẋ_d‖ (m/s): the norm of the per-axis sums Σ_k A_k ω_k."""
        return float(np.linalg.norm((self.amplitudes * self.omegas).sum(axis=1)))

    def __repr__(self) -> str:
        return f"SumOfSinesReference(seed={self.seed})"


class TimeScaledReference(Reference):
    """``reference`` run at ``speed`` times its own pace: ``x_d(t) = x_base(speed · t)``.

    Velocities scale by ``speed``, accelerations by ``speed²``; the path in space is unchanged.

    :param reference: the base reference
    :param speed: time-scale factor (> 0)
    """

    name = "time_scaled"

    def __init__(self, reference: Reference, speed: float):
        if not (np.isfinite(speed) and speed > 0):
            raise ValueError(f"speed must be a positive number, got {speed!r}")
        self.base, self.speed = reference, float(speed)
        self.period = None if reference.period is None else reference.period / self.speed

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        pos, vel, acc = self.base.evaluate(self.speed * np.asarray(t, dtype=np.float64))
        return pos, self.speed * vel, self.speed**2 * acc

    def __repr__(self) -> str:
        return f"TimeScaledReference({self.base!r}, speed={self.speed:g})"


REFERENCES: dict[str, Callable[..., Reference]] = {
    "paper": PaperReference,
    "figure_eight": FigureEightReference,
    "random": SumOfSinesReference,
}


def make_reference(name: str | Reference, **kwargs) -> Reference:
    """Build a reference by name (``"paper"``, ``"figure_eight"``, ``"random"``) or pass one through."""
    if isinstance(name, Reference):
        if kwargs:
            raise ValueError("keyword arguments are only accepted with a reference name")
        return name
    try:
        factory = REFERENCES[name]
    except KeyError:
        raise ValueError(f"unknown reference {name!r}; choose one of {sorted(REFERENCES)}") from None
    return factory(**kwargs)
