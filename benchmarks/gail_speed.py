"""What the adversarial part costs: env steps/s of SACGAIL vs SAC and SLGAIL vs RecurrentSAC.

    python benchmarks/gail_speed.py --rounds 4 --steps 300

Same env (``PhantomOmniTracking-v0``), same steps, same seeds, same networks, one torch thread; the
pairs are measured back to back, in alternating order, round after round, in one process. The
machine is a shared VM whose speed drifts by ±20 % from one round to the next, so each round's ratio
(GAIL variant / its base, measured seconds apart) is the unit: the median of the per-round ratios is
the result (target: ≥ 0.85, i.e. the adversarial part costs ≤ 15 %), with its quartiles; the ratio
of the median rates is reported beside it. Demonstrations: the
computed-torque controller. Writes ``benchmarks/results/gail_speed.{json,md}``.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import torch  # noqa: E402

import phantom_omni  # noqa: E402,F401
from phantom_omni.controllers import ComputedTorqueController  # noqa: E402
from sb3_slgail import SACGAIL, SLGAIL, RecurrentSAC  # noqa: E402
from sb3_slgail.demonstrations import collect_demonstrations  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"
ENV = "PhantomOmniTracking-v0"


def build(name: str, demos, seed: int):
    from stable_baselines3 import SAC

    common = dict(learning_starts=200, buffer_size=20_000, batch_size=256, seed=seed, device="cpu", verbose=0)
    if name == "SAC":
        return SAC("MlpPolicy", ENV, **common)
    if name == "SACGAIL":
        return SACGAIL("MlpPolicy", ENV, demonstrations=demos, **common)
    if name == "RecurrentSAC":
        return RecurrentSAC("MlpLstmPolicy", ENV, **common)
    if name == "SLGAIL":
        return SLGAIL("MlpLstmPolicy", ENV, demonstrations=demos, **common)
    raise ValueError(name)


def steps_per_second(model, steps: int) -> float:
    start = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    return steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--steps", type=int, default=300, help="env steps (one gradient step each) per round")
    args = parser.parse_args()
    torch.set_num_threads(1)
    demos = collect_demonstrations(ComputedTorqueController(), ENV, n_episodes=1, env_kwargs={"max_episode_steps": 1000})
    pairs = [("SAC", "SACGAIL"), ("RecurrentSAC", "SLGAIL")]
    models = {name: build(name, demos, seed=0) for pair in pairs for name in pair}
    for model in models.values():
        model.learn(250)  # past learning_starts, so every measured step trains
    rates: dict[str, list[float]] = {name: [] for name in models}
    for _ in range(args.rounds):
        for base, gail in pairs:
            for name in (base, gail) if _ % 2 == 0 else (gail, base):
                rates[name].append(steps_per_second(models[name], args.steps))
    medians = {name: float(np.median(r)) for name, r in rates.items()}
    paired = {gail: np.array(rates[gail]) / np.array(rates[base]) for base, gail in pairs}
    ratios = {gail: float(np.median(r)) for gail, r in paired.items()}
    quartiles = {gail: np.percentile(r, [25, 75]).tolist() for gail, r in paired.items()}
    ratio_of_medians = {gail: medians[gail] / medians[base] for base, gail in pairs}
    lines = ["# Cost of the adversarial part", "", f"Command: `python benchmarks/gail_speed.py --rounds {args.rounds} --steps {args.steps}`",
             "", "Env steps/s (one gradient step per env step, batch 256), median over rounds; ratio = median of the",
             "per-round ratios (each round measures a pair back to back), with its quartiles.",
             f"Load average at the end of the run: {', '.join(f'{v:.1f}' for v in os.getloadavg())} on {os.cpu_count()} CPUs.", "",
             "| algorithm | env steps/s | baseline | ratio (median of rounds) | quartiles | ratio of medians | target |",
             "|---|---|---|---|---|---|---|"]
    for base, gail in pairs:
        lines.append(f"| {base} | {medians[base]:.1f} | – | – | – | – | – |")
        lines.append(f"| {gail} | {medians[gail]:.1f} | {base} | {ratios[gail]:.3f} | "
                     f"{quartiles[gail][0]:.3f}–{quartiles[gail][1]:.3f} | {ratio_of_medians[gail]:.3f} | ≥ 0.85 |")
    report = "\n".join(lines) + "\n"
    print(report)
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "gail_speed.md").write_text(report)
    (RESULTS / "gail_speed.json").write_text(json.dumps({"rates": rates, "medians": medians, "ratios": ratios,
                                                         "ratio_quartiles": quartiles, "ratio_of_medians": ratio_of_medians,
                                                         "rounds": args.rounds, "steps": args.steps}, indent=1))


if __name__ == "__main__":
    main()
