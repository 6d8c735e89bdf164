"""Command line of :mod:`slgail_paper.reproduce`."""

from __future__ import annotations

import argparse
import os
import shlex
import sys
import time
from pathlib import Path
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")

from slgail_paper.reproduce import __doc__ as DOC  # noqa: E402
from slgail_paper.reproduce.budgets import ALGORITHMS, BUDGETS  # noqa: E402
from sb3_slgail.cli import OneLineArgumentParser, one_line_errors  # noqa: E402
from slgail_paper.reproduce.pipeline import StageError, plan, run_stages, stage_wall_times  # noqa: E402
from slgail_paper.reproduce.report import (  # noqa: E402
    evaluate_agents, evaluate_suite, git_state, pipeline_agents, shipped_agents, write_report)

SHIPPED = Path("trained-agents")
"""Where the shipped agents are looked for by default: ``trained-agents/`` of the current folder (the repository
root, as ``make reproduce`` runs it). The wheel does not carry them (23 MB); ``--agents PATH`` names another."""


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineArgumentParser(prog="python -m slgail_paper.reproduce", description=DOC,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--train", action="store_true", help="train every stage from scratch instead of "
                        "evaluating the shipped agents")
    parser.add_argument("--budget", choices=sorted(BUDGETS), default="default", help="step counts of --train")
    parser.add_argument("--seeds", type=int, default=1, help="training seeds 0..N-1 (--train)")
    parser.add_argument("--jobs", type=int, default=2, help="trainings run at once (one core each)")
    parser.add_argument("--algorithms", nargs="+", choices=ALGORITHMS, default=list(ALGORITHMS))
    parser.add_argument("--agents", type=Path, default=SHIPPED, help="folder of shipped agents in the zoo layout "
                        "(default: ./trained-agents, the repository's; the installed package does not include them)")
    parser.add_argument("--eval-seeds", type=int, nargs="+", default=None,
                        help="seeds of the protocol evaluation (default: the budget's; 0 1 2 for shipped agents)")
    parser.add_argument("--output", "-o", type=Path, default=None,
                        help="run folder (default: results/shipped, or results/<budget> with --train)")
    parser.add_argument("--no-rerun", action="store_true", help="skip the Rerun recording")
    parser.add_argument("--no-suite", action="store_true", help="skip the generalisation suite (other references, "
                        "speeds and starts; about 20 s per agent)")
    parser.add_argument("--verbose", action="store_true",
                        help="on an error, the traceback instead of one line (also: SB3_SLGAIL_TRACEBACK=1)")
    return parser


def main(argv: list[str] | None = None) -> None:
    """The ``sb3-slgail-reproduce`` / ``python -m slgail_paper.reproduce`` command: :func:`run`, whose summary
    (verdicts, the report's path) is printed; returns nothing, so the console script exits with status 0."""
    run(argv)


def run(argv: list[str] | None = None) -> dict[str, Any]:
    """Run the command line ``argv`` (default: ``sys.argv[1:]``); the results written to ``results.json``.

    :raises SystemExit: with a one-line message on a bad option, a failed stage or, evaluating shipped agents,
        none under ``--agents``
    """
    args = build_parser().parse_args(argv)
    with one_line_errors(args.verbose):
        return _run(args, argv)


def _run(args: argparse.Namespace, argv: list[str] | None) -> dict[str, Any]:
    import torch

    torch.set_num_threads(1)

    command = "python -m slgail_paper.reproduce " + " ".join(shlex.quote(a) for a in (sys.argv[1:] if argv is None else argv))
    started = time.time()
    git = git_state()  # the code and agents this run reads; edits made while it runs are not theirs
    budget = BUDGETS[args.budget] if args.train else None
    out = args.output or Path("results") / (args.budget if args.train else "shipped")
    if args.jobs < 1 or args.seeds < 1:
        sys.exit("error: --jobs and --seeds must be at least 1")
    walls: dict[str, float] = {}
    if args.train:
        seeds = list(range(args.seeds))
        eval_seeds = args.eval_seeds or list(budget.eval_seeds)
        print(f"[reproduce] budget {budget.name} ({budget.description}); seeds {seeds}; run folder {out}", flush=True)
        try:
            stages = plan(out, budget, seeds, args.algorithms)
            run_stages(stages, out, jobs=args.jobs, echo=lambda m: print(m, flush=True))
            walls = stage_wall_times(out)
        except (StageError, ValueError) as exc:
            sys.exit(f"error: {exc}")
        agents = pipeline_agents(out, seeds, args.algorithms)
    else:
        try:
            agents = shipped_agents(args.agents, args.algorithms)
        except ValueError as exc:
            sys.exit(f"error: {exc}")
        if not agents:
            sys.exit(f"error: no shipped agents under {args.agents.resolve()} (expected <algo>/"
                     f"PhantomOmniTracking-v0_<n>/PhantomOmniTracking-v0.zip); they are in the repository's "
                     f"trained-agents/, not in the installed package: run from the repository root, pass --agents "
                     f"PATH, or train them with --train")
        seeds = sorted({a.seed for a in agents})
        eval_seeds = args.eval_seeds or [0, 1, 2]
        print(f"[reproduce] evaluating {len(agents)} shipped agents from {args.agents}; run folder {out}", flush=True)
    try:
        evaluation = evaluate_agents(agents, eval_seeds, echo=lambda m: print(m, flush=True))
        suite = None if args.no_suite else evaluate_suite(agents, None if budget is None else budget.suite_steps,
                                                          echo=lambda m: print(m, flush=True))
    except ValueError as exc:
        sys.exit(f"error: {exc}")
    results = write_report(out, evaluation, agents, mode="trained here" if args.train else "shipped agents",
                           budget=budget, seeds=seeds, eval_seeds=eval_seeds, stage_walls=walls, command=command,
                           rerun=not args.no_rerun, suite=suite, git=git, echo=lambda m: print(m, flush=True))
    print(f"[reproduce] done in {time.time() - started:.0f} s; verdicts:", flush=True)
    for text in results["verdicts"].values():
        print("  " + text, flush=True)
    print(f"[reproduce] report: {out / 'report.md'} (results.json beside it)", flush=True)
    return results
