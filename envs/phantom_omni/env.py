"""Gymnasium environment: the Phantom Omni tip tracks a 3-D reference curve (SPEC §2–3)."""

from __future__ import annotations

import math
from typing import Any, Sequence

import gymnasium as gym
import numba
import numpy as np
from gymnasium import spaces

from phantom_omni import dynamics
from phantom_omni.dynamics import PhantomOmniParams
from phantom_omni.references import Reference, make_reference
from phantom_omni.rewards import RewardFunction, get_reward_function

__all__ = ["PhantomOmniTrackingEnv", "OBSERVATION_LABELS", "PHYSICAL_OBSERVATION_SCALE"]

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

# Fixed physical scale of each observation group: rad, rad/s, m, m/s, m, m/s, m, m/s.
PHYSICAL_OBSERVATION_SCALE = np.repeat([np.pi, 5.0, 0.265, 0.5, 0.265, 0.5, 0.05, 0.5], 3)


@numba.njit(cache=True, error_model="numpy")
def _observe(p, q, dq, xd, dxd, raw):
    """Fill ``raw`` (24,) with Eq. 20's state [θ, θ̇, x, ẋ, x_d, ẋ_d, e, ė] in physical units."""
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
    Rigid-body dynamics (paper Eq. 1, see :mod:`phantom_omni.dynamics`)::

        M(θ) θ̈ + C(θ, θ̇) θ̇ + G(θ) = τ + τ_d

    integrated with RK4 (``substeps`` per control period ``dt = 0.01 s``) under a zero-order-hold torque
    τ saturated to ``[−torque_limit, torque_limit]``; the joint stops clip θ to ``joint_limits`` and
    zero the velocity driving into a stop (|θ̇| is also capped at ``max_joint_velocity``). The tip ``x = FK(θ)`` (Eq. 4) must follow ``x_d(t)``
    (default: the paper's Eq. 25, ``[0.1 sin t + 0.12, 0.1 cos t + 0.12, 0.1 sin t]`` m).

    ## Action space
    ``Box(-torque_limit, torque_limit, (3,), float32)``: joint torques τ (N·m). Values outside the box
    are saturated (that is the plant's torque limit, not an error); NaN/inf or a wrong shape raises
    ``ValueError``.

    ## Observation space
    ``Box(-inf, inf, (24,), float32)`` (Eq. 20), divided element-wise by ``observation_scale``
    (``"none"``: ones; ``"physical"``: :data:`PHYSICAL_OBSERVATION_SCALE`; or an array of 24)::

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

    :meth:`scale_observation` / :meth:`unscale_observation` convert between the two.

    ## Rewards
    ``r = f(‖e‖; ς, ϵ) − torque_penalty · mean_j (τ_j / torque_limit)²`` with ``f`` chosen by ``reward``
    (see :mod:`phantom_omni.rewards`; ``"exp"`` is SPEC §3's reading ``exp(−ς‖e‖/ϵ)`` of Eq. 23,
    ς = 2, ϵ = 0.02). The evaluation metrics (AAE, RMSE, AAT) never depend on it.

    ## Training recipe (measured, ``benchmarks/results/recipe/``)
    The defaults are the paper's protocol, which is also how every agent is evaluated. For training, the
    ablation of the training-recipe issue found (SB3 SAC, Table A2, DFENV AAE X / Y / Z, median of 3 seeds):
    observation scaling dominates — on raw observations the ``"exp"`` reward learns nothing in 45k steps
    (118 / 117 / 64 mm); with VecNormalize on observations (a wrapper, so it lives in ``zoo_configs/``),
    500-step episodes (``max_episode_steps=500, random_reference_phase=True, start_near_reference=True,
    initial_noise=0.05``) and γ = 0.98 the default ``"exp"`` reaches 2.8 / 2.5 / 2.0 mm at 50k steps, ahead
    of ``"negative_distance"`` (12.9 / 15.9 / 12.2 mm at 50k, 7.7 / 7.8 / 6.6 mm at 100k) and ``"reciprocal"``
    (4.6 / 3.7 / 2.7 mm at 30k, one seed). ``observation_scale="physical"`` learns, but slower than
    VecNormalize (20.8 / 16.7 / 17.3 mm at 40k with ``"negative_distance"``).
    Full 3000-step training episodes from the fixed start instead reach only 50.4 / 86.4 / 32.6 mm at 50k.
    A torque penalty of 0.1 (``torque_penalty``), γ 0.99 and the update-to-data ratio change the result by
    about a millimetre (one seed each), so the penalty stays 0.

    ## Starting state
    ``θ(0) = initial_theta`` (paper: (0.3, 0.3, 0.8) rad) plus ``N(0, initial_noise²)`` per joint,
    ``θ̇(0) = 0``. With ``start_near_reference=True`` the arm instead starts at the inverse kinematics
    of ``x_d(t0)`` (elbow up), plus the same noise. With ``random_reference_phase=True`` the
    reference starts at a random phase ``t0 ~ U[0, period)`` instead of ``t0 = 0``.
    With ``protocol_start_probability = p > 0``, each reset with probability p ignores both options and
    starts as the paper's protocol does (``initial_theta`` plus noise, ``t0 = 0``): short training
    episodes then also contain the protocol's start transient (≈ 23 cm of initial error).

    ## Disturbance
    Each step, with ``a ~ U[0, 1)`` from the env's seeded RNG: if ``a > 1 − disturbance_probability``
    then ``τ_d = disturbance_scale · [sin t, cos t, sin t]`` else 0 (Eq. 26 with p = 0.2, scale 5),
    added after saturation.

    ## Episode end
    Truncated (never terminated) after ``max_episode_steps`` steps (3000, i.e. 30 s).

    ## Info
    ``tracking_error`` (e, m), ``tip_position``, ``target_position``, ``torque`` (applied, after
    saturation), ``disturbance`` (τ_d), ``joint_angles`` (θ, rad), ``link_positions`` (shoulder, elbow,
    tip; (3, 3), m), ``time`` (s, since the episode start).

    :param reference: reference name (``"paper"``, ``"figure_eight"``, ``"random"``) or a
        :class:`~phantom_omni.references.Reference`
    :param reference_kwargs: keyword arguments for the named reference
    :param max_episode_steps: steps per episode before truncation
    :param dt: control period (s)
    :param substeps: RK4 sub-steps per control period
    :param torque_limit: torque saturation (N·m)
    :param joint_limits: (lower, upper) joint stops (rad)
    :param max_joint_velocity: joint speed limit (rad/s); the default 1000 is never reached with the
        paper's settings (bang-bang ±5 N·m peaks near 190 rad/s) and only keeps the state bounded, hence
        finite, under extreme settings (large torques with long periods)
    :param initial_theta: start joint angles (rad)
    :param initial_noise: std of Gaussian noise on the start angles (rad)
    :param start_near_reference: start at the inverse kinematics of the first reference point
    :param random_reference_phase: start the reference at a random phase
    :param protocol_start_probability: probability that a reset starts from ``initial_theta`` at
        ``t0 = 0`` whatever ``start_near_reference`` and ``random_reference_phase`` say
    :param reward: reward form name or callable ``f(error_norm, ς, ϵ)``
    :param reward_sensitivity: ς
    :param reward_threshold: ϵ (m)
    :param torque_penalty: weight c of the torque penalty
    :param disturbance_probability: probability of the disturbance at each step (0.2 in DENV)
    :param disturbance_scale: amplitude of the disturbance (N·m)
    :param observation_scale: ``"none"``, ``"physical"`` or an array of 24 positive scales
    :param params: physical parameters (Table A1 by default)
    :param render_mode: ``None`` or ``"rgb_array"`` (top and side views of arm, tip and reference)
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 100}

    def __init__(
        self,
        reference: str | Reference = "paper",
        reference_kwargs: dict[str, Any] | None = None,
        max_episode_steps: int = 3000,
        dt: float = 0.01,
        substeps: int = 1,
        torque_limit: float = 5.0,
        joint_limits: tuple[float, float] = (-np.pi, np.pi),
        max_joint_velocity: float = 1000.0,
        initial_theta: Sequence[float] = (0.3, 0.3, 0.8),
        initial_noise: float = 0.0,
        start_near_reference: bool = False,
        random_reference_phase: bool = False,
        protocol_start_probability: float = 0.0,
        reward: str | RewardFunction = "exp",
        reward_sensitivity: float = 2.0,
        reward_threshold: float = 0.02,
        torque_penalty: float = 0.0,
        disturbance_probability: float = 0.0,
        disturbance_scale: float = 5.0,
        observation_scale: str | Sequence[float] = "none",
        params: PhantomOmniParams | None = None,
        render_mode: str | None = None,
    ):
        super().__init__()
        _check(render_mode is None or render_mode in self.metadata["render_modes"],
               f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.render_mode = render_mode
        _check(isinstance(max_episode_steps, (int, np.integer)) and max_episode_steps >= 1,
               f"max_episode_steps must be a positive integer, got {max_episode_steps!r}")
        _check(np.isfinite(dt) and dt > 0, f"dt must be a positive number of seconds, got {dt!r}")
        _check(isinstance(substeps, (int, np.integer)) and substeps >= 1, f"substeps must be a positive integer, got {substeps!r}")
        _check(np.isfinite(torque_limit) and torque_limit > 0, f"torque_limit must be positive, got {torque_limit!r}")
        lo, hi = (float(v) for v in joint_limits)
        _check(np.isfinite(lo) and np.isfinite(hi) and lo < hi, f"joint_limits must be finite with lower < upper, got {joint_limits!r}")
        _check(max_joint_velocity > 0, f"max_joint_velocity must be positive (rad/s), got {max_joint_velocity!r}")
        initial = np.asarray(initial_theta, dtype=np.float64)
        _check(initial.shape == (3,) and np.all(np.isfinite(initial)), f"initial_theta must be 3 finite angles, got {initial_theta!r}")
        _check(np.all((initial >= lo) & (initial <= hi)), f"initial_theta {initial_theta!r} lies outside joint_limits {joint_limits!r}")
        _check(np.isfinite(initial_noise) and initial_noise >= 0, f"initial_noise must be >= 0, got {initial_noise!r}")
        _check(np.isfinite(protocol_start_probability) and 0.0 <= protocol_start_probability <= 1.0,
               f"protocol_start_probability must lie in [0, 1], got {protocol_start_probability!r}")
        _check(np.isfinite(reward_sensitivity) and reward_sensitivity > 0, f"reward_sensitivity must be positive, got {reward_sensitivity!r}")
        _check(np.isfinite(reward_threshold) and reward_threshold > 0, f"reward_threshold must be positive, got {reward_threshold!r}")
        _check(np.isfinite(torque_penalty) and torque_penalty >= 0, f"torque_penalty must be >= 0, got {torque_penalty!r}")
        _check(0.0 <= disturbance_probability <= 1.0, f"disturbance_probability must lie in [0, 1], got {disturbance_probability!r}")
        _check(np.isfinite(disturbance_scale) and disturbance_scale >= 0, f"disturbance_scale must be >= 0, got {disturbance_scale!r}")

        self.reference = make_reference(reference, **(reference_kwargs or {}))
        self.max_episode_steps = int(max_episode_steps)
        self.dt = float(dt)
        self.substeps = int(substeps)
        self.torque_limit = float(torque_limit)
        self.joint_limits = (lo, hi)
        self.max_joint_velocity = float(max_joint_velocity)
        self.initial_theta = initial
        self.initial_noise = float(initial_noise)
        self.start_near_reference = bool(start_near_reference)
        self.random_reference_phase = bool(random_reference_phase)
        self.protocol_start_probability = float(protocol_start_probability)
        self.reward_function = get_reward_function(reward)
        self.reward_sensitivity = float(reward_sensitivity)
        self.reward_threshold = float(reward_threshold)
        self.torque_penalty = float(torque_penalty)
        self.disturbance_probability = float(disturbance_probability)
        self.disturbance_scale = float(disturbance_scale)
        self.params = params or dynamics.DEFAULT_PARAMS
        self.observation_scale = _observation_scale(observation_scale)
        self._inverse_scale = 1.0 / self.observation_scale

        self.action_space = spaces.Box(-self.torque_limit, self.torque_limit, shape=(3,), dtype=np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(24,), dtype=np.float32)

        self._p = self.params.as_array()
        self._lower = np.full(3, lo)
        self._upper = np.full(3, hi)
        self._theta = np.zeros(3)
        self._dtheta = np.zeros(3)
        self._step = 0
        self._t0 = 0.0
        self._ref_pos = self._ref_vel = None

    # ------------------------------------------------------------------ observation helpers
    def scale_observation(self, raw: np.ndarray) -> np.ndarray:
        """Physical observation (Eq. 20 units) → the observation the agent sees."""
        return (np.asarray(raw, dtype=np.float64) * self._inverse_scale).astype(np.float32)

    def unscale_observation(self, obs: np.ndarray) -> np.ndarray:
        """The observation the agent sees → physical units (float64)."""
        return np.asarray(obs, dtype=np.float64) * self.observation_scale

    def _raw_observation(self) -> np.ndarray:
        raw = np.empty(24)
        _observe(self._p, self._theta, self._dtheta, self._ref_pos[self._step], self._ref_vel[self._step], raw)
        return raw

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        # Drawn only when the option is on, so seeded resets without it are unchanged.
        protocol_start = self.protocol_start_probability > 0 and bool(self.np_random.random() < self.protocol_start_probability)
        period = self.reference.period or self.max_episode_steps * self.dt
        random_phase = self.random_reference_phase and not protocol_start
        self._t0 = float(self.np_random.uniform(0.0, period)) if random_phase else 0.0
        times = self._t0 + self.dt * np.arange(self.max_episode_steps + 1)
        self._ref_pos, self._ref_vel, _ = self.reference.evaluate(times)
        if self.start_near_reference and not protocol_start:
            theta = dynamics.inverse_kinematics(self._ref_pos[0], self.params, elbow=1.0, margin=1e-3)
        else:
            theta = self.initial_theta.copy()
        if self.initial_noise > 0:
            theta = theta + self.np_random.normal(0.0, self.initial_noise, size=3)
        self._theta[:] = np.clip(theta, *self.joint_limits)
        self._dtheta[:] = 0.0
        self._step = 0
        raw = self._raw_observation()
        return self.scale_observation(raw), self._info(raw, np.zeros(3), np.zeros(3))

    def step(self, action: np.ndarray):
        if self._ref_pos is None:
            raise RuntimeError("call reset() before step()")
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (3,):
            raise ValueError(f"action must have shape (3,) (one torque per joint), got shape {action.shape}")
        t = self._step * self.dt
        fires = self.disturbance_probability > 0 and self.np_random.random() > 1.0 - self.disturbance_probability
        raw, tau, disturbance = np.empty(24), np.empty(3), np.empty(3)
        ok = _step_kernel(self._p, self._theta, self._dtheta, action, self.torque_limit,
                          self.disturbance_scale if fires else 0.0, t, self.dt, self.substeps, self._lower, self._upper, self.max_joint_velocity,
                          self._ref_pos[self._step + 1], self._ref_vel[self._step + 1], raw, tau, disturbance)
        if not ok:
            raise ValueError(f"action must be finite, got {action}")
        self._step += 1
        error_norm = float(np.sqrt(raw[18:21] @ raw[18:21]))
        reward = self.reward_function(error_norm, self.reward_sensitivity, self.reward_threshold)
        if self.torque_penalty:
            reward -= self.torque_penalty * float(tau @ tau) / (3.0 * self.torque_limit**2)
        truncated = self._step >= self.max_episode_steps
        return self.scale_observation(raw), float(reward), False, truncated, self._info(raw, tau, disturbance)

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
        """An RGB image (240 × 480): top view (x–y) left, side view (x–z) right; reference green,
        arm grey, tip red. ``None`` unless ``render_mode="rgb_array"``."""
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
        return self._step


def _check(condition: bool, message: str) -> None:
    if not condition:
        raise ValueError(message)


def _observation_scale(spec: str | Sequence[float]) -> np.ndarray:
    if isinstance(spec, str):
        if spec == "none":
            return np.ones(24)
        if spec == "physical":
            return PHYSICAL_OBSERVATION_SCALE.astype(np.float64).copy()
        raise ValueError(f"observation_scale must be 'none', 'physical' or 24 positive numbers, got {spec!r}")
    scale = np.asarray(spec, dtype=np.float64)
    _check(scale.shape == (24,) and np.all(np.isfinite(scale)) and np.all(scale > 0),
           f"observation_scale must be 24 positive finite numbers, got shape {scale.shape}")
    return scale
