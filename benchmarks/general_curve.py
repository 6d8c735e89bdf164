"""The generalisation suite on the checkpoints of a training run: its learning curve.

    python benchmarks/general_curve.py logs/general/sac/PhantomOmniTracking-v0_1 --algo sac --every 50000 \\
        --output benchmarks/results/general/sac_seed0

For every ``--save-freq`` checkpoint ``rl_model_<N>_steps.zip`` of the run folder with N a multiple of
``--every``, or N one of ``--steps`` when given (and the final ``<env>.zip`` with ``--final``), that has no
result yet in ``--output``, runs
``slgail_paper.general_suite`` (the agent with its own checkpoint's VecNormalize statistics, and computed
torque) and writes ``checkpoint_<N>.{json,md,png}``; then rebuilds ``curve.{json,md,png}`` from every
result there: per checkpoint the training wall time (the checkpoint file's time minus the run's start in
``0.monitor.csv``; a resumed run restarts that clock in a new folder, so the folders of one training are given in
order and each adds the wall time at the checkpoint it was resumed from, :func:`resumed_offsets`, unless
``--wall-offset`` gives the offsets) and each family's mean AAE. Safe to run while the training goes on (a checkpoint's
model file appears only once it is whole).
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
import textwrap
import time
from pathlib import Path
from typing import Sequence

os.environ.setdefault("OMP_NUM_THREADS", "1")

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from sb3_slgail.checkpoints import Checkpoint  # noqa: E402
from slgail_paper.agents import load_agent  # noqa: E402
from slgail_paper.general_suite import (FAMILIES, TARGET_FLOOR, cells_within_target, evaluate_yardstick,  # noqa: E402
                                        learned_agent, run_suite, write_suite)

ENV = "PhantomOmniTracking-v0"


def run_start(run: Path) -> float | None:
    """The run's start (``t_start`` of its first monitor file), seconds since the epoch."""
    for monitor in sorted(run.glob("*.monitor.csv")):
        header = monitor.read_text().splitlines()[0]
        if header.startswith("#"):
            return float(json.loads(header[1:])["t_start"])
    return None


def checkpoint_steps(run: Path) -> list[tuple[int, Path]]:
    """The ``rl_model_<N>_steps.zip`` checkpoints of a run folder, as ``(N, model path)`` by N."""
    found = [Checkpoint.from_model_path(path) for path in run.glob("rl_model_*_steps.zip")]
    return sorted((c.num_timesteps, c.model) for c in found if c is not None and c.prefix == "rl_model")


def resumed_offsets(runs: Sequence[Path]) -> list[float]:
    """Seconds to add to each folder's wall times when ``runs`` are the folders of one training, resumed in order.

    Folder k + 1 was resumed from the last checkpoint of folder k before its own first one; its offset is folder
    k's offset plus the wall time at that checkpoint (its file time minus folder k's start). The first folder's
    offset is 0; a folder without a monitor start or without such a checkpoint passes its offset on unchanged.
    """
    offsets = [0.0]
    for earlier, later in zip(runs, runs[1:]):
        start, later_steps = run_start(earlier), checkpoint_steps(later)
        first = later_steps[0][0] if later_steps else float("inf")
        before = [path for steps, path in checkpoint_steps(earlier) if steps < first]
        gained = before[-1].stat().st_mtime - start if before and start is not None else 0.0
        offsets.append(offsets[-1] + gained)
    return offsets


def family_means(result: dict, label: str) -> dict[str, list[float]]:
    """Per family, the AAE per axis (m) averaged over its cases."""
    out = {}
    for family in FAMILIES:
        names = [c["name"] for c in result["cases"] if c["family"] == family]
        out[family] = np.mean([result["agents"][label]["cases"][n]["aae"]["mean"] for n in names], axis=0).tolist()
    return out


