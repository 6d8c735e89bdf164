"""SACBase's update is SB3's SAC update: on the same seed, networks and replay buffer, K gradient steps
of ``SACBase.train`` give the losses and parameters of ``stable_baselines3.SAC.train``.

SACBase computes it with less work (fused Adam, Polyak on all tensors at once, no critic weight gradients
in the actor loss, SB3's squashed Gaussian without torch's argument checks). The fused Adam kernel orders
its floating-point operations differently from torch's per-parameter loop, so the numbers agree to
``rtol=1e-5``, not bit for bit; the test also runs SB3's SAC with fused Adam to show that everything else
is exact.
"""

import copy

import numpy as np
import pytest
import torch as th
from stable_baselines3 import SAC
from stable_baselines3.common.distributions import SquashedDiagGaussianDistribution, StateDependentNoiseDistribution
from stable_baselines3.common.logger import configure
from stable_baselines3.common.utils import polyak_update as sb3_polyak_update

from sb3_slgail.common.distributions import UncheckedSquashedDiagGaussianDistribution
from sb3_slgail.common.sac_base import SACBase, frozen, polyak_update, prefer_fused_adam

GRADIENT_STEPS = 25
SETTINGS = {
    "auto entropy": {},
    "fixed entropy, targets every 2 steps": {"ent_coef": 0.2, "target_update_interval": 2},
    "shared features extractor": {"policy_kwargs": {"net_arch": [32, 32], "share_features_extractor": True}},
}


def fill(model, n: int = 300) -> None:
    rng = np.random.default_rng(5)
    for t in range(n):
        model.replay_buffer.add(rng.normal(size=(1, 3)).astype(np.float32), rng.normal(size=(1, 3)).astype(np.float32),
                                rng.uniform(-1, 1, size=(1, 1)).astype(np.float32), rng.normal(size=(1,)).astype(np.float32),
                                np.array([t % 40 == 39]), [{}])


def trained(cls, settings: dict, fused_sb3: bool = False):
    settings = copy.deepcopy(settings)
    policy_kwargs = settings.pop("policy_kwargs", {"net_arch": [32, 32]})
    model = cls("MlpPolicy", "Pendulum-v1", learning_starts=0, batch_size=64, seed=3, device="cpu",
                policy_kwargs=policy_kwargs, **settings)
    if fused_sb3:
        for optimizer in [model.actor.optimizer, model.critic.optimizer, model.ent_coef_optimizer]:
            if optimizer is not None:
                prefer_fused_adam(optimizer)
    model.set_logger(configure(None, []))
    fill(model)
    np.random.seed(1)
    th.manual_seed(1)
    model.train(gradient_steps=GRADIENT_STEPS, batch_size=model.batch_size)
    return model


def numbers(model) -> dict:
    logged = {key: float(value) for key, value in model.logger.name_to_value.items()
              if key in ("train/actor_loss", "train/critic_loss", "train/ent_coef", "train/ent_coef_loss")}
    tensors = {f"{part}.{name}": p.detach().clone() for part in ("actor", "critic", "critic_target")
               for name, p in getattr(model, part).named_parameters()}
    return {"logged": logged, "tensors": tensors}


def assert_same(ours: dict, sb3: dict, rtol: float, atol: float) -> None:
    assert set(ours["logged"]) == set(sb3["logged"]) and len(sb3["logged"]) >= 3
    for key, value in sb3["logged"].items():
        assert ours["logged"][key] == pytest.approx(value, rel=rtol, abs=atol), key
    assert set(ours["tensors"]) == set(sb3["tensors"])
    for key, value in sb3["tensors"].items():
        th.testing.assert_close(ours["tensors"][key], value, rtol=rtol, atol=atol, msg=key)


@pytest.mark.parametrize("name", sorted(SETTINGS))
def test_sac_base_train_is_sb3_sac_train(name):
    ours = numbers(trained(SACBase, SETTINGS[name]))
    assert_same(ours, numbers(trained(SAC, SETTINGS[name])), rtol=1e-5, atol=1e-6)
    # With the same (fused) Adam kernel, the rest of the update is exactly SB3's.
    assert_same(ours, numbers(trained(SAC, SETTINGS[name], fused_sb3=True)), rtol=0, atol=0)


