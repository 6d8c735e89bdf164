"""Training speed: gradient steps/s of RecurrentSAC vs SB3's SAC, one torch thread.

    python benchmarks/recurrent_sac_speed.py [--rounds 5] [--steps 60] [--profile]

Both train on 256 transitions per gradient step (RecurrentSAC: 16 windows × 16 steps) with the same MLP
sizes ([256, 256] actor head and critics; RecurrentSAC's actor adds its 128-unit LSTM), from buffers
filled with the same number of random transitions of the plant (``PhantomOmniTracking-v0``, 24-dim
observations). The algorithms are timed alternately, ``--steps`` gradient steps per block, for
``--rounds`` rounds, so machine load hits both alike; the ratio is that of the median blocks.
Target (issue 3): RecurrentSAC / SAC ≥ 0.6. Variants (recurrent critic, burn-in) are timed alongside,
for information. ``--profile`` prints where RecurrentSAC's time goes. Writes
``benchmarks/results/recurrent_sac_speed.{json,md}``.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import platform
import pstats
import time
from pathlib import Path
from typing import Callable, Dict

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import torch as th  # noqa: E402
from stable_baselines3 import SAC  # noqa: E402
from stable_baselines3.common.base_class import BaseAlgorithm  # noqa: E402
from stable_baselines3.common.logger import configure  # noqa: E402

import phantom_omni  # noqa: E402,F401
from sb3_slgail import RecurrentSAC  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"
BATCH_SIZE = 256
NET_ARCH = [256, 256]


def filled(make: Callable[..., BaseAlgorithm], env_id: str, n_transitions: int, seed: int) -> BaseAlgorithm:
    """A model whose buffer holds ``n_transitions`` random-action transitions (``learn`` before ``learning_starts``)."""
    model = make(env_id, learning_starts=n_transitions + 1, batch_size=BATCH_SIZE, seed=seed, buffer_size=100_000)
    model.learn(n_transitions)
    model.set_logger(configure(None, []))
    return model


def candidates() -> Dict[str, Callable[..., BaseAlgorithm]]:
    lstm = dict(net_arch=NET_ARCH, lstm_hidden_size=128, n_lstm_layers=1)
    return {
        "SAC": lambda env, **kw: SAC("MlpPolicy", env, policy_kwargs=dict(net_arch=NET_ARCH), **kw),
        "RecurrentSAC": lambda env, **kw: RecurrentSAC("MlpLstmPolicy", env, sequence_length=16, policy_kwargs=lstm, **kw),
        "RecurrentSAC, burn_in=8": lambda env, **kw: RecurrentSAC(
            "MlpLstmPolicy", env, sequence_length=16, burn_in=8, policy_kwargs=lstm, **kw
        ),
        "RecurrentSAC, critic LSTM": lambda env, **kw: RecurrentSAC(
            "MlpLstmPolicy", env, sequence_length=16, policy_kwargs={**lstm, "enable_critic_lstm": True}, **kw
        ),
    }


def steps_per_second(model: BaseAlgorithm, n_steps: int) -> float:
    start = time.perf_counter()
    model.train(gradient_steps=n_steps, batch_size=BATCH_SIZE)
    return n_steps / (time.perf_counter() - start)


def profile(model: BaseAlgorithm, n_steps: int, lines: int = 18) -> str:
    profiler = cProfile.Profile()
    profiler.runcall(model.train, gradient_steps=n_steps, batch_size=BATCH_SIZE)
    out = io.StringIO()
    pstats.Stats(profiler, stream=out).sort_stats("tottime").print_stats(lines)
    return out.getvalue()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="PhantomOmniTracking-v0")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--steps", type=int, default=60, help="gradient steps per timed block")
    parser.add_argument("--transitions", type=int, default=5000, help="random transitions in each buffer")
    parser.add_argument("--profile", action="store_true")
    parser.add_argument("--output", type=Path, default=RESULTS / "recurrent_sac_speed")
    args = parser.parse_args()
    th.set_num_threads(1)

    models = {name: filled(make, args.env, args.transitions, seed=0) for name, make in candidates().items()}
    for model in models.values():
        steps_per_second(model, 5)  # warm-up
    blocks: Dict[str, list] = {name: [] for name in models}
    for round_index in range(args.rounds):
        for name, model in models.items():
            blocks[name].append(steps_per_second(model, args.steps))
        ratio = blocks["RecurrentSAC"][-1] / blocks["SAC"][-1]
        print(f"round {round_index + 1}: " + ", ".join(f"{n} {v[-1]:.1f}" for n, v in blocks.items()) + f"  ratio {ratio:.2f}")

    medians = {name: float(np.median(values)) for name, values in blocks.items()}
    ratios = {name: medians[name] / medians["SAC"] for name in medians}
    print(f"RecurrentSAC / SAC gradient steps/s: {ratios['RecurrentSAC']:.2f} (target ≥ 0.6)")
    profile_text = profile(models["RecurrentSAC"], args.steps) if args.profile else ""
    if profile_text:
        print(profile_text)

    record = {
        "command": "python benchmarks/recurrent_sac_speed.py " + " ".join(
            f"--{k} {v}" for k, v in [("rounds", args.rounds), ("steps", args.steps)]
        ) + (" --profile" if args.profile else ""),
        "env": args.env,
        "batch_transitions": BATCH_SIZE,
        "net_arch": NET_ARCH,
        "recurrent": {"sequence_length": 16, "windows": BATCH_SIZE // 16, "lstm_hidden_size": 128, "n_lstm_layers": 1},
        "torch_threads": th.get_num_threads(),
        "torch": th.__version__,
        "machine": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "load_average": os.getloadavg(),
        "blocks_steps_per_s": blocks,
        "median_steps_per_s": medians,
        "ratio_to_sac": ratios,
        "target_ratio": 0.6,
    }
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.with_suffix(".json").write_text(json.dumps(record, indent=2) + "\n")
    rows = "\n".join(f"| {name} | {medians[name]:.1f} | {ratios[name]:.2f} |" for name in medians)
    args.output.with_suffix(".md").write_text(
        "# RecurrentSAC training speed (one torch thread)\n\n"
        f"Command: `{record['command']}`\n\n"
        f"{BATCH_SIZE} transitions per gradient step (RecurrentSAC: 16 windows × 16 steps), MLPs {NET_ARCH}, "
        f"LSTM 128 × 1, env `{args.env}`; blocks of {args.steps} gradient steps timed alternately over "
        f"{args.rounds} rounds, median block shown. Load average during the run: "
        f"{', '.join(f'{x:.1f}' for x in record['load_average'])} on {record['cpus']} CPUs (shared machine).\n\n"
        "| algorithm | gradient steps/s | ratio to SAC |\n|---|---|---|\n"
        f"{rows}\n\nTarget: RecurrentSAC / SAC ≥ 0.6.\n"
        + (f"\n## Profile of RecurrentSAC.train (tottime)\n\n```\n{profile_text.strip()}\n```\n" if profile_text else "")
    )


if __name__ == "__main__":
    main()