def curve_title(label: str, width: int = 75) -> str:
    """The curve figure's title, wrapped at ``width`` characters so that a long label stays inside the figure."""
    return textwrap.fill(f"{label} on the generalisation suite", width) + "\n(dashed: computed torque, dotted: 3 mm)"


def _mean_or_none(case: dict, metric: str) -> list[float] | None:
    """A suite case's mean of ``metric``, or ``None`` for a result saved before the metric existed."""
    return case[metric]["mean"] if metric in case else None


def curve(output: Path, label: str) -> dict:
    """``curve.{json,md,png}`` from every ``checkpoint_<N>.json`` in ``output`` (named ``label``, whatever
    label each checkpoint was evaluated under)."""
    results = [(json.loads(path.read_text()), path) for path in output.glob("checkpoint_*.json")]
    results.sort(key=lambda pair: pair[0]["checkpoint"]["steps"])
    points = []
    for result, path in results:
        try:
            evaluated = learned_agent(result)
        except ValueError as error:
            raise ValueError(f"{path}: {error}") from None
        agent = result["agents"][evaluated]
        protocol = agent["cases"]["protocol DFENV"]
        points.append({"steps": result["checkpoint"]["steps"], "wall_time_s": result["checkpoint"]["wall_time_s"],
                       "aae": family_means(result, evaluated), "within_target": list(cells_within_target(agent)),
                       "protocol_dfenv_aae": protocol["aae"]["mean"],
                       "protocol_denv_aae": agent["cases"]["protocol DENV"]["aae"]["mean"],
                       "protocol_dfenv_aat": protocol["aat"]["mean"],
                       "protocol_dfenv_torque_rate": _mean_or_none(protocol, "torque_rate")})
    if results:  # computed torque as the newest result has it (older ones may lack the torque rate)
        newest = results[-1][0]
        yard = family_means(newest, newest["yardstick"])
        yard_cases = newest["agents"][newest["yardstick"]]["cases"]
    payload = {"label": label, "points": points, "computed_torque_aae": yard if points else None}
    (output / "curve.json").write_text(json.dumps(payload, indent=1))
    fmt = lambda v: " / ".join(f"{x * 1e3:.1f}" for x in v)  # noqa: E731
    torque = lambda v: "–" if v is None else " / ".join(f"{x:.3f}" for x in v)  # noqa: E731
    lines = [f"# {label}: the generalisation suite per checkpoint", "",
             "AAE X / Y / Z in mm, mean over each family's cases (protocol: DFENV and DENV). Wall time: training "
             "time to the checkpoint. Cells: AAE cells (case × axis) within issue 22's target. Torque on the "
             "protocol, DFENV, joints 1 / 2 / 3 in N·m: AAT (Eq. 29) and the torque rate (mean |Δτ| per step; "
             "– where the result predates it).", "",
             "| steps | wall time (s) | protocol DFENV | protocol DENV | held-out references | figure-eight | speeds | "
             "held-out starts | cells within target | protocol AAT | protocol torque rate |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for p in points:
        wall = "–" if p["wall_time_s"] is None else f"{p['wall_time_s']:.0f}"
        lines.append(f"| {p['steps']} | {wall} | {fmt(p['protocol_dfenv_aae'])} | {fmt(p['protocol_denv_aae'])} | "
                     + " | ".join(fmt(p["aae"][f]) for f in FAMILIES[1:])
                     + f" | {p['within_target'][0]}/{p['within_target'][1]} | {torque(p['protocol_dfenv_aat'])} | "
                     f"{torque(p['protocol_dfenv_torque_rate'])} |")
    if points:
        dfenv = yard_cases["protocol DFENV"]
        lines.append(f"| computed torque | – | {fmt(dfenv['aae']['mean'])} | "
                     f"{fmt(yard_cases['protocol DENV']['aae']['mean'])} | " + " | ".join(fmt(yard[f]) for f in FAMILIES[1:])
                     + f" | | {torque(dfenv['aat']['mean'])} | {torque(_mean_or_none(dfenv, 'torque_rate'))} |")
    (output / "curve.md").write_text("\n".join(lines) + "\n")
    if points:
        fig, ax = plt.subplots(figsize=(6.5, 3.8), layout="constrained")
        steps = [p["steps"] / 1e3 for p in points]
        for i, family in enumerate(FAMILIES):
            c = f"C{i}"
            ax.plot(steps, [np.mean(p["aae"][family]) * 1e3 for p in points], "o-", color=c, label=family)
            ax.axhline(np.mean(yard[family]) * 1e3, color=c, ls="--", lw=0.8)
        ax.axhline(TARGET_FLOOR * 1e3, color="#999999", ls=":", lw=0.8)
        ax.set_yscale("log")
        ax.set_xlabel("training steps (thousands)")
        ax.set_ylabel("AAE, mean of X/Y/Z (mm)")
        ax.set_title(curve_title(label), fontsize=9)
        ax.grid(True, which="both", alpha=0.25)
        ax.legend(fontsize=7)
        fig.savefig(output / "curve.png", dpi=90)
        plt.close(fig)
    return payload


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run", type=Path, nargs="+", help="zoo run folder(s) of one training (a resumed run: both)")
    parser.add_argument("--algo", required=True)
    parser.add_argument("--label", default="general SAC")
    parser.add_argument("--every", type=int, default=50_000)
    parser.add_argument("--steps", type=int, nargs="+", default=None,
                        help="score exactly these checkpoints (step counts) instead of every --every")
    parser.add_argument("--final", action="store_true", help="also the run's final model (<env>.zip)")
    parser.add_argument("--wall-offset", type=float, nargs="*", default=None,
                        help="seconds to add to each run folder's wall times (default: each resumed folder's "
                             "earlier time, from the folder before it)")
    parser.add_argument("--output", type=Path, required=True)
    args = parser.parse_args(argv)
    import torch

    torch.set_num_threads(1)
    args.output.mkdir(parents=True, exist_ok=True)
    offsets = args.wall_offset if args.wall_offset else resumed_offsets(args.run)
    if len(offsets) != len(args.run):
        parser.error(f"--wall-offset needs one value per run folder ({len(args.run)}), got {len(offsets)}")
    yardstick = None  # computed torque's suite result: the same at every checkpoint, so evaluated once
    for run, offset in zip(args.run, offsets):
        start = run_start(run)
        found = [(steps, path) for steps, path in checkpoint_steps(run)
                 if (steps in args.steps if args.steps else steps % args.every == 0)]
        if args.final and (run / f"{ENV}.zip").exists():
            found.append((None, run / f"{ENV}.zip"))
        for steps, path in sorted(found, key=lambda f: (f[0] is None, f[0] or 0)):
            agent = None
            if steps is None:  # the final model: its step count is in the model
                agent = load_agent(f"{args.algo}:{path}", args.label)
                steps = int(agent.policy.num_timesteps)
            out_name = f"checkpoint_{steps}"
            if (args.output / f"{out_name}.json").exists():
                continue
            agent = agent or load_agent(f"{args.algo}:{path}", args.label)
            tick = time.time()
            if yardstick is None:
                yardstick = evaluate_yardstick()
            result = run_suite([agent], yardstick_cases=yardstick)
            wall = None if start is None else path.stat().st_mtime - start + offset
            result["checkpoint"] = {"steps": steps, "path": str(path), "wall_time_s": wall,
                                    "vecnormalize": str(agent.vec_normalize_path)}
            command = "python benchmarks/general_curve.py " + shlex.join(argv if argv is not None else sys.argv[1:])
            write_suite(result, args.output, out_name, command)
            print(f"{path}: {steps} steps, suite in {time.time() - tick:.0f} s", file=sys.stderr)
    payload = curve(args.output, args.label)
    print((args.output / "curve.md").read_text())
    del payload


if __name__ == "__main__":
    main()
