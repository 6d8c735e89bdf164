"""Distributed sweeps on a real PostgreSQL server: ``train.py --optimize --storage postgresql://...`` workers
on one study, one of them SIGKILLed in the middle of a trial.

The server is Debian's PostgreSQL (``apt-get install -y postgresql`` when it is missing and we are root),
started on 127.0.0.1 from a scratch data directory (``initdb`` / ``pg_ctl``, as the ``postgres`` user when
we are root) and stopped afterwards. The test is skipped, with the reason, only where no server can be had.
"""

from __future__ import annotations

import glob
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Dict, Iterator, List, Optional

import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent
WORKERS = 3
BUDGET = 10
"""Trials the study runs in all (``--max-total-trials``), the killed one's retry included. The killed trial counts
as running until its heartbeat is stale: survivors that fill the budget before then wait for it and run its retry
(sb3_slgail.sweeps.SweepStudy), so the outcome does not depend on how fast the trials are."""
SAMPLED = {"one_minus_gamma", "batch_size_pow", "learning_rate", "train_freq", "tau", "net_arch"}
"""What rl_zoo3's SAC sampler suggests: a trial that has all of them is building or training its model."""
HEARTBEAT = {"SB3_SLGAIL_HEARTBEAT_INTERVAL": "1", "SB3_SLGAIL_HEARTBEAT_GRACE_PERIOD": "5", "SB3_SLGAIL_TRIAL_RETRIES": "1"}
TIMEOUT = 600
"""Seconds to wait for the kill point, and again for the workers to finish: hang guards (about 80 s in all
on an idle machine, several times that on a loaded one)."""


def _postgres_bin() -> Optional[Path]:
    """The folder of ``initdb`` / ``pg_ctl``: on PATH, else Debian's newest ``/usr/lib/postgresql/<v>/bin``."""
    on_path = shutil.which("initdb")
    if on_path and shutil.which("pg_ctl"):
        return Path(os.path.realpath(on_path)).parent
    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"), key=lambda p: int(Path(p).parent.parent.name))
    return Path(found[-1]).parent if found else None


def _install_postgres() -> Optional[Path]:
    """Debian's ``postgresql`` package, installed if missing (root only); ``None`` with no way to get it."""
    found = _postgres_bin()
    if found is not None or os.geteuid() != 0 or shutil.which("apt-get") is None:
        return found
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    for command in (["apt-get", "install", "-y", "-q", "postgresql"], ["apt-get", "update", "-q"],
                    ["apt-get", "install", "-y", "-q", "postgresql"]):
        subprocess.run(command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=600)
        found = _postgres_bin()
        if found is not None:
            return found
    return None


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def postgres_url() -> Iterator[str]:
    """A scratch PostgreSQL server on 127.0.0.1 with an empty database ``sweeps``; its URL."""
    bindir = _install_postgres()
    if bindir is None:
        pytest.skip("PostgreSQL is not installed and cannot be installed here (needs root and apt-get)")
    as_postgres: List[str] = []
    base = Path(tempfile.mkdtemp(prefix="sb3-slgail-pg-"))
    if os.geteuid() == 0:  # initdb refuses to run as root
        shutil.chown(base, "postgres")
        as_postgres = ["runuser", "-u", "postgres", "--"]
    data, port = base / "data", _free_port()
    subprocess.run([*as_postgres, str(bindir / "initdb"), "-D", str(data), "-U", "postgres", "-A", "trust",
                    "-E", "UTF8", "--no-sync"], check=True, capture_output=True, timeout=120)
    options = f"-c listen_addresses=127.0.0.1 -p {port} -c unix_socket_directories={base} -c fsync=off"
    pg_ctl = [*as_postgres, str(bindir / "pg_ctl"), "-D", str(data)]
    subprocess.run([*pg_ctl, "-l", str(base / "server.log"), "-o", options, "-w", "-t", "60", "start"],
                   check=True, capture_output=True, timeout=90)
    try:
        subprocess.run([str(bindir / "createdb"), "-h", "127.0.0.1", "-p", str(port), "-U", "postgres", "sweeps"],
                       check=True, capture_output=True, timeout=60)
        yield f"postgresql://postgres@127.0.0.1:{port}/sweeps"
    finally:
        subprocess.run([*pg_ctl, "-m", "immediate", "stop"], capture_output=True, timeout=60)
        shutil.rmtree(base, ignore_errors=True)


