"""SACGAIL against imitation's own ``GAIL(gen_algo=SAC)``: env steps to reach 90 % of the expert's return.

    python benchmarks/gail_vs_imitation.py --steps 15000 --seeds 0

Same expert data (10 episodes of a hand-written Pendulum-v1 swing-up expert, about −150 per episode),
same env, same seeds, the same SAC generator settings (net [64, 64], γ 0.98, learning_starts 1000,
batch 256) and one torch thread. The generator's deterministic policy is evaluated every
``--eval-every`` env steps on 5 episodes of the true env reward. "90 % of the expert's return" is
read as 90 % of the expert's return gap over uniform random actions (Pendulum's returns are negative):
``random + 0.9 (expert − random)``. Configurations:

* ``sacgail`` — ours, its defaults (discriminator on imitation's ``BasicRewardNet`` (256,), trained
  every gradient step on 256 vs 256, rewards relabelled at sample time);
* ``imitation_default`` — imitation's defaults for an SAC generator: ``gen_train_timesteps`` = 1 (a
  round per env step), 2 discriminator updates per round, ``BasicRewardNet`` (32, 32) with input
  normalisation; ``demo_batch_size`` 256 (it has no default);
* ``imitation_tuned`` — the best setting found in a small sweep: a round per episode
  (``gen_train_timesteps`` 200), 4 discriminator updates per round, reward net (256,), generator
  replay of 2000 transitions.

Writes ``benchmarks/results/gail_vs_imitation.{json,md,png}``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any, Callable

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("TQDM_DISABLE", "1")  # imitation's per-round progress bar

import numpy as np  # noqa: E402
import torch  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from pendulum_expert import PendulumExpert  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"
RANDOM_RETURN = -1160.0  # uniform random actions on Pendulum-v1 (tests/test_gail_learning.py)
SAC_SETTINGS: dict[str, Any] = dict(learning_starts=1000, gamma=0.98, batch_size=256, policy_kwargs=dict(net_arch=[64, 64]))
CONFIGS = ("sacgail", "imitation_default", "imitation_tuned")


def _evaluator(seed: int) -> Callable[[Any], float]:
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.evaluation import evaluate_policy

    env = make_vec_env("Pendulum-v1", n_envs=1, seed=10_000 + seed)
    return lambda policy: float(evaluate_policy(policy, env, n_eval_episodes=5, deterministic=True)[0])


def run(config: str, seed: int, steps: int, eval_every: int, demos: list) -> dict[str, Any]:
    """Train one configuration; returns its curve [(env steps, eval return, wall s)]."""
    from stable_baselines3 import SAC
    from stable_baselines3.common.env_util import make_vec_env

    torch.set_num_threads(1)
    evaluate = _evaluator(seed)
    venv = make_vec_env("Pendulum-v1", n_envs=1, seed=seed)
    curve: list[tuple[int, float, float]] = []
    start = time.perf_counter()
    if config == "sacgail":
        from stable_baselines3.common.callbacks import BaseCallback

        from sb3_slgail import SACGAIL

        model = SACGAIL("MlpPolicy", venv, demonstrations=demos, seed=seed, device="cpu", **SAC_SETTINGS)

        class Every(BaseCallback):
            def _on_step(self) -> bool:
                if self.num_timesteps % eval_every == 0:
                    curve.append((self.num_timesteps, evaluate(model), time.perf_counter() - start))
                return True

        model.learn(steps, callback=Every())
        return {"curve": curve}
    from imitation.algorithms.adversarial.gail import GAIL
    from imitation.rewards.reward_nets import BasicRewardNet
    from imitation.util.logger import configure

    gen = SAC("MlpPolicy", venv, seed=seed, device="cpu", **SAC_SETTINGS)
    if config == "imitation_default":
        net = BasicRewardNet(venv.observation_space, venv.action_space)
        kwargs: dict[str, Any] = {}
    else:
        net = BasicRewardNet(venv.observation_space, venv.action_space, hid_sizes=(256,))
        kwargs = dict(gen_train_timesteps=200, n_disc_updates_per_round=4, gen_replay_buffer_capacity=2000)
    trainer = GAIL(demonstrations=demos, demo_batch_size=256, venv=venv, gen_algo=gen, reward_net=net,
                   custom_logger=configure(format_strs=[]), allow_variable_horizon=True, **kwargs)
    next_eval = eval_every

    def on_round(_: int) -> None:
        nonlocal next_eval
        while gen.num_timesteps >= next_eval:
            curve.append((next_eval, evaluate(gen), time.perf_counter() - start))
            next_eval += eval_every

    trainer.train(steps, callback=on_round)
    return {"curve": curve}


def first_reaching(curve: list, threshold: float) -> int | None:
    return next((int(step) for step, value, _ in curve if value >= threshold), None)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=15_000)
    parser.add_argument("--eval-every", type=int, default=1000)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--configs", nargs="+", choices=CONFIGS, default=list(CONFIGS))
    parser.add_argument("--default-steps", type=int, default=None,
                        help="budget of imitation_default (it re-enters learn() every env step: ~4 env steps/s here)")
    args = parser.parse_args()
    from sb3_slgail.demonstrations import collect_demonstrations

    demos = collect_demonstrations(PendulumExpert(), "Pendulum-v1", n_episodes=10, seed=0)
    expert = float(np.mean([t.rews.sum() for t in demos]))
    threshold = RANDOM_RETURN + 0.9 * (expert - RANDOM_RETURN)
    out = RESULTS / "gail_vs_imitation.json"
    results: dict[str, Any] = json.loads(out.read_text()) if out.exists() else {}
    results.update({"expert_return": expert, "random_return": RANDOM_RETURN, "threshold": threshold,
                    "steps": args.steps, "eval_every": args.eval_every})
    runs = results.setdefault("runs", {})
    results.setdefault("commands", []).append("python benchmarks/gail_vs_imitation.py " + " ".join(sys.argv[1:]))
    for seed in args.seeds:
        for config in args.configs:
            print(f"[{config} seed {seed}] training {args.steps} steps", flush=True)
            budget = args.default_steps if (config == "imitation_default" and args.default_steps) else args.steps
            rec = run(config, seed, budget, args.eval_every, demos)
            rec["budget"] = budget
            rec["steps_to_90"] = first_reaching(rec["curve"], threshold)
            rec["wall_time"] = rec["curve"][-1][2] if rec["curve"] else None
            runs[f"{config}/seed{seed}"] = rec
            print(f"[{config} seed {seed}] curve {[round(v) for _, v, _ in rec['curve']]}; steps to 90 %: "
                  f"{rec['steps_to_90']}", flush=True)
            RESULTS.mkdir(parents=True, exist_ok=True)
            out.write_text(json.dumps(results, indent=1))
    report(results)


def report(results: dict[str, Any]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lines = ["# SACGAIL vs imitation's GAIL(gen_algo=SAC), Pendulum-v1", "",
             "Commands (settings in the script's docstring; runs of the same name replace earlier ones):",
             *[f"`{c}`" for c in results.get("commands", [])], "",
             f"Expert return {results['expert_return']:.0f}, random {results['random_return']:.0f}; target "
             f"(90 % of the gap) {results['threshold']:.0f}. Evaluation: deterministic, 5 episodes, every "
             f"{results['eval_every']} env steps. Load average at the end: "
             f"{', '.join(f'{v:.1f}' for v in os.getloadavg())} on {os.cpu_count()} CPUs.", "",
             "| run | env steps to 90 % | best return | final return | wall time (s) |", "|---|---|---|---|---|"]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    colors = {"sacgail": "#2ca02c", "imitation_default": "#7f7f7f", "imitation_tuned": "#9467bd"}
    for name, rec in sorted(results["runs"].items()):
        curve = rec["curve"]
        values = [v for _, v, _ in curve]
        reached = rec["steps_to_90"]
        lines.append(f"| {name} | {'not within ' + str(rec.get('budget', results['steps'])) if reached is None else reached} | "
                     f"{max(values):.0f} | {values[-1]:.0f} | {rec['wall_time']:.0f} |")
        ax.plot([s for s, _, _ in curve], values, marker="o", ms=3, color=colors.get(name.split("/")[0]), label=name)
    ax.axhline(results["threshold"], color="black", ls="--", lw=1, label="90 % of expert gap")
    ax.axhline(results["expert_return"], color="black", ls=":", lw=1, label="expert")
    ax.set_xlabel("env steps")
    ax.set_ylabel("evaluation return (true reward)")
    ax.set_title("Pendulum-v1: GAIL with an SAC generator")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(RESULTS / "gail_vs_imitation.png", dpi=90)
    (RESULTS / "gail_vs_imitation.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
