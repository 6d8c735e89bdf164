"""Issue 22's targets, checked on the shipped general agents: one table of pass / fail per agent and target.

    python benchmarks/general_targets.py --general benchmarks/results/shipped-general \\
        --paper-curve benchmarks/results/shipped --output benchmarks/results/general/targets

Reads two reproduce reports (``python -m slgail_paper.reproduce``): ``--general``, made on the general agents
(``trained-agents/general``, several training seeds each, with the generalisation suite), and ``--paper-curve``,
made on the agents trained on the paper's curve alone (``trained-agents/<algo>``). Every statistic is the
median over the general agent's training seeds (issue 22: "median of 3 seeds"), per cell:

1. **Held-out suite**: per case and axis, the AAE median over the seeds within
   max(2 × computed torque's, 3 mm) (:func:`slgail_paper.general_suite.median_over_seeds`); the cells missed,
   with their value and bound.
2. **DENV**, the paper's protocol: AAE per axis ≤ computed torque's DENV AAE and ≤ the paper's DENV SL-GAIL
   (Table 3).
3. **DFENV cost of generality**: each of the nine cells (AAE and RMSE per axis, AAT per joint) ≤ 1.2 × the
   paper-curve agent of the same algorithm.
4. **The paper's SL-GAIL column**: the nine DFENV cells below the paper's SL-GAIL (Table 2).
5. **Verdict (c)** as the general report states it.

With ``--secondary FOLDER`` (``python -m slgail_paper.evaluate --agent "SAC (seed 0)=sac:…" … --envs DFENV
--initial-theta 0.3 0.3 -0.8 --output FOLDER``), target 4 again from the secondary reading of the paper's start,
θ(0) = (0.3, 0.3, −0.8) (SPEC §2: the protocol keeps the printed θ(0); the paper's per-axis RMSE / AAE ratios fit
this reading better), as a separate, labelled table: per agent label ``"ALGO (seed S)"``, the median over its
seeds of the nine DFENV cells against the paper's SL-GAIL column.

Writes ``<output>.md`` and ``<output>.json`` and prints the summary rows.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from slgail_paper.general_suite import TARGET_FACTOR, TARGET_FLOOR, YARDSTICK, aae_bound, median_over_seeds
from slgail_paper.paper import PAPER_RESULTS
from slgail_paper.plots import split_seed_label

COST_FACTOR = 1.2
"""Issue 22: the general agents' DFENV cells may be at most 20 % worse than the paper-curve agents'."""

CELLS = (("aae", "AAE", ("X", "Y", "Z")), ("rmse", "RMSE", ("X", "Y", "Z")), ("aat", "AAT", ("1", "2", "3")))
"""Table 2's nine DFENV cells: metric key, its name, the axes or joints."""


def _load(folder: Path, name: str, maker: str = "reproduce") -> dict:
    path = Path(folder) / name
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise SystemExit(f"no {name} in {folder} (make it with python -m slgail_paper.{maker})") from None
    except json.JSONDecodeError as error:
        raise SystemExit(f"{path} is not a {maker} result (invalid JSON: {error})") from None


def per_seed(tables: Mapping[str, Any], algo: str, env: str, metric: str) -> np.ndarray:
    """``(seeds, 3)``: one row per training seed of ``tables[algo][env][metric]`` (a report's ``tables``)."""
    try:
        entry = tables[algo][env][metric]
    except KeyError:
        raise SystemExit(f"the report has no {env} {metric} for {algo}") from None
    return np.asarray(entry.get("per_seed") or [entry["mean"]], float)


def seeds_by_algorithm(labels: Sequence[str]) -> dict[str, list[tuple[str, str]]]:
    """``{algo: [(seed, label), ...]}`` for labels ``"<algo> (seed <s>)"``; any other label is its own algorithm,
    seed ``"0"``."""
    seeds: dict[str, list[tuple[str, str]]] = defaultdict(list)
    for label in labels:
        algo, seed = split_seed_label(label)
        seeds[algo].append((seed or "0", label))
    return seeds


