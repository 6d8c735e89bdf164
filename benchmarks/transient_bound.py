"""How much of the protocol's RMSE the start transient costs, and how little it could cost.

    python benchmarks/transient_bound.py

The paper's protocol starts the arm at θ(0) = (0.3, 0.3, 0.8) rad, at rest, ≈ 23 cm from x_d(0)
(61 / −160 / 153 mm per axis), and RMSE_i = sqrt(mean_t e_i²) over 3000 steps (Eq. 28), so the first
few steps weigh heavily: one step at 150 mm alone adds 150² / 3000 mm² (2.7 mm of RMSE on its own).
Three numbers per axis, each the RMSE over the 3000 steps that the first ``--horizon`` steps contribute
(the sum of their e² over 3000, square-rooted):

- ``computed torque``: the model-based yardstick (``ComputedTorqueController``, its default gains);
  also its RMSE over all steps and over the steps after the horizon.
- ``best open loop``: the smallest contribution of one torque sequence (|τ| ≤ 5 N·m) found by
  L-BFGS-B from several starts, minimising Σ_t ‖e_t‖² over the horizon — a transient some controller
  can achieve (an upper bound on the optimum, up to the optimiser's local minima).
- ``per-step minimum``: for each step k alone, the smallest |e_i(k)| any torque sequence reaches
  (same optimiser), summed: no single trajectory can do better on that axis (a lower bound, up to
  local minima).

- each agent of ``--agents`` (``ALGO:PATH`` as ``python -m slgail_paper.evaluate`` takes them; default:
  the shipped SAC and RecurrentSAC): its first steps, the other steps and the whole episode.

Compare with the paper's SL-GAIL RMSE (Table 2: 10.1 / 19.75 / 5.2 mm): a controller meets a cell only
if its transient plus the rest of its episode fits under it. Writes ``OUTPUT.{json,md}`` (``--output``,
default ``benchmarks/results/transient_bound``).
"""

from __future__ import annotations

import argparse
import copy
import json
import os
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from scipy.optimize import minimize  # noqa: E402

from phantom_omni.controllers import ComputedTorqueController  # noqa: E402
from slgail_paper.evaluation import geometric_floor, make_protocol_env, rollout  # noqa: E402
from slgail_paper.paper import PAPER_RESULTS  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"
SHIPPED = ("sac:trained-agents/sac/PhantomOmniTracking-v0_2", "recurrent_sac:trained-agents/recurrent_sac/PhantomOmniTracking-v0_2")
TORQUE = 5.0


def errors_of(base, torques: np.ndarray) -> np.ndarray:
    """Tracking errors (k, 3) in m after applying the torque sequence (k, 3) from a copy of ``base``."""
    env = copy.deepcopy(base)
    out = []
    for tau in torques.reshape(-1, 3):
        *_, info = env.step(np.clip(tau, -TORQUE, TORQUE))
        out.append(info["tracking_error"].copy())
    return np.array(out)


