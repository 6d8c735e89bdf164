"""Which reading of the paper's initial state θ(0) do its own error tables agree with?

    python benchmarks/initial_state_readings.py

SPEC §2 takes θ(0) = (0.3, 0.3, 0.8) rad as printed and warns that a sign may have been lost. The sign
decides how far the tip starts from x_d(0) on each axis, and the start transient is what separates
RMSE from AAE on an axis (a large initial error inflates RMSE_i = sqrt(mean e_i²) far more than
AAE_i = mean |e_i|, Eqs. 27–28). So the paper's ratios RMSE_i / AAE_i (Tables 2–4, every method)
carry a fingerprint of its initial error: an axis that starts far off has a large ratio.

For each of the 8 sign readings this prints the initial error per axis and the RMSE / AAE ratio per
axis of the computed-torque controller from that start (a model-based controller whose transient
follows the initial error, not any training), beside the paper's ratios for its four methods, and the
rank correlation between the reading's per-axis initial |error| and each method's per-axis ratio.
Then each agent of ``--agents`` (default: the shipped SAC, RecurrentSAC and SL-GAIL, all trained from
SPEC's reading) is evaluated from every reading's start, to show what the reading does to the
metrics that Table 2 compares.
Writes ``benchmarks/results/initial_state_readings.{json,md}``. Nothing here changes the protocol:
the evaluation keeps SPEC's reading (``python -m slgail_paper.evaluate --initial-theta`` evaluates from
another).
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from phantom_omni.controllers import ComputedTorqueController  # noqa: E402
from slgail_paper.evaluation import make_protocol_env, rollout  # noqa: E402
from slgail_paper.paper import PAPER_RESULTS  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"
SHIPPED = ("sac:trained-agents/sac/PhantomOmniTracking-v0_2", "recurrent_sac:trained-agents/recurrent_sac/PhantomOmniTracking-v0_2",
           "slgail:trained-agents/slgail/PhantomOmniTracking-v0_3")
PRINTED = np.array([0.3, 0.3, 0.8])


def _ranks(values: np.ndarray) -> np.ndarray:
    return np.argsort(np.argsort(values)).astype(float)


def rank_correlation(a: np.ndarray, b: np.ndarray) -> float:
    """Spearman's ρ of two length-3 vectors (no ties expected)."""
    ra, rb = _ranks(np.asarray(a)), _ranks(np.asarray(b))
    ra, rb = ra - ra.mean(), rb - rb.mean()
    return float(ra @ rb / np.sqrt((ra @ ra) * (rb @ rb)))


def reading(signs: tuple[int, int, int]) -> dict:
    theta = PRINTED * np.array(signs)
    env = make_protocol_env("PhantomOmniTracking-v0", initial_theta=theta)
    _, info = env.reset(seed=0)
    initial_error = info["tracking_error"] * 1e3
    ro = rollout(ComputedTorqueController.for_env(env), seeds=[0], initial_theta=theta)
    m = ro.metrics()[0]
    return {"signs": list(signs), "initial_theta": theta.tolist(), "initial_error_mm": initial_error.tolist(),
            "ct_aae_mm": (m.aae * 1e3).tolist(), "ct_rmse_mm": (m.rmse * 1e3).tolist(),
            "ct_ratio": (m.rmse / m.aae).tolist()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--agents", nargs="*", default=list(SHIPPED), help="ALGO:PATH of trained agents to evaluate from each start")
    args = parser.parse_args()
    paper = {name: np.array(v["rmse"]) / np.array(v["aae"]) for name, v in PAPER_RESULTS["DFENV"].items()}
    paper_denv = {name: np.array(v["rmse"]) / np.array(v["aae"]) for name, v in PAPER_RESULTS["DENV"].items()}
    rows = [reading(s) for s in itertools.product((1, -1), repeat=3)]
    for row in rows:
        row["rank_correlation_with_paper"] = {name: rank_correlation(np.abs(row["initial_error_mm"]), ratio)
                                              for name, ratio in paper.items()}
    fmt = lambda v, d=1: " / ".join(f"{x:.{d}f}" for x in v)  # noqa: E731
    lines = ["# The paper's initial state: which sign reading its tables agree with", "",
             "Command: `python benchmarks/initial_state_readings.py"
             + ("" if tuple(args.agents) == SHIPPED else " --agents " + " ".join(args.agents)) + "` (see its docstring).", "",
             "Paper, Tables 2–4, RMSE / AAE per axis X / Y / Z:", "",
             "| method | DFENV | DENV |", "|---|---|---|"]
    lines += [f"| {name} | {fmt(ratio, 2)} | {fmt(paper_denv[name], 2)} |" for name, ratio in paper.items()]
    lines += ["", "Each reading of θ(0): the initial error, computed torque's RMSE / AAE from that start, and Spearman's ρ "
              "between |initial error| per axis and each paper method's RMSE / AAE per axis (1 = same order):", "",
              "| θ(0) (rad) | initial error X / Y / Z (mm) | CT RMSE / AAE | ρ with " + ", ".join(paper) + " |",
              "|---|---|---|---|"]
    for row in rows:
        rho = " / ".join(f"{v:+.1f}" for v in row["rank_correlation_with_paper"].values())
        lines.append(f"| {fmt(row['initial_theta'])} | {fmt(row['initial_error_mm'])} | {fmt(row['ct_ratio'], 2)} | {rho} |")
    lines.append("")
    agents = {}
    if args.agents:
        from slgail_paper.agents import load_agent

        lines += ["Trained agents (DFENV, seed 0) from each start: AAE and RMSE X / Y / Z (mm), AAT 1 / 2 / 3 (N·m):", "",
                  "| agent | θ(0) (rad) | AAE | RMSE | AAT |", "|---|---|---|---|---|"]
        for spec in args.agents:
            agent = load_agent(spec)
            vn = None if agent.vec_normalize_path is None else str(agent.vec_normalize_path)
            agents[spec] = []
            for theta in (row["initial_theta"] for row in rows):
                m = rollout(agent.policy, seeds=[0], env_kwargs=agent.env_kwargs, vec_normalize=vn,
                            initial_theta=theta).metrics()[0]
                agents[spec].append({"initial_theta": theta, "aae_mm": (m.aae * 1e3).tolist(),
                                     "rmse_mm": (m.rmse * 1e3).tolist(), "aat": m.aat.tolist()})
                lines.append(f"| `{spec}` | {fmt(theta)} | {fmt(m.aae * 1e3)} | {fmt(m.rmse * 1e3)} | {fmt(m.aat, 2)} |")
        sl = PAPER_RESULTS["DFENV"]["SL-GAIL"]
        lines += [f"| paper SL-GAIL | | {fmt(np.array(sl['aae']) * 1e3)} | {fmt(np.array(sl['rmse']) * 1e3)} | {fmt(sl['aat'], 2)} |", ""]
    report = "\n".join(lines)
    print(report)
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "initial_state_readings.md").write_text(report)
    (RESULTS / "initial_state_readings.json").write_text(json.dumps({"paper_ratio": {k: v.tolist() for k, v in paper.items()},
                                                                     "paper_ratio_denv": {k: v.tolist() for k, v in paper_denv.items()},
                                                                     "readings": rows, "agents": agents}, indent=1))


if __name__ == "__main__":
    main()
