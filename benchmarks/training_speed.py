"""Training speed (issue #23): env steps/s of SB3's SAC, SBX's SAC and our algorithms, one thread each.

    python benchmarks/training_speed.py --rounds 5 --steps 400
    python benchmarks/training_speed.py --profile before --steps 300   # cProfile of each algorithm's learn()

Every algorithm learns with one gradient step per env step (``train_freq=1``, ``gradient_steps=1``,
batch 256) on two works:

* ``plant``: ``PhantomOmniTracking-v0`` as each algorithm's rl-zoo recipe trains it
  (``sb3_slgail/zoo_configs/<algo>.yml``: its env options, ``TrainingStarts`` wrapper, ``VecNormalize`` on
  observations, learning rates, buffer, networks: [256, 256] MLPs, RecurrentSAC's LSTM 128 × 1, windows
  of 16, SLGAIL/SACGAIL's discriminator with gradient penalty 10); SB3's and SBX's SAC and our plain
  SAC path (``SACBase``) use ``sac.yml``;
* ``pendulum``: ``Pendulum-v1``, [256, 256] MLPs, lr 1e-3 (the zoo's quick check; RecurrentSAC/SLGAIL
  add their LSTM 128 × 1 over windows of 16).

``learning_starts`` is set to 500 for all (instead of the recipe's 5000) and every model first learns
``--warmup`` steps past it (SBX compiles then), so every timed step trains. Then, for ``--rounds`` rounds,
each model learns ``--steps`` more steps, in alternating order (forward, then backward), all in one
process with one torch thread (``OMP_NUM_THREADS=1``; JAX on one CPU thread via XLA flags). The machine
is shared, its speed drifts, so each round's ratio to SB3's SAC (measured seconds apart) is the unit:
reported are the median env steps/s, the median of the per-round ratios and their quartiles.

SBX (``pip install -e '.[bench]'``) is measured only when ``sbx`` and ``jax`` import; otherwise its row
says why it was skipped. Writes ``benchmarks/results/training_speed.{json,md}``; ``--profile LABEL``
instead writes the top 15 lines (tottime) of each algorithm's ``learn`` under the heading LABEL in
``benchmarks/results/training_speed_profile.md``.
"""

from __future__ import annotations

import argparse
import copy
import cProfile
import io
import json
import os
import platform
import pstats
import re
import sys
import time
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1")

import numpy as np  # noqa: E402
import torch as th  # noqa: E402
import yaml  # noqa: E402
from stable_baselines3 import SAC  # noqa: E402
from stable_baselines3.common.env_util import make_vec_env  # noqa: E402
from stable_baselines3.common.vec_env import VecNormalize  # noqa: E402

import phantom_omni  # noqa: E402,F401
from phantom_omni.controllers import ComputedTorqueController  # noqa: E402
from phantom_omni.wrappers import TrainingStarts  # noqa: E402
from sb3_slgail import SACGAIL, SLGAIL, RecurrentSAC  # noqa: E402
from sb3_slgail.common.sac_base import SACBase  # noqa: E402
from sb3_slgail.demonstrations import collect_demonstrations  # noqa: E402
from sb3_slgail.zoo import ZOO_CONFIGS  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"
PLANT = "PhantomOmniTracking-v0"
LEARNING_STARTS = 500
SEED = 0

try:  # SBX is optional (the `bench` extra)
    import jax  # noqa: F401
    from sbx import SAC as SBXSAC

    SBX_SKIPPED: Optional[str] = None
except Exception as exc:  # noqa: BLE001 - any import failure means "not measured", with its reason
    SBXSAC = None
    SBX_SKIPPED = f"{type(exc).__name__}: {exc} (pip install -e '.[bench]')"

# zoo file of each algorithm's plant recipe; the keys that are not constructor arguments
ZOO_FILE = {"SB3 SAC": "sac", "SBX SAC": "sac", "our SAC (SACBase)": "sac", "RecurrentSAC": "recurrent_sac",
            "SACGAIL": "sac_gail", "SLGAIL": "slgail"}
