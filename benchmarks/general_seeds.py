"""Issue 22's targets on the median of a configuration's training seeds, from their suite results.

    python benchmarks/general_seeds.py --label "general SAC" --output benchmarks/results/general/sac_exp_median \\
        --name checkpoint_300000 0=benchmarks/results/general/sac_exp_seed0/checkpoint_300000.json \\
        1=benchmarks/results/general/sac_exp_seed1/checkpoint_300000.json 2=...

Reads one generalisation-suite JSON per training seed (``benchmarks/general_curve.py`` or ``python -m
slgail_paper.evaluate --suite general`` wrote them), each given as ``SEED=PATH`` (or all as ``PATH``: seeds
0, 1, …), combines them with :func:`slgail_paper.general_suite.median_over_seeds` (per case, metric and
axis, the median over the seeds) and writes ``<name>.{json,md,png}`` with every seed, the median and computed torque; prints the
cells within target per agent.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

from slgail_paper.general_suite import cells_within_target, median_over_seeds, write_suite


def _load(path: Path) -> dict:
    try:
        return json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise SystemExit(f"no suite result at {path}") from None
    except json.JSONDecodeError as error:
        raise SystemExit(f"{path} is not a suite result (invalid JSON: {error})") from None


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("results", nargs="+", metavar="[SEED=]PATH", help="one suite JSON per training seed")
    parser.add_argument("--label", required=True, help="the configuration's name in the tables and figure")
    parser.add_argument("--output", type=Path, required=True)
    parser.add_argument("--name", default="median")
    args = parser.parse_args(argv)
    pairs = [item.split("=", 1) if "=" in item else [None, item] for item in args.results]
    named = [seed is not None for seed, _ in pairs]
    if any(named) and not all(named):
        raise SystemExit("give every result as SEED=PATH, or none")
    seeds = [seed for seed, _ in pairs] if all(named) else None
    try:
        combined = median_over_seeds([_load(Path(path)) for _, path in pairs], args.label, seeds)
    except (KeyError, TypeError) as error:
        raise SystemExit(f"a result is not a generalisation-suite JSON (missing {error})") from None
    except ValueError as error:
        raise SystemExit(str(error)) from None
    command = "python benchmarks/general_seeds.py " + shlex.join(argv if argv is not None else sys.argv[1:])
    paths = write_suite(combined, args.output, args.name, command=command)
    for label, entry in combined["agents"].items():
        within, cells = cells_within_target(entry)
        print(f"{label}: {within}/{cells} cells within target")
    print("wrote " + ", ".join(str(p) for p in paths))
    return combined


if __name__ == "__main__":
    main()
