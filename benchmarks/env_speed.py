"""Plant speed on one core: single-env ``step`` throughput and batched dynamics throughput.

    python benchmarks/env_speed.py

Targets (the plant issue): ≥ 30,000 env steps/s (``gym.make`` env, random actions) and ≥ 2,000,000
state-steps/s for the batched RK4 at N = 1024. Writes ``benchmarks/results/env_speed.{json,md}``.
Each number is the best of ``--repeats`` timed blocks (the machine is shared; the best block is the
least disturbed one).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import phantom_omni  # noqa: E402,F401
from phantom_omni import dynamics  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"


def env_steps_per_second(env: gym.Env, n: int) -> float:
    actions = np.random.default_rng(0).uniform(-5, 5, size=(n, 3)).astype(np.float32)
    env.reset(seed=0)
    start = time.perf_counter()
    for a in actions:
        if env.step(a)[3]:
            env.reset()
    return n / (time.perf_counter() - start)


def batched_state_steps_per_second(n_states: int, n_steps: int, substeps: int) -> float:
    rng = np.random.default_rng(0)
    q = np.ascontiguousarray(rng.uniform(-1, 1, (n_states, 3)))
    dq = np.zeros((n_states, 3))
    tau = np.ascontiguousarray(rng.uniform(-0.5, 0.5, (n_states, 3)))
    integ = dynamics.Integrator(0.01, substeps)
    integ.step(q, dq, tau)  # compile/warm
    start = time.perf_counter()
    for _ in range(n_steps):
        integ.step(q, dq, tau)
    return n_states * n_steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=30_000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    wrapped = gym.make("PhantomOmniTracking-v0")
    disturbed = gym.make("PhantomOmniTrackingDisturbed-v0")
    env_steps_per_second(wrapped, 100)  # compile/warm
    rows = {
        "env.step, gym.make(PhantomOmniTracking-v0)": max(env_steps_per_second(wrapped, args.steps) for _ in range(args.repeats)),
        "env.step, gym.make(PhantomOmniTrackingDisturbed-v0)": max(env_steps_per_second(disturbed, args.steps) for _ in range(args.repeats)),
        "env.step, unwrapped env": max(env_steps_per_second(wrapped.unwrapped, args.steps) for _ in range(args.repeats)),
        "batched RK4, N=1024, 1 sub-step (state-steps/s)": max(batched_state_steps_per_second(1024, 300, 1) for _ in range(args.repeats)),
        "batched RK4, N=1024, 4 sub-steps (state-steps/s)": max(batched_state_steps_per_second(1024, 100, 4) for _ in range(args.repeats)),
        "batched RK4, N=1, 1 sub-step (state-steps/s)": max(batched_state_steps_per_second(1, 30_000, 1) for _ in range(args.repeats)),
    }
    targets = {
        "env.step, gym.make(PhantomOmniTracking-v0)": 30_000,
        "batched RK4, N=1024, 1 sub-step (state-steps/s)": 2_000_000,
    }
    lines = ["# Plant speed (one core)", "", "Command: `python benchmarks/env_speed.py`", "",
             "| measurement | per second | target | ratio to target |", "|---|---|---|---|"]
    for name, value in rows.items():
        target = targets.get(name)
        lines.append(f"| {name} | {value:,.0f} | {f'{target:,}' if target else '–'} | {f'{value / target:.2f}' if target else '–'} |")
    report = "\n".join(lines) + "\n"
    print(report)
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "env_speed.md").write_text(report)
    (RESULTS / "env_speed.json").write_text(json.dumps(
        {"per_second": rows, "targets": targets, "python": platform.python_version(), "machine": platform.machine(),
         "numpy": np.__version__}, indent=1))


if __name__ == "__main__":
    main()