NOT_ARGUMENTS = ("n_timesteps", "policy", "normalize", "env_kwargs", "env_wrapper", "callback", "demonstrations")
BASELINE = "SB3 SAC"


class ZeroAction:
    """Pendulum demonstrations for the speed runs (their quality does not change the cost of an update)."""

    def predict(self, obs: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True):
        return np.zeros((len(obs), 1), dtype=np.float32), state


def plant_recipe(algo_file: str) -> Dict[str, Any]:
    """The zoo entry of ``PhantomOmniTracking-v0`` in ``<algo_file>.yml`` (anchors resolved)."""
    text = (ZOO_CONFIGS / f"{algo_file}.yml").read_text()
    return copy.deepcopy(yaml.safe_load(text)[PLANT])


def plant_env(recipe: Dict[str, Any]) -> VecNormalize:
    starts: Dict[str, Any] = {}
    for wrapper in recipe.get("env_wrapper", []):
        (name, kwargs), = wrapper.items()
        assert name.endswith("TrainingStarts"), name
        starts = kwargs
    venv = make_vec_env(PLANT, n_envs=1, seed=SEED, env_kwargs=recipe.get("env_kwargs"),
                        wrapper_class=TrainingStarts if starts else None, wrapper_kwargs=starts or None)
    normalize = eval(recipe.get("normalize", "False"))  # the zoo's own reading of this key  # noqa: S307
    assert normalize, "the plant recipes normalise observations"
    return VecNormalize(venv, gamma=recipe.get("gamma", 0.99), **normalize)


def plant_kwargs(recipe: Dict[str, Any]) -> Dict[str, Any]:
    kwargs = {key: value for key, value in recipe.items() if key not in NOT_ARGUMENTS}
    if "policy_kwargs" in kwargs:
        kwargs["policy_kwargs"] = eval(kwargs["policy_kwargs"])  # noqa: S307 - as rl_zoo3 reads it
    kwargs["learning_starts"] = LEARNING_STARTS
    return kwargs


def build(name: str, work: str, demos: Dict[str, Any]) -> Any:
    """The model ``name`` on ``work`` (``plant`` or ``pendulum``)."""
    if work == "plant":
        recipe = plant_recipe(ZOO_FILE[name])
        env: Any = plant_env(recipe)
        kwargs = plant_kwargs(recipe)
        policy = recipe["policy"]
    else:
        env = "Pendulum-v1"
        recurrent = name in ("RecurrentSAC", "SLGAIL")
        kwargs = dict(learning_rate=1e-3, learning_starts=LEARNING_STARTS, batch_size=256, train_freq=1, gradient_steps=1,
                      buffer_size=100_000,
                      policy_kwargs=dict(net_arch=[256, 256], **({"lstm_hidden_size": 128} if recurrent else {})))
        if recurrent:
            kwargs["sequence_length"] = 16
        policy = "MlpLstmPolicy" if recurrent else "MlpPolicy"
    common = dict(seed=SEED, verbose=0, **kwargs)
    if name == "SB3 SAC":
        return SAC(policy, env, device="cpu", **common)
    if name == "SBX SAC":
        common.pop("qf_learning_rate", None)
        common.pop("ent_coef_learning_rate", None)
        return SBXSAC(policy, env, **common)
    if name == "our SAC (SACBase)":
        return SACBase(policy, env, device="cpu", **common)
    if name == "RecurrentSAC":
        return RecurrentSAC(policy, env, device="cpu", **common)
    if name == "SACGAIL":
        return SACGAIL(policy, env, demonstrations=demos[work], device="cpu", **common)
    if name == "SLGAIL":
        return SLGAIL(policy, env, demonstrations=demos[work], device="cpu", **common)
    raise ValueError(name)


