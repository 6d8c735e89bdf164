"""Gymnasium environment: the Phantom Omni tip tracks a 3-D reference curve (paper Sections 2, 4.1 and 5)."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numba
import numpy as np
from gymnasium import spaces

from phantom_omni import dynamics
from phantom_omni.dynamics import PhantomOmniParams
from phantom_omni.references import Reference, make_reference
from phantom_omni.rewards import RewardFunction, get_reward_function

__all__ = ["PhantomOmniTrackingEnv", "OBSERVATION_LABELS", "PROTOCOL_INITIAL_THETA", "RESET_OPTIONS"]

OBSERVATION_LABELS: tuple[str, ...] = tuple(
    f"{group}_{axis}"
    for group, axes in (
        ("theta", "123"),
        ("dtheta", "123"),
        ("x", "xyz"),
        ("dx", "xyz"),
        ("x_d", "xyz"),
        ("dx_d", "xyz"),
        ("e", "xyz"),
        ("de", "xyz"),
    )
    for axis in axes
)
"""Names of the 24 observation entries, in order (Eq. 20)."""

PROTOCOL_INITIAL_THETA: tuple[float, float, float] = (0.3, 0.3, 0.8)
"""The paper's start angles θ(0) (rad), as printed in Section 5."""

RESET_OPTIONS: frozenset[str] = frozenset(
    {"initial_theta", "start_near_reference", "initial_noise", "reference", "reference_time", "disturbance_probability"}
)
"""Keys :meth:`PhantomOmniTrackingEnv.reset` accepts in ``options`` (see the class docstring)."""

_REFERENCE_CHUNK = 1024
"""Reference samples evaluated at once; the episode has no horizon of its own, so they are extended lazily."""


@numba.njit(cache=True, error_model="numpy")
def _observe(p, q, dq, xd, dxd, raw):
    """Fill ``raw`` (24,) with Eq. 20's state [θ, θ̇, x, ẋ, x_d, ẋ_d, e, ė]."""
    tip = dynamics._tip_state(p, q, dq)
    for i in range(3):
        raw[i] = q[i]
        raw[3 + i] = dq[i]
        raw[6 + i] = tip[i]
        raw[9 + i] = tip[3 + i]
        raw[12 + i] = xd[i]
        raw[15 + i] = dxd[i]
        raw[18 + i] = tip[i] - xd[i]
        raw[21 + i] = tip[3 + i] - dxd[i]


@numba.njit(cache=True, error_model="numpy")
def _step_kernel(p, q, dq, action, limit, disturbance_gain, t, dt, substeps, lower, upper, vmax, xd, dxd, raw, applied, disturbance):
    """One control period: saturate, add the disturbance (Eq. 26), integrate (Eq. 1), observe.

    Returns ``False`` (and does nothing) if the action is not finite.
    """
    for i in range(3):
        if not np.isfinite(action[i]):
            return False
    tau = np.empty(3)
    for i in range(3):
        applied[i] = min(max(action[i], -limit), limit)
    disturbance[0] = disturbance_gain * np.sin(t)
    disturbance[1] = disturbance_gain * np.cos(t)
    disturbance[2] = disturbance_gain * np.sin(t)
    for i in range(3):
        tau[i] = applied[i] + disturbance[i]
    dynamics._rk4_one(p, q, dq, tau, dt, substeps, lower, upper, vmax)
    _observe(p, q, dq, xd, dxd, raw)
    return True


