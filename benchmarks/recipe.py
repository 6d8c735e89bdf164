"""Training-recipe ablation harness (the training-recipe issue).

Trains named configurations of an algorithm on the Phantom Omni plant for a step budget with several
seeds, evaluates the deterministic policy on the paper's protocol (DFENV, fixed start, 3000 steps)
every ``--eval-every`` steps, and writes one JSON per (config, seed) plus an aggregated markdown
table and learning-curve PNG under ``benchmarks/results/recipe/``.

    python benchmarks/recipe.py run --configs physical_negdist_short --seeds 0 1 2 --steps 100000
    python benchmarks/recipe.py report

Runs are independent processes (``--jobs`` in parallel, one torch thread each); a (config, seed)
whose JSON already holds the requested budget is skipped, and a run interrupted after an evaluation
resumes from its checkpoint (``$SB3_SLGAIL_RECIPE_CHECKPOINTS``, default ``~/.cache/sb3_slgail/recipe``).
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import shutil
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")

RESULTS = Path(__file__).resolve().parent / "results" / "recipe"
# Checkpoints (model, replay buffer, VecNormalize, curve) at every evaluation, outside the work tree so
# that a later session on the same machine resumes an interrupted run instead of starting over.
CHECKPOINTS = Path(os.environ.get("SB3_SLGAIL_RECIPE_CHECKPOINTS", Path.home() / ".cache" / "sb3_slgail" / "recipe"))

# Episode design for training only: short episodes from random reference phases, starting near the
# reference. Evaluation always uses the paper's protocol.
SHORT_EPISODES = {"max_episode_steps": 500, "random_reference_phase": True, "start_near_reference": True, "initial_noise": 0.05}

FINE_SCALE = [3.1416] * 3 + [5.0] * 3 + [0.265] * 3 + [0.5] * 3 + [0.265] * 3 + [0.5] * 3 + [0.01] * 3 + [0.1] * 3

SAC_TABLE_A2 = {
    "learning_rate": 3e-4,
    "buffer_size": 1_000_000,
    "learning_starts": 5000,
    "batch_size": 256,
    "tau": 0.005,
    "gamma": 0.99,
    "train_freq": 1,
    "gradient_steps": 1,
}


def _config(env: dict[str, Any], normalize: bool = False, **algo: Any) -> dict[str, Any]:
    hyper = dict(SAC_TABLE_A2)
    hyper.update(algo)
    return {"env_kwargs": env, "normalize": normalize, "algo_kwargs": hyper}


CONFIGS: dict[str, dict[str, Any]] = {
    # The SPEC reading of Eq. 23 with Table A2 as a new user would run it.
    "spec_raw_full": _config({"reward": "exp"}),
    # Observation scaling.
    "raw_negdist_short": _config({"reward": "negative_distance", **SHORT_EPISODES}, gamma=0.98),
    "vecnorm_negdist_short": _config({"reward": "negative_distance", **SHORT_EPISODES}, normalize=True, gamma=0.98),
    "physical_negdist_short": _config({"reward": "negative_distance", "observation_scale": "physical", **SHORT_EPISODES}, gamma=0.98),
    # Physical scaling with the error in centimetres (e / 1 cm, ė / 0.1 m/s) instead of e / 5 cm.
    "physicalfine_negdist_short": _config({"reward": "negative_distance", "observation_scale": FINE_SCALE, **SHORT_EPISODES}, gamma=0.98),
    # Reward readings and episode design around VecNormalize.
    "vecnorm_exp_short": _config({"reward": "exp", **SHORT_EPISODES}, normalize=True, gamma=0.98),
    "vecnorm_reciprocal_short": _config({"reward": "reciprocal", **SHORT_EPISODES}, normalize=True, gamma=0.98),
    "vecnorm_negdist_full": _config({"reward": "negative_distance"}, normalize=True, gamma=0.98),
    # Reward readings (physical scaling, short episodes).
    "physical_exp_short": _config({"reward": "exp", "observation_scale": "physical", **SHORT_EPISODES}, gamma=0.98),
    "physical_reciprocal_short": _config({"reward": "reciprocal", "observation_scale": "physical", **SHORT_EPISODES}, gamma=0.98),
    "physical_neglog_short": _config({"reward": "negative_log", "observation_scale": "physical", **SHORT_EPISODES}, gamma=0.98),
    "physical_negdist_short_torque": _config(
        {"reward": "negative_distance", "observation_scale": "physical", "torque_penalty": 0.1, **SHORT_EPISODES}, gamma=0.98
    ),
    # Episode design and discount.
    "physical_negdist_full": _config({"reward": "negative_distance", "observation_scale": "physical"}, gamma=0.98),
    "physical_negdist_short_g099": _config({"reward": "negative_distance", "observation_scale": "physical", **SHORT_EPISODES}),
    "physical_negdist_short_g095": _config({"reward": "negative_distance", "observation_scale": "physical", **SHORT_EPISODES}, gamma=0.95),
    # Update-to-data ratio.
    "physical_negdist_short_tf4": _config(
        {"reward": "negative_distance", "observation_scale": "physical", **SHORT_EPISODES}, gamma=0.98, train_freq=4, gradient_steps=4
    ),
    "physical_negdist_short_utd2": _config(
        {"reward": "negative_distance", "observation_scale": "physical", **SHORT_EPISODES}, gamma=0.98, gradient_steps=2
    ),
    # The same factors around the VecNormalize + exp winner.
    "vecnorm_exp_full": _config({"reward": "exp"}, normalize=True, gamma=0.98),
    "vecnorm_exp_short_g099": _config({"reward": "exp", **SHORT_EPISODES}, normalize=True),
    "vecnorm_exp_short_g095": _config({"reward": "exp", **SHORT_EPISODES}, normalize=True, gamma=0.95),
    "vecnorm_exp_short_utd2": _config({"reward": "exp", **SHORT_EPISODES}, normalize=True, gamma=0.98, gradient_steps=2),
    "vecnorm_exp_short_tf4": _config({"reward": "exp", **SHORT_EPISODES}, normalize=True, gamma=0.98, train_freq=4,
                                     gradient_steps=4),
    "vecnorm_exp_short_torque": _config({"reward": "exp", "torque_penalty": 0.1, **SHORT_EPISODES}, normalize=True, gamma=0.98),
    # Training under DENV's random disturbance (Eq. 26, p = 0.2): does it buy robustness (the DENV columns)?
    # The protocol evaluation removes the disturbance for DFENV as always.
    "vecnorm_exp_short_dist": _config({"reward": "exp", "disturbance_probability": 0.2, **SHORT_EPISODES}, normalize=True,
                                      gamma=0.98),
    # Short episodes of which a share starts as the protocol does, so training sees its start transient
    # (the protocol's RMSE is dominated by the first ~10 steps from 23 cm of initial error).
    "vecnorm_negdist_short_pstart": _config({"reward": "negative_distance", **SHORT_EPISODES, "protocol_start_probability": 0.25},
                                            normalize=True, gamma=0.98),
    "vecnorm_exp_short_pstart": _config({"reward": "exp", **SHORT_EPISODES, "protocol_start_probability": 0.25}, normalize=True,
                                        gamma=0.98),
    "vecnorm_expsq_short_pstart": _config({"reward": "exp_squared", **SHORT_EPISODES, "protocol_start_probability": 0.25},
                                          normalize=True, gamma=0.98),
    # The other reading of the paper's θ(0) (a sign lost in print, benchmarks/initial_state_readings.py):
    # the protocol start of training and of the evaluation is (0.3, 0.3, −0.8); SPEC's reading stays the default.
    "vecnorm_negdist_short_pstart_flip3": _config({"reward": "negative_distance", **SHORT_EPISODES, "protocol_start_probability": 0.25,
                                                   "initial_theta": (0.3, 0.3, -0.8)}, normalize=True, gamma=0.98),
    "vecnorm_negdist_short_dist": _config({"reward": "negative_distance", "disturbance_probability": 0.2, **SHORT_EPISODES},
                                          normalize=True, gamma=0.98),
}

ALGOS = ("sac", "recurrent_sac", "sac_gail", "slgail")
GAIL_ALGOS = ("sac_gail", "slgail")


def _algos() -> dict[str, tuple[type, str, dict[str, Any]]]:
    from stable_baselines3 import SAC

    from sb3_slgail import SACGAIL, SLGAIL, RecurrentSAC

    # Table A2's separate critic and α learning rates where the algorithm has them (SB3's SAC has one),
    # and its discriminator learning rate for the GAIL variants.
    recurrent = {"qf_learning_rate": 3e-3, "ent_coef_learning_rate": 3e-4}
    return {"sac": (SAC, "MlpPolicy", {}),
            "recurrent_sac": (RecurrentSAC, "MlpLstmPolicy", recurrent),
            "sac_gail": (SACGAIL, "MlpPolicy", {"disc_learning_rate": 1e-3}),
            "slgail": (SLGAIL, "MlpLstmPolicy", {**recurrent, "disc_learning_rate": 1e-3})}


PROTOCOL_KEYS = ("max_episode_steps", "random_reference_phase", "start_near_reference", "initial_noise",
                 "protocol_start_probability", "initial_theta")


def evaluation_start(env_kwargs: dict[str, Any]) -> tuple[float, float, float] | None:
    """The evaluation's θ(0): a configuration that trains from another reading of it is evaluated from there too."""
    theta = env_kwargs.get("initial_theta")
    return None if theta is None else tuple(float(v) for v in theta)