def learn_rate(model: Any, steps: int) -> Tuple[float, float]:
    """Env steps/s of ``steps`` more steps of ``learn``, and the process's CPU time per wall second
    meanwhile (above 1: more than one thread worked)."""
    start, cpu_start = time.perf_counter(), time.process_time()
    model.learn(steps, reset_num_timesteps=False)
    wall = time.perf_counter() - start
    return steps / wall, (time.process_time() - cpu_start) / wall


def demonstrations() -> Dict[str, Any]:
    plant = collect_demonstrations(ComputedTorqueController(), PLANT, n_episodes=1, env_kwargs={"max_episode_steps": 1000})
    pendulum = collect_demonstrations(ZeroAction(), "Pendulum-v1", n_episodes=2, seed=SEED)
    return {"plant": plant, "pendulum": pendulum}


def profile_text(model: Any, steps: int, lines: int = 15) -> str:
    profiler = cProfile.Profile()
    profiler.runcall(model.learn, steps, reset_num_timesteps=False)
    out = io.StringIO()
    pstats.Stats(profiler, stream=out).sort_stats("tottime").print_stats(lines)
    # paths of this machine's site-packages and work tree are noise in a committed file
    text = re.sub(r"\S*/site-packages/", "", out.getvalue())
    return re.sub(re.escape(str(Path(__file__).resolve().parent.parent)) + "/", "", text).strip()


def write_profile_section(label: str, command: str, sections: Dict[str, str]) -> Path:
    path = RESULTS / "training_speed_profile.md"
    old = path.read_text() if path.exists() else "# Where training time goes (cProfile, tottime, top 15)\n"
    body = f"## {label}\n\nCommand: `{command}`\n\n" + "".join(
        f"### {name}\n\n```\n{text}\n```\n\n" for name, text in sections.items())
    pattern = re.compile(rf"^## {re.escape(label)}\n.*?(?=^## |\Z)", re.S | re.M)
    new = pattern.sub(lambda _: body, old) if pattern.search(old) else old.rstrip("\n") + "\n\n" + body
    path.write_text(new.rstrip("\n") + "\n")
    return path


