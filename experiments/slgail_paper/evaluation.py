"""Tracking metrics (paper Eqs. 27–29) and the paper's evaluation protocol in DFENV and DENV.

Per axis ``i`` of the tip error ``e = x − x_d`` and per joint ``j`` of the applied torque τ (after
saturation, disturbance excluded), over all T steps of an episode::

    RMSE_i = sqrt(mean_t e_i²)      AAE_i = mean_t |e_i|      AAT_j = mean_t |τ_j|

The protocol (the paper's Section 5): the paper's reference from phase 0, θ(0) = (0.3, 0.3, 0.8), θ̇(0) = 0, no start
noise, 3000 steps; DFENV without disturbance, DENV with Eq. 26. Any object with SB3's
``predict(obs, state, episode_start, deterministic)`` is a policy here: SB3 models, recurrent ones
(their state is threaded through) and :class:`phantom_omni.controllers.ComputedTorqueController`.
Seeds select the disturbance draws (DENV) and the policy's noise when not deterministic; the seeds
run side by side in one vectorised env.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Protocol, Sequence

import gymnasium as gym
import numpy as np
import phantom_omni  # noqa: F401  (registers the envs)
from phantom_omni import DENV_ID, DFENV_ID, dynamics
from phantom_omni.dynamics import PhantomOmniParams
from phantom_omni.metrics import METRICS, TrackingMetrics, geometric_floor, tracking_metrics
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecNormalize

from phantom_omni import ResetOptions, split_legacy_env_kwargs
from phantom_omni.env import PROTOCOL_INITIAL_THETA
from sb3_slgail.common.vec_normalize import frozen_vec_normalize
from sb3_slgail.rerun_logging import TrackingEpisode

__all__ = [
    "PROTOCOL",
    "ENVIRONMENTS",
    "TrackingMetrics",
    "Rollout",
    "tracking_metrics",
    "rollout",
    "rollout_envs",
    "evaluate_tracking",
    "summarise_rollout",
    "geometric_floor",
    "make_protocol_env",
]

PROTOCOL: dict[str, Any] = {
    "reference": "paper",
    "reference_kwargs": None,
    "max_episode_steps": 3000,
    "dt": 0.01,
}
"""Env settings the paper's evaluation fixes, whatever the policy was trained with (``max_episode_steps``
goes to ``gym.make``'s time limit). The start is the env's default reset: θ(0) = (0.3, 0.3, 0.8), phase 0."""

ENVIRONMENTS: dict[str, str] = {"DFENV": DFENV_ID, "DENV": DENV_ID}


class Policy(Protocol):
    def predict(self, observation, state=None, episode_start=None, deterministic=False): ...


@dataclass
class Rollout:
    """Per-step records of a batch of evaluation episodes, arrays of shape (n_seeds, T, 3)."""

    errors: np.ndarray
    torques: np.ndarray
    tip: np.ndarray
    target: np.ndarray
    disturbance: np.ndarray
    rewards: np.ndarray  # (n_seeds, T)
    seeds: list[int] = field(default_factory=list)
    joint_angles: np.ndarray | None = None  # θ after each step (n_seeds, T, 3), rad
    times: np.ndarray | None = None  # simulated time after each step (T,), s

    def metrics(self) -> list[TrackingMetrics]:
        return [tracking_metrics(e, t) for e, t in zip(self.errors, self.torques)]

    def episode(self, index: int = 0, params: PhantomOmniParams | None = None) -> TrackingEpisode:
        """Episode ``index`` as Rerun logging takes it, the arm drawn base – elbow – tip."""
        if self.joint_angles is None or self.times is None:
            raise ValueError("the rollout has no joint_angles/times; record it with slgail_paper.evaluation.rollout")
        tip = self.tip[index]
        links = np.stack([np.zeros_like(tip), dynamics.elbow_position(self.joint_angles[index], params), tip], axis=1)
        return TrackingEpisode(tip=tip, target=self.target[index], errors=self.errors[index],
                               torques=self.torques[index], disturbance=self.disturbance[index],
                               rewards=self.rewards[index], times=self.times, links=links)


def make_protocol_env(env_id: str, env_kwargs: Mapping[str, Any] | None = None,
                      initial_theta: Sequence[float] | None = None) -> gym.Env:
    """``gym.make(env_id)`` with the user's env options, the paper's protocol forced on top.

    :param initial_theta: start joint angles (rad) instead of our reading (0.3, 0.3, 0.8) of the
        printed θ(0), for the other sign readings (``benchmarks/initial_state_readings.py``); everything
        else of the protocol stays
    """
    kwargs, _ = split_legacy_env_kwargs(env_kwargs)  # training curricula (wrappers) do not apply
    kwargs = {k: v for k, v in kwargs.items() if k not in ("disturbance_probability",)}
    kwargs.update(PROTOCOL)
    env = gym.make(env_id, **kwargs)
    if initial_theta is not None:
        theta = np.asarray(initial_theta, dtype=np.float64)
        if theta.shape != (3,) or not np.all(np.isfinite(theta)):
            raise ValueError(f"initial_theta must be 3 finite joint angles (rad), got {initial_theta!r}")
        env = ResetOptions(env, initial_theta=tuple(theta.tolist()))
    return env


def rollout(
    policy: Policy,
    env_id: str = DFENV_ID,
    seeds: Sequence[int] = (0,),
    env_kwargs: Mapping[str, Any] | None = None,
    vec_normalize: VecNormalize | str | None = None,
    deterministic: bool = True,
    env_factory: Callable[[], gym.Env] | None = None,
    initial_theta: Sequence[float] | None = None,
) -> Rollout:
    """Run one protocol episode per seed, side by side, and record errors, torques and positions.

    :param policy: anything with SB3's ``predict``
    :param env_id: ``PhantomOmniTracking-v0`` (DFENV) or ``PhantomOmniTrackingDisturbed-v0`` (DENV)
    :param seeds: one episode per seed
    :param env_kwargs: options the policy was trained with (e.g. ``reward``); the protocol
        keys of :data:`PROTOCOL` are forced
    :param vec_normalize: VecNormalize statistics (object or path of ``vecnormalize.pkl``) the policy
        was trained with; applied to observations only, frozen
    :param deterministic: use the policy's deterministic action
    :param env_factory: build the env yourself instead (advanced; bypasses the protocol)
    :param initial_theta: start joint angles instead of the protocol's (see :func:`make_protocol_env`)
    """
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("need at least one seed")
    if env_factory is not None and initial_theta is not None:
        raise ValueError("give initial_theta or env_factory, not both (env_factory bypasses the protocol)")
    factory = env_factory or (lambda: make_protocol_env(env_id, env_kwargs, initial_theta))
    return rollout_envs(policy, [factory() for _ in seeds], seeds, vec_normalize, deterministic)


def rollout_envs(
    policy: Policy,
    envs: Sequence[gym.Env],
    seeds: Sequence[int],
    vec_normalize: VecNormalize | str | None = None,
    deterministic: bool = True,
    n_steps: int | None = None,
) -> Rollout:
    """One episode in each of ``envs`` (reset with its seed), side by side in one vectorised env.

    The envs may differ (other references, starts or disturbance: the cases of
    :mod:`slgail_paper.general_suite`) but must share their time limit; :func:`rollout` is this on
    copies of one protocol env.

    :param n_steps: record only the first ``n_steps`` steps (default: the whole episode, the envs' time limit)
    """
    seeds = [int(s) for s in seeds]
    if not envs or len(envs) != len(seeds):
        raise ValueError(f"need one seed per env, got {len(envs)} envs and {len(seeds)} seeds")
    limits = {env.spec.max_episode_steps for env in envs}
    if len(limits) != 1:
        raise ValueError(f"the envs must share one time limit, got {sorted(limits, key=str)}")
    (limit,) = limits
    if n_steps is None:
        n_steps = limit
    if not (isinstance(n_steps, int) and 0 < n_steps <= (limit or n_steps)):
        raise ValueError(f"n_steps must be a positive integer up to the time limit {limit}, got {n_steps!r}")
    # Seed each env's own reset (VecEnv.seed(s) would give env i the seed s + i).
    obs = np.stack([env.reset(seed=seed)[0] for env, seed in zip(envs, seeds)])
    venv: VecEnv = DummyVecEnv([lambda env=env: env for env in envs])
    if vec_normalize is not None:
        venv = frozen_vec_normalize(vec_normalize, venv)
        obs = venv.normalize_obs(obs)
    n = len(seeds)
    shape = (n, n_steps, 3)
    rec = {k: np.zeros(shape) for k in ("errors", "torques", "tip", "target", "disturbance", "joint_angles")}
    rewards = np.zeros((n, n_steps))
    times = np.zeros(n_steps)
    state = None
    episode_start = np.ones(n, dtype=bool)
    for t in range(n_steps):
        action, state = policy.predict(obs, state=state, episode_start=episode_start, deterministic=deterministic)
        obs, reward, _, infos = venv.step(np.asarray(action).reshape(n, -1))
        episode_start = np.zeros(n, dtype=bool)
        rewards[:, t] = venv.get_original_reward() if isinstance(venv, VecNormalize) else reward
        times[t] = infos[0]["time"]
        for i, info in enumerate(infos):
            rec["errors"][i, t] = info["tracking_error"]
            rec["torques"][i, t] = info["torque"]
            rec["tip"][i, t] = info["tip_position"]
            rec["target"][i, t] = info["target_position"]
            rec["disturbance"][i, t] = info["disturbance"]
            rec["joint_angles"][i, t] = info["joint_angles"]
    venv.close()
    return Rollout(rewards=rewards, seeds=seeds, times=times, **rec)


def evaluate_tracking(
    policy: Policy,
    seeds: Sequence[int] = (0, 1, 2),
    environments: Sequence[str] = ("DFENV", "DENV"),
    env_kwargs: Mapping[str, Any] | None = None,
    vec_normalize: VecNormalize | str | None = None,
    deterministic: bool = True,
    initial_theta: Sequence[float] | None = None,
) -> dict[str, Any]:
    """Evaluate ``policy`` on the paper's protocol; returns per-env mean/std/per-seed metrics and return.

    ``initial_theta`` replaces the protocol's start angles (see :func:`make_protocol_env`).

    Result layout: ``{"DFENV": {"aae": {"mean": [..3], "std": [..3], "per_seed": [[..3], ...]},
    "rmse": ..., "aat": ..., "torque_rate": ..., "return": {...}, "seeds": [...]}, "DENV": ...}``
    (the metrics of :class:`~phantom_omni.metrics.TrackingMetrics`).
    """
    results: dict[str, Any] = {}
    for name in environments:
        if name not in ENVIRONMENTS:
            raise ValueError(f"unknown environment {name!r}; choose from {sorted(ENVIRONMENTS)}")
        results[name] = summarise_rollout(rollout(policy, ENVIRONMENTS[name], seeds, env_kwargs, vec_normalize, deterministic,
                                                  initial_theta=initial_theta))
    return results


def summarise_rollout(ro: Rollout) -> dict[str, Any]:
    """One environment's entry of :func:`evaluate_tracking`: metrics and return, mean/std/per seed."""
    metrics = ro.metrics()
    entry: dict[str, Any] = {"seeds": list(ro.seeds)}
    for key in METRICS:
        per_seed = np.array([getattr(m, key) for m in metrics])
        entry[key] = {"mean": per_seed.mean(0).tolist(), "std": per_seed.std(0).tolist(), "per_seed": per_seed.tolist()}
    returns = ro.rewards.sum(axis=1)
    entry["return"] = {"mean": float(returns.mean()), "std": float(returns.std()), "per_seed": returns.tolist()}
    return entry
