"""Time to quality: env steps and seconds of training until the paper-protocol DFENV AAE first falls below a
threshold (default 5 mm) on every axis, per (algorithm, variant, seed) of the sweep records.

    python benchmarks/time_to_quality.py                       # benchmarks/results/recipe/ -> results/time_to_quality.*
    python benchmarks/time_to_quality.py --results benchmarks/results/general/sweep --threshold-mm 10

How the two clocks are read: ``METHOD`` below (also printed at the head of the table).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any, Optional, Sequence

import numpy as np

HERE = Path(__file__).resolve().parent
METHOD = ("Two clocks, because the recorded wall times were measured on a machine shared with other jobs at varying "
          "load: the run's own training wall time to that evaluation (*recorded wall s*), and the steps to quality "
          "divided by the algorithm's env steps/s measured side by side in the training-speed benchmark (*s at "
          "benchmark speed*, load-independent up to that benchmark's own noise). The resolution is the records' "
          "evaluation interval; a run that never got there shows its trained steps (>N). A GAIL run's time "
          "excludes its expert's training and the demonstrations.")
SPEED_LABELS = {"sac": "SB3 SAC", "recurrent_sac": "RecurrentSAC", "sac_gail": "SACGAIL", "slgail": "SLGAIL"}
"""The training-speed benchmark's label of each zoo algorithm (a record's ``algo`` may carry a tag suffix)."""


def speed_label(algo: str) -> Optional[str]:
    """The benchmark label of a record's algorithm (``slgail_rsac_gp10`` -> ``SLGAIL``), longest name first."""
    for name in sorted(SPEED_LABELS, key=len, reverse=True):
        if algo == name or algo.startswith(name + "_"):
            return SPEED_LABELS[name]
    return None


def steps_to_quality(curve: Sequence[dict[str, Any]], threshold: float) -> Optional[dict[str, Any]]:
    """The first curve point whose AAE is below ``threshold`` (m) on every axis, or ``None``."""
    return next((p for p in curve if all(v < threshold for v in p["aae"])), None)


def analyse(records: Sequence[dict[str, Any]], threshold: float, rates: dict[str, float]) -> list[dict[str, Any]]:
    """One row per (algo, config): per-seed steps / recorded wall s / seconds at benchmark speed, and their medians
    over the seeds that reached the threshold."""
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for record in records:
        groups.setdefault((record["algo"], record["config"]), []).append(record)
    rows = []
    for (algo, config), runs in sorted(groups.items()):
        label = speed_label(algo)
        rate = rates.get(label) if label else None
        seeds = []
        for run in sorted(runs, key=lambda r: r["seed"]):
            hit = steps_to_quality(run["curve"], threshold)
            last = run["curve"][-1]["step"] if run["curve"] else 0
            seeds.append({"seed": run["seed"], "trained": last, "steps": None if hit is None else hit["step"],
                          "wall_s": None if hit is None else hit["wall_time"],
                          "benchmark_s": None if hit is None or rate is None else hit["step"] / rate})
        reached = [s for s in seeds if s["steps"] is not None]
        median = (lambda key: float(np.median([s[key] for s in reached])) if reached and all(s[key] is not None for s in reached)
                  else None)
        rows.append({"algo": algo, "config": config, "speed_label": label, "env_steps_per_s": rate, "seeds": seeds,
                     "reached": len(reached), "median_steps": median("steps"), "median_wall_s": median("wall_s"),
                     "median_benchmark_s": median("benchmark_s")})
    return rows


def _fmt(value: Optional[float], spec: str = ".0f") -> str:
    return "–" if value is None else format(value, spec)


def markdown(rows: Sequence[dict[str, Any]], threshold_mm: float, command: str, speed_source: str) -> str:
    lines = [f"# Time to quality: DFENV AAE below {threshold_mm:g} mm on every axis", "", f"Command: `{command}`", "",
             METHOD, "",
             f"Env steps/s: `{speed_source}` (plant recipes, median of rounds).", "",
             "| algo | config | seeds reaching it | steps to quality, median (per seed) | recorded wall s, median | "
             "s at benchmark speed, median | env steps/s |",
             "|---|---|---|---|---|---|---|"]
    for row in rows:
        per_seed = ", ".join(f"{s['seed']}: {_fmt(s['steps'])}" + ("" if s["steps"] is not None else f" (>{s['trained']})")
                             for s in row["seeds"])
        lines.append(f"| {row['algo']} | {row['config']} | {row['reached']}/{len(row['seeds'])} | "
                     f"{_fmt(row['median_steps'])} ({per_seed}) | {_fmt(row['median_wall_s'])} | "
                     f"{_fmt(row['median_benchmark_s'])} | {_fmt(row['env_steps_per_s'], '.1f')} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--results", type=Path, default=HERE / "results" / "recipe", help="folder of sweep records")
    parser.add_argument("--threshold-mm", type=float, default=5.0)
    parser.add_argument("--speed", type=Path, default=HERE / "results" / "training_speed.json")
    parser.add_argument("--output", type=Path, default=HERE / "results" / "time_to_quality")
    args = parser.parse_args(argv)
    records = [json.loads(p.read_text()) for p in sorted(args.results.glob("*__*__seed*.json"))]
    if not records:
        raise SystemExit(f"no sweep records (*__*__seed*.json) in {args.results}")
    speed = json.loads(args.speed.read_text())
    rates = {label: entry["median"] for label, entry in speed["summary"]["plant"].items()}
    rows = analyse(records, args.threshold_mm * 1e-3, rates)
    command = "python benchmarks/time_to_quality.py" + ("" if argv is None else " " + " ".join(argv))
    text = markdown(rows, args.threshold_mm, command, str(args.speed.relative_to(HERE.parent) if args.speed.is_relative_to(HERE.parent) else args.speed))
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.with_suffix(".md").write_text(text)
    args.output.with_suffix(".json").write_text(json.dumps({"threshold_mm": args.threshold_mm, "rows": rows}, indent=1))
    print(text)


if __name__ == "__main__":
    main()
