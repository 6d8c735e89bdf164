"""benchmarks/disturbance_response.py: how an agent answers Eq. 26's disturbance."""

from __future__ import annotations

import json

import numpy as np
import pytest

from benchmark_scripts import load_benchmark
from slgail_paper.agents import LoadedAgent


@pytest.fixture(scope="module")
def dr():
    return load_benchmark("disturbance_response.py", "disturbance_response")


class Constant:
    """A policy that commands the same torque at every step."""

    def __init__(self, torque):
        self.torque = np.asarray(torque, dtype=np.float32)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.tile(self.torque, (len(obs), 1)), None


def test_mean_disturbance_is_eq26_expectation(dr):
    t = np.array([0.0, np.pi / 2])
    m = dr.mean_disturbance(t, 0.2, 5.0)
    np.testing.assert_allclose(m, [[0.0, 1.0, 0.0], [1.0, 0.0, 1.0]], atol=1e-12)


def test_compensation_gain_reads_what_was_cancelled(dr):
    rng = np.random.default_rng(0)
    m = dr.mean_disturbance(np.arange(0, 30, 0.01), 0.2, 5.0)
    free = 3.0 * m + 0.01 * rng.standard_normal(m.shape)  # the reference's own torque, in phase with sin t
    np.testing.assert_allclose(dr.compensation_gain(free - m, free, m), [1, 1, 1], atol=1e-9)
    np.testing.assert_allclose(dr.compensation_gain(free, free, m), [0, 0, 0], atol=1e-9)
    half = free - 0.5 * m + 0.01 * rng.standard_normal(m.shape)
    np.testing.assert_allclose(dr.compensation_gain(np.stack([half, half]), free, m), [0.5] * 3, atol=0.01)
    np.testing.assert_allclose(dr.compensation_gain(free + m, free, m), [-1, -1, -1], atol=1e-9)


def test_slope_of_a_constant_regressor_is_zero(dr):
    assert dr.slope(np.arange(5.0), np.ones(5)) == 0.0
    assert dr.slope(2 * np.arange(5.0) + 1, np.arange(5.0)) == pytest.approx(2.0)


def test_block_errors_keep_a_partial_block(dr):
    errors = np.zeros((2, 5, 3))
    errors[:, :, 0] = [1, 1, 3, 3, 5]
    assert dr.block_errors(errors, 2) == [1.0, 3.0, 5.0]


def test_a_zero_torque_policy_ignores_the_disturbance_and_falls_on_its_stops(dr):
    r = dr.respond(LoadedAgent(Constant([0, 0, 0]), "zero"), seeds=(0,), n_steps=600)
    np.testing.assert_allclose(r["compensation_gain"], 0.0, atol=1e-12)
    assert r["mean_abs_torque_denv"] == [0.0, 0.0, 0.0]
    assert r["saturated_share_denv"] == [0.0, 0.0, 0.0]
    assert max(r["joint_stop_share_denv"]) > 0.1  # gravity and the disturbance take the arm to its stops
    assert len(r["error_per_block_denv"]) == 2  # 600 steps in blocks of 500
    assert r["max_error_after_first_block_denv"] >= r["error_per_block_denv"][1] > 0


def test_a_policy_at_the_torque_limit_is_saturated(dr):
    r = dr.respond(LoadedAgent(Constant([9.0, -9.0, 9.0]), "push"), seeds=(0, 1), n_steps=50, block=10)
    assert r["saturated_share_denv"] == [1.0, 1.0, 1.0]
    np.testing.assert_allclose(r["mean_abs_torque_dfenv"], 5.0)
    assert r["seeds"] == [0, 1] and len(r["error_per_block_denv"]) == 5
    # the first episode's steps after the first block are among those the largest is taken over
    assert r["max_error_after_first_block_denv"] >= max(r["_trace"]["error_norm"][10:]) > 0


class Alternating:
    """A policy that switches between +τ and −τ at every step (chattering)."""

    def __init__(self, torque):
        self.torque, self.sign = np.asarray(torque, dtype=np.float32), 1.0

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        self.sign = -self.sign
        return np.tile(self.sign * self.torque, (len(obs), 1)), None