def run_one(name: str, seed: int, steps: int, eval_every: int, algo: str, demonstrations: str | None = None,
            tag: str = "", algo_kwargs: dict[str, Any] | None = None) -> dict[str, Any]:
    """Train one (config, seed) and return its learning curve; writes the JSON as it goes.

    The GAIL algorithms learn from ``demonstrations`` (a folder) and the discriminator only; the env
    reward of the configuration is logged and evaluated, never learned from. ``tag`` names the run
    apart from others of the same (algo, config, seed), e.g. the demonstration source; ``algo_kwargs``
    override the configuration's algorithm arguments (e.g. a GAIL variant's ``gradient_penalty``) and
    are recorded in the result's ``settings``.
    """
    import numpy as np
    import torch
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    import phantom_omni  # noqa: F401
    from phantom_omni.wrappers import TrainingStarts, split_legacy_env_kwargs
    from slgail_paper.evaluation import evaluate_tracking

    torch.set_num_threads(1)
    cfg = copy.deepcopy(CONFIGS[name])
    cfg["algo_kwargs"].update(algo_kwargs or {})
    path = RESULTS / f"{algo}{tag}__{name}__seed{seed}.json"
    env_kwargs = cfg["env_kwargs"]
    eval_kwargs = {k: v for k, v in env_kwargs.items() if k not in PROTOCOL_KEYS}
    start_theta = evaluation_start(env_kwargs)
    make_kwargs, starts = split_legacy_env_kwargs(env_kwargs)  # the curriculum keys are TrainingStarts'
    venv = make_vec_env("PhantomOmniTracking-v0", n_envs=1, seed=seed, env_kwargs=make_kwargs,
                        wrapper_class=TrainingStarts if starts else None, wrapper_kwargs=starts or None)
    if cfg["normalize"]:
        venv = VecNormalize(venv, norm_obs=True, norm_reward=False)
    algo_cls, policy, extra = _algos()[algo]
    if algo in GAIL_ALGOS:
        if demonstrations is None:
            raise ValueError(f"--algo {algo} needs --demonstrations FOLDER")
        extra = {**extra, "demonstrations": str(demonstrations)}
    checkpoint = CHECKPOINTS / path.stem
    record: dict[str, Any] = {
        "algo": algo + tag, "config": name, "seed": seed, "budget": steps, "settings": copy.deepcopy(cfg),
        "demonstrations": demonstrations,
        "curve": [], "complete": False, "resumed_at": [],
    }
    if (checkpoint / "model.zip").exists():
        # Resume a run an earlier session left: model, replay buffer, VecNormalize stats and curve.
        if cfg["normalize"]:
            venv = VecNormalize.load(str(checkpoint / "vecnormalize.pkl"), venv.venv)
        loaded = {"demonstrations": extra["demonstrations"]} if "demonstrations" in extra else {}
        model = algo_cls.load(checkpoint / "model.zip", env=venv, device="cpu", **loaded)
        model.load_replay_buffer(checkpoint / "replay_buffer.pkl")
        record = json.loads((checkpoint / "record.json").read_text())
        record["budget"] = steps
        record.setdefault("resumed_at", []).append(model.num_timesteps)
        print(f"[{name} seed {seed}] resumed at step {model.num_timesteps} from {checkpoint}", flush=True)
    else:
        model = algo_cls(policy, venv, seed=seed, verbose=0, device="cpu", **{**extra, **cfg["algo_kwargs"]})
    start = time.time() - (record["curve"][-1]["wall_time"] if record["curve"] else 0.0)

    def save_checkpoint() -> None:
        tmp = checkpoint.with_name(checkpoint.name + ".tmp")
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir(parents=True)
        model.save(tmp / "model.zip")
        model.save_replay_buffer(tmp / "replay_buffer.pkl")
        if model.get_vec_normalize_env() is not None:
            model.get_vec_normalize_env().save(str(tmp / "vecnormalize.pkl"))
        (tmp / "record.json").write_text(json.dumps(record))
        shutil.rmtree(checkpoint, ignore_errors=True)
        tmp.rename(checkpoint)

    def evaluate(step: int) -> None:
        res = evaluate_tracking(model, seeds=[0], environments=["DFENV"], env_kwargs=eval_kwargs,
                                vec_normalize=model.get_vec_normalize_env(), initial_theta=start_theta)["DFENV"]
        point = {"step": step, "wall_time": time.time() - start,
                 **{k: res[k]["mean"] for k in ("aae", "rmse", "aat")}, "return": res["return"]["mean"]}
        record["curve"].append(point)
        print(f"[{name} seed {seed}] step {step}: AAE mm {np.round(np.array(point['aae']) * 1e3, 1)} "
              f"AAT {np.round(point['aat'], 2)} ({point['wall_time']:.0f}s)", flush=True)
        _write(path, record)
        if step < steps:
            save_checkpoint()

    class EvalEvery(BaseCallback):
        def _on_step(self) -> bool:
            # The last evaluation waits until learn() returns: at this point the step's gradient update
            # has not run yet, and the curve's last point must be the model that is saved and shipped.
            if self.num_timesteps % eval_every == 0 and self.num_timesteps < steps:
                evaluate(self.num_timesteps)
            return True

    model.learn(steps - model.num_timesteps, callback=EvalEvery(), reset_num_timesteps=False)
    # The trained agent (model + VecNormalize stats) outlives the run's checkpoint, for shipping.
    final_dir = CHECKPOINTS / f"{path.stem}.final"
    final_dir.mkdir(parents=True, exist_ok=True)
    model.save(final_dir / "model.zip")
    if model.get_vec_normalize_env() is not None:
        model.get_vec_normalize_env().save(str(final_dir / "vecnormalize.pkl"))
    if not record["curve"] or record["curve"][-1]["step"] != steps:
        evaluate(steps)
    final = evaluate_tracking(model, seeds=[0, 1, 2], environments=["DFENV", "DENV"], env_kwargs=eval_kwargs,
                              vec_normalize=model.get_vec_normalize_env(), initial_theta=start_theta)
    record["final"] = final
    record["wall_time"] = time.time() - start
    record["complete"] = True
    _write(path, record)
    shutil.rmtree(checkpoint, ignore_errors=True)
    return record


