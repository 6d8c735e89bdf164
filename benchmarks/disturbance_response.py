"""How an agent answers the paper's disturbance (Eq. 26): compensation, effort, joint stops, error over time.

    python benchmarks/disturbance_response.py computed_torque \\
        recurrent_sac:trained-agents/general/recurrent_sac/PhantomOmniTracking-v0_1 slgail:RUN/rl_model_20000_steps.zip \\
        --labels "computed torque" "RecurrentSAC" "SL-GAIL 20k" --output benchmarks/results/general/<dir>

Every agent (a spec of ``slgail_paper.agents.load_agent``) runs the paper protocol (Eq. 25 from θ(0) =
(0.3, 0.3, 0.8), 3000 steps) once in DFENV (seed 0) and in DENV on ``--seeds``. Eq. 26 adds
τ_d = s·[sin t, cos t, sin t] on a share p of the steps (s = 5 N·m, p = 0.2), after saturation; a controller can
only cancel its expectation m(t) = p·s·[sin t, cos t, sin t], a bias of up to 1 N·m per joint. Per joint j:

* **compensation gain** g_j = −(β_DENV − β_DFENV), β the least-squares slope of the commanded torque τ_j(t) on
  m_j(t) (with an intercept) over the episode. The DFENV slope takes out what the reference itself asks for in
  phase with sin t / cos t. g = 1: the mean disturbance cancelled; g = 0: ignored; g < 0: pushed along with it.
* mean |τ_j| in DFENV and in DENV (N·m), and the share of DENV steps with τ_j at the torque limit;
* the share of DENV steps with θ_j on a joint stop (within 1e-6 rad of ``joint_limits``);
* in DFENV, the torque rate mean |τ_j(k) − τ_j(k−1)| (N·m per step) and the share of steps at which τ_j reverses
  its sign: chattering, the deterministic policy switching between opposite torques from step to step, shows as
  a rate of the order of mean |τ_j| and a reversal share near one half;
* the DENV tracking error ‖e‖ (mm) per block of ``--block`` steps, mean over the seeds, and its largest value
  after the first block (past the start transient: an excursion, the arm pushed off the curve).

Writes ``--output/summary.{json,md}`` and ``summary.png``: per algorithm (the seeds of one, labelled
``"NAME (seed S)"``, pooled), ‖e‖ in DENV over time and τ_1 of DENV minus DFENV against −m_1(t); per agent the
DFENV torque rate of each joint.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
from pathlib import Path
from typing import Any, Mapping, Sequence

os.environ.setdefault("OMP_NUM_THREADS", "1")

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from phantom_omni.metrics import torque_rate as episode_torque_rate, tracking_metrics  # noqa: E402

from slgail_paper.agents import LoadedAgent, load_agent  # noqa: E402
from slgail_paper.evaluation import ENVIRONMENTS, Rollout, make_protocol_env, rollout_envs  # noqa: E402
from slgail_paper.plots import split_seed_label  # noqa: E402

STOP_TOLERANCE = 1e-6
"""Radians within which a joint counts as on its stop."""


def mean_disturbance(times: np.ndarray, probability: float, scale: float) -> np.ndarray:
    """m(t) = p·s·[sin t, cos t, sin t] (Eq. 26's expectation), shape (T, 3), for the steps' times (s)."""
    t = np.asarray(times, dtype=np.float64)
    return probability * scale * np.stack([np.sin(t), np.cos(t), np.sin(t)], axis=-1)


def slope(y: np.ndarray, x: np.ndarray) -> float:
    """Least-squares slope of y on x with an intercept (0 if x does not vary)."""
    x = np.asarray(x, np.float64) - np.mean(x)
    y = np.asarray(y, np.float64) - np.mean(y)
    denominator = float(x @ x)
    return 0.0 if denominator == 0.0 else float(x @ y) / denominator


def compensation_gain(torque_denv: np.ndarray, torque_dfenv: np.ndarray, mean_dist: np.ndarray) -> list[float]:
    """Per joint, g = −(β(τ_DENV, m) − β(τ_DFENV, m)); ``torque_denv`` may hold several seeds (n, T, 3)."""
    denv = np.asarray(torque_denv, np.float64).reshape(-1, *np.shape(mean_dist))
    dfenv = np.asarray(torque_dfenv, np.float64).reshape(-1, *np.shape(mean_dist))
    gains = []
    for j in range(np.shape(mean_dist)[-1]):
        b_denv = np.mean([slope(episode[:, j], mean_dist[:, j]) for episode in denv])
        b_dfenv = np.mean([slope(episode[:, j], mean_dist[:, j]) for episode in dfenv])
        gains.append(float(-(b_denv - b_dfenv)))
    return gains


def block_errors(errors: np.ndarray, block: int) -> list[float]:
    """Mean tracking-error norm (m) per block of ``block`` steps, over the episodes (n, T, 3); a last partial
    block is kept."""
    norms = np.linalg.norm(np.asarray(errors, np.float64), axis=-1)  # (n, T)
    return [float(norms[:, i:i + block].mean()) for i in range(0, norms.shape[1], block)]


def torque_rate(torques: np.ndarray) -> tuple[list[float], list[float]]:
    """Per joint, over the episodes (n, T, 3): the mean |τ(k) − τ(k−1)| and the share of steps whose torque has
    the opposite sign of the step before (a zero torque reverses nothing)."""
    tau = np.asarray(torques, np.float64)
    if tau.shape[1] < 2:
        return [0.0] * tau.shape[-1], [0.0] * tau.shape[-1]
    rate = np.mean([episode_torque_rate(episode) for episode in tau], axis=0)
    reversals = (tau[:, 1:] * tau[:, :-1] < 0).mean(axis=(0, 1))
    return rate.tolist(), reversals.tolist()


def _aae_and_aat(rollout: Rollout) -> tuple[list[float], list[float]]:
    """AAE and AAT (Eqs. 27, 29) per axis / joint, mean over the rollout's episodes."""
    metrics = [tracking_metrics(e, t) for e, t in zip(rollout.errors, rollout.torques)]
    return np.mean([m.aae for m in metrics], 0).tolist(), np.mean([m.aat for m in metrics], 0).tolist()


def _run(agent: LoadedAgent, env: str, seeds: Sequence[int], n_steps: int | None) -> tuple[Rollout, Any]:
    envs = [make_protocol_env(ENVIRONMENTS[env], agent.env_kwargs) for _ in seeds]
    plant = envs[0].unwrapped
    return rollout_envs(agent.policy, envs, seeds, agent.vec_normalize_path, True, n_steps=n_steps), plant


def respond(agent: LoadedAgent, seeds: Sequence[int] = (0, 1, 2), block: int = 500,
            n_steps: int | None = None) -> dict[str, Any]:
    """One agent's disturbance response (see the module docstring); lengths in m, torques in N·m."""
    if block < 1:
        raise ValueError(f"block must be a positive number of steps, got {block!r}")
    free, _ = _run(agent, "DFENV", (0,), n_steps)
    disturbed, plant = _run(agent, "DENV", seeds, n_steps)
    # step k draws Eq. 26 at t = k·dt; the rollout's times are those after each step, (k + 1)·dt
    m = mean_disturbance(disturbed.times - plant.dt, plant.disturbance_probability, plant.disturbance_scale)
    lo, hi = plant.joint_limits
    angles = disturbed.joint_angles
    on_stop = (angles <= lo + STOP_TOLERANCE) | (angles >= hi - STOP_TOLERANCE)
    limit = np.asarray(plant.torque_limit, np.float64)
    # the commanded torque after saturation (info["torque"]), so at the limit means saturated
    saturated = np.abs(disturbed.torques) >= limit - 1e-9
    (aae_free, aat_free), (aae_disturbed, aat_disturbed) = _aae_and_aat(free), _aae_and_aat(disturbed)
    rate, reversals = torque_rate(free.torques)
    return {
        "label": agent.label,
        "source": agent.source,
        "seeds": [int(s) for s in seeds],
        "aae_dfenv": aae_free,
        "aae_denv": aae_disturbed,
        "compensation_gain": compensation_gain(disturbed.torques, free.torques, m),
        "mean_abs_torque_dfenv": aat_free,
        "mean_abs_torque_denv": aat_disturbed,
        "torque_rate_dfenv": rate,
        "torque_reversal_share_dfenv": reversals,
        "saturated_share_denv": saturated.mean(axis=(0, 1)).tolist(),
        "joint_stop_share_denv": on_stop.mean(axis=(0, 1)).tolist(),
        "block": int(block),
        "error_per_block_denv": block_errors(disturbed.errors, block),
        "max_error_after_first_block_denv": float(np.linalg.norm(disturbed.errors[:, block:], axis=-1).max(initial=0.0)),
        "_trace": {"times": disturbed.times.tolist(), "dt": float(plant.dt), "error_norm": np.linalg.norm(disturbed.errors[0], axis=-1).tolist(),
                   "torque_difference_1": (disturbed.torques[0, :, 0] - free.torques[0, :, 0]).tolist(),
                   "minus_mean_disturbance_1": (-m[:, 0]).tolist()},
    }


def _fmt(values: Sequence[float], scale: float = 1.0, digits: int = 1) -> str:
    return " / ".join(f"{v * scale:.{digits}f}" for v in values)


def summary_table(results: Sequence[Mapping[str, Any]], command: str) -> str:
    """The markdown of ``summary.md``."""
    block = results[0]["block"] if results else 0
    lines = ["# Disturbance response on the paper protocol", "", f"`{command}`", "",
             "AAE X / Y / Z (mm); per joint 1 / 2 / 3: compensation gain g (1: the mean of Eq. 26 cancelled, 0: "
             "ignored), mean |τ| (N·m), in DFENV the torque rate mean |Δτ| (N·m per step) and the share of steps "
             "reversing τ's sign (chattering: a rate of the order of mean |τ|, reversals near 0.5), the share of DENV "
             "steps with τ at the limit and with θ on a joint stop; DENV "
             f"tracking error ‖e‖ (mm) per block of {block} steps, mean over the seeds, and its largest value after the first block.", "",
             "| agent | AAE DFENV | AAE DENV | g | mean abs τ DFENV | mean abs τ DENV | mean abs Δτ DFENV | "
             "τ sign reversals (DFENV) | saturated (DENV) | "
             "on a stop (DENV) | DENV ‖e‖ per block | DENV largest ‖e‖ after the first block |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        lines.append(f"| {r['label']} | {_fmt(r['aae_dfenv'], 1e3)} | {_fmt(r['aae_denv'], 1e3)} | "
                     f"{_fmt(r['compensation_gain'], digits=2)} | {_fmt(r['mean_abs_torque_dfenv'], digits=2)} | "
                     f"{_fmt(r['mean_abs_torque_denv'], digits=2)} | {_fmt(r['torque_rate_dfenv'], digits=3)} | "
                     f"{_fmt(r['torque_reversal_share_dfenv'], digits=2)} | {_fmt(r['saturated_share_denv'], digits=2)} | "
                     f"{_fmt(r['joint_stop_share_denv'], digits=2)} | {_fmt(r['error_per_block_denv'], 1e3)} | "
                     f"{r['max_error_after_first_block_denv'] * 1e3:.0f} |")
    return "\n".join(lines) + "\n"


def agent_groups(results: Sequence[Mapping[str, Any]]) -> dict[str, list[Mapping[str, Any]]]:
    """The results grouped by algorithm, in the order they first appear: ``"SAC (seed 0)"`` and ``"SAC (seed 1)"``
    are one group ``"SAC"`` (``slgail_paper.plots.split_seed_label``); any other label is its own group."""
    groups: dict[str, list[Mapping[str, Any]]] = {}
    for r in results:
        groups.setdefault(split_seed_label(r["label"])[0], []).append(r)
    return groups


def moving_mean(values: Sequence[float], width: int) -> np.ndarray:
    """The moving mean over the ``width`` steps around each step (from ``k − width // 2``), over the steps that
    exist at the ends (no zero padding; wider than the trace: its mean)."""
    x = np.asarray(values, np.float64)
    width = max(1, int(width))
    sums = np.concatenate([[0.0], np.cumsum(x)])
    first = np.arange(len(x)) - width // 2
    start, stop = np.clip(first, 0, len(x)), np.clip(first + width, 0, len(x))
    return (sums[stop] - sums[start]) / (stop - start)


def plot(results: Sequence[Mapping[str, Any]], path: Path) -> Path:
    """Per algorithm (its seeds pooled: the mean of their traces), over time: ‖e‖ in DENV and τ_1(DENV) − τ_1(DFENV)
    against −m_1(t), both as 1 s moving means; and per agent, each seed a bar, the DFENV torque rate of every
    joint (chattering)."""
    groups = agent_groups(results)
    fig = plt.figure(figsize=(10.0, 7.5), layout="constrained")
    top, middle, bottom = fig.subplots(3, 1, gridspec_kw={"height_ratios": [1.0, 1.0, 0.9]})
    middle.sharex(top)
    for i, (name, members) in enumerate(groups.items()):
        colour = f"C{i % 10}"
        label = name if len(members) == 1 else f"{name} (mean of {len(members)} seeds)"
        trace = members[0]["_trace"]
        # 1 s moving means: the disturbance fires on single steps, its expectation is what can be cancelled
        width = max(1, int(round(1.0 / trace["dt"])))
        error = np.mean([m["_trace"]["error_norm"] for m in members], axis=0)
        top.plot(trace["times"], moving_mean(error, width) * 1e3, color=colour, lw=1.0, label=label)
        difference = np.mean([m["_trace"]["torque_difference_1"] for m in members], axis=0)
        middle.plot(trace["times"], moving_mean(difference, width), color=colour, lw=1.0)
    if results:
        middle.plot(results[0]["_trace"]["times"], results[0]["_trace"]["minus_mean_disturbance_1"], "k--", lw=0.8,
                    label="−m₁(t): full compensation")
    top.set_yscale("log")
    top.set_ylabel("‖e‖ in DENV (mm, 1 s mean)")
    top.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    middle.set_ylabel("τ₁ DENV − DFENV\n(N·m, 1 s mean)")
    middle.set_xlabel("time (s)")
    middle.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    positions, names, width = [], [], 0.8 / 3
    x = 0.0
    for i, (name, members) in enumerate(groups.items()):
        for member in members:
            for joint in range(3):
                bottom.bar(x + (joint - 1) * width, max(member["torque_rate_dfenv"][joint], 1e-4), width,
                           color=f"C{i % 10}", alpha=(1.0, 0.65, 0.35)[joint], edgecolor="none")
            positions.append(x)
            names.append(member["label"] if len(members) == 1 else f"{name} {split_seed_label(member['label'])[1]}")
            x += 1.0
        x += 0.5
    bottom.set_yscale("log")
    bottom.set_xticks(positions, names, rotation=35, ha="right", fontsize=7)
    bottom.set_ylabel("DFENV mean |Δτ| per step\n(N·m; joints 1 / 2 / 3)")
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("agents", nargs="+", help="agent specs: computed_torque or ALGO:PATH")
    parser.add_argument("--labels", nargs="*", default=None, help="one label per agent (default: the spec)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="DENV seeds (the suite's)")
    parser.add_argument("--block", type=int, default=500, help="steps per block of the error over time")
    parser.add_argument("--steps", type=int, default=None, help="record only the first N steps (default: all)")
    parser.add_argument("--output", type=Path, required=True)
    args = parser.parse_args(argv)
    labels = args.labels or args.agents
    if len(labels) != len(args.agents):
        parser.error(f"--labels needs one label per agent ({len(args.agents)}), got {len(labels)}")
    if args.block < 1:
        parser.error(f"--block must be a positive number of steps, got {args.block}")
    import torch

    torch.set_num_threads(1)
    results = [respond(load_agent(spec, label), args.seeds, args.block, args.steps)
               for spec, label in zip(args.agents, labels)]
    args.output.mkdir(parents=True, exist_ok=True)
    command = "python benchmarks/disturbance_response.py " + " ".join(shlex.quote(a) for a in (argv or sys.argv[1:]))
    (args.output / "summary.json").write_text(json.dumps(
        {"command": command, "results": [{k: v for k, v in r.items() if k != "_trace"} for r in results]}, indent=1))
    table = summary_table(results, command)
    (args.output / "summary.md").write_text(table)
    plot(results, args.output / "summary.png")
    print(table)


if __name__ == "__main__":
    main()
