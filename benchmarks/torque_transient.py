"""Where the protocol's joint torque goes: the start transient, the tracking, and the torque tracking needs.

    python benchmarks/torque_transient.py

AAT_j = mean_t |τ_j(t)| over the protocol's 3000 steps (Eq. 29), so a start transient's few large torques can
weigh as much as the rest of the episode. For each agent of ``--agents`` (``ALGO:PATH`` as ``python -m
slgail_paper.evaluate`` takes them, or ``computed_torque``; default: the shipped general agents' first seeds, the
shipped paper-curve SL-GAIL and computed torque), on DFENV from the protocol's start:

- ``AAT``: the paper's metric, per joint;
- ``first H steps`` and ``other steps``: the two parts of that mean (each part's Σ|τ_j| over all 3000 steps), which
  add up to it; ``H`` is ``--horizon`` (default 100 steps, 1 s);
- ``mean |τ| after H`` and ``AAE after H``: what the agent spends and reaches once it is on the curve.

``inverse dynamics``: mean |τ_j| of M(θ_d) θ̈_d + C(θ_d, θ̇_d) θ̇_d + G(θ_d) along θ_d(t) = IK(x_d(t)), the paper
reference projected into the reachable shell (:func:`phantom_omni.dynamics.inverse_kinematics`), the elbow branch of
the protocol's start: the torque that following the curve exactly needs, with no transient and no feedback.
Writes ``OUTPUT.{json,md}`` (``--output``, default ``benchmarks/results/general/torque_transient``).
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from phantom_omni import dynamics  # noqa: E402
from phantom_omni.env import PROTOCOL_INITIAL_THETA  # noqa: E402
from phantom_omni.references import PaperReference, Reference  # noqa: E402
from slgail_paper.evaluation import make_protocol_env, rollout  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"
DEFAULT_OUTPUT = RESULTS / "general" / "torque_transient"
DEFAULT_AGENTS = (
    "sac:trained-agents/general/sac/PhantomOmniTracking-v0_1",
    "recurrent_sac:trained-agents/general/recurrent_sac/PhantomOmniTracking-v0_1",
    "sac_gail:trained-agents/general/sac_gail/PhantomOmniTracking-v0_1",
    "slgail:trained-agents/general/slgail/PhantomOmniTracking-v0_1",
    "slgail:trained-agents/slgail/PhantomOmniTracking-v0_3",
    "computed_torque",
)


def inverse_dynamics_torque(reference: Reference, duration: float, dt: float, elbow: float = 1.0,
                            oversample: int = 10) -> np.ndarray:
    """Mean |τ| per joint (N·m) of exactly following ``reference`` for ``duration`` seconds.

    θ_d = IK(x_d) on a grid ``oversample`` times finer than ``dt``, its derivatives by central differences, and
    τ = M θ̈ + C θ̇ + G (the plant's model, no friction).
    """
    step = dt / oversample
    t = np.arange(int(round(duration / step)) + 1) * step
    theta = np.unwrap(dynamics.inverse_kinematics(reference.position(t), elbow=elbow), axis=0)
    dtheta = np.gradient(theta, step, axis=0)
    ddtheta = np.gradient(dtheta, step, axis=0)
    mass, coriolis, grav = dynamics.model_matrices(theta, dtheta)
    tau = np.einsum("nij,nj->ni", mass, ddtheta) + np.einsum("nij,nj->ni", coriolis, dtheta) + grav
    return np.abs(tau).mean(axis=0)


def torque_split(torques: np.ndarray, errors: np.ndarray, horizon: int) -> dict[str, list[float]]:
    """The AAT of one episode (``torques``, ``errors``: (T, 3)) split at step ``horizon``."""
    torques, errors = np.abs(np.asarray(torques, dtype=float)), np.abs(np.asarray(errors, dtype=float))
    n = len(torques)
    if not 0 < horizon < n:
        raise ValueError(f"horizon must be between 1 and the episode's {n - 1} steps, got {horizon}")
    return {
        "aat": torques.mean(axis=0).tolist(),
        "first_steps": (torques[:horizon].sum(axis=0) / n).tolist(),
        "other_steps": (torques[horizon:].sum(axis=0) / n).tolist(),
        "mean_after": torques[horizon:].mean(axis=0).tolist(),
        "aae_after_mm": (errors[horizon:].mean(axis=0) * 1e3).tolist(),
    }


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--horizon", type=int, default=100, help="steps counted as the start transient (default 100: 1 s)")
    parser.add_argument("--agents", nargs="*", default=list(DEFAULT_AGENTS), help="ALGO:PATH or computed_torque")
    parser.add_argument("--output", type=Path, default=DEFAULT_OUTPUT,
                        help="where to write OUTPUT.md and OUTPUT.json (default: benchmarks/results/general/torque_transient)")
    args = parser.parse_args(argv)
    env = make_protocol_env("PhantomOmniTracking-v0")
    env.reset(seed=0)
    n_steps, dt = env.spec.max_episode_steps, env.unwrapped.dt
    if not 0 < args.horizon < n_steps:
        parser.error(f"--horizon must be between 1 and {n_steps - 1}, got {args.horizon}")
    elbow = 1.0 if PROTOCOL_INITIAL_THETA[2] >= 0 else -1.0

    from slgail_paper.agents import load_agent

    agents = {}
    for spec in args.agents:
        agent = load_agent(spec)
        vn = None if agent.vec_normalize_path is None else str(agent.vec_normalize_path)
        ro = rollout(agent.policy, seeds=[0], env_kwargs=agent.env_kwargs, vec_normalize=vn)
        agents[spec] = torque_split(ro.torques[0], ro.errors[0], args.horizon)
    floor = inverse_dynamics_torque(PaperReference(), n_steps * dt, dt, elbow=elbow)
    command = shlex.join(["python", "benchmarks/torque_transient.py", *(sys.argv[1:] if argv is None else argv)])
    result = {"command": command, "horizon": args.horizon, "n_steps": n_steps, "agents": agents,
              "inverse_dynamics_mean_abs_torque": floor.tolist()}

    fmt = lambda v, d=4: " / ".join(f"{x:.{d}f}" for x in v)  # noqa: E731
    k = args.horizon
    lines = ["# The protocol's joint torque: start transient and tracking", "", f"Command: `{command}`", "",
             f"DFENV from the protocol's start, evaluation seed 0, {n_steps} steps; N·m per joint 1 / 2 / 3 (AAE in mm, "
             f"X / Y / Z). The first {k} steps' and the other steps' parts add up to the AAT (see the script's "
             "docstring).", "",
             f"| agent | AAT | first {k} steps | other steps | mean \\|τ\\| after step {k} | AAE after step {k} (mm) |",
             "|---|---|---|---|---|---|"]
    lines += [f"| `{spec}` | {fmt(v['aat'])} | {fmt(v['first_steps'])} | {fmt(v['other_steps'])} | "
              f"{fmt(v['mean_after'])} | {fmt(v['aae_after_mm'], 2)} |" for spec, v in agents.items()]
    lines += ["", f"Inverse dynamics of following the reachable projection of the paper reference exactly: mean |τ| "
              f"{fmt(floor)} N·m.", ""]
    report = "\n".join(lines)
    print(report)
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.with_name(args.output.name + ".md").write_text(report)
    args.output.with_name(args.output.name + ".json").write_text(json.dumps(result, indent=1))
    return result


if __name__ == "__main__":
    main()
