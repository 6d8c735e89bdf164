"""The pipeline's child processes: they die with the pipeline, and one stage never runs twice at once.

* :func:`die_with_parent` (Linux): the child asks the kernel for ``SIGKILL`` when the pipeline that
  started it dies (``prctl(PR_SET_PDEATHSIG)``), also when the pipeline is killed with ``SIGKILL`` and
  cannot stop its children itself.
* :class:`StageLock`: an exclusive ``flock`` on ``logs/<stage>.lock``, taken by the pipeline before it
  touches the stage's folder and then held by the stage's process alone (the descriptor is passed to it);
  the file holds that process's pid. A pipeline started again while a process of an earlier one still
  runs the stage (on a system without the parent-death signal, say) finds the lock held and refuses,
  naming the pid, instead of training into the same folder.
"""

from __future__ import annotations

import ctypes
import fcntl
import os
import signal
import subprocess
import sys
from pathlib import Path
from typing import Callable, Optional

__all__ = ["StageBusyError", "StageLock", "die_with_parent"]

_PR_SET_PDEATHSIG = 1


class StageBusyError(RuntimeError):
    """The stage's lock is held: a process (named by its pid) still runs it."""


def die_with_parent(parent_pid: int) -> Callable[[], None]:
    """A ``preexec_fn`` for ``subprocess.Popen``: the child gets ``SIGKILL`` when ``parent_pid`` dies (Linux;
    elsewhere nothing), and exits at once if the parent is already gone."""

    prctl = ctypes.CDLL(None, use_errno=True).prctl if sys.platform.startswith("linux") else None

    def preexec() -> None:
        if prctl is not None and prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) != 0:
            os._exit(125)
        if os.getppid() != parent_pid:  # the parent died before the signal was armed
            os._exit(125)

    return preexec


class StageLock:
    """The lock of one stage (see the module docstring).

    :param path: the lock file (created if missing; it is never removed, an unlocked file is free)
    """

    def __init__(self, path: Path):
        self.path = path
        self._fd: Optional[int] = None

    def acquire(self) -> None:
        """Take the lock.

        :raises StageBusyError: another process holds it (its pid, as the file records it, in the message)
        """
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            pid = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
            os.close(fd)
            raise StageBusyError(f"process {pid} still runs it (it holds {self.path}): wait for it to end or "
                                 f"kill it, then start the pipeline again") from None
        self._fd = fd

    def start(self, command: list[str], **popen_kwargs) -> subprocess.Popen:
        """Start ``command`` holding the lock (and dying with this process); the lock file gets its pid and
        this process lets go of the lock, which is released when the child ends."""
        assert self._fd is not None, "acquire() first"
        process = subprocess.Popen(command, pass_fds=(self._fd,), preexec_fn=die_with_parent(os.getpid()),
                                   **popen_kwargs)
        os.ftruncate(self._fd, 0)
        os.pwrite(self._fd, f"{process.pid}\n".encode(), 0)
        self.release()
        return process

    def release(self) -> None:
        """Close this process's descriptor (the lock is free unless a child holds it)."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None
