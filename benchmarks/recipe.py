"""The training-recipe sweep: zoo-config variants (``benchmarks/recipe_variants.yml``) trained with
``train.py``, scored on the paper's protocol as they train (:mod:`slgail_paper.sweep`).

    python benchmarks/recipe.py run --algo sac --variants vecnorm_exp_short vecnorm_negdist_short --seeds 0 1 2 --steps 50000
    python benchmarks/recipe.py run --algo slgail --variants vecnorm_negdist_short_pstart --seeds 0 \\
        --steps 60000 --eval-every 3000 --demonstrations demos/rsac_pstart
    python benchmarks/recipe.py report
    python benchmarks/recipe.py config sac vecnorm_negdist_short     # the zoo config a variant trains with
    python benchmarks/recipe.py export --algo sac --variants vecnorm_exp_short --seeds 1 --steps 50000
    python benchmarks/recipe.py export ... --checkpoint 40000    # a --save-freq checkpoint instead of the final model
    python benchmarks/recipe.py snapshot --algo recurrent_sac --variants exp_qflr --seeds 0 --to DIR   # resumable, no replay buffer

Results: one JSON per (algorithm, variant, seed) and ``summary.md`` / ``curves.png`` in
``benchmarks/results/recipe/``. Run folders (models, checkpoints, logs) under ``--logs`` (default
``$SB3_SLGAIL_RECIPE_LOGS`` or ``~/.cache/sb3_slgail/recipe``, outside the work tree): a sweep started
again skips finished runs and resumes interrupted ones from their newest checkpoint.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import yaml

os.environ.setdefault("OMP_NUM_THREADS", "1")

from slgail_paper.sweep import (  # noqa: E402
    SweepRun, export, load_variants, report, run_sweep, snapshot, sweep_settings, variant_config, write_record)

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results" / "recipe"
VARIANTS = HERE / "recipe_variants.yml"
LOGS = Path(os.environ.get("SB3_SLGAIL_RECIPE_LOGS", Path.home() / ".cache" / "sb3_slgail" / "recipe"))
REPORT_COMMAND = "`python benchmarks/recipe.py run ...` then `python benchmarks/recipe.py report`"


def _runs(args: argparse.Namespace, variants: dict) -> list[SweepRun]:
    known = variants.get(args.algo, {})
    unknown = [v for v in args.variants if v not in known]
    if unknown:
        raise SystemExit(f"unknown variant(s) {unknown} of {args.algo}; known: {sorted(known)}")
    params = list(getattr(args, "params", None) or [])
    return [SweepRun(args.algo, variant, seed, args.logs, tag=args.tag, params=params)
            for seed in args.seeds for variant in args.variants]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--variants-file", type=Path, default=VARIANTS)
    parser.add_argument("--results", type=Path, default=RESULTS)
    parser.add_argument("--title", default="Training-recipe ablation", help="heading of the results' summary.md")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="train variants (skips finished runs, resumes interrupted ones)")
    exp = sub.add_parser("export", help="copy finished agents into the zoo layout (trained-agents/)")
    collect = sub.add_parser("collect", help="write the records of runs from their folders as they are (no training)")
    snap = sub.add_parser("snapshot", help="copy what resumes runs (newest checkpoint, no replay buffer) to --to")
    for p in (run, exp, collect, snap):
        p.add_argument("--algo", default="sac")
        p.add_argument("--variants", nargs="+", required=True)
        p.add_argument("--seeds", nargs="+", type=int, default=[0])
        p.add_argument("--steps", type=int, default=100_000)
        p.add_argument("--tag", default="", help="suffix of the algorithm's name in results (e.g. _ct: demonstrations "
                                                 "of computed torque); needed with --params")
        p.add_argument("--logs", type=Path, default=LOGS)
    for p in (run, collect):
        p.add_argument("--eval-every", type=int, default=10_000, help="protocol evaluation and checkpoint interval (env steps)")
        p.add_argument("--demonstrations", default=None, help="demonstration folder (GAIL algorithms; a "
                                                         "BehaviorCloningCallback naming none)")
    run.add_argument("--params", nargs="+", default=None, metavar="KEY:VALUE",
                     help="train.py -params overriding the variant's hyperparameters, e.g. gradient_penalty:0 (needs --tag)")
    run.add_argument("--jobs", type=int, default=1)
    exp.add_argument("--to", type=Path, default=HERE.parent / "trained-agents")
    exp.add_argument("--checkpoint", type=int, default=None, metavar="N",
                     help="export the run's checkpoint at N steps instead of its final model")
    snap.add_argument("--to", type=Path, required=True, help="snapshot folder; copy <to>/<run> back into --logs to resume")
    show = sub.add_parser("config", help="print the zoo config a variant trains with")
    show.add_argument("algo")
    show.add_argument("variant")
    show.add_argument("--eval-every", type=int, default=10_000)
    sub.add_parser("list", help="list the variants")
    sub.add_parser("report", help="aggregate results into summary.md and curves.png")
    args = parser.parse_args(argv)

    if args.command == "report":
        print(report(args.results, args.title, command=REPORT_COMMAND))
        return
    try:
        variants = load_variants(args.variants_file)
    except (OSError, ValueError) as exc:
        raise SystemExit(str(exc)) from None
    if args.command == "list":
        for algo, entries in variants.items():
            for name, changes in entries.items():
                print(f"{algo} {name} {changes}")
        return
    if args.command == "config":
        try:
            entry = variant_config(args.algo, args.variant, variants, args.eval_every)
        except ValueError as exc:
            raise SystemExit(str(exc)) from None
        print(yaml.safe_dump({"PhantomOmniTracking-v0": entry}, sort_keys=False), end="")
        return
    if args.command == "export":
        for r in _runs(args, variants):
            try:
                print(f"exported {r.name} to {export(r, args.to, args.steps, args.results, args.checkpoint)}")
            except ValueError as exc:
                raise SystemExit(str(exc)) from None
        return
    if args.command == "snapshot":
        for r in _runs(args, variants):
            try:
                copied = snapshot(r, args.to)
            except ValueError as exc:
                raise SystemExit(str(exc)) from None
            latest = r.latest_checkpoint()
            print(f"{r.name}: " + (f"checkpoint at step {copied.num_timesteps} copied to {args.to / r.name}" if copied
                                   else f"{args.to / r.name} already holds step {latest.num_timesteps}"))
        return
    if args.command == "collect":
        demonstrations = None if args.demonstrations is None else str(Path(args.demonstrations).resolve())
        for r in _runs(args, variants):
            rec = write_record(*sweep_settings(r, variants, args.eval_every, demonstrations), args.steps,
                               args.eval_every, args.results, demonstrations)
            print(f"{r.name}: {len(rec['curve'])} evaluations, last at step "
                  f"{rec['curve'][-1]['step'] if rec['curve'] else '-'}, complete: {rec['complete']}")
        print(report(args.results, args.title, command=REPORT_COMMAND))
        return
    if args.params and not args.tag:
        raise SystemExit("--params changes the variant: give the runs a --tag to keep their results apart")
    try:
        run_sweep(_runs(args, variants), variants, args.steps, args.eval_every, args.results,
                  demonstrations=args.demonstrations, jobs=args.jobs)
    except (ValueError, RuntimeError) as exc:
        raise SystemExit(str(exc)) from None
    print(report(args.results, args.title, command=REPORT_COMMAND))


if __name__ == "__main__":
    main(sys.argv[1:])
