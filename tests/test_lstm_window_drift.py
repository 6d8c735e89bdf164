"""benchmarks/lstm_window_drift.py: an LSTM clone trained further on its cloning loss, by window regime."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest
import torch as th

from benchmark_scripts import load_benchmark
from sb3_slgail import RecurrentSAC
from sb3_slgail.common.recurrent_types import LSTMStates


@pytest.fixture(scope="module")
def drift():
    return load_benchmark("lstm_window_drift.py", "lstm_window_drift")


@pytest.fixture()
def model():
    return RecurrentSAC("MlpLstmPolicy", "Pendulum-v1", policy_kwargs=dict(lstm_hidden_size=8, net_arch=[16]),
                        buffer_size=100, sequence_length=4, batch_size=8, seed=0)


def _episodes(lengths, seed=0):
    """Random observations; the "expert" action is a fixed function of the observation, so it can be learnt."""
    rng = np.random.default_rng(seed)
    out = []
    for n in lengths:
        obs = rng.normal(size=(n, 3)).astype(np.float32)
        out.append((obs, (0.8 * np.tanh(obs[:, :1] - 0.5 * obs[:, 1:2])).astype(np.float32)))
    return out


def _state_after(actor, obs, t):
    states = LSTMStates.zeros(actor.n_lstm_layers, 1, actor.lstm_hidden_size, actor.device)
    if t == 0:
        return states
    with th.no_grad():
        _, _, states = actor.get_action_dist_params(th.as_tensor(obs[:t])[None], states)
    return states


def test_step_states_are_the_states_before_each_step_of_episodes_of_any_length(drift, model):
    episodes = _episodes([7, 4])
    table = drift.step_states(model.actor, episodes)
    assert [h.shape for h, _ in table] == [(7, 1, 8), (4, 1, 8)]
    for (obs, _), (hidden, cell) in zip(episodes, table):
        for t in (0, 2, len(obs) - 1):
            expected = _state_after(model.actor, obs, t)
            np.testing.assert_allclose(hidden[t], expected.hidden[:, 0].numpy(), atol=1e-6)
            np.testing.assert_allclose(cell[t], expected.cell[:, 0].numpy(), atol=1e-6)


def test_each_regime_enters_its_windows_with_its_own_state(drift, model):
    episodes = _episodes([12, 12])
    actor = model.actor
    table = drift.step_states(actor, episodes)
    rng = np.random.default_rng(1)
    chosen, obs, acts, prefix, burn = drift.window_batch(episodes, rng, n_windows=6, length=4, burn_in=3)
    assert obs.shape == (6, 4, 3) and acts.shape == (6, 4, 1) and prefix.shape == (6, 3, 3)
    for i, (e, s) in enumerate(chosen):
        np.testing.assert_array_equal(obs[i], episodes[e][0][s:s + 4])
        assert burn[i] == min(3, s)
        np.testing.assert_array_equal(prefix[i, :burn[i]], episodes[e][0][s - burn[i]:s])
    stored = drift.entry_states("windows_stored", actor, chosen, table, prefix, burn)
    for i, (e, s) in enumerate(chosen):
        np.testing.assert_allclose(stored.hidden[:, i].numpy(), table[e][0][s], atol=0)
    zeros = drift.entry_states("windows_zeros", actor, chosen, table, prefix, burn)
    assert float(zeros.hidden.abs().sum()) == 0.0
    warmed = drift.entry_states("windows_zeros_burnin", actor, chosen, table, prefix, burn)
    for i, (e, s) in enumerate(chosen):  # the state after the (up to 3) steps before the window, from zeros
        start = s - burn[i]
        expected = LSTMStates.zeros(1, 1, 8, actor.device)
        if burn[i]:
            with th.no_grad():
                _, _, expected = actor.get_action_dist_params(th.as_tensor(episodes[e][0][start:s])[None], expected)
        np.testing.assert_allclose(warmed.hidden[:, i].numpy(), expected.hidden[:, 0].numpy(), atol=1e-6)


@pytest.mark.parametrize("regime", ["episodes", "windows_stored", "windows_fresh", "windows_zeros_burnin", "windows_zeros"])
def test_a_regime_fits_the_demonstrations_and_leaves_the_clone_alone(drift, model, regime):
    train, validation = _episodes([20] * 4, seed=2), _episodes([20], seed=3)
    before = {k: v.clone() for k, v in model.actor.state_dict().items()}
    saved = []
    args = argparse.Namespace(learning_rate=1e-2, seed=0, updates=60, every=30, windows=4, sequence_length=4,
                              burn_in=2, refresh=10, episodes_per_batch=2)
    points = drift.train_regime(regime, model, train, validation, args, lambda actor, n: saved.append(n))
    assert saved == [30, 60] and [p["updates"] for p in points] == [0, 30, 60]
    assert all(np.isfinite(p["whole_episode_error"]) for p in points)
    assert points[-1]["whole_episode_error"] < 0.7 * points[0]["whole_episode_error"]  # it learns the held-out map
    assert all(th.equal(before[k], v) for k, v in model.actor.state_dict().items())  # the clone is copied, not moved


def test_the_summary_takes_each_point_from_its_regimes_curve_and_the_clone_from_the_first(drift, tmp_path):
    for regime, points in (("a", [(0, 64, 0.006), (10, 60, 0.007)]), ("b", [(10, 50, 0.05)])):
        (tmp_path / regime).mkdir()
        curve = {"points": [{"steps": n, "within_target": [c, 66], "protocol_denv_aae": [x, x, x]} for n, c, x in points]}
        (tmp_path / regime / "curve.json").write_text(json.dumps(curve))
    point = lambda n: {"updates": n, "window_error": None if n == 0 else 0.1, "whole_episode_error": 0.2}  # noqa: E731
    summary = {"command": "python benchmarks/lstm_window_drift.py …",
               "regimes": {"a": {"points": [point(0), point(10)]}, "b": {"points": [point(0), point(10), point(20)]}}}
    drift.attach_suite(summary, tmp_path)
    assert [p["cells"] for p in summary["regimes"]["b"]["points"]] == [64, 50, None]  # the clone's from "a"; 20 unscored
    assert summary["regimes"]["a"]["points"][1]["protocol_denv_aae"] == [0.007] * 3
    drift.write_summary(summary, tmp_path)
    table = (tmp_path / "summary.md").read_text()
    assert "| b | 10 | 0.10000 | 0.20000 | 50 | 50.0 / 50.0 / 50.0 |" in table and "| b | 20 | 0.10000 | 0.20000 | – | – |" in table
    assert json.loads((tmp_path / "summary.json").read_text()) == summary