def _worker(url: str, index: int, tmp: Path) -> subprocess.Popen:
    command = [
        sys.executable, str(ROOT / "train.py"), "--algo", "sac", "--env", "Pendulum-v1", "-conf", str(tmp / "sac.yml"),
        "-optimize", "--storage", url, "--study-name", "pg", "--max-total-trials", str(BUDGET), "--n-trials", str(BUDGET),
        "--sampler", "random", "--pruner", "none", "--n-evaluations", "1", "--eval-episodes", "1", "--no-optim-plots",
        "--num-threads", "1", "--seed", str(index), "-f", str(tmp / f"logs{index}"),
    ]
    env = {**os.environ, "OMP_NUM_THREADS": "1", **HEARTBEAT}
    with open(tmp / f"worker{index}.log", "w") as log:  # a file, not a pipe nobody reads while we wait
        return subprocess.Popen(command, cwd=tmp, env=env, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT)


def _finished_trials(log: str) -> List[int]:
    """Trial numbers a worker's Optuna log reports finished with a value."""
    return [int(n) for n in re.findall(r"Trial (\d+) finished with value", log)]


def test_sweep_survives_a_worker_killed_mid_trial(postgres_url: str, tmp_path: Path) -> None:
    import optuna
    from optuna.trial import TrialState

    # Trials of a few seconds: 300 steps of SAC, 50 of them learning, one evaluation episode.
    (tmp_path / "sac.yml").write_text(yaml.safe_dump(
        {"Pendulum-v1": {"n_timesteps": 300, "policy": "MlpPolicy", "learning_starts": 250, "buffer_size": 1000}}
    ))
    workers = [_worker(postgres_url, index, tmp_path) for index in range(WORKERS)]
    victim, logs = workers[0], {}
    try:
        # Kill point: the first trial the victim is running with all its parameters, as the database shows it.
        storage = optuna.storages.RDBStorage(postgres_url)
        victim_id, killed_number, deadline = f"{socket.gethostname()}:{victim.pid}", None, time.time() + TIMEOUT
        while killed_number is None:
            assert time.time() < deadline and victim.poll() is None, "the victim never started a trial"
            try:
                running = optuna.load_study(study_name="pg", storage=storage).get_trials(states=(TrialState.RUNNING,))
            except KeyError:  # the study does not exist yet
                running = []
            killed_number = next((t.number for t in running
                                  if t.user_attrs.get("worker") == victim_id and set(t.params) == SAMPLED), None)
            time.sleep(0.05)
        victim.send_signal(signal.SIGKILL)
        deadline = time.time() + TIMEOUT
        for index, worker in enumerate(workers):
            worker.wait(timeout=max(deadline - time.time(), 1))
            logs[index] = (tmp_path / f"worker{index}.log").read_text()
    finally:
        for worker in workers:
            if worker.poll() is None:
                worker.kill()
    survivors_ok = [workers[i].returncode == 0 for i in range(1, WORKERS)]
    assert all(survivors_ok), "\n\n".join(logs[i][-3000:] for i in range(1, WORKERS))
    assert victim.returncode == -signal.SIGKILL

    trials = optuna.load_study(study_name="pg", storage=postgres_url).get_trials()
    by_state: Dict[TrialState, List[optuna.trial.FrozenTrial]] = {}
    for trial in trials:
        by_state.setdefault(trial.state, []).append(trial)
    complete = {t.number for t in by_state.get(TrialState.COMPLETE, [])}
    killed = next(t for t in trials if t.number == killed_number)
    retries = [t for t in trials if t.system_attrs.get("failed_trial") == killed_number]
    reported: List[int] = [n for log in logs.values() for n in _finished_trials(log)]
    summary = (f"{len(trials)} trials: {len(complete)} complete, {len(by_state.get(TrialState.FAIL, []))} failed "
               f"(killed: #{killed_number}), {len(retries)} retried as #{[t.number for t in retries]}; "
               f"finished per worker: {[_finished_trials(logs[i]) for i in range(WORKERS)]}")
    print(summary)

    assert killed.state == TrialState.FAIL, summary  # Optuna's heartbeat: its worker stopped beating
    assert len(retries) == 1 and retries[0].state == TrialState.COMPLETE, summary
    assert retries[0].params == killed.params, summary
    assert retries[0].user_attrs["worker"] != victim_id, summary
    # No completed trial lost or duplicated: each finished once, in one worker, and is COMPLETE in the study.
    assert len(reported) == len(set(reported)), summary
    assert set(reported) == complete, summary
    assert set(by_state) <= {TrialState.COMPLETE, TrialState.FAIL}, summary
    assert len(by_state[TrialState.FAIL]) == 1, summary
    # The budget is met: MaxTrialsCallback may start one trial more when two workers finish at once.
    assert BUDGET <= len(complete) <= BUDGET + WORKERS - 2, summary