def test_torque_rate_and_reversals_tell_chattering_from_a_steady_torque(dr):
    tau = np.zeros((2, 4, 3))
    tau[:, :, 0] = [1.0, -1.0, 1.0, -1.0]  # chattering: every step reverses, |Δτ| = 2
    tau[:, :, 1] = [0.5, 0.5, 0.5, 0.5]  # steady
    tau[:, :, 2] = [0.0, 1.0, 0.0, -1.0]  # through zero: no reversal counted
    rate, reversals = dr.torque_rate(tau)
    np.testing.assert_allclose(rate, [2.0, 0.0, 1.0])
    np.testing.assert_allclose(reversals, [1.0, 0.0, 0.0])
    assert dr.torque_rate(tau[:, :1]) == ([0.0] * 3, [0.0] * 3)


def test_a_chattering_policy_is_measured_as_one(dr):
    chatter = dr.respond(LoadedAgent(Alternating([0.3, 0.3, 0.3]), "chatter"), seeds=(0,), n_steps=100, block=50)
    np.testing.assert_allclose(chatter["torque_rate_dfenv"], 0.6, rtol=1e-6)
    np.testing.assert_allclose(chatter["torque_reversal_share_dfenv"], 1.0)
    steady = dr.respond(LoadedAgent(Constant([0.3, 0.3, 0.3]), "steady"), seeds=(0,), n_steps=100, block=50)
    assert steady["torque_rate_dfenv"] == [0.0] * 3 and steady["torque_reversal_share_dfenv"] == [0.0] * 3


def test_bad_block_is_refused(dr):
    with pytest.raises(ValueError, match="block"):
        dr.respond(LoadedAgent(Constant([0, 0, 0]), "zero"), block=0, n_steps=10)


def test_cli_writes_the_summary(dr, tmp_path):
    out = tmp_path / "out"
    dr.main(["computed_torque", "--labels", "computed torque", "--seeds", "0", "--steps", "300", "--block", "100",
             "--output", str(out)])
    payload = json.loads((out / "summary.json").read_text())
    (result,) = payload["results"]
    assert result["label"] == "computed torque" and "_trace" not in result
    assert all(np.isfinite(result["compensation_gain"]))
    assert len(result["error_per_block_denv"]) == 3
    assert "| computed torque |" in (out / "summary.md").read_text()
    assert (out / "summary.png").stat().st_size > 0


def test_cli_wants_one_label_per_agent(dr, tmp_path):
    with pytest.raises(SystemExit):
        dr.main(["computed_torque", "computed_torque", "--labels", "one", "--output", str(tmp_path)])


def test_seeds_of_one_algorithm_are_one_group_in_order_of_appearance(dr):
    labels = ["computed torque", "SAC (seed 0)", "SL-GAIL (seed 0)", "SAC (seed 1)", "paper-curve SAC"]
    groups = dr.agent_groups([{"label": label} for label in labels])
    assert list(groups) == ["computed torque", "SAC", "SL-GAIL", "paper-curve SAC"]
    assert [r["label"] for r in groups["SAC"]] == ["SAC (seed 0)", "SAC (seed 1)"]


def test_moving_mean_averages_only_the_steps_that_exist_at_the_ends(dr):
    np.testing.assert_allclose(dr.moving_mean([1.0, 1.0, 1.0, 1.0], 3), [1.0] * 4)
    np.testing.assert_allclose(dr.moving_mean([0.0, 3.0, 6.0], 3), [1.5, 3.0, 4.5])
    np.testing.assert_allclose(dr.moving_mean([2.0, 4.0], 1), [2.0, 4.0])
    np.testing.assert_allclose(dr.moving_mean([2.0, 4.0], 100), [3.0, 3.0])  # wider than the trace: its mean


def test_the_figure_pools_the_seeds_of_an_algorithm(dr, tmp_path, monkeypatch):
    seeds = [dr.respond(LoadedAgent(Constant([0.1 * s, 0, 0]), f"steady (seed {s})"), seeds=(0,), n_steps=60, block=20)
             for s in (0, 1)]
    chatter = dr.respond(LoadedAgent(Alternating([0.3, 0.3, 0.3]), "chatter"), seeds=(0,), n_steps=60, block=20)
    lines = []
    original = dr.plt.Axes.plot

    def record(ax, *args, **kwargs):
        lines.append(kwargs.get("label"))
        return original(ax, *args, **kwargs)

    monkeypatch.setattr(dr.plt.Axes, "plot", record)
    dr.plot(seeds + [chatter], tmp_path / "f.png")
    assert lines.count("steady (mean of 2 seeds)") == 1 and lines.count("chatter") == 1
    assert (tmp_path / "f.png").stat().st_size > 0
