"""CAPSSAC: SAC with the CAPS smoothness terms (sb3_slgail.common.smoothness) in its actor loss."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from sb3_slgail import CAPSSAC
from sb3_slgail.common.sac_base import SACBase
from sb3_slgail.common.smoothness import ActionSmoothness, perturbed_observations
from sb3_slgail.registry import algorithm_class


def _model(algorithm=CAPSSAC, seed: int = 0, **kwargs) -> SACBase:
    arguments = dict(learning_starts=50, batch_size=32, seed=seed, device="cpu", policy_kwargs={"net_arch": [32, 32]})
    return algorithm("MlpPolicy", "Pendulum-v1", **{**arguments, **kwargs})


def _trained(algorithm=CAPSSAC, steps: int = 200, **kwargs) -> SACBase:
    """Built and trained before the next model is built: the replay sampling draws from numpy's global RNG,
    which building a model seeds."""
    model = _model(algorithm, **kwargs)
    model.learn(steps)
    return model


def _temporal_distance(model: SACBase, batch) -> float:
    with th.no_grad():
        now = th.tanh(model.actor.get_action_dist_params(batch.observations)[0])
        then = th.tanh(model.actor.get_action_dist_params(batch.next_observations)[0])
    return th.linalg.vector_norm(now - then, dim=-1).mean().item()


def test_with_both_weights_zero_it_trains_as_sac():
    """The smoothness terms are the only change: with λ_T = λ_S = 0 every parameter is SACBase's (SB3's SAC's)."""
    caps = _trained(temporal_smoothness=0.0, spatial_smoothness=0.0)
    sac = _trained(SACBase)
    for a, b in zip(caps.policy.state_dict().values(), sac.policy.state_dict().values()):
        assert th.equal(a, b)


def test_the_smoothness_terms_change_the_actor_update_only():
    """One gradient step from the same start: the critic (updated before the actor) is SAC's, the actor is not."""
    caps, sac = _trained(steps=51), _trained(SACBase, steps=51)
    assert caps._n_updates == sac._n_updates == 1
    assert all(th.equal(a, b) for a, b in zip(caps.critic.state_dict().values(), sac.critic.state_dict().values()))
    assert any(not th.equal(a, b) for a, b in zip(caps.actor.state_dict().values(), sac.actor.state_dict().values()))


def test_the_loss_is_the_caps_distance_of_the_deterministic_actions():
    model = _model(temporal_smoothness=0.5, spatial_smoothness=2.0, smoothness_noise_std=0.1)
    model.learn(60)
    batch = model.replay_buffer.sample(16)
    mean = model.actor.get_action_dist_params(batch.observations)[0]
    th.manual_seed(7)
    loss, records = model.smoothness.loss(model.actor, batch.observations, batch.next_observations, mean,
                                          model.observation_space)
    th.manual_seed(7)
    noisy = batch.observations + 0.1 * th.randn_like(batch.observations)
    with th.no_grad():
        a = th.tanh(mean)
        temporal = (a - th.tanh(model.actor.get_action_dist_params(batch.next_observations)[0])).norm(dim=1).mean()
        spatial = (a - th.tanh(model.actor.get_action_dist_params(noisy)[0])).norm(dim=1).mean()
    assert records["temporal_smoothness_loss"] == pytest.approx(temporal.item(), rel=1e-6)
    assert records["spatial_smoothness_loss"] == pytest.approx(spatial.item(), rel=1e-6)
    assert loss.item() == pytest.approx(0.5 * temporal.item() + 2.0 * spatial.item(), rel=1e-6)
    assert loss.requires_grad  # it reaches the actor's parameters


def test_a_heavy_temporal_weight_makes_consecutive_actions_close():
    """Many actor steps under a large λ_T bring the batch's consecutive actions together; without it they do not."""
    distances = {}
    for weight in (0.0, 50.0):
        model = _model(temporal_smoothness=weight, spatial_smoothness=0.0, learning_starts=200, gradient_steps=1)
        model.learn(200)  # random actions only: the buffer, no update yet
        batch = model.replay_buffer.sample(256)
        before = _temporal_distance(model, batch)
        model.train(gradient_steps=300, batch_size=64)
        distances[weight] = (before, _temporal_distance(model, batch))
    smooth_before, smooth_after = distances[50.0]
    assert smooth_after < 0.25 * smooth_before
    assert smooth_after < 0.25 * distances[0.0][1]