def test_the_parameters_moved():
    """The comparison above is not between two untrained models."""
    model = trained(SACBase, {})
    fresh = SACBase("MlpPolicy", "Pendulum-v1", seed=3, device="cpu", policy_kwargs={"net_arch": [32, 32]})
    moved = [not th.equal(p, q) for p, q in zip(model.actor.parameters(), fresh.actor.parameters())]
    assert all(moved)


def test_optimizers_use_fused_adam_also_after_load(tmp_path):
    model = SACBase("MlpPolicy", "Pendulum-v1", seed=0, device="cpu", learning_starts=0, batch_size=32)
    assert all(group["fused"] for opt in model._optimizers() for group in opt.param_groups)
    # a model saved with torch's default (fused=None), e.g. by an earlier version, gets it on load
    for opt in model._optimizers():
        for group in opt.param_groups:
            group["fused"] = None
    model.save(tmp_path / "model.zip")
    loaded = SACBase.load(tmp_path / "model.zip", device="cpu")
    assert all(group["fused"] for opt in loaded._optimizers() for group in opt.param_groups)


def test_prefer_fused_adam_keeps_an_explicit_choice():
    params = [th.nn.Parameter(th.zeros(3))]
    explicit = [th.optim.Adam(params, fused=False), th.optim.Adam(params, foreach=True), th.optim.SGD(params, lr=0.1)]
    for optimizer in explicit:
        before = copy.deepcopy(optimizer.param_groups[0])
        prefer_fused_adam(optimizer)
        assert {k: v for k, v in optimizer.param_groups[0].items() if k != "params"} == \
            {k: v for k, v in before.items() if k != "params"}
    default = th.optim.Adam(params)
    prefer_fused_adam(default)
    assert default.param_groups[0]["fused"] is True


def test_polyak_update_is_sb3s():
    rng = th.Generator().manual_seed(0)
    params = [th.randn(5, 4, generator=rng), th.randn(4, generator=rng)]
    targets = [th.randn(5, 4, generator=rng), th.randn(4, generator=rng)]
    expected = [t.clone() for t in targets]
    sb3_polyak_update(params, expected, 0.005)
    polyak_update(params, targets, 0.005)
    assert all(th.equal(t, e) for t, e in zip(targets, expected))
    with pytest.raises(ValueError, match="2 parameters for 1 target"):
        polyak_update(params, targets[:1], 0.005)


@pytest.mark.parametrize("shape", [(256, 7), (1, 1), (16, 3)])
def test_unchecked_squashed_gaussian_is_sb3s_bit_for_bit(shape):
    """The same actions, log-probabilities and gradients as SB3's distribution, from the same random draws."""
    gen = th.Generator().manual_seed(shape[0])
    mean_data, log_std_data = th.randn(shape, generator=gen), th.randn(shape, generator=gen).clamp(-3, 1)
    results = []
    for cls in (SquashedDiagGaussianDistribution, UncheckedSquashedDiagGaussianDistribution):
        mean, log_std = mean_data.clone().requires_grad_(), log_std_data.clone().requires_grad_()
        dist = cls(shape[1])
        th.manual_seed(4)
        actions, log_prob = dist.log_prob_from_params(mean, log_std)
        sampled = dist.actions_from_params(mean, log_std)
        mode = dist.actions_from_params(mean, log_std, deterministic=True)
        (log_prob.sum() + actions.sum()).backward()
        results.append([actions, log_prob, sampled, mode, mean.grad, log_std.grad, th.randn(3)])
    for sb3, ours in zip(*results):
        assert th.equal(sb3, ours)
    assert not dist.distribution._validate_args


def test_sac_base_actor_skips_the_checks_and_gsde_keeps_its_distribution():
    model = SACBase("MlpPolicy", "Pendulum-v1", device="cpu")
    assert type(model.actor.action_dist) is UncheckedSquashedDiagGaussianDistribution
    assert model.actor.action_dist.epsilon == SquashedDiagGaussianDistribution(1).epsilon
    sde = SACBase("MlpPolicy", "Pendulum-v1", device="cpu", use_sde=True)
    assert type(sde.actor.action_dist) is StateDependentNoiseDistribution


def test_frozen_restores_each_parameters_own_flag():
    trained_, fixed = th.nn.Parameter(th.zeros(2)), th.nn.Parameter(th.zeros(2), requires_grad=False)
    with frozen([trained_, fixed]):
        assert not trained_.requires_grad and not fixed.requires_grad
    assert trained_.requires_grad and not fixed.requires_grad
