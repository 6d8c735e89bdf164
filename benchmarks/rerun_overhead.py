"""Cost of Rerun logging: one 3000-step rollout, and SAC training with RerunCallback on vs off.

    python benchmarks/rerun_overhead.py            # writes benchmarks/results/rerun_overhead.{json,md}

1. *Rollout*: ``log_rollout`` + ``flush`` of a 3000-step DENV rollout (computed-torque controller)
   into a fresh ``.rrd``, median of ``--repeats`` (target ≤ 1 s). The rollout itself is not timed.
2. *Training*: two identical SB3 SAC models learn, one with ``RerunCallback`` at its default period,
   one without, in alternating segments (off, on, on, off, ...) of whole episodes after an untimed
   warm-up, so that load changes on a shared machine hit both arms alike; the overhead is the on/off
   ratio of the summed times (target ≤ 5 %). Process CPU time (all threads, including Rerun's) is
   reported beside wall time. Because both are noisy when other jobs share the cores, the time spent
   inside the callback itself is also measured and reported as a share of the "on" arm's training.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shlex
import statistics
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402
import rerun as rr  # noqa: E402
import torch  # noqa: E402
from stable_baselines3 import SAC  # noqa: E402
from stable_baselines3.common.monitor import Monitor  # noqa: E402

from phantom_omni import DENV_ID, TrainingStarts  # noqa: E402
from phantom_omni.controllers import ComputedTorqueController  # noqa: E402
from sb3_slgail import rerun_logging  # noqa: E402
from sb3_slgail.callbacks import RerunCallback  # noqa: E402
from slgail_paper.evaluation import rollout  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"


def timed(fn) -> tuple[float, float]:
    """(wall, process CPU) seconds of ``fn()``."""
    wall, cpu = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - wall, time.process_time() - cpu


def rollout_logging(repeats: int, folder: Path) -> dict:
    episode = rollout(ComputedTorqueController(), DENV_ID, seeds=[0])

    def log_once(i: int) -> None:
        recording = rerun_logging.open_recording(str(folder / f"rollout_{i}.rrd"))
        rerun_logging.log_rollout(recording, "controller/DENV", episode.episode())
        recording.flush()
        recording.disconnect()

    times = [timed(lambda i=i: log_once(i)) for i in range(repeats)]
    return {
        "steps": int(episode.tip.shape[1]),
        "wall_s": {"median": statistics.median(t[0] for t in times), "all": [t[0] for t in times]},
        "cpu_s": {"median": statistics.median(t[1] for t in times), "all": [t[1] for t in times]},
        "file_bytes": (folder / "rollout_0.rrd").stat().st_size,
        "target_s": 1.0,
    }


class _TimedRerunCallback(RerunCallback):
    """RerunCallback that adds up the wall time spent in its step and end-of-training hooks."""

    seconds = 0.0

    def on_step(self) -> bool:
        start = time.perf_counter()
        result = super().on_step()
        self.seconds += time.perf_counter() - start
        return result

    def on_training_end(self) -> None:
        start = time.perf_counter()
        super().on_training_end()
        self.seconds += time.perf_counter() - start


def training(episode_steps: int, segments: int, episodes_per_segment: int, folder: Path) -> dict:
    def make_model() -> SAC:
        env = TrainingStarts(Monitor(gym.make("PhantomOmniTracking-v0", max_episode_steps=episode_steps)), initial_noise=0.1)
        return SAC("MlpPolicy", env, learning_starts=100, batch_size=64, policy_kwargs={"net_arch": [64, 64]},
                   seed=0, verbose=0)

    models = {"off": make_model(), "on": make_model()}
    for model in models.values():  # one-time costs (first torch calls, first gradient steps) untimed
        model.learn(2 * episode_steps)
    callback = _TimedRerunCallback(recording_path=str(folder / "training.rrd"))
    totals = {arm: [0.0, 0.0] for arm in models}
    segment_steps = episodes_per_segment * episode_steps
    for segment in range(segments):
        for arm in ("off", "on") if segment % 2 == 0 else ("on", "off"):
            model = models[arm]
            wall, cpu = timed(lambda: model.learn(segment_steps, callback=callback if arm == "on" else None,
                                                  reset_num_timesteps=False))
            totals[arm][0] += wall
            totals[arm][1] += cpu
    callback.close()
    return {
        "episode_steps": episode_steps,
        "episodes_per_arm": segments * episodes_per_segment,
        "log_every_episodes": callback.log_every_episodes,
        "logged_episodes": callback.logged_episodes,
        "wall_s": {arm: t[0] for arm, t in totals.items()},
        "cpu_s": {arm: t[1] for arm, t in totals.items()},
        "overhead_wall": totals["on"][0] / totals["off"][0] - 1.0,
        "overhead_cpu": totals["on"][1] / totals["off"][1] - 1.0,
        "callback_s": callback.seconds,
        "callback_share": callback.seconds / (totals["on"][0] - callback.seconds),
        "target": 0.05,
    }


def markdown(result: dict) -> str:
    r, t = result["rollout"], result["training"]
    return "\n".join([
        "# Rerun logging overhead",
        "",
        f"Command: `{result['command']}` ({result['machine']}, load average at start {result['load_average']})",
        "",
        f"| measurement | wall | CPU | target |",
        "|---|---|---|---|",
        f"| log one {r['steps']}-step rollout (median of {len(r['wall_s']['all'])}) | {r['wall_s']['median']:.3f} s "
        f"| {r['cpu_s']['median']:.3f} s | ≤ {r['target_s']:.0f} s |",
        f"| SAC training, callback on vs off ({t['episodes_per_arm']} episodes of {t['episode_steps']} steps each, "
        f"period {t['log_every_episodes']}, logged {t['logged_episodes']}) | {100 * t['overhead_wall']:+.1f} % "
        f"| {100 * t['overhead_cpu']:+.1f} % | ≤ {100 * t['target']:.0f} % |",
        f"| time inside the callback, share of the training it rode on | {100 * t['callback_share']:.2f} % "
        f"({t['callback_s']:.2f} s) | | ≤ {100 * t['target']:.0f} % |",
        "",
        f"Training seconds, off / on: wall {t['wall_s']['off']:.1f} / {t['wall_s']['on']:.1f}, "
        f"CPU {t['cpu_s']['off']:.1f} / {t['cpu_s']['on']:.1f}. One rollout file: {r['file_bytes'] / 1e6:.2f} MB.",
        "",
    ])


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=5, help="rollout logging repeats")
    parser.add_argument("--episode-steps", type=int, default=300,
                        help="training episode length (short episodes make the fixed per-episode cost count more)")
    parser.add_argument("--segments", type=int, default=10, help="alternating training segments per arm")
    parser.add_argument("--episodes-per-segment", type=int, default=2)
    parser.add_argument("--output", type=Path, default=RESULTS)
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        result = {
            "command": "python benchmarks/rerun_overhead.py " + shlex.join(argv if argv is not None else sys.argv[1:]),
            "machine": f"{platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}, "
                       f"rerun-sdk {rr.__version__}",
            "load_average": round(os.getloadavg()[0], 2),
            "rollout": rollout_logging(args.repeats, folder),
            "training": training(args.episode_steps, args.segments, args.episodes_per_segment, folder),
        }
    args.output.mkdir(parents=True, exist_ok=True)
    (args.output / "rerun_overhead.json").write_text(json.dumps(result, indent=1))
    (args.output / "rerun_overhead.md").write_text(markdown(result))
    print(markdown(result))
    return result


if __name__ == "__main__":
    main()
