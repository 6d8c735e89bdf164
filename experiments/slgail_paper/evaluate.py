"""Evaluate policies on the paper's protocol and print Tables 2–4 beside the paper's numbers.

    python -m slgail_paper.evaluate --agent computed_torque --seeds 0 1 2 --output results/yardstick
    python -m slgail_paper.evaluate --agent SAC=sac:logs/sac/PhantomOmniTracking-v0_1 --agent computed_torque
    python -m slgail_paper.evaluate --suite general --agent SAC=sac:logs/sac/PhantomOmniTracking-v0_1 --output results/general

Each ``--agent`` is ``[LABEL=]SPEC`` with SPEC as in :mod:`slgail_paper.agents` (``computed_torque``,
``ALGO:ZIP`` or ``ALGO:ZOO_RUN_FOLDER``). Writes ``results.json`` and ``tables.md`` to ``--output``.

``--suite general`` runs the generalisation suite instead (:mod:`slgail_paper.general_suite`: the
protocol in DFENV and DENV, the held-out references, the figure-eight, the paper circle at 0.5× and 2×
speed, the held-out starts; computed torque always included, every metric also as its ratio to
computed torque's) and writes ``<--name>.json``, ``.md`` and ``.png`` (default ``general_suite``) to
``--output``; ``--seeds`` are then the DENV episodes' seeds.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shlex
import sys
import time
from pathlib import Path
from typing import Any

from sb3_slgail.cli import OneLineArgumentParser, one_line_errors
from slgail_paper import general_suite
from slgail_paper.agents import load_agent
from slgail_paper.evaluation import PROTOCOL_INITIAL_THETA, evaluate_tracking, geometric_floor
from slgail_paper.tables import all_tables

os.environ.setdefault("OMP_NUM_THREADS", "1")


def parse_agent(text: str) -> tuple[str | None, str]:
    """``LABEL=SPEC`` → (LABEL, SPEC); a bare SPEC has no label."""
    if "=" in text:
        label, spec = text.split("=", 1)
        if not label:
            raise ValueError(f"empty label in agent {text!r}")
        return label, spec
    return None, text


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = OneLineArgumentParser(prog="python -m slgail_paper.evaluate", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--agent", action="append", default=[], help="[LABEL=]SPEC; repeatable")
    parser.add_argument("--controller", choices=["computed_torque"], help="shorthand for --agent computed_torque")
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    parser.add_argument("--envs", nargs="+", default=["DFENV", "DENV"], choices=["DFENV", "DENV"])
    parser.add_argument("--env-kwargs", type=json.loads, default=None,
                        help="JSON env options the agents were trained with (e.g. '{\"reward\": \"exp\"}')")
    parser.add_argument("--initial-theta", nargs=3, type=float, default=None, metavar=("TH1", "TH2", "TH3"),
                        help="start joint angles (rad) instead of our reading 0.3 0.3 0.8 of the paper's θ(0) "
                             "(a sign may have been lost in print; see benchmarks/initial_state_readings.py)")
    parser.add_argument("--stochastic", action="store_true", help="sample actions instead of the deterministic policy")
    parser.add_argument("--best", action="store_true", help="use best_model.zip of zoo run folders")
    parser.add_argument("--output", type=Path, default=None, help="folder for results.json and tables.md")
    parser.add_argument("--suite", choices=["protocol", "general"], default="protocol",
                        help="protocol: the paper's Tables 2-4 (default); general: the generalisation suite")
    parser.add_argument("--name", default="general_suite", help="file stem of the general suite's json/md/png")
    parser.add_argument("--verbose", action="store_true",
                        help="on an error, the traceback instead of one line (also: SB3_SLGAIL_TRACEBACK=1)")
    args = parser.parse_args(argv)
    with one_line_errors(args.verbose, status=2):
        return _evaluate(parser, args, argv)


def _evaluate(parser: argparse.ArgumentParser, args: argparse.Namespace, argv: list[str] | None) -> dict[str, Any]:
    if args.suite == "general" and (args.initial_theta is not None or args.envs != ["DFENV", "DENV"]):
        parser.error("--initial-theta and --envs are the protocol suite's; the general suite has its own cases")

    import torch

    torch.set_num_threads(1)

    specs = [parse_agent(a) for a in args.agent] + ([(None, args.controller)] if args.controller else [])
    if not specs:
        parser.error("give at least one --agent (or --controller computed_torque)")
    agents = [load_agent(spec, label) for label, spec in specs]
    labels = [a.label for a in agents]
    if len(set(labels)) != len(labels):
        parser.exit(2, f"error: agent labels must be unique, got {labels}; name them with LABEL=SPEC\n")

    command = "python -m slgail_paper.evaluate " + shlex.join(argv if argv is not None else sys.argv[1:])
    if args.suite == "general":
        start = time.time()
        suite = general_suite.run_suite(agents, general_suite.general_cases(denv_seeds=args.seeds),
                                        deterministic=not args.stochastic, env_kwargs=args.env_kwargs)
        suite["wall_time_s"] = round(time.time() - start, 1)
        print(general_suite.suite_table(suite, command))
        print(f"evaluated {len(suite['agents'])} agents on {len(suite['cases'])} cases in {suite['wall_time_s']:.1f} s",
              file=sys.stderr)
        if args.output is not None:
            paths = general_suite.write_suite(suite, args.output, args.name, command)
            print("wrote " + ", ".join(map(str, paths)), file=sys.stderr)
        return suite

    results: dict[str, Any] = {}
    for agent in agents:
        start = time.time()
        env_kwargs = {**agent.env_kwargs, **(args.env_kwargs or {})}
        results[agent.label] = evaluate_tracking(agent.policy, args.seeds, args.envs, env_kwargs,
                                                 agent.vec_normalize_path, deterministic=not args.stochastic,
                                                 initial_theta=args.initial_theta)
        results[agent.label]["source"] = agent.source
        print(f"evaluated {agent.label} in {time.time() - start:.1f} s", file=sys.stderr)
    floor = geometric_floor()
    tables = all_tables(results, floor)
    if args.initial_theta is not None:
        tables = (f"Start θ(0) = ({', '.join(f'{v:g}' for v in args.initial_theta)}) rad, not our reading (0.3, 0.3, 0.8); "
                  "the geometric floor does not depend on it.\n\n" + tables)
    print(tables)
    if args.output is not None:
        args.output.mkdir(parents=True, exist_ok=True)
        payload = {
            "agents": results,
            "geometric_floor": floor.as_dict(),
            "seeds": args.seeds,
            "initial_theta": list(args.initial_theta or PROTOCOL_INITIAL_THETA),
            "command": command,
            "python": platform.python_version(),
        }
        (args.output / "results.json").write_text(json.dumps(payload, indent=1))
        (args.output / "tables.md").write_text(tables)
        print(f"wrote {args.output / 'results.json'} and {args.output / 'tables.md'}", file=sys.stderr)
    return results


if __name__ == "__main__":
    main()
