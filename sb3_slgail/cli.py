"""How the command lines of this package fail: one line on stderr and a non-zero exit, or the traceback.

Every command (``train.py`` / ``sb3-slgail-train``, ``enjoy.py`` / ``sb3-slgail-enjoy``, and the paper
experiment's ``evaluate``, ``demonstrations``, ``replay`` and ``reproduce``) runs its work inside
:func:`one_line_errors`: an exception ends it with the line ``error: <message>`` on stderr and a non-zero
exit status. With ``--verbose`` (the experiment's commands) or the
environment variable ``SB3_SLGAIL_TRACEBACK=1`` (every command; ``train.py`` and ``enjoy.py`` keep
rl-zoo's own ``--verbose``, an integer for SB3's logging) the exception propagates with its traceback.
A bad option is one line too (:class:`OneLineArgumentParser`: ``error: <argparse's message> (see --help)``,
status 2, no usage block).
"""

from __future__ import annotations

import argparse
import os
import sys
from contextlib import contextmanager
from typing import Any, Iterator, NoReturn

__all__ = [
    "ARGPARSE_WITH_ONE_LINE_ERRORS", "OneLineArgumentParser", "TRACEBACK_VARIABLE", "one_line", "one_line_errors",
    "tracebacks_requested",
]

TRACEBACK_VARIABLE = "SB3_SLGAIL_TRACEBACK"
"""Environment variable: ``1`` shows the traceback of a failed command instead of its one-line message."""


def tracebacks_requested() -> bool:
    """Whether ``SB3_SLGAIL_TRACEBACK`` asks for tracebacks (set, and not ``0``/``false``/``no``/empty)."""
    return os.environ.get(TRACEBACK_VARIABLE, "").strip().lower() not in ("", "0", "false", "no")


def one_line(exc: BaseException) -> str:
    """``exc`` as one line: its message (prefixed with its type unless a ``ValueError``, an ``OSError`` or one
    of this package's errors, whose messages say what is wrong), the first line of a multi-line message with a
    hint to the rest."""
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    message = lines[0] if lines else ""
    if len(lines) > 1:
        message += f" [{len(lines) - 1} more lines: {TRACEBACK_VARIABLE}=1 shows them]"
    ours = type(exc).__module__.split(".")[0] == __name__.split(".")[0]
    if not message or not (ours or isinstance(exc, (ValueError, OSError))):
        message = f"{type(exc).__name__}: {message}" if message else type(exc).__name__
    return message


@contextmanager
def one_line_errors(verbose: bool = False, status: int | None = None) -> Iterator[None]:
    """Turn any exception of the block into ``error: <one line>`` on stderr and an exit; with ``verbose`` or
    ``SB3_SLGAIL_TRACEBACK=1``, let it propagate (traceback). ``SystemExit`` and ``KeyboardInterrupt`` pass.

    :param verbose: show the traceback instead
    :param status: ``None``: ``SystemExit("error: ...")`` (status 1, the message is the exit code as
        ``sys.exit(message)`` has it); a number: the line is written to stderr, then ``SystemExit(status)``
    """
    try:
        yield
    except Exception as exc:
        if verbose or tracebacks_requested():
            raise
        message = f"error: {one_line(exc)}"
        if status is None:
            raise SystemExit(message) from exc
        print(message, file=sys.stderr)
        raise SystemExit(status) from exc


class OneLineArgumentParser(argparse.ArgumentParser):
    """``argparse.ArgumentParser`` whose usage errors are one line, ``error: <message> (see <prog> --help)``,
    with argparse's status 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"error: {' '.join(message.split())} (see {self.prog} --help)\n")


class _ArgparseWithOneLineErrors:
    """Stands in for the ``argparse`` module of a command we do not own (rl-zoo's ``train``/``enjoy``):
    its ``ArgumentParser`` is :class:`OneLineArgumentParser`, everything else is argparse's."""

    ArgumentParser = OneLineArgumentParser

    def __getattr__(self, name: str) -> Any:
        return getattr(argparse, name)


ARGPARSE_WITH_ONE_LINE_ERRORS = _ArgparseWithOneLineErrors()
"""Put in place of a module's ``argparse`` (e.g. ``rl_zoo3.train.argparse``) for one-line option errors."""
