"""Distributed Optuna sweeps of rl_zoo3's ``train.py --optimize --storage URL``: the storage and the study.

* :func:`prepare_storage` creates the Optuna tables first, so workers started together on a fresh database do
  not race on its schema;
* :func:`sweep_storage` is Optuna's ``RDBStorage`` with its heartbeat: the trial of a killed worker is marked
  ``FAIL`` and re-enqueued with the same parameters (:class:`RetryStaleTrials`);
* :class:`SweepStudy` keeps a worker in a study with a trial budget (``--max-total-trials``) until no trial of
  the budget can still be lost to a dead worker.
"""

from __future__ import annotations

import os
import time
import warnings
from typing import Any, Callable, Optional

import optuna
import sqlalchemy.exc
from optuna.trial import FrozenTrial, TrialState

__all__ = ["HEARTBEAT_SETTINGS", "BUDGET_STATES", "RetryStaleTrials", "SweepStudy", "prepare_storage", "sweep_storage"]

HEARTBEAT_SETTINGS = {
    "SB3_SLGAIL_HEARTBEAT_INTERVAL": 60,
    "SB3_SLGAIL_HEARTBEAT_GRACE_PERIOD": 120,
    "SB3_SLGAIL_TRIAL_RETRIES": 3,
}
"""Environment variables (and defaults) of :func:`sweep_storage`: seconds between a running trial's
heartbeats, seconds without one after which the trial counts as dead, and how often a trial is retried."""

BUDGET_STATES = (TrialState.COMPLETE, TrialState.RUNNING, TrialState.PRUNED)
"""The trials rl_zoo3 counts against ``--max-total-trials`` (running ones too, so that N workers do not
start N - 1 trials too many)."""


def prepare_storage(url: str, attempts: int = 5) -> None:
    """Create the Optuna tables of the RDB ``url`` if needed, tolerating other workers doing it too.

    Workers started together on a fresh database race on its schema (one fails with ``UNIQUE constraint
    failed: alembic_version``); rl_zoo3 does not retry, so sweeps prepare the storage first.

    :param url: Optuna RDB URL (``sqlite:///study.db``, ``postgresql://user:password@host/db``, ...)
    :param attempts: tries before the database error is raised
    """
    for attempt in range(1, attempts + 1):
        try:
            optuna.storages.RDBStorage(url)
            return
        except sqlalchemy.exc.SQLAlchemyError:
            if attempt == attempts:
                raise
            time.sleep(0.2 * attempt)


class RetryStaleTrials(optuna.storages.RetryHeartbeatStaleTrialCallback):
    """Optuna's retry of heartbeat-stale trials, counting the retries this process enqueued.

    Optuna calls it only in the process whose ``fail_stale_trials`` moved the trial to ``FAIL``, so
    :attr:`enqueued` tells a worker whether a retry it must see run is its own.

    :param max_retry: how often one trial is run again (``None``: without limit)
    """

    def __init__(self, max_retry: Optional[int] = None):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            super().__init__(max_retry=max_retry)
        self.max_retry = max_retry
        self.enqueued = 0

    def __call__(self, study: optuna.Study, trial: FrozenTrial) -> None:
        super().__call__(study, trial)
        runs = len(trial.system_attrs.get("retry_history", [])) + 1
        if self.max_retry is None or runs <= self.max_retry:
            self.enqueued += 1


def sweep_storage(url: str) -> optuna.storages.RDBStorage:
    """The storage of a sweep on the database ``url``: Optuna's ``RDBStorage`` with its heartbeat.

    Each running trial writes a heartbeat every ``SB3_SLGAIL_HEARTBEAT_INTERVAL`` seconds (default 60); a
    trial without one for ``SB3_SLGAIL_HEARTBEAT_GRACE_PERIOD`` seconds (default 120; its worker was killed)
    is marked ``FAIL`` when a worker starts its next trial (or, in a :class:`SweepStudy`, while a worker waits
    at the end of the budget), and re-enqueued with the same parameters, up to ``SB3_SLGAIL_TRIAL_RETRIES``
    times (default 3; the retry's ``failed_trial`` system attribute names it).

    :param url: Optuna RDB URL (``postgresql://user:password@host/db``, ``sqlite:///study.db``, ...)
    """
    settings = {name: int(os.environ.get(name, default)) for name, default in HEARTBEAT_SETTINGS.items()}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)  # heartbeat_interval is "experimental"
        return optuna.storages.RDBStorage(
            url,
            heartbeat_interval=settings["SB3_SLGAIL_HEARTBEAT_INTERVAL"],
            grace_period=settings["SB3_SLGAIL_HEARTBEAT_GRACE_PERIOD"],
            heartbeat_stale_trial_callback=RetryStaleTrials(max_retry=settings["SB3_SLGAIL_TRIAL_RETRIES"]),
        )


class SweepStudy(optuna.Study):
    """An Optuna study whose ``optimize`` returns only when no trial of the sweep's budget can still be lost.

    With a trial budget (rl_zoo3's ``--max-total-trials``, counted over :data:`BUDGET_STATES`) the trial of a
    killed worker counts as running until its heartbeat's grace period is over. Survivors that fill the budget
    within that time would stop, and the trial would never be retried: the sweep would end one result short,
    with a trial ``RUNNING`` for ever. So once ``optimize`` is done, the worker stays while trials of other
    workers run, failing stale ones every heartbeat interval (:func:`optuna.storages.fail_stale_trials`); when
    it re-enqueued one and the budget has room, it runs ``optimize`` again, which takes the retry first. It
    leaves when no trial is running. On a storage without heartbeat, or without a budget, it is Optuna's study.

    :param study_name: name of an existing study in ``storage``
    :param storage: the study's storage (:func:`sweep_storage` for the heartbeat)
    :param sampler: as :class:`optuna.Study`
    :param pruner: as :class:`optuna.Study`
    :param budget: trials the whole sweep runs (``None``: no budget)
    :param verbose: print a line when the worker starts waiting for other workers' trials
    """

    def __init__(self, study_name: str, storage: Any, sampler: Optional[optuna.samplers.BaseSampler] = None,
                 pruner: Optional[optuna.pruners.BasePruner] = None, *, budget: Optional[int] = None,
                 verbose: bool = True):
        super().__init__(study_name=study_name, storage=storage, sampler=sampler, pruner=pruner)
        self.budget = budget
        self.verbose = verbose

    def optimize(self, func: Callable[[optuna.Trial], Any], *args: Any, **kwargs: Any) -> None:
        super().optimize(func, *args, **kwargs)
        while self._wait_for_other_workers():
            super().optimize(func, *args, **kwargs)

    def _room(self) -> int:
        return self.budget - len(self.get_trials(deepcopy=False, states=BUDGET_STATES))

    def _wait_for_other_workers(self) -> bool:
        """Wait while other workers' trials run; ``True`` as soon as this worker re-enqueued a dead one's
        trial and the budget has room for it, ``False`` when none is running."""
        storage = self._storage
        interval = storage.get_heartbeat_interval() if hasattr(storage, "get_heartbeat_interval") else None
        retry = storage.get_heartbeat_stale_trial_callback() if interval else None
        if self.budget is None or not isinstance(retry, RetryStaleTrials):
            return False
        told = False
        while running := self.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
            if self.verbose and not told:
                print(f"Waiting for {len(running)} running trial(s) of other workers (a dead worker's trial is "
                      "retried once its heartbeat is stale)", flush=True)
                told = True
            before = retry.enqueued
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
                optuna.storages.fail_stale_trials(self)
            if retry.enqueued > before and self._room() > 0:
                return True
            time.sleep(interval)
        return False
