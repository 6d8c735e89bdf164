"""SAC against CAPSSAC on Pendulum-v1: return, action smoothness and training time, side by side.

    python benchmarks/caps_pendulum.py --steps 15000 --seeds 0 1 2

For each seed, SB3's SAC and CAPSSAC (``--temporal``, ``--spatial``, ``--noise``) train with the same settings
(rl-zoo's Pendulum SAC values: lr 1e-3, γ 0.9; one torch thread) one after the other in one process; each is then
run deterministically on ``--episodes`` evaluation episodes (seeds 1000, 1001, ...). Per run: mean return,
mean |a_t − a_{t−1}| per step (N·m, Pendulum's torque) and the training seconds; the ratio of CAPSSAC's
training time to SAC's is measured within each seed (the machine's speed drifts between seeds). Writes
``benchmarks/results/caps_pendulum.{json,md}``.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402
from stable_baselines3 import SAC  # noqa: E402

from sb3_slgail import CAPSSAC  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"
ENV = "Pendulum-v1"
SETTINGS = dict(learning_rate=1e-3, gamma=0.9, learning_starts=1000, buffer_size=100_000, batch_size=256, device="cpu")


def evaluate(model, episodes: int) -> dict:
    env = gym.make(ENV)
    returns, changes = [], []
    for episode in range(episodes):
        obs, _ = env.reset(seed=1000 + episode)
        previous, total, done = None, 0.0, False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            if previous is not None:
                changes.append(float(np.abs(action - previous).mean()))
            previous = action
            obs, reward, terminated, truncated, _ = env.step(action)
            total += float(reward)
            done = terminated or truncated
        returns.append(total)
    return {"return": float(np.mean(returns)), "action_change": float(np.mean(changes))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=15_000)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--temporal", type=float, default=1.0)
    parser.add_argument("--spatial", type=float, default=1.0)
    parser.add_argument("--noise", type=float, default=0.05)
    parser.add_argument("--output", type=Path, default=RESULTS / "caps_pendulum")
    args = parser.parse_args()
    torch.set_num_threads(1)

    runs = []
    for seed in args.seeds:
        for name in ("SAC", "CAPSSAC"):
            if name == "SAC":
                model = SAC("MlpPolicy", ENV, seed=seed, **SETTINGS)
            else:
                model = CAPSSAC("MlpPolicy", ENV, seed=seed, temporal_smoothness=args.temporal,
                                spatial_smoothness=args.spatial, smoothness_noise_std=args.noise, **SETTINGS)
            start = time.perf_counter()
            model.learn(args.steps)
            seconds = time.perf_counter() - start
            runs.append({"algorithm": name, "seed": seed, "seconds": seconds, **evaluate(model, args.episodes)})
            print(runs[-1], flush=True)

    def of(name: str, key: str) -> list:
        return [run[key] for run in runs if run["algorithm"] == name]

    time_ratios = [c / s for s, c in zip(of("SAC", "seconds"), of("CAPSSAC", "seconds"))]
    summary = {
        name: {"return": float(np.median(of(name, "return"))), "action_change": float(np.median(of(name, "action_change")))}
        for name in ("SAC", "CAPSSAC")
    }
    result = {"command": "python benchmarks/caps_pendulum.py " + " ".join(
                  f"--{k} {' '.join(map(str, v)) if isinstance(v, list) else v}" for k, v in
                  [("steps", args.steps), ("seeds", args.seeds), ("episodes", args.episodes),
                   ("temporal", args.temporal), ("spatial", args.spatial), ("noise", args.noise)]),
              "runs": runs, "median": summary, "training_time_ratio_median": float(np.median(time_ratios))}
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.with_suffix(".json").write_text(json.dumps(result, indent=2) + "\n")
    lines = [
        "# SAC and CAPSSAC on Pendulum-v1", "",
        f"Command: `{result['command']}`", "",
        f"Settings: {', '.join(f'{k} {v}' for k, v in SETTINGS.items())}; CAPS λ_T {args.temporal}, λ_S {args.spatial}, "
        f"σ {args.noise}; {args.episodes} deterministic evaluation episodes per run.", "",
        "| algorithm | seed | return | mean abs action change per step (N·m) | training (s) |",
        "|---|---|---|---|---|",
        *[f"| {r['algorithm']} | {r['seed']} | {r['return']:.1f} | {r['action_change']:.3f} | {r['seconds']:.0f} |" for r in runs],
        "",
        "| median over seeds | return | mean abs action change per step (N·m) |", "|---|---|---|",
        *[f"| {name} | {v['return']:.1f} | {v['action_change']:.3f} |" for name, v in summary.items()],
        "",
        f"CAPSSAC's training time / SAC's, median of the per-seed ratios: {result['training_time_ratio_median']:.2f}.",
    ]
    args.output.with_suffix(".md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