def main(argv: Optional[List[str]] = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--steps", type=int, default=400, help="env steps (one gradient step each) per model per round")
    parser.add_argument("--warmup", type=int, default=200, help="training steps before the first timed round")
    parser.add_argument("--works", nargs="+", default=["plant", "pendulum"], choices=["plant", "pendulum"])
    parser.add_argument("--profile", metavar="LABEL", help="profile each algorithm's learn() instead of timing rounds")
    parser.add_argument("--only", nargs="+", help="algorithms to run (default: all)")
    args = parser.parse_args(argv)
    th.set_num_threads(1)
    command = "python benchmarks/training_speed.py " + " ".join(sys.argv[1:] if argv is None else argv)

    names = [name for name in ZOO_FILE if not (name == "SBX SAC" and SBXSAC is None)]
    if args.only:
        names = [name for name in names if name in args.only]
    if SBX_SKIPPED:
        print(f"SBX SAC skipped: {SBX_SKIPPED}")
    demos = demonstrations()
    models = {(work, name): build(name, work, demos) for work in args.works for name in names}
    for model in models.values():
        model.learn(LEARNING_STARTS + args.warmup)

    if args.profile:
        sections = {f"{name}, {work}": profile_text(model, args.steps) for (work, name), model in models.items()}
        for title, text in sections.items():
            print(f"### {title}\n{text}\n")
        print(f"written to {write_profile_section(args.profile, command, sections)}")
        return

    rates: Dict[str, Dict[str, List[float]]] = {work: {name: [] for name in names} for work in args.works}
    cpu_per_wall: Dict[str, Dict[str, List[float]]] = {work: {name: [] for name in names} for work in args.works}
    for round_index in range(args.rounds):
        order = list(models) if round_index % 2 == 0 else list(reversed(models))
        for work, name in order:
            rate, cpu = learn_rate(models[work, name], args.steps)
            rates[work][name].append(rate)
            cpu_per_wall[work][name].append(cpu)
        print(f"round {round_index + 1}: " + "; ".join(
            f"{work}: " + ", ".join(f"{name} {r[-1]:.1f}" for name, r in rates[work].items()) for work in args.works), flush=True)

    summary: Dict[str, Dict[str, Dict[str, Any]]] = {}
    for work in args.works:
        summary[work] = {}
        base = np.array(rates[work][BASELINE]) if BASELINE in rates[work] else None
        for name, values in rates[work].items():
            row: Dict[str, Any] = {"median": float(np.median(values)), "quartiles": np.percentile(values, [25, 75]).tolist(),
                                   "cpu_per_wall": float(np.median(cpu_per_wall[work][name]))}
            if base is not None:
                ratios = np.array(values) / base
                row.update(ratio=float(np.median(ratios)), ratio_quartiles=np.percentile(ratios, [25, 75]).tolist())
            summary[work][name] = row
    overhead = {}
    for work in args.works:
        for gail, base in (("SACGAIL", "our SAC (SACBase)"), ("SLGAIL", "RecurrentSAC")):
            if gail in rates[work] and base in rates[work]:
                ratios = np.array(rates[work][gail]) / np.array(rates[work][base])
                overhead[f"{work}: {gail} / {base}"] = {"median": float(np.median(ratios)),
                                                        "quartiles": np.percentile(ratios, [25, 75]).tolist()}

    lines = ["# Training speed (issue #23)", "", f"Command: `{command}`", "",
             f"Env steps/s, one gradient step per env step (batch 256), one thread each, {args.rounds} alternating rounds of "
             f"{args.steps} steps per model in one process; ratio = median of the per-round ratios to SB3 SAC "
             "(quartiles beside it); CPU s per wall s above 1 means more than one thread worked. Plant: each algorithm's zoo recipe; Pendulum-v1: [256, 256] MLPs "
             "(see the script's docstring). torch " + th.__version__ + f", {platform.machine()}, "
             f"load average at the end {', '.join(f'{v:.1f}' for v in os.getloadavg())} on {os.cpu_count()} CPUs.", ""]
    if SBX_SKIPPED:
        lines += [f"SBX SAC: skipped ({SBX_SKIPPED}).", ""]
    for work in args.works:
        lines += [f"## {work}", "", "| algorithm | env steps/s (median) | quartiles | ratio to SB3 SAC | ratio quartiles | target "
                  "| CPU s per wall s |", "|---|---|---|---|---|---|---|"]
        for name, row in summary[work].items():
            target = "≥ 1.5" if work == "plant" and name in ("RecurrentSAC", "SACGAIL", "SLGAIL") else "–"
            ratio = f"{row['ratio']:.2f}" if "ratio" in row else "–"
            ratio_q = "–" if "ratio" not in row else f"{row['ratio_quartiles'][0]:.2f}–{row['ratio_quartiles'][1]:.2f}"
            lines.append(f"| {name} | {row['median']:.1f} | {row['quartiles'][0]:.1f}–{row['quartiles'][1]:.1f} | "
                         f"{ratio} | {ratio_q} | {target} | {row['cpu_per_wall']:.2f} |")
        lines.append("")
    if overhead:
        lines += ["## Adversarial overhead (ratio of env steps/s, median of rounds; target ≥ 0.90)", "",
                  "| pair | ratio | quartiles |", "|---|---|---|"]
        lines += [f"| {pair} | {o['median']:.3f} | {o['quartiles'][0]:.3f}–{o['quartiles'][1]:.3f} |" for pair, o in overhead.items()]
        lines.append("")
    report = "\n".join(lines)
    print(report)
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "training_speed.md").write_text(report)
    (RESULTS / "training_speed.json").write_text(json.dumps(
        {"command": command, "rounds": args.rounds, "steps": args.steps, "torch": th.__version__, "sbx_skipped": SBX_SKIPPED,
         "rates": rates, "cpu_per_wall": cpu_per_wall, "summary": summary, "adversarial_overhead": overhead, "load_average": os.getloadavg()}, indent=1) + "\n")


if __name__ == "__main__":
    main()