def test_the_terms_are_logged_only_when_on():
    model = _model(temporal_smoothness=1.0, spatial_smoothness=0.0)
    model.learn(80)
    logged = model.logger.name_to_value
    assert "train/temporal_smoothness_loss" in logged and "train/spatial_smoothness_loss" not in logged
    assert math.isfinite(logged["train/temporal_smoothness_loss"])


def test_save_load_keeps_the_weights_and_load_can_change_them(tmp_path):
    model = _model(temporal_smoothness=0.3, spatial_smoothness=0.7, smoothness_noise_std=0.02)
    model.learn(60)
    model.save(tmp_path / "caps.zip")
    loaded = CAPSSAC.load(tmp_path / "caps.zip", device="cpu")
    assert loaded.smoothness == ActionSmoothness(0.3, 0.7, 0.02)
    changed = CAPSSAC.load(tmp_path / "caps.zip", device="cpu", temporal_smoothness=2.0)
    assert changed.smoothness == ActionSmoothness(2.0, 0.7, 0.02)
    with pytest.raises(ValueError, match="temporal_smoothness must be a finite number >= 0"):
        CAPSSAC.load(tmp_path / "caps.zip", device="cpu", temporal_smoothness=-1.0)


@pytest.mark.parametrize("kwargs,argument", [
    ({"temporal_smoothness": -0.1}, "temporal_smoothness"),
    ({"temporal_smoothness": float("nan")}, "temporal_smoothness"),
    ({"temporal_smoothness": True}, "temporal_smoothness"),
    ({"spatial_smoothness": "1"}, "spatial_smoothness"),
    ({"spatial_smoothness": float("inf")}, "spatial_smoothness"),
    ({"smoothness_noise_std": -0.05}, "smoothness_noise_std"),
    ({"spatial_smoothness": 1.0, "smoothness_noise_std": 0.0}, "smoothness_noise_std must be > 0"),
])
def test_bad_weights_are_refused_naming_the_argument(kwargs, argument):
    with pytest.raises(ValueError, match=argument):
        _model(**kwargs)


def test_a_zero_noise_is_fine_without_the_spatial_term():
    assert _model(spatial_smoothness=0.0, smoothness_noise_std=0.0).smoothness.active


def test_the_noise_is_measured_in_the_units_the_policy_sees():
    th.manual_seed(0)
    box = spaces.Box(-1.0, 1.0, (4,), np.float32)
    image = spaces.Box(0, 255, (1, 36, 36), np.uint8)
    observations = {"vector": th.zeros(2000, 4), "image": th.full((50, 1, 36, 36), 100, dtype=th.uint8)}
    noisy = perturbed_observations(observations, spaces.Dict({"vector": box, "image": image}), 0.1)
    assert noisy["vector"].std().item() == pytest.approx(0.1, rel=0.05)
    assert noisy["image"].dtype == th.float32
    assert (noisy["image"] - 100).std().item() == pytest.approx(25.5, rel=0.05)  # 10 % of the pixel range


def test_it_is_registered_for_the_zoo_and_the_file_checks():
    assert algorithm_class("caps_sac") is CAPSSAC


class _Alternating:
    """A "model" whose deterministic action flips between −1 and +1 every step."""

    def __init__(self):
        self.sign = 1.0

    def predict(self, obs, deterministic=True):
        self.sign = -self.sign
        return np.array([self.sign], dtype=np.float32), None


def test_the_pendulum_benchmark_measures_the_action_change_per_step():
    from benchmark_scripts import load_benchmark

    benchmark = load_benchmark("caps_pendulum.py", "caps_pendulum")
    result = benchmark.evaluate(_Alternating(), episodes=1)
    assert result["action_change"] == pytest.approx(2.0)
    assert -2000 < result["return"] < 0


def test_numpy_scalars_are_weights_too():
    """A weight read from an Optuna trial or a numpy computation is a numpy scalar."""
    model = _model(temporal_smoothness=np.float32(0.5), spatial_smoothness=np.float64(0.25))
    assert model.smoothness == ActionSmoothness(0.5, 0.25, 0.05)