class PhantomOmniTrackingEnv(gym.Env):
    r"""The 3-DoF Phantom Omni arm tracks a reference curve with its tip (Hu et al., Biomimetics 2024).

    ## Description
    Rigid-body dynamics of the arm (Eq. 1, see :mod:`phantom_omni.dynamics`)::

        M(θ) θ̈ + C(θ, θ̇) θ̇ + G(θ) = τ + τ_d

    integrated with RK4 (``substeps`` per control period ``dt``) under a zero-order-hold torque τ
    saturated to ``[−torque_limit, torque_limit]``. The joint stops clip θ to ``joint_limits`` and zero
    the velocity driving into a stop; \|θ̇\| is capped at ``max_joint_velocity``. The tip ``x = FK(θ)``
    (Eq. 4) must follow the reference ``x_d(t)``, by default the paper's curve (Eq. 25)::

        x_d(t) = [0.1 sin t + 0.12,  0.1 cos t + 0.12,  0.1 sin t]   (m)

    Part of Eq. 25 lies outside the reachable sphere ``|x| ≤ l2 + l3 = 0.265 m``; there the best a
    controller can do is the radial projection of x_d onto the sphere.

    ## Action space
    ``Box(-torque_limit, torque_limit, (3,), float32)``: the joint torques τ (N·m). Values outside the
    box are saturated (the plant's torque limit, not an error); NaN/inf or a wrong shape raises
    ``ValueError``.

    ## Observation space
    ``Box(-inf, inf, (24,), float32)``, the state of Eq. 20 in physical units::

    | index | group | meaning                       | unit  |
    |-------|-------|-------------------------------|-------|
    | 0-2   | θ     | joint angles                  | rad   |
    | 3-5   | θ̇     | joint velocities              | rad/s |
    | 6-8   | x     | tip position                  | m     |
    | 9-11  | ẋ     | tip velocity                  | m/s   |
    | 12-14 | x_d   | reference position            | m     |
    | 15-17 | ẋ_d   | reference velocity            | m/s   |
    | 18-20 | e     | tracking error x − x_d        | m     |
    | 21-23 | ė     | error rate ẋ − ẋ_d            | m/s   |

    The entries span different scales (metres and radians per second); normalise them for learning,
    e.g. with SB3's ``VecNormalize``.

    ## Rewards
    ``r = f(‖e‖; ς, ϵ)`` with ς = ``reward_sensitivity``, ϵ = ``reward_threshold`` and ``f`` chosen by
    ``reward`` (see :mod:`phantom_omni.rewards`). The default ``"exp"`` reads Eq. 23 as
    ``r = exp(−ς ‖e‖ / ϵ)`` with ς = 2, ϵ = 0.02 m: 1 at zero error, e⁻² at ‖e‖ = ϵ.
    The tracking metrics of Eqs. 27–29 do not depend on the reward.

    ## Starting state
    By default the paper's protocol (Section 5): ``θ(0) = (0.3, 0.3, 0.8)`` rad, ``θ̇(0) = 0``, and the
    reference entered at ``t0 = 0``. ``reset(options=...)`` changes one episode (keys not given take these
    defaults; unknown keys raise ``ValueError``)::

    | key                       | value                   | effect                                              |
    |---------------------------|-------------------------|-----------------------------------------------------|
    | ``initial_theta``         | 3 angles within limits  | θ(0) (rad)                                          |
    | ``start_near_reference``  | bool                    | θ(0) = IK(x_d(t0)), elbow up (θ3 > 0)               |
    | ``initial_noise``         | float ≥ 0               | σ (rad): N(0, σ²) added to each start angle         |
    | ``reference``             | a ``Reference`` or name | the curve x_d of this episode                       |
    | ``reference_time``        | finite float            | t0 (s): the target at step k is x_d(t0 + k·dt)      |
    | ``disturbance_probability`` | float in [0, 1]       | p of Eq. 26 for this episode (per-episode switch)   |

    ``initial_theta`` and ``start_near_reference=True`` exclude each other. The start noise is drawn
    from the env's seeded ``np_random``. Training curricula that draw these options at each reset are
    in :mod:`phantom_omni.wrappers`.

    ## Disturbance
    Eq. 26: at each step, with ``a ~ U[0, 1)`` from ``np_random``, ``τ_d = disturbance_scale ·
    [sin t, cos t, sin t]`` if ``a > 1 − disturbance_probability``, else 0; t = k·dt is the time since
    the episode start. τ_d is added after saturation. The paper's disturbed environment (DENV) has
    p = 0.2 and scale 5 N·m; its disturbance-free environment (DFENV) has p = 0.

    ## Episode end
    The episode never terminates. It is truncated by gymnasium's ``TimeLimit``: the registered ids have
    ``max_episode_steps=3000`` (30 s, Section 5); ``gym.make(id, max_episode_steps=n)`` changes it. The
    class itself has no time limit.

    ## Info
    ``tracking_error`` (e, m), ``tip_position`` (x), ``target_position`` (x_d), ``torque`` (applied,
    after saturation, N·m), ``disturbance`` (τ_d, N·m), ``joint_angles`` (θ, rad), ``link_positions``
    (shoulder, elbow, tip; (3, 3), m, for drawing the arm), ``time`` (s since the episode start).

    ## Arguments

    :param reference: the default reference: a name (``"paper"``, ``"figure_eight"``, ``"random"``) or a
        :class:`~phantom_omni.references.Reference`
    :param reference_kwargs: keyword arguments of the named reference
    :param dt: control period (s), 0.01 in the paper
    :param substeps: RK4 sub-steps per control period
    :param torque_limit: torque saturation (N·m), 5 in the paper
    :param joint_limits: (lower, upper) joint stops (rad), ±π in the paper
    :param max_joint_velocity: joint speed limit (rad/s); the default is never reached with the paper's
        settings and only keeps the state finite under extreme ones
    :param reward: reward form name or callable ``f(error_norm, ς, ϵ)``
    :param reward_sensitivity: ς of Eq. 23
    :param reward_threshold: ϵ of Eq. 23 (m)
    :param disturbance_probability: p of Eq. 26 (0.2 in DENV, 0 in DFENV)
    :param disturbance_scale: amplitude of the disturbance of Eq. 26 (N·m)
    :param params: physical parameters (Table A1 by default)
    :param render_mode: ``None`` or ``"rgb_array"`` (top and side views of arm, tip and reference)
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 100}

    def __init__(
        self,
        reference: str | Reference = "paper",
        reference_kwargs: dict[str, Any] | None = None,
        dt: float = 0.01,
        substeps: int = 1,
        torque_limit: float = 5.0,
        joint_limits: tuple[float, float] = (-np.pi, np.pi),
        max_joint_velocity: float = 1000.0,
        reward: str | RewardFunction = "exp",
        reward_sensitivity: float = 2.0,
        reward_threshold: float = 0.02,
        disturbance_probability: float = 0.0,
        disturbance_scale: float = 5.0,
        params: PhantomOmniParams | None = None,
        render_mode: str | None = None,
    ):
        super().__init__()
        _check(render_mode is None or render_mode in self.metadata["render_modes"],
               f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.render_mode = render_mode
        _check(_is_number(dt) and np.isfinite(dt) and dt > 0, f"dt must be a positive number of seconds, got {dt!r}")
        _check(_is_integer(substeps) and substeps >= 1, f"substeps must be a positive integer, got {substeps!r}")
        _check(_is_number(torque_limit) and np.isfinite(torque_limit) and torque_limit > 0,
               f"torque_limit must be positive, got {torque_limit!r}")
        lo, hi = (float(v) for v in joint_limits)
        _check(np.isfinite(lo) and np.isfinite(hi) and lo < hi, f"joint_limits must be finite with lower < upper, got {joint_limits!r}")
        _check(_is_number(max_joint_velocity) and max_joint_velocity > 0,
               f"max_joint_velocity must be positive (rad/s), got {max_joint_velocity!r}")
        _check(_is_number(reward_sensitivity) and np.isfinite(reward_sensitivity) and reward_sensitivity > 0,
               f"reward_sensitivity must be positive, got {reward_sensitivity!r}")
        _check(_is_number(reward_threshold) and np.isfinite(reward_threshold) and reward_threshold > 0,
               f"reward_threshold must be positive, got {reward_threshold!r}")
        _check(_is_probability(disturbance_probability),
               f"disturbance_probability must lie in [0, 1], got {disturbance_probability!r}")
        _check(_is_number(disturbance_scale) and np.isfinite(disturbance_scale) and disturbance_scale >= 0,
               f"disturbance_scale must be >= 0, got {disturbance_scale!r}")

        self.reference = make_reference(reference, **(reference_kwargs or {}))
        self.dt = float(dt)
        self.substeps = int(substeps)
        self.torque_limit = float(torque_limit)
        self.joint_limits = (lo, hi)
        self.max_joint_velocity = float(max_joint_velocity)
        self.reward_function = get_reward_function(reward)
        self.reward_sensitivity = float(reward_sensitivity)
        self.reward_threshold = float(reward_threshold)
        self.disturbance_probability = float(disturbance_probability)
        self.disturbance_scale = float(disturbance_scale)
        self.params = params or dynamics.DEFAULT_PARAMS

        self.action_space = spaces.Box(-self.torque_limit, self.torque_limit, shape=(3,), dtype=np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(24,), dtype=np.float32)

        self._p = self.params.as_array()
        self._lower = np.full(3, lo)
        self._upper = np.full(3, hi)
        self._theta = np.zeros(3)
        self._dtheta = np.zeros(3)
        self._step = 0
        self._episode_reference = self.reference
        self._t0 = 0.0
        self._episode_disturbance = self.disturbance_probability
        self._chunk_start = 0
        self._ref_pos = self._ref_vel = None

    # ------------------------------------------------------------------ reference samples
    def _evaluate_reference(self, first_step: int) -> None:
        """Reference position and velocity at steps ``first_step … first_step + _REFERENCE_CHUNK``."""
        times = self._t0 + self.dt * np.arange(first_step, first_step + _REFERENCE_CHUNK + 1)
        self._ref_pos, self._ref_vel, _ = self._episode_reference.evaluate(times)
        self._chunk_start = first_step

    def _target(self, step: int) -> tuple[np.ndarray, np.ndarray]:
        """(x_d, ẋ_d) at ``step`` of the episode."""
        if step - self._chunk_start > _REFERENCE_CHUNK:
            self._evaluate_reference(step)
        k = step - self._chunk_start
        return self._ref_pos[k], self._ref_vel[k]

    def _raw_observation(self) -> np.ndarray:
        raw = np.empty(24)
        _observe(self._p, self._theta, self._dtheta, *self._target(self._step), raw)
        return raw

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode: the paper's protocol start, changed by ``options`` (see the class docstring)."""
        super().reset(seed=seed)
        opts = self.parse_reset_options(options)
        self._episode_reference = opts["reference"]
        self._t0 = opts["reference_time"]
        self._episode_disturbance = opts["disturbance_probability"]
        self._evaluate_reference(0)
        if opts["start_near_reference"]:
            theta = dynamics.inverse_kinematics(self._ref_pos[0], self.params, elbow=1.0, margin=1e-3)
        else:
            theta = opts["initial_theta"]
        if opts["initial_noise"] > 0:
            theta = theta + self.np_random.normal(0.0, opts["initial_noise"], size=3)
        self._theta[:] = np.clip(theta, *self.joint_limits)
        self._dtheta[:] = 0.0
        self._step = 0
        raw = self._raw_observation()
        return raw.astype(np.float32), self._info(raw, np.zeros(3), np.zeros(3))

    def parse_reset_options(self, options: dict[str, Any] | None) -> dict[str, Any]:
        """``options`` of :meth:`reset` checked and completed with the defaults (the paper's protocol).

        :raises ValueError: naming an unknown key or a bad value
        """
        options = dict(options or {})
        unknown = sorted(set(options) - RESET_OPTIONS, key=str)
        _check(not unknown, f"unknown reset option(s) {', '.join(map(repr, unknown))}; valid: {', '.join(sorted(RESET_OPTIONS))}")
        near = options.get("start_near_reference", False)
        _check(isinstance(near, (bool, np.bool_)), f"reset option start_near_reference must be a bool, got {near!r}")
        _check(not (near and "initial_theta" in options),
               "reset options initial_theta and start_near_reference=True exclude each other")
        theta = np.asarray(options.get("initial_theta", PROTOCOL_INITIAL_THETA), dtype=np.float64)
        lo, hi = self.joint_limits
        _check(theta.shape == (3,) and np.all(np.isfinite(theta)) and np.all((theta >= lo) & (theta <= hi)),
               f"reset option initial_theta must be 3 finite angles within joint_limits {self.joint_limits}, "
               f"got {options.get('initial_theta')!r}")
        noise = options.get("initial_noise", 0.0)
        _check(_is_number(noise) and np.isfinite(noise) and noise >= 0, f"reset option initial_noise must be a number >= 0, got {noise!r}")
        t0 = options.get("reference_time", 0.0)
        _check(_is_number(t0) and np.isfinite(t0), f"reset option reference_time must be a finite number of seconds, got {t0!r}")
        p = options.get("disturbance_probability", self.disturbance_probability)
        _check(_is_probability(p), f"reset option disturbance_probability must lie in [0, 1], got {p!r}")
        reference = options.get("reference", self.reference)
        try:
            reference = make_reference(reference)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"reset option reference: {exc}") from None
        return {"initial_theta": theta, "start_near_reference": bool(near), "initial_noise": float(noise),
                "reference": reference, "reference_time": float(t0), "disturbance_probability": float(p)}

    def step(self, action: np.ndarray):
        if self._ref_pos is None:
            raise RuntimeError("call reset() before step()")
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (3,):
            raise ValueError(f"action must have shape (3,) (one torque per joint), got shape {action.shape}")
        t = self._step * self.dt
        p = self._episode_disturbance
        fires = p > 0 and self.np_random.random() > 1.0 - p
        target, target_velocity = self._target(self._step + 1)
        raw, tau, disturbance = np.empty(24), np.empty(3), np.empty(3)
        ok = _step_kernel(self._p, self._theta, self._dtheta, action, self.torque_limit,
                          self.disturbance_scale if fires else 0.0, t, self.dt, self.substeps, self._lower, self._upper,
                          self.max_joint_velocity, target, target_velocity, raw, tau, disturbance)
        if not ok:
            raise ValueError(f"action must be finite, got {action}")
        self._step += 1
        error_norm = float(np.sqrt(raw[18:21] @ raw[18:21]))
        reward = self.reward_function(error_norm, self.reward_sensitivity, self.reward_threshold)
        return raw.astype(np.float32), float(reward), False, False, self._info(raw, tau, disturbance)

    def _info(self, raw: np.ndarray, tau: np.ndarray, disturbance: np.ndarray) -> dict[str, Any]:
        return {
            "tracking_error": raw[18:21],
            "tip_position": raw[6:9],
            "target_position": raw[12:15],
            "torque": tau,
            "disturbance": disturbance,
            "joint_angles": raw[0:3],
            "link_positions": self._link_positions(raw[0:3], raw[6:9]),
            "time": self._step * self.dt,
        }

    def _link_positions(self, theta: np.ndarray, tip: np.ndarray) -> np.ndarray:
        """The arm as a polyline (3, 3): shoulder (origin), elbow (end of link 2, Eq. 4), tip."""
        reach = self.params.l2 * math.cos(theta[1])
        elbow = (reach * math.cos(theta[0]), reach * math.sin(theta[0]), self.params.l2 * math.sin(theta[1]))
        return np.array([(0.0, 0.0, 0.0), elbow, tip])

    def render(self) -> np.ndarray | None:
        """An RGB image (240 × 480): top view (x–y) left, side view (x–z) right; the reference ahead
        (about 10 s of it) green, arm grey, tip red. ``None`` unless ``render_mode="rgb_array"``."""
        if self.render_mode != "rgb_array" or self._ref_pos is None:
            return None
        size, reach = 240, self.params.reach * 1.1
        image = np.full((size, 2 * size, 3), 255, dtype=np.uint8)
        elbow = dynamics.elbow_position(self._theta, self.params)
        tip = dynamics.forward_kinematics(self._theta, self.params)
        for panel, (a, b) in enumerate(((0, 1), (0, 2))):
            def pixels(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
                points = np.atleast_2d(points)
                col = ((points[:, a] / reach + 1) * 0.5 * (size - 1)).astype(int) + panel * size
                row = ((1 - (points[:, b] / reach + 1) * 0.5) * (size - 1)).astype(int)
                keep = (row >= 0) & (row < size) & (col >= panel * size) & (col < (panel + 1) * size)
                return row[keep], col[keep]

            image[pixels(self._ref_pos)] = (40, 170, 60)
            links = np.concatenate([np.linspace(np.zeros(3), elbow, 40), np.linspace(elbow, tip, 40)])
            image[pixels(links)] = (110, 110, 110)
            row, col = pixels(tip)
            for dr in range(-2, 3):
                for dc in range(-2, 3):
                    image[np.clip(row + dr, 0, size - 1), np.clip(col + dc, panel * size, (panel + 1) * size - 1)] = (220, 40, 40)
        return image

    # ------------------------------------------------------------------ state access
    @property
    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """Current (θ, θ̇), copies."""
        return self._theta.copy(), self._dtheta.copy()

    @property
    def elapsed_steps(self) -> int:
        """Steps since the last reset."""
        return self._step

    @property
    def episode_reference(self) -> Reference:
        """The reference of the current episode (the constructor's unless a reset option chose another)."""
        return self._episode_reference

    @property
    def reference_time(self) -> float:
        """t0 of the current episode (s): the target at step k is x_d(t0 + k·dt)."""
        return self._t0


def _check(condition: bool, message: str) -> None:
    if not condition:
        raise ValueError(message)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


def _is_integer(value: Any) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _is_probability(value: Any) -> bool:
    return _is_number(value) and 0.0 <= value <= 1.0