def optimise(base, horizon: int, objective, rng: np.random.Generator, n_random: int = 3) -> np.ndarray:
    """The best torque sequence (horizon, 3) found for ``objective(errors)`` from bang-bang and random starts."""
    corners = [np.tile(s, horizon) for s in ((5, -5, -5), (5, -5, 5), (-5, 5, 5), (0, 0, 0))]
    starts = corners + [rng.uniform(-TORQUE, TORQUE, 3 * horizon) for _ in range(n_random)]
    best, best_value = None, np.inf
    for x0 in starts:
        res = minimize(lambda x: objective(errors_of(base, x)), x0, method="L-BFGS-B",
                       bounds=[(-TORQUE, TORQUE)] * (3 * horizon), options={"maxiter": 400})
        if res.fun < best_value:
            best, best_value = res.x, res.fun
    return best.reshape(horizon, 3)


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--horizon", type=int, default=15, help="steps counted as the transient")
    parser.add_argument("--agents", nargs="*", default=list(SHIPPED), help="ALGO:PATH of trained agents to split the same way")
    parser.add_argument("--output", type=Path, default=RESULTS / "transient_bound",
                        help="where to write OUTPUT.md and OUTPUT.json (default: benchmarks/results/transient_bound)")
    args = parser.parse_args(argv)
    k = args.horizon
    if k < 1:
        parser.error(f"--horizon must be >= 1, got {k}")
    env = make_protocol_env("PhantomOmniTracking-v0")
    env.reset(seed=0)
    base = env.unwrapped
    n_steps = env.spec.max_episode_steps
    contribution = lambda e: np.sqrt((np.asarray(e) ** 2).sum(axis=0) / n_steps) * 1e3  # noqa: E731  (mm)

    ct = rollout(ComputedTorqueController.for_env(env), seeds=[0])
    ct_errors = ct.errors[0]
    rng = np.random.default_rng(0)
    open_loop = errors_of(base, optimise(base, k, lambda e: 1e4 * float((e**2).sum()), rng))
    per_step = np.zeros((k, 3))
    for axis in range(3):
        for step in range(1, k + 1):
            seq = optimise(base, step, lambda e, a=axis: 1e4 * float(e[-1, a] ** 2), rng, n_random=1)
            per_step[step - 1, axis] = abs(errors_of(base, seq)[-1, axis])
            if per_step[step - 1, axis] < 1e-5:
                break  # reached: every later step can be held at (near) zero
    agents = {}
    for spec in args.agents:
        from slgail_paper.agents import load_agent

        agent = load_agent(spec)
        vn = None if agent.vec_normalize_path is None else str(agent.vec_normalize_path)
        errors = rollout(agent.policy, seeds=[0], env_kwargs=agent.env_kwargs, vec_normalize=vn).errors[0]
        agents[spec] = {"transient_mm": contribution(errors[:k]).tolist(), "rest_mm": contribution(errors[k:]).tolist(),
                        "total_rmse_mm": contribution(errors).tolist()}
    floor_target = geometric_floor(n_steps)
    result = {
        "horizon": k, "n_steps": n_steps,
        "initial_error_mm": (base._raw_observation()[18:21] * 1e3).tolist(),
        "computed_torque": {"transient_mm": contribution(ct_errors[:k]).tolist(),
                            "rest_mm": contribution(ct_errors[k:]).tolist(),
                            "total_rmse_mm": contribution(ct_errors).tolist()},
        "best_open_loop_transient_mm": contribution(open_loop).tolist(),
        "per_step_minimum_transient_mm": contribution(per_step).tolist(),
        "agents": agents,
        "geometric_floor_rmse_mm": (floor_target.rmse * 1e3).tolist(),
        "paper_slgail_rmse_mm": [v * 1e3 for v in PAPER_RESULTS["DFENV"]["SL-GAIL"]["rmse"]],
    }
    fmt = lambda v: " / ".join(f"{x:.2f}" for x in v)  # noqa: E731
    lines = ["# The protocol's start transient and the RMSE", "", "Command: `python benchmarks/transient_bound.py"
             + (f" --horizon {k}" if k != 15 else "")
             + ("" if tuple(args.agents) == SHIPPED else " --agents " + " ".join(args.agents))
             + ("" if args.output == RESULTS / "transient_bound" else f" --output {args.output}") + "`", "",
             f"Initial error {fmt(result['initial_error_mm'])} mm (X / Y / Z). RMSE contributions over the {n_steps} "
             f"steps of the first {k} steps, mm per axis (see the script's docstring):", "",
             "| quantity | X / Y / Z (mm) |", "|---|---|",
             f"| computed torque, first {k} steps | {fmt(result['computed_torque']['transient_mm'])} |",
             f"| computed torque, the other steps | {fmt(result['computed_torque']['rest_mm'])} |",
             f"| computed torque, whole episode | {fmt(result['computed_torque']['total_rmse_mm'])} |",
             f"| best open-loop transient found | {fmt(result['best_open_loop_transient_mm'])} |",
             f"| per-step minimum (lower bound) | {fmt(result['per_step_minimum_transient_mm'])} |",
             f"| geometric floor, whole episode | {fmt(result['geometric_floor_rmse_mm'])} |",
             f"| paper's SL-GAIL RMSE (Table 2) | {fmt(result['paper_slgail_rmse_mm'])} |", ""]
    if agents:
        lines += ["Trained agents (DFENV, seed 0), the same split:", "",
                  f"| agent | first {k} steps | other steps | whole episode |", "|---|---|---|---|"]
        lines += [f"| `{spec}` | {fmt(v['transient_mm'])} | {fmt(v['rest_mm'])} | {fmt(v['total_rmse_mm'])} |"
                  for spec, v in agents.items()]
        lines.append("")
    report = "\n".join(lines)
    print(report)
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.with_name(args.output.name + ".md").write_text(report)
    args.output.with_name(args.output.name + ".json").write_text(json.dumps(result, indent=1))
    return result


if __name__ == "__main__":
    main()
