"""How much the trained discriminator's reward changes when the tip misses the expert's path by a few mm.

    python benchmarks/discriminator_sensitivity.py
    python benchmarks/discriminator_sensitivity.py --agent slgail:PATH DEMONSTRATIONS --agent ...

SL-GAIL learns only from the discriminator's logit f(s, a) (the "logit" reward, DESIGN.md), so the
precision it can reach on an axis is bounded by how much f falls when the tip is a few mm further from
the reference than the expert's. This measures it on the expert's own transitions: for each
demonstration step, move the tip by δ along one axis — the position x and the error e = x − x_d
together, so the state stays consistent (the velocities, the reference and the action unchanged) —
and average f(shifted) − f(original) over all steps. A reward that drops little within ±5 mm gives the
generator little to climb towards the expert's precision (compare the env reward −‖e‖/ϵ, ϵ = 20 mm, that
the experts were trained on: −0.25 per step at 5 mm).

The discriminator sees VecNormalize-scaled observations (the training's statistics, as in training),
where the error's standard deviation is that of everything the replay buffer ever held (≈ 50 mm per
axis after 60k steps, the early untrained episodes included), and a gradient penalty of weight λ keeps
‖∇f‖ near 1 in those units — both limit how steep f can be around the expert. (An option that
standardised the discriminator's input by the demonstrations' spread made f steeper but SL-GAIL no
more precise; it was removed in 0.2.0, its numbers are in ``benchmarks/results/discriminator_sensitivity.md``.)
Each ``--agent`` is
``ALGO:PATH DEMONSTRATIONS`` (ALGO ``slgail`` or ``sac_gail``, PATH as ``python -m slgail_paper.evaluate``
takes it, with its ``vecnormalize.pkl``); default: the shipped SL-GAIL with its demonstrations.
Writes ``benchmarks/results/discriminator_sensitivity.{json,md}``.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from slgail_paper.agents import load_agent  # noqa: E402
from sb3_slgail.demonstrations import flatten_transitions, load_demonstrations  # noqa: E402
from sb3_slgail.files import read_vecnormalize  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"
SHIPPED = (("slgail:trained-agents/slgail/PhantomOmniTracking-v0_3", "trained-agents/slgail/PhantomOmniTracking-v0_3/demonstrations"),)
SHIFTS_MM = (-10.0, -5.0, -2.0, -1.0, 1.0, 2.0, 5.0, 10.0)
POSITION, ERROR = slice(6, 9), slice(18, 21)  # x and e in the 24-float state (SPEC §3, Eq. 20)


def shifted(obs: np.ndarray, axis: int, shift_m: float) -> np.ndarray:
    """The observations with the tip moved by ``shift_m`` along ``axis``: x and e = x − x_d together."""
    out = obs.copy()
    out[:, POSITION.start + axis] += shift_m
    out[:, ERROR.start + axis] += shift_m
    return out


def sensitivity(spec: str, demonstrations: str) -> dict:
    """Mean logit change per axis and shift over the demonstration transitions of one trained agent."""
    agent = load_agent(spec)
    model = agent.policy
    if not hasattr(model, "discriminator_logits"):
        raise ValueError(f"{spec}: not an adversarial-imitation model (slgail or sac_gail)")
    statistics = None if agent.vec_normalize_path is None else read_vecnormalize(agent.vec_normalize_path)
    flat = flatten_transitions(load_demonstrations(demonstrations, model))
    obs, acts, next_obs = flat["obs"], flat["acts"], flat["next_obs"]
    logits = lambda o, o_next: model.discriminator_logits(o, acts, o_next, flat["dones"], vec_normalize=statistics)  # noqa: E731
    base = logits(obs, next_obs)
    change = {}
    for axis, name in enumerate("XYZ"):
        change[name] = [float((logits(shifted(obs, axis, d * 1e-3), shifted(next_obs, axis, d * 1e-3)) - base).mean())
                        for d in SHIFTS_MM]
    std = None if statistics is None else (np.sqrt(statistics.obs_rms.var[ERROR]) * 1e3).tolist()
    return {"agent": spec, "demonstrations": demonstrations, "gradient_penalty": float(model.gradient_penalty),
            "error_std_in_discriminator_input_mm": std,
            "n_transitions": int(len(acts)), "expert_abs_error_mm": (np.abs(obs[:, ERROR]).mean(axis=0) * 1e3).tolist(),
            "logit_mean": float(base.mean()), "logit_std": float(base.std()), "error_std_in_normalisation_mm": std,
            "shifts_mm": list(SHIFTS_MM), "logit_change": change}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--agent", nargs=2, action="append", metavar=("ALGO:PATH", "DEMONSTRATIONS"),
                        help="a trained GAIL agent and the demonstrations it learnt from; repeatable")
    args = parser.parse_args()
    pairs = [tuple(p) for p in args.agent] if args.agent else list(SHIPPED)
    rows = [sensitivity(spec, demos) for spec, demos in pairs]
    command = "python benchmarks/discriminator_sensitivity.py" + (
        "" if pairs == list(SHIPPED) else "".join(f" --agent {s} {d}" for s, d in pairs))
    head = " | ".join(f"{d:+g}" for d in SHIFTS_MM)
    lines = ["# How steep the discriminator's reward is around the expert", "", f"Command: `{command}` (see its docstring).", "",
             "Mean change of the logit reward f(s, a) over the demonstration transitions when the tip is moved by δ mm "
             "along one axis (x and e together). For scale: the logit's standard deviation across the expert's own "
             "transitions, and the env reward −‖e‖/ϵ the experts learnt from changes by −0.05 per mm.", ""]
    for row in rows:
        std = row["error_std_in_discriminator_input_mm"]
        where = "the VecNormalize statistics"
        lines += [f"`{row['agent']}` (λ = {row['gradient_penalty']:g}; {row['n_transitions']} transitions of "
                  f"`{row['demonstrations']}`, expert |e| {' / '.join(f'{v:.1f}' for v in row['expert_abs_error_mm'])} mm; "
                  f"logit {row['logit_mean']:.2f} ± {row['logit_std']:.2f}"
                  + ("" if std is None else f"; e's std in the discriminator's input scale, {where}: "
                          f"{' / '.join(f'{v:.0f}' for v in std)} mm")
                  + "):", "", f"| axis | {head} |", "|---|" + "---|" * len(SHIFTS_MM)]
        lines += [f"| {axis} | " + " | ".join(f"{v:+.3f}" for v in values) + " |" for axis, values in row["logit_change"].items()]
        lines.append("")
    report = "\n".join(lines)
    print(report)
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "discriminator_sensitivity.md").write_text(report)
    (RESULTS / "discriminator_sensitivity.json").write_text(json.dumps({"command": command, "agents": rows}, indent=1))


if __name__ == "__main__":
    main()
