"""sb3_slgail.sweeps: a budgeted sweep retries the trial of a dead worker even when the survivors have filled the
budget before its heartbeat went stale (the dead trial counts as running until it is failed).

A dead worker is simulated: a RUNNING trial with one heartbeat, never beaten again. Each test takes the grace
period (2 s) and a few trivial trials.
"""

from __future__ import annotations

from pathlib import Path

import optuna
import pytest
from optuna.study import MaxTrialsCallback
from optuna.trial import TrialState

from sb3_slgail.sweeps import BUDGET_STATES, RetryStaleTrials, SweepStudy, sweep_storage

GRACE = {"SB3_SLGAIL_HEARTBEAT_INTERVAL": "1", "SB3_SLGAIL_HEARTBEAT_GRACE_PERIOD": "2"}


@pytest.fixture
def storage(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> optuna.storages.RDBStorage:
    for name, value in GRACE.items():
        monkeypatch.setenv(name, value)
    monkeypatch.setenv("SB3_SLGAIL_TRIAL_RETRIES", "1")
    return sweep_storage(f"sqlite:///{tmp_path / 'study.db'}")


def _dead_worker_trial(storage: optuna.storages.RDBStorage, study: optuna.Study, x: float) -> int:
    """A trial left RUNNING by a killed worker: parameters set, one heartbeat, nothing after. Its number."""
    study.enqueue_trial({"x": x})
    trial = study.ask()
    trial.suggest_float("x", 0.0, 1.0)
    storage.record_heartbeat(trial._trial_id)
    return trial.number


def _objective(trial: optuna.Trial) -> float:
    return trial.suggest_float("x", 0.0, 1.0)


def _sweep(storage: optuna.storages.RDBStorage, budget: int | None) -> SweepStudy:
    optuna.create_study(storage=storage, study_name="s", load_if_exists=True)
    return SweepStudy("s", storage, sampler=optuna.samplers.RandomSampler(seed=0), budget=budget, verbose=False)


def test_the_dead_workers_trial_is_retried_after_the_budget_is_full(storage):
    study = _sweep(storage, budget=3)
    dead = _dead_worker_trial(storage, study, x=0.25)
    # The survivor: two quick trials fill the budget (2 complete + the dead one running) long before 2 s pass.
    study.optimize(_objective, callbacks=[MaxTrialsCallback(3, states=BUDGET_STATES)])

    trials = study.get_trials()
    by_number = {t.number: t for t in trials}
    assert by_number[dead].state == TrialState.FAIL
    retries = [t for t in trials if t.system_attrs.get("failed_trial") == dead]
    assert len(retries) == 1 and retries[0].state == TrialState.COMPLETE
    assert retries[0].params == {"x": 0.25}
    assert [t.state for t in trials].count(TrialState.COMPLETE) == 3
    assert not study.get_trials(states=(TrialState.RUNNING, TrialState.WAITING))
    assert storage.get_heartbeat_stale_trial_callback().enqueued == 1


def test_a_full_budget_is_not_exceeded_by_the_retry(storage):
    """Three trials complete besides the dead one: the retry is enqueued but the budget has no room for it."""
    study = _sweep(storage, budget=3)
    dead = _dead_worker_trial(storage, study, x=0.5)
    for _ in range(3):
        study.enqueue_trial({"x": 0.1})
    plain = optuna.load_study(study_name="s", storage=storage)
    plain.optimize(_objective, n_trials=3)  # another worker's three trials, no budget callback
    study.optimize(lambda t: 0.0, n_trials=0)

    states = {t.number: t.state for t in study.get_trials()}
    assert states[dead] == TrialState.FAIL
    assert list(states.values()).count(TrialState.COMPLETE) == 3


def test_without_a_budget_it_is_optunas_study(storage):
    study = _sweep(storage, budget=None)
    dead = _dead_worker_trial(storage, study, x=0.5)
    study.optimize(_objective, n_trials=2)
    assert study.get_trials()[dead].state == TrialState.RUNNING  # not waited for: n_trials is per worker


def test_retries_are_counted_only_when_enqueued():
    retry = RetryStaleTrials(max_retry=1)
    study = optuna.create_study()
    study.enqueue_trial({"x": 0.5})
    trial = study.ask()
    trial.suggest_float("x", 0.0, 1.0)
    study.tell(trial, state=TrialState.FAIL)
    first = study.get_trials()[0]
    retry(study, first)
    assert retry.enqueued == 1
    retried = study.get_trials(states=(TrialState.WAITING,))[0]
    retry(study, retried)  # its second failure: max_retry reached, nothing enqueued
    assert retry.enqueued == 1
    assert len(study.get_trials(states=(TrialState.WAITING,))) == 1