def suite_by_algorithm(suite: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """Split a reproduce report's generalisation suite (agents ``"<algo> (seed <s>)"``) into the median result
    of each algorithm's seeds (:func:`median_over_seeds`), keyed by algorithm."""
    seeds = seeds_by_algorithm([label for label in suite["agents"] if label != suite["yardstick"]])
    out = {}
    for algo, pairs in seeds.items():
        singles = [{**suite, "agents": {label: suite["agents"][label], suite["yardstick"]: suite["agents"][suite["yardstick"]]}}
                   for _, label in pairs]
        out[algo] = median_over_seeds(singles, algo, [seed for seed, _ in pairs])
    return out


def suite_check(combined: Mapping[str, Any], algo: str) -> dict[str, Any]:
    """Target 1 on one algorithm's median: the cells within target and each miss with its value and bound (mm)."""
    median = combined["agents"][f"{algo} (median)"]
    yard = combined["agents"][combined["yardstick"]]["cases"]
    misses = []
    for case, flags in median["within_target"].items():
        bound = aae_bound(yard[case]["aae"]["mean"])
        for k, (axis, ok) in enumerate(zip("XYZ", flags)):
            if not ok:
                misses.append({"case": case, "axis": axis, "aae_mm": 1e3 * median["cases"][case]["aae"]["mean"][k],
                               "bound_mm": 1e3 * float(bound[k])})
    cells = sum(len(flags) for flags in median["within_target"].values())
    return {"seeds": combined["combined"]["seeds"], "within": cells - len(misses), "cells": cells, "misses": misses}


def denv_check(tables: Mapping[str, Any], algo: str) -> dict[str, Any]:
    """Target 2: the DENV AAE median per axis against computed torque's and the paper's SL-GAIL."""
    mine = np.median(per_seed(tables, algo, "DENV", "aae"), axis=0)
    ct = np.asarray(tables[YARDSTICK]["DENV"]["aae"]["mean"], float)
    paper = np.asarray(PAPER_RESULTS["DENV"]["SL-GAIL"]["aae"], float)
    bound = np.minimum(ct, paper)
    return {"aae": mine.tolist(), "computed_torque": ct.tolist(), "paper_slgail": paper.tolist(),
            "pass": (mine <= bound).tolist()}


def paper_cell(key: str, name: str, axis: str, k: int, median: np.ndarray) -> dict[str, Any]:
    """One DFENV cell (metric ``key``, its ``k``-th axis or joint) of a median against the paper's SL-GAIL (target 4)."""
    paper = PAPER_RESULTS["DFENV"]["SL-GAIL"][key]
    return {"cell": f"{name} {axis}", "median": float(median[k]), "paper_slgail": float(paper[k]),
            "paper_pass": bool(median[k] < paper[k])}


def dfenv_checks(tables: Mapping[str, Any], paper_curve: Mapping[str, Any] | None, algo: str) -> dict[str, Any]:
    """Targets 3 and 4: the nine DFENV cells' medians against 1.2 × the paper-curve agent and the paper's SL-GAIL."""
    checked = paper_curve is not None and algo in paper_curve
    out: dict[str, Any] = {"cells": [], "cost_pass": 0, "paper_pass": 0, "cost_checked": checked}
    for key, name, axes in CELLS:
        mine = np.median(per_seed(tables, algo, "DFENV", key), axis=0)
        ref = np.median(per_seed(paper_curve, algo, "DFENV", key), axis=0) if checked else None
        for k, axis in enumerate(axes):
            cell = paper_cell(key, name, axis, k, mine)
            if ref is not None:
                cell.update(paper_curve=float(ref[k]), cost_pass=bool(mine[k] <= COST_FACTOR * ref[k]))
                out["cost_pass"] += cell["cost_pass"]
            out["paper_pass"] += cell["paper_pass"]
            out["cells"].append(cell)
    return out


def secondary_check(evaluated: Mapping[str, Any]) -> dict[str, Any]:
    """Target 4 from another start: ``evaluated`` is a ``python -m slgail_paper.evaluate`` ``results.json`` (with
    DFENV); per algorithm (its labels ``"ALGO (seed S)"`` pooled), the median over its seeds of the nine DFENV cells
    against the paper's SL-GAIL."""
    evaluated_agents = evaluated.get("agents", {})
    groups = seeds_by_algorithm([label for label, entry in evaluated_agents.items() if "DFENV" in entry])
    if not groups:
        raise SystemExit("the secondary-reading results have no DFENV agent (evaluate with --envs DFENV)")
    agents = {}
    for algo, members in groups.items():
        cells = []
        for key, name, axes in CELLS:
            median = np.median([np.asarray(evaluated_agents[label]["DFENV"][key]["mean"], float)
                                for _, label in members], axis=0)
            cells += [paper_cell(key, name, axis, k, median) for k, axis in enumerate(axes)]
        agents[algo] = {"seeds": [seed for seed, _ in members], "cells": cells,
                        "paper_pass": sum(c["paper_pass"] for c in cells)}
    return {"initial_theta": evaluated.get("initial_theta"), "command": evaluated.get("command"), "agents": agents}


def check(general: Mapping[str, Any], paper_curve: Mapping[str, Any] | None,
          suite: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Every target for every learned agent of the ``general`` report (a reproduce ``results.json``), its
    generalisation ``suite`` (the report's ``general_suite.json``; without it target 1 is not checked) and the
    ``paper_curve`` report (without it target 3 is not checked)."""
    tables = general["tables"]
    suites = suite_by_algorithm(suite) if suite else {}
    curve_tables = None if paper_curve is None else paper_curve["tables"]
    agents = {}
    for algo in tables:
        if algo == YARDSTICK:
            continue
        agents[algo] = {"training_seeds": general.get("agent_training_seeds", {}).get(algo),
                        "suite": suite_check(suites[algo], algo) if algo in suites else None,
                        "denv": denv_check(tables, algo),
                        "dfenv": dfenv_checks(tables, curve_tables, algo)}
    return {"agents": agents, "verdict_c": general.get("verdicts", {}).get("c"),
            "general_report": general.get("command"), "paper_curve_report": None if paper_curve is None
            else paper_curve.get("command")}


def _mm(values: Sequence[float]) -> str:
    return " / ".join(f"{1e3 * v:.1f}" for v in values)


def _flags(flags: Sequence[bool]) -> str:
    return " / ".join("✓" if ok else "✗" for ok in flags)


def summary_rows(result: Mapping[str, Any]) -> list[str]:
    """One Markdown row per agent: its seeds and the pass counts of every target."""
    rows = []
    for algo, entry in result["agents"].items():
        suite, dfenv = entry["suite"], entry["dfenv"]
        seeds = ", ".join(map(str, entry["training_seeds"] or [])) or "–"
        cells = "–" if suite is None else "{within}/{cells}".format(**suite)
        cost = "{}/9".format(dfenv["cost_pass"]) if dfenv["cost_checked"] else "– (no paper-curve agent)"
        rows.append(f"| {algo} | {seeds} | {cells} | {_mm(entry['denv']['aae'])} | {_flags(entry['denv']['pass'])} | "
                    f"{cost} | {dfenv['paper_pass']}/9 |")
    return rows


def render(result: Mapping[str, Any], command: str) -> str:
    """The targets as Markdown: a summary table, then each agent's misses."""
    lines = ["# Issue 22's targets on the shipped general agents", "", f"Command: `{command}`", "",
             f"General report: `{result['general_report']}`; paper-curve report: `{result['paper_curve_report']}`. "
             "Every number is the median over the agent's training seeds. Targets: (1) held-out suite cells with AAE "
             f"≤ max({TARGET_FACTOR:g} × computed torque's, {1e3 * TARGET_FLOOR:g} mm); (2) DENV AAE per axis ≤ "
             "computed torque's and ≤ the paper's SL-GAIL; (3) each DFENV cell ≤ "
             f"{COST_FACTOR:g} × the paper-curve agent of the same algorithm; (4) each DFENV cell below the paper's "
             "SL-GAIL (the target for SL-GAIL; shown for all).", "",
             "| agent | seeds | (1) suite cells | (2) DENV AAE X / Y / Z (mm) | (2) pass | (3) DFENV cells ≤ 1.2 × "
             "paper-curve | (4) cells beating the paper's SL-GAIL |",
             "|---|---|---|---|---|---|---|"]
    lines += summary_rows(result)
    first = next(iter(result["agents"].values()), None)
    if first is not None:
        denv = first["denv"]
        lines += ["", f"DENV bounds: computed torque {_mm(denv['computed_torque'])} mm, the paper's SL-GAIL "
                      f"{_mm(denv['paper_slgail'])} mm."]
    if result["verdict_c"]:
        lines += ["", f"Verdict {result['verdict_c']}"]
    secondary = result.get("secondary")
    if secondary:
        theta = ", ".join(f"{v:g}" for v in secondary["initial_theta"] or [])
        lines += ["", f"## Secondary reading: θ(0) = ({theta}), not the protocol's", "",
                  "SPEC §2 keeps the printed θ(0) = (0.3, 0.3, 0.8) for the protocol; the paper's per-axis RMSE / AAE "
                  "ratios fit this reading of its start better. Target (4) from there, median over the seeds "
                  f"(`{secondary['command']}`):", "",
                  "| agent | seeds | AAE X / Y / Z (mm) | RMSE X / Y / Z (mm) | AAT 1 / 2 / 3 (N·m) | (4) cells beating "
                  "the paper's SL-GAIL | cells not beaten |", "|---|---|---|---|---|---|---|"]
        for algo, entry in secondary["agents"].items():
            values = [c["median"] for c in entry["cells"]]
            lost = ", ".join(f"{c['cell']} {c['median']:.4f} against {c['paper_slgail']:.4f}"
                             for c in entry["cells"] if not c["paper_pass"]) or "none"
            lines.append(f"| {algo} | {', '.join(entry['seeds'])} | {_mm(values[0:3])} | {_mm(values[3:6])} | "
                         + " / ".join(f"{v:.3f}" for v in values[6:9]) + f" | {entry['paper_pass']}/9 | {lost} |")
    for algo, entry in result["agents"].items():
        lines += ["", f"## {algo}", ""]
        suite = entry["suite"]
        if suite is not None:
            missed = "; ".join(f"{m['case']} {m['axis']}: {m['aae_mm']:.2f} mm against {m['bound_mm']:.2f}"
                               for m in suite["misses"]) or "none"
            lines.append(f"- (1) suite cells missed: {missed}.")
        failed = [c for c in entry["dfenv"]["cells"] if c.get("cost_pass") is False]
        lines.append("- (3) DFENV cells over 1.2 × the paper-curve agent: " + (
            "; ".join(f"{c['cell']} {c['median']:.4f} against {c['paper_curve']:.4f}" for c in failed) or "none") + ".")
        lost = [c for c in entry["dfenv"]["cells"] if not c["paper_pass"]]
        lines.append("- (4) DFENV cells not below the paper's SL-GAIL: " + (
            "; ".join(f"{c['cell']} {c['median']:.4f} against {c['paper_slgail']:.4f}" for c in lost) or "none") + ".")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--general", type=Path, required=True, help="the general agents' reproduce output folder")
    parser.add_argument("--paper-curve", type=Path, default=None, help="the paper-curve agents' reproduce output folder")
    parser.add_argument("--secondary", type=Path, default=None,
                        help="python -m slgail_paper.evaluate output folder of the general agents from θ(0) = (0.3, "
                             "0.3, -0.8) (--envs DFENV --initial-theta 0.3 0.3 -0.8): target 4 from that reading")
    parser.add_argument("--output", type=Path, required=True, help="writes <output>.md and <output>.json")
    args = parser.parse_args(argv)
    general = _load(args.general, "results.json")
    paper_curve = None if args.paper_curve is None else _load(args.paper_curve, "results.json")
    if "tables" not in general or (paper_curve is not None and "tables" not in paper_curve):
        raise SystemExit("a results.json without tables: give reproduce output folders")
    suite = _load(args.general, general["general_suite"]) if general.get("general_suite") else None
    result = check(general, paper_curve, suite)
    if args.secondary is not None:
        result["secondary"] = secondary_check(_load(args.secondary, "results.json", "evaluate"))
    command = "python benchmarks/general_targets.py " + shlex.join(argv if argv is not None else sys.argv[1:])
    result["command"] = command
    args.output.parent.mkdir(parents=True, exist_ok=True)
    md, js = args.output.with_suffix(".md"), args.output.with_suffix(".json")
    md.write_text(render(result, command))
    js.write_text(json.dumps(result, indent=2) + "\n")
    print("\n".join(summary_rows(result)))
    print(f"wrote {md}, {js}")
    return result


if __name__ == "__main__":
    main()
