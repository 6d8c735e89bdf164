"""Markdown tables in the layout of the paper's Tables 2–4, with the paper's numbers beside ours.

* Table 2 — DFENV: AAE (X, Y, Z), AAT (joints 1–3), RMSE (X, Y, Z), one column per algorithm.
* Table 3 — AAE in DFENV and DENV, one row per (algorithm, environment).
* Table 4 — RMSE in DFENV and DENV, same layout.

Errors in metres, torques in N·m, as in the paper. Our cells are ``mean ± std`` over seeds.
"""

from __future__ import annotations

from typing import Any, Mapping

from slgail_paper.evaluation import TrackingMetrics
from slgail_paper.paper import ALGORITHMS, PAPER_RESULTS

__all__ = ["table2", "table_dfenv_denv", "all_tables"]

AXES = ("X", "Y", "Z")
JOINTS = ("1", "2", "3")
Results = Mapping[str, Mapping[str, Any]]  # label -> evaluate_tracking() output


SPREADS = {"std": "std over seeds", "ci95": "95 % confidence interval"}


def _cell(entry: Mapping[str, Any] | None, metric: str, k: int, spread: str = "std") -> str:
    if entry is None or metric not in entry:
        return "–"
    stats = entry[metric]
    return f"{stats['mean'][k]:.4f} ± {stats[spread][k]:.4f}"


def table2(results: Results, floor: TrackingMetrics | None = None, spread: str = "std") -> str:
    """Table 2 (DFENV): rows are metrics, columns the paper's algorithms then ours."""
    labels = list(results)
    header = ["metric"] + [f"paper {a}" for a in ALGORITHMS] + [f"ours: {label}" for label in labels]
    if floor is not None:
        header.append("geometric floor")
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for metric, names in (("aae", AXES), ("aat", JOINTS), ("rmse", AXES)):
        for k, name in enumerate(names):
            row = [f"{metric.upper()} {name}"]
            row += [f"{PAPER_RESULTS['DFENV'][a][metric][k]:.4f}" for a in ALGORITHMS]
            row += [_cell(results[label].get("DFENV"), metric, k, spread) for label in labels]
            if floor is not None:
                row.append(f"{getattr(floor, metric)[k]:.4f}")
            lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def table_dfenv_denv(results: Results, metric: str, spread: str = "std") -> str:
    """Table 3 (``metric="aae"``) or Table 4 (``"rmse"``): per algorithm and environment, X/Y/Z."""
    lines = [f"| algorithm | env | {metric.upper()} X | {metric.upper()} Y | {metric.upper()} Z |", "|---|---|---|---|---|"]
    for algo in ALGORITHMS:
        for env in ("DFENV", "DENV"):
            values = PAPER_RESULTS[env][algo][metric]
            lines.append(f"| paper {algo} | {env} | " + " | ".join(f"{v:.4f}" for v in values) + " |")
    for label, entry in results.items():
        for env in ("DFENV", "DENV"):
            lines.append(f"| ours: {label} | {env} | " + " | ".join(_cell(entry.get(env), metric, k, spread) for k in range(3)) + " |")
    return "\n".join(lines)


def all_tables(results: Results, floor: TrackingMetrics | None = None, spread: str = "std") -> str:
    """Tables 2, 3 and 4 as one markdown document; ``spread`` is the ± of our cells (``std`` or ``ci95``)."""
    if spread not in SPREADS:
        raise ValueError(f"spread must be one of {sorted(SPREADS)}, got {spread!r}")
    return "\n\n".join(
        [
            f"## Table 2 — DFENV (errors in m, torques in N·m; ours: mean ± {SPREADS[spread]})",
            table2(results, floor, spread),
            f"## Table 3 — AAE, DFENV vs DENV (m; ours: mean ± {SPREADS[spread]})",
            table_dfenv_denv(results, "aae", spread),
            f"## Table 4 — RMSE, DFENV vs DENV (m; ours: mean ± {SPREADS[spread]})",
            table_dfenv_denv(results, "rmse", spread),
        ]
    ) + "\n"
