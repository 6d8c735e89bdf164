"""Memory benchmark: RecurrentSAC vs SB3's SAC on ``PendulumNoVel-v1`` (Pendulum without the velocity).

    python benchmarks/pendulum_novel.py [--algos recurrent_sac sac] [--seeds 0 1 2] [--steps 50000]

``PendulumNoVel-v1`` is registered by ``rl_zoo3.import_envs``; its observation is (cos θ, sin θ) only, so a
policy must infer the velocity from the history. Each (algorithm, seed) run trains for ``--steps`` steps,
records a learning curve (5 deterministic episodes every 10k steps, wall time included; its training
time includes these evaluations), then returns the mean return of ``--eval-episodes`` deterministic
episodes, and is written to
``benchmarks/results/pendulum_novel/<algo>_seed<k>.json`` (so runs can be made one at a time); the summary
``benchmarks/results/pendulum_novel.{json,md}`` gathers every run file present. Target (issue 3):
RecurrentSAC median ≥ −250 at 50k steps (rl-zoo's RecurrentPPO: −218 ± 140 at 100k steps).

The critic needs the velocity too, so RecurrentSAC runs with a recurrent critic here
(``enable_critic_lstm=True``); SAC uses rl-zoo's Pendulum hyperparameters (learning rate 1e-3).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path
from typing import Any, Callable, Dict

os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import rl_zoo3.import_envs  # noqa: E402,F401  (registers PendulumNoVel-v1)
import torch as th  # noqa: E402
from stable_baselines3 import SAC  # noqa: E402
from stable_baselines3.common.base_class import BaseAlgorithm  # noqa: E402
from stable_baselines3.common.callbacks import BaseCallback  # noqa: E402
from stable_baselines3.common.evaluation import evaluate_policy  # noqa: E402
from stable_baselines3.common.monitor import Monitor  # noqa: E402

from sb3_slgail import RecurrentSAC  # noqa: E402

ENV_ID = "PendulumNoVel-v1"
RESULTS = Path(__file__).resolve().parent / "results"

HYPERPARAMETERS: Dict[str, Dict[str, Any]] = {
    "recurrent_sac": dict(
        learning_rate=1e-3,
        learning_starts=1000,
        batch_size=256,
        sequence_length=16,
        burn_in=0,
        hidden_state_init="stored",
        policy_kwargs=dict(net_arch=[256, 256], lstm_hidden_size=128, enable_critic_lstm=True),
    ),
    "sac": dict(learning_rate=1e-3, learning_starts=1000, batch_size=256, policy_kwargs=dict(net_arch=[256, 256])),
}
MAKERS: Dict[str, Callable[..., BaseAlgorithm]] = {
    "recurrent_sac": lambda env, **kw: RecurrentSAC("MlpLstmPolicy", env, **kw),
    "sac": lambda env, **kw: SAC("MlpPolicy", env, **kw),
}


class LearningCurve(BaseCallback):
    """Every ``every`` steps: the mean return of ``n_episodes`` deterministic episodes (own eval env, seeded)."""

    def __init__(self, every: int, n_episodes: int, seed: int, label: str):
        super().__init__()
        self.every, self.n_episodes, self.label = every, n_episodes, label
        self.eval_env = Monitor(gym.make(ENV_ID))
        self.eval_env.reset(seed=20_000 + seed)
        self.points: list = []
        self.start = time.perf_counter()

    def _on_step(self) -> bool:
        if self.num_timesteps % self.every == 0:
            mean_return, _ = evaluate_policy(self.model, self.eval_env, n_eval_episodes=self.n_episodes, deterministic=True)
            self.points.append({"step": self.num_timesteps, "mean_return": float(mean_return),
                                "wall_time": time.perf_counter() - self.start})
            print(f"[{self.label}] step {self.num_timesteps}: return {mean_return:.1f} "
                  f"({self.points[-1]['wall_time']:.0f} s)", flush=True)
        return True


def run(algo: str, seed: int, steps: int, eval_episodes: int, curve_every: int = 10_000) -> Dict[str, Any]:
    """Train one (algorithm, seed), recording a learning curve (5 episodes every ``curve_every`` steps),
    then evaluate it deterministically on ``eval_episodes`` episodes."""
    hyperparameters = HYPERPARAMETERS[algo]
    model = MAKERS[algo](gym.make(ENV_ID), seed=seed, **hyperparameters)
    curve = LearningCurve(curve_every, 5, seed, f"{algo} seed {seed}")
    start = time.perf_counter()
    model.learn(steps, callback=curve)
    train_seconds = time.perf_counter() - start
    eval_env = Monitor(gym.make(ENV_ID))
    eval_env.reset(seed=10_000 + seed)
    mean_return, std_return = evaluate_policy(model, eval_env, n_eval_episodes=eval_episodes, deterministic=True)
    return {
        "curve": curve.points,
        "algo": algo,
        "seed": seed,
        "steps": steps,
        "eval_episodes": eval_episodes,
        "mean_return": float(mean_return),
        "std_return": float(std_return),
        "train_seconds": train_seconds,
        "hyperparameters": json.loads(json.dumps(hyperparameters, default=str)),
    }


def summarise(run_dir: Path, output: Path) -> None:
    """Gather every run file into ``output.{json,md}``: per (algorithm, steps), the median over seeds."""
    runs = [json.loads(path.read_text()) for path in sorted(run_dir.glob("*_seed*_*.json"))]
    groups: Dict[str, list] = {}
    for record in runs:
        groups.setdefault(f"{record['algo']} @ {record['steps']} steps", []).append(record)
    summary = {
        key: {
            "seeds": [r["seed"] for r in group],
            "mean_returns": [r["mean_return"] for r in group],
            "median_return": float(np.median([r["mean_return"] for r in group])),
            "train_minutes": [round(r["train_seconds"] / 60, 1) for r in group],
        }
        for key, group in sorted(groups.items())
    }
    for key, group in sorted(groups.items()):
        summary[key]["curve_median"] = _curve_median([r.get("curve", []) for r in group])
    output.with_suffix(".json").write_text(json.dumps({"env": ENV_ID, "summary": summary, "runs": runs}, indent=2) + "\n")
    rows = "\n".join(
        f"| {key} | {', '.join(map(str, s['seeds']))} | {', '.join(f'{x:.0f}' for x in s['mean_returns'])} "
        f"| {s['median_return']:.0f} | {', '.join(map(str, s['train_minutes']))} |"
        for key, s in summary.items()
    )
    output.with_suffix(".md").write_text(
        f"# {ENV_ID}: RecurrentSAC vs SAC\n\n"
        "Command: `python benchmarks/pendulum_novel.py --algos ALGO --seeds SEEDS --steps STEPS` "
        "(one run file per algorithm and seed under `pendulum_novel/`).\n\n"
        "Mean return of deterministic evaluation episodes after training. Target: RecurrentSAC median ≥ −250 "
        "at 50k steps (rl-zoo RecurrentPPO: −218 ± 140 at 100k).\n\n"
        "| run | seeds | mean return per seed | median | train minutes |\n|---|---|---|---|---|\n"
        f"{rows}\n\n"
        "Learning curves (5 deterministic episodes per point; median over seeds):\n\n"
        + "\n".join(f"- {key}: " + "; ".join(f"{p['step'] // 1000}k: {p['median']:.0f} (n={p['n']})" for p in s["curve_median"])
                    for key, s in summary.items()) + "\n"
    )


def _curve_median(curves: list) -> list:
    """Per curve step, the median over the runs that reached it (and how many did)."""
    by_step: Dict[int, list] = {}
    for curve in curves:
        for point in curve:
            by_step.setdefault(int(point["step"]), []).append(point["mean_return"])
    return [{"step": step, "median": float(np.median(values)), "n": len(values)} for step, values in sorted(by_step.items())]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--algos", nargs="+", choices=sorted(MAKERS), default=["recurrent_sac", "sac"])
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    parser.add_argument("--steps", type=int, default=50_000)
    parser.add_argument("--eval-episodes", type=int, default=10)
    parser.add_argument("--curve-every", type=int, default=10_000, help="learning-curve evaluation interval (steps)")
    parser.add_argument("--output", type=Path, default=RESULTS / "pendulum_novel")
    args = parser.parse_args()
    th.set_num_threads(1)

    run_dir = args.output  # one file per run; the summary is output.{json,md}
    run_dir.mkdir(parents=True, exist_ok=True)
    for seed in args.seeds:
        for algo in args.algos:
            record = run(algo, seed, args.steps, args.eval_episodes, args.curve_every)
            (run_dir / f"{algo}_seed{seed}_{args.steps}.json").write_text(json.dumps(record, indent=2) + "\n")
            print(f"{algo} seed {seed}: {record['mean_return']:.1f} ± {record['std_return']:.1f} "
                  f"after {args.steps} steps ({record['train_seconds'] / 60:.1f} min)", flush=True)
    summarise(run_dir, args.output)


if __name__ == "__main__":
    main()