def _final_point(record: dict[str, Any]) -> dict[str, Any]:
    """A run's result for the summary: its final model's DFENV evaluation if it finished, else its last curve point.

    Runs made before the curve's last point waited for the last gradient update evaluated that point one
    update early; ``final`` always evaluates the saved model.
    """
    last = record["curve"][-1]
    dfenv = (record.get("final") or {}).get("DFENV")
    if not dfenv:
        return last
    return {**last, **{k: dfenv[k]["mean"] for k in ("aae", "rmse", "aat")}}


def _write(path: Path, record: dict[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(record, indent=1))
    tmp.replace(path)


def _done(algo: str, name: str, seed: int, steps: int) -> bool:
    path = RESULTS / f"{algo}__{name}__seed{seed}.json"
    if not path.exists():
        return False
    rec = json.loads(path.read_text())
    return rec.get("complete") and rec.get("budget", 0) >= steps


def report() -> None:
    """Aggregate every JSON under results/recipe into summary.md and curves.png."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    records = [json.loads(p.read_text()) for p in sorted(RESULTS.glob("*__*__seed*.json"))]
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in records:
        groups.setdefault((r["algo"], r["config"]), []).append(r)
    lines = [
        "# Training-recipe ablation",
        "",
        "Evaluation: deterministic policy, paper protocol (fixed start, 3000 steps, paper reference).",
        "Final AAE/RMSE in mm per axis (X, Y, Z) and AAT in N·m per joint, DFENV, median over seeds",
        "(each seed's value is the evaluation of its final, saved model; a run stopped early: its last",
        "evaluation). Made by `python benchmarks/recipe.py run ...` then",
        "`python benchmarks/recipe.py report`; the per-run JSONs beside this file hold every curve.",
        "",
        "| algo | config | budget | seeds | AAE X | AAE Y | AAE Z | RMSE X | RMSE Y | RMSE Z | AAT 1 | AAT 2 | AAT 3 | DENV AAE (X, Y, Z) | wall time/seed (s) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for (algo, name), runs in sorted(groups.items()):
        last = [_final_point(r) for r in runs if r["curve"]]
        if not last:
            continue
        aae = np.median([p["aae"] for p in last], axis=0) * 1e3
        rmse = np.median([p["rmse"] for p in last], axis=0) * 1e3
        aat = np.median([p["aat"] for p in last], axis=0)
        denv = [r["final"]["DENV"]["aae"]["mean"] for r in runs if r.get("final")]
        denv_s = ", ".join(f"{v:.1f}" for v in np.median(denv, axis=0) * 1e3) if denv else "–"
        budget = max(p["step"] for p in last)
        complete = sum(r.get("complete", False) for r in runs)
        wall = np.median([p["wall_time"] for p in last])
        seeds_s = f"{len(runs)}" + ("" if complete == len(runs) else f" ({complete} complete)")
        cells = [f"{v:.1f}" for v in (*aae, *rmse)] + [f"{v:.2f}" for v in aat]
        lines.append(f"| {algo} | {name} | {budget} | {seeds_s} | " + " | ".join(cells) + f" | {denv_s} | {wall:.0f} |")
    lines += ["", "## Learning curves (DFENV AAE X / Y / Z in mm, median over the seeds that reached each step)", ""]
    for (algo, name), runs in sorted(groups.items()):
        steps_seen = sorted({p["step"] for r in runs for p in r["curve"]})
        cells = []
        for step in steps_seen:
            at = [p["aae"] for r in runs for p in r["curve"] if p["step"] == step]
            med = np.median(at, axis=0) * 1e3
            cells.append(f"{step // 1000}k: {med[0]:.1f} / {med[1]:.1f} / {med[2]:.1f} (n={len(at)})")
        lines.append(f"- {algo}/{name}: " + "; ".join(cells))
    (RESULTS / "summary.md").write_text("\n".join(lines) + "\n")

    # One row per algorithm family, so that each row's curves get distinct colours and a readable legend.
    family = lambda algo: "GAIL" if algo.startswith(("sac_gail", "slgail")) else algo  # noqa: E731
    families = sorted({family(algo) for algo, _ in groups}, key=["sac", "recurrent_sac", "GAIL"].index)
    fig, axes = plt.subplots(len(families), 3, figsize=(19, 3.6 * len(families)), squeeze=False)
    for (algo, name), runs in sorted(groups.items()):
        row = axes[families.index(family(algo))]
        for k, ax in enumerate(row):
            curves = [([p["step"] for p in r["curve"]], [p["aae"][k] * 1e3 for p in r["curve"]]) for r in runs]
            n = min(len(c[0]) for c in curves)
            if n == 0:
                continue
            steps = curves[0][0][:n]
            med = np.median([c[1][:n] for c in curves], axis=0)
            ax.plot(steps, med, marker="o", markersize=3, label=f"{algo}/{name} ({len(runs)} seed{'s' * (len(runs) > 1)})")
    for fam, row in zip(families, axes):
        for k, ax in enumerate(row):
            ax.set_title(f"{fam}: AAE {'XYZ'[k]} (DFENV, median over seeds)")
            ax.set_xlabel("training steps")
            ax.set_ylabel("AAE (mm)")
            ax.set_yscale("log")
            ax.grid(True, which="both", alpha=0.3)
        row[-1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    fig.tight_layout()
    fig.savefig(RESULTS / "curves.png", dpi=90, bbox_inches="tight")
    print((RESULTS / "summary.md").read_text())


ZOO_NAMES = {"sac": "sac", "recurrent_sac": "recurrent_sac", "sac_gail": "sac_gail", "slgail": "slgail"}


def export(algo: str, name: str, seed: int, to: Path, tag: str = "", command: str = "") -> Path:
    """Copy a finished run's agent into rl-zoo's layout under ``to`` (``<algo>/<env>_<seed + 1>/``).

    Writes ``<env>.zip``, ``<env>/vecnormalize.pkl``, ``<env>/config.yml`` and ``<env>/args.yml`` as
    the zoo does (so ``enjoy.py``, ``slgail_paper.agents.load_agent`` and the reproduce pipeline read it),
    ``evaluations.npz`` (the recipe's learning curve: paper-protocol return at each evaluation) and
    ``command.txt`` (how it was made and what it scored).
    """
    from collections import OrderedDict

    import numpy as np
    import yaml

    record_path = RESULTS / f"{algo}{tag}__{name}__seed{seed}.json"
    final = CHECKPOINTS / f"{record_path.stem}.final"
    if not (final / "model.zip").exists() and (CHECKPOINTS / record_path.stem / "model.zip").exists():
        final = CHECKPOINTS / record_path.stem  # a run stopped early: its newest checkpoint (at its last evaluation)
    if not (final / "model.zip").exists() or not record_path.exists():
        raise SystemExit(f"no finished agent for {algo}{tag}/{name}/seed {seed}: expected {final / 'model.zip'} and {record_path}")
    record = json.loads(record_path.read_text())
    if not record.get("complete"):
        record = json.loads((final / "record.json").read_text())
        record["budget"] = record["curve"][-1]["step"]
    env_id = "PhantomOmniTracking-v0"
    run = to / ZOO_NAMES[algo] / f"{env_id}_{seed + 1}"
    params = run / env_id
    shutil.rmtree(run, ignore_errors=True)
    params.mkdir(parents=True)
    shutil.copy2(final / "model.zip", run / f"{env_id}.zip")
    cfg = record["settings"]
    hyper = OrderedDict(sorted({**_algos()[algo][2], **cfg["algo_kwargs"], "n_timesteps": record["budget"],
                                "policy": _algos()[algo][1], "env_kwargs": cfg["env_kwargs"]}.items()))
    if record.get("demonstrations"):
        hyper["demonstrations"] = str(record["demonstrations"])
    if cfg["normalize"]:
        shutil.copy2(final / "vecnormalize.pkl", params / "vecnormalize.pkl")
        hyper["normalize"] = "{'norm_obs': True, 'norm_reward': False}"
    (params / "config.yml").write_text(yaml.dump(hyper))
    args = OrderedDict([("algo", algo), ("env", env_id), ("env_kwargs", cfg["env_kwargs"]), ("seed", seed),
                        ("n_timesteps", record["budget"]), ("trained_with", "benchmarks/recipe.py")])
    (params / "args.yml").write_text(yaml.dump(args))
    curve = record["curve"]
    np.savez(run / "evaluations.npz", timesteps=np.array([p["step"] for p in curve]),
             results=np.array([[p["return"]] for p in curve]), ep_lengths=np.full((len(curve), 1), 3000))
    final_dfenv = record.get("final", {}).get("DFENV", {})
    aae = np.round(np.array(final_dfenv.get("aae", {}).get("mean", [np.nan] * 3)) * 1e3, 1).tolist()
    budget = record["budget"]
    train = command or f"python benchmarks/recipe.py run --algo {algo} --configs {name} --seeds {seed} --steps {budget}"
    lines = [train,
             f"python benchmarks/recipe.py export --algo {algo} --configs {name} --seeds {seed}" + (f" --tag {tag}" if tag else ""),
             f"trained {budget} steps in {record.get('wall_time', float('nan')):.0f} s; DFENV AAE (mm, eval seeds 0-2): {aae}",
             "evaluations.npz: the deterministic return on the paper protocol (3000 steps, env reward) at each evaluation"]
    (run / "command.txt").write_text("\n".join(lines) + "\n")
    print(f"exported {algo}{tag}/{name}/seed {seed} to {run}")
    return run


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="train configurations")
    run.add_argument("--configs", nargs="+", default=["physical_negdist_short"], help=f"any of {sorted(CONFIGS)}")
    run.add_argument("--seeds", nargs="+", type=int, default=[0])
    run.add_argument("--steps", type=int, default=100_000)
    run.add_argument("--eval-every", type=int, default=10_000)
    run.add_argument("--algo", default="sac", choices=list(ALGOS))
    run.add_argument("--demonstrations", default=None, help="demonstration folder (GAIL algorithms)")
    run.add_argument("--tag", default="", help="suffix of the algorithm's name in results (e.g. _ct for computed-torque demonstrations)")
    run.add_argument("--algo-kwargs", type=json.loads, default=None,
                     help='JSON algorithm arguments overriding the configuration\'s, e.g. \'{"gradient_penalty": 10}\' (needs --tag)')
    run.add_argument("--jobs", type=int, default=1)
    exp = sub.add_parser("export", help="copy finished agents into the zoo layout (trained-agents/)")
    exp.add_argument("--configs", nargs="+", required=True)
    exp.add_argument("--seeds", nargs="+", type=int, default=[0])
    exp.add_argument("--algo", default="sac", choices=list(ALGOS))
    exp.add_argument("--tag", default="")
    exp.add_argument("--to", type=Path, default=Path(__file__).resolve().parent.parent / "trained-agents")
    exp.add_argument("--train-command", default="", help="the training command, recorded in command.txt")
    sub.add_parser("report", help="aggregate results into summary.md and curves.png")
    sub.add_parser("list", help="list configurations")
    args = parser.parse_args(argv)
    if args.command == "list":
        for name, cfg in CONFIGS.items():
            print(name, json.dumps(cfg))
        return
    if args.command == "report":
        report()
        return
    if args.command == "export":
        for c in args.configs:
            for seed in args.seeds:
                export(args.algo, c, seed, args.to, args.tag, args.train_command)
        return
    if args.algo_kwargs is not None and not isinstance(args.algo_kwargs, dict):
        sys.exit(f"--algo-kwargs must be a JSON object, got {args.algo_kwargs!r}")
    if args.algo_kwargs and not args.tag:
        sys.exit("--algo-kwargs changes the configuration: give the run a --tag to keep its results apart")
    unknown = [c for c in args.configs if c not in CONFIGS]
    if unknown:
        sys.exit(f"unknown configuration(s) {unknown}; known: {sorted(CONFIGS)}")
    jobs = [(c, s) for s in args.seeds for c in args.configs if not _done(args.algo + args.tag, c, s, args.steps)]
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        futures = [pool.submit(run_one, c, s, args.steps, args.eval_every, args.algo, args.demonstrations, args.tag,
                               args.algo_kwargs) for c, s in jobs]
        for f in futures:
            f.result()
    report()


if __name__ == "__main__":
    main()
