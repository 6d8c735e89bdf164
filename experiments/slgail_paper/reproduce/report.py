"""Evaluate the agents of a run on the paper's protocol and write ``results.json``, ``report.md``, figures, Rerun.

The agents come either from a pipeline run (``runs/seed<S>/<algo>/<env>_1/``) or from a folder of
shipped agents in the zoo layout (``trained-agents/<algo>/<env>_<n>/``, one folder per training seed).
"""

from __future__ import annotations

import json
import platform
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from sb3_slgail import rerun_logging
from slgail_paper import general_suite, plots
from sb3_slgail.runs import differing_keys, read_zoo_yaml
from slgail_paper.agents import load_agent
from slgail_paper.evaluation import ENVIRONMENTS, geometric_floor, rollout, summarise_rollout
from slgail_paper.paper import PAPER_RESULTS
from slgail_paper.reproduce.analysis import Curve, aggregate_seeds, read_curve, training_summary, verdicts
from slgail_paper.reproduce.budgets import ALGORITHMS, LABELS, Budget
from slgail_paper.reproduce.pipeline import ENV_ID, run_folder
from slgail_paper.tables import all_tables

__all__ = ["AgentRun", "pipeline_agents", "shipped_agents", "run_configuration", "shown_path", "evaluate_agents",
           "evaluate_suite", "write_report", "FILES", "SUITE_FILES"]

REPO = Path(__file__).resolve().parents[3]
"""The checkout (``experiments/slgail_paper/reproduce/report.py``); agent folders inside it are reported relative to it."""

FILES = ("results.json", "report.md", "fig5_learning_curves.png", "fig6_tracking_dfenv.png",
         "fig7_9_dfenv_vs_denv.png", "replay.rrd")
"""What a finished run folder holds."""

SUITE = "general_suite"
SUITE_FILES = tuple(f"{SUITE}.{ext}" for ext in ("json", "md", "png"))
"""The generalisation suite's files in a run folder (unless the run skipped it)."""


@dataclass
class AgentRun:
    """One trained agent: its algorithm (zoo name), training seed and zoo run folder."""

    algo: str
    seed: int
    folder: Path

    @property
    def label(self) -> str:
        return LABELS[self.algo]

    @property
    def spec(self) -> str:
        return f"{self.algo}:{self.folder}"


def shown_path(path: Path) -> str:
    """``path`` relative to the checkout when it lies inside it (so a committed report names no machine's folders)."""
    try:
        return str(Path(path).resolve().relative_to(REPO))
    except ValueError:
        return str(path)


def pipeline_agents(root: Path, seeds: Sequence[int], algorithms: Sequence[str] = ALGORITHMS) -> list[AgentRun]:
    """The agents a pipeline run trained (every stage must be done)."""
    return [AgentRun(a, s, run_folder(root, a, s)) for a in algorithms for s in seeds]


def _zoo_yaml(path: Path) -> dict[str, Any]:
    return read_zoo_yaml(path) if path.exists() else {}


def run_configuration(run: Path) -> dict[str, Any]:
    """What makes two zoo runs the same configuration: every ``config.yml`` entry and ``args.yml``'s step count.

    ``config.yml`` holds the hyperparameters and env options (but the zoo writes the YAML's
    ``n_timesteps`` there, not ``-n``), ``args.yml`` the ``-n`` the run was trained with.
    """
    config = _zoo_yaml(run / ENV_ID / "config.yml")
    args = _zoo_yaml(run / ENV_ID / "args.yml")
    config.pop("n_timesteps", None)
    return {**config, "trained n_timesteps": args.get("n_timesteps")}


def _training_seed(run: Path) -> int:
    """The run's training seed (``args.yml``), or the folder number ``n`` of ``<env>_<n>`` if it has none."""
    seed = _zoo_yaml(run / ENV_ID / "args.yml").get("seed")
    return int(seed) if isinstance(seed, int) else int(run.name.rsplit("_", 1)[-1])


def shipped_agents(folder: Path, algorithms: Sequence[str] = ALGORITHMS) -> list[AgentRun]:
    """Agents in the zoo layout under ``folder`` (``<algo>/<env>_<n>/<env>.zip``), seed from each ``args.yml``.

    Several runs of one algorithm are pooled as training seeds only if they are true seeds of one
    configuration: the same :func:`run_configuration` and different seeds.

    :raises ValueError: runs of one algorithm with different configurations (the differing keys are
        named) or the same seed
    """
    found = []
    for algo in algorithms:
        runs = [run for run in sorted((folder / algo).glob(f"{ENV_ID}_*"))
                if (run / f"{ENV_ID}.zip").exists() and run.name.rsplit("_", 1)[-1].isdigit()]
        configs = {run: run_configuration(run) for run in runs}
        for run in runs[1:]:
            first, other = configs[runs[0]], configs[run]
            differing = differing_keys(first, other)
            if differing:
                raise ValueError(f"{runs[0]} and {run} are two configurations of {algo}, not two training seeds "
                                 f"(they differ in {', '.join(differing)}); ship one agent per configuration")
        seeds = [_training_seed(run) for run in runs]
        if len(set(seeds)) != len(seeds):
            raise ValueError(f"the runs of {algo} under {folder / algo} share a training seed ({seeds}): "
                             "they are not independent seeds")
        found += [AgentRun(algo, seed, run) for seed, run in zip(seeds, runs)]
    return found


@dataclass
class Evaluation:
    """Protocol results of every agent and the yardstick, with one rollout per (label, env) for the figures."""

    per_agent: dict[str, list[dict[str, Any]]] = field(default_factory=dict)  # label -> evaluate_tracking() per seed
    cells: dict[str, dict[str, Any]] = field(default_factory=dict)  # label -> env -> aggregated cell
    rollouts: dict[str, dict[str, Any]] = field(default_factory=dict)  # label -> env -> Rollout (first seed)
    sources: dict[str, list[str]] = field(default_factory=dict)


def evaluate_agents(agents: Sequence[AgentRun], eval_seeds: Sequence[int], echo: Callable[[str], None] = print) -> Evaluation:
    """Evaluate every agent and the computed-torque yardstick in DFENV and DENV (paper protocol)."""

    ev = Evaluation()
    jobs = [(a.label, a.spec, shown_path(a.folder)) for a in agents] + [(LABELS["computed_torque"], "computed_torque", "computed_torque")]
    for label, spec, source in jobs:
        loaded = load_agent(spec, label=label, env_id=ENV_ID)
        entry = {}
        for env, env_id in ENVIRONMENTS.items():
            ro = rollout(loaded.policy, env_id, eval_seeds, loaded.env_kwargs, loaded.vec_normalize_path)
            entry[env] = summarise_rollout(ro)
            ev.rollouts.setdefault(label, {}).setdefault(env, ro)
        ev.per_agent.setdefault(label, []).append(entry)
        ev.sources.setdefault(label, []).append(source)
        aae = np.array(entry["DFENV"]["aae"]["mean"]) * 1e3
        echo(f"[evaluate] {label} ({source}): DFENV AAE {aae[0]:.1f} / {aae[1]:.1f} / {aae[2]:.1f} mm")
    for label, entries in ev.per_agent.items():
        ev.cells[label] = {env: aggregate_seeds([e[env] for e in entries]) for env in ENVIRONMENTS}
    return ev


def evaluate_suite(agents: Sequence[AgentRun], n_steps: int | None = None, echo: Callable[[str], None] = print) -> dict[str, Any]:
    """The generalisation suite (:mod:`slgail_paper.general_suite`) on every agent and computed torque; an agent is
    labelled with its training seed when its algorithm has several."""
    per_algo: dict[str, int] = {}
    for agent in agents:
        per_algo[agent.algo] = per_algo.get(agent.algo, 0) + 1
    loaded = [load_agent(a.spec, label=a.label if per_algo[a.algo] == 1 else f"{a.label} (seed {a.seed})", env_id=ENV_ID)
              for a in agents]
    for agent in loaded:
        agent.source = shown_path(Path(agent.source))
    echo(f"[suite] {len(general_suite.general_cases())} cases x {len(loaded) + 1} policies"
         + ("" if n_steps is None else f", first {n_steps} steps of each"))
    return general_suite.run_suite(loaded, n_steps=n_steps)


def write_recording(path: Path, evaluation: Evaluation) -> Path:
    """The evaluation episodes (first training seed, first evaluation seed) side by side in one Rerun file."""

    prefixes = {(label, env): rerun_logging.entity_path(label, env)
                for label, by_env in evaluation.rollouts.items() for env in by_env}
    recording = rerun_logging.open_recording(str(path), blueprint=rerun_logging.rollout_blueprint(list(prefixes.values())))
    for (label, env), prefix in prefixes.items():
        rerun_logging.log_rollout(recording, prefix, evaluation.rollouts[label][env].episode(), label=f"{label} {env}")
    recording.flush()
    recording.disconnect()
    return path


def _versions() -> dict[str, str]:
    import importlib.metadata as md

    out = {"python": platform.python_version(), "platform": platform.platform()}
    for dist in ("sb3-slgail", "torch", "stable-baselines3", "sb3-contrib", "rl-zoo3", "imitation", "gymnasium",
                 "numpy", "rerun-sdk"):
        try:
            out[dist] = md.version(dist)
        except md.PackageNotFoundError:
            out[dist] = "not installed"
    return out


def git_state() -> dict[str, Any]:
    """The checkout's commit and whether tracked files differ from it (``None`` for both outside a git checkout)."""

    here = Path(__file__).resolve().parent
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=10)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=here,
                               capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "dirty": None}
    if commit.returncode != 0:
        return {"commit": None, "dirty": None}
    return {"commit": commit.stdout.strip(), "dirty": bool(dirty.stdout.strip())}


def _fmt_mm(values: Sequence[float]) -> str:
    return " / ".join(f"{v * 1e3:.1f}" for v in values)


def _comparison_table(cells: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """Our SL-GAIL (and every learned agent) against the paper's SL-GAIL column, cell by cell."""

    lines = ["| quantity | paper SL-GAIL | " + " | ".join(f"ours: {label}" for label in cells) + " |",
             "|---|---|" + "---|" * len(cells)]
    for env, metrics in (("DFENV", ("aae", "rmse", "aat")), ("DENV", ("aae", "rmse"))):
        for metric in metrics:
            names = ("1", "2", "3") if metric == "aat" else ("X", "Y", "Z")
            for k, name in enumerate(names):
                target = PAPER_RESULTS[env]["SL-GAIL"][metric][k]
                row = [f"{env} {metric.upper()} {name}", f"{target:.4f}"]
                for label in cells:
                    value = cells[label][env][metric]["mean"][k]
                    row.append(f"{value:.4f} {'✓' if value < target else '✗'}")
                lines.append("| " + " | ".join(row) + " |")
    return lines


def _suite_section(suite: Mapping[str, Any]) -> list[str]:
    """The report's summary of the generalisation suite: its per-family table (every case: ``general_suite.md``)."""
    table = general_suite.suite_table(suite)
    summary = table.split("## Summary per family", 1)[1].split("## Every case", 1)[0].strip().splitlines()
    intro = table.split("## Summary per family", 1)[0].splitlines()[2:]
    steps = suite["n_steps"]
    return ["## Generalisation suite", "",
            "The agents beyond the paper's protocol: other references, speeds and starts (`slgail_paper.general_suite`; "
            + ("" if steps == 3000 else f"first {steps} steps of each case; ") + "every case in `general_suite.md`).",
            *[line for line in intro if line], "", *summary, "", f"![generalisation suite]({SUITE}.png)"]


def write_report(out: Path, evaluation: Evaluation, agents: Sequence[AgentRun], *, mode: str,
                 budget: Budget | None, seeds: Sequence[int], eval_seeds: Sequence[int],
                 stage_walls: Mapping[str, float] | None = None, command: str = "", rerun: bool = True,
                 suite: Mapping[str, Any] | None = None, git: Mapping[str, Any] | None = None,
                 echo: Callable[[str], None] = print) -> dict[str, Any]:
    """Write results.json, report.md, the figures and the Rerun recording to ``out``; return the results.

    :param suite: the result of :func:`evaluate_suite`, written as ``general_suite.{json,md,png}`` and summarised
        in the report (``None``: no suite section)
    :param git: the checkout's :func:`git_state` when the run started, which is what trained and evaluated the
        agents (``None``: taken now, before anything is written)
    """

    # Never after writing: the run folder may hold tracked files (the committed benchmarks/results/shipped/),
    # which the figures below overwrite.
    git = dict(git_state() if git is None else git)
    out.mkdir(parents=True, exist_ok=True)
    seed_of = {shown_path(agent.folder): agent.seed for agent in agents}
    curves: dict[str, list[Curve]] = {}
    for agent in agents:
        curve = read_curve(agent.folder)
        if curve is not None:
            curves.setdefault(agent.label, []).append(curve)
    training = training_summary(curves)
    claims = verdicts(evaluation.cells, training)
    floor = geometric_floor()

    plots.plot_learning_curves({k: [(c.timesteps, c.returns) for c in v] for k, v in curves.items()},
                               out / "fig5_learning_curves.png", title="Fig. 5 — learning curves (mean, band: min–max over seeds)",
                               rewards={label: entry["reward"] for label, entry in training.items()})
    learned = {k: v["DFENV"] for k, v in evaluation.rollouts.items()}
    plots.plot_tracking(learned, out / "fig6_tracking_dfenv.png", title="Fig. 6 — DFENV, evaluation seed "
                        f"{eval_seeds[0]}, first training seed")
    plots.plot_dfenv_vs_denv(evaluation.cells, evaluation.rollouts, out / "fig7_9_dfenv_vs_denv.png", PAPER_RESULTS)

    rerun_note = "not recorded (--no-rerun)"
    if rerun:
        rerun_note = (f"`rerun {out / 'replay.rrd'}` — every policy side by side (first training seed), DFENV and "
                      f"DENV, evaluation seed {eval_seeds[0]}")
        write_recording(out / "replay.rrd", evaluation)
    if suite is not None:
        general_suite.write_suite(suite, out, SUITE, command=command)
    results = {
        "mode": mode,
        "budget": None if budget is None else {"name": budget.name, "timesteps": budget.timesteps,
                                               "eval_freq": budget.eval_freq, "demo_episodes": budget.demo_episodes},
        "training_seeds": list(seeds), "evaluation_seeds": list(eval_seeds),
        "agents": {label: evaluation.sources[label] for label in evaluation.sources},
        "agent_training_seeds": {label: [seed_of.get(s) for s in sources] for label, sources in evaluation.sources.items()},
        "tables": evaluation.cells,
        "per_agent": evaluation.per_agent,
        "geometric_floor": floor.as_dict(),
        "training": training,
        "curves": {k: [c.as_dict() for c in v] for k, v in curves.items()},
        "verdicts": claims,
        "general_suite": None if suite is None else f"{SUITE}.json",
        "stage_wall_times_s": dict(stage_walls or {}),
        "versions": _versions(),
        "git": git,
        "command": command,
        "written": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
    }
    (out / "results.json").write_text(json.dumps(results, indent=1, default=float))

    spread_note = ("Our cells: mean over training seeds ± the half-width of the 95 % Student-t interval over "
                   "training seeds; with one training seed, over the evaluation seeds (0 in DFENV, which is "
                   "deterministic).")
    lines = [
        f"# Reproduction report ({mode}{'' if budget is None else ', budget ' + budget.name})",
        "",
        f"Made by `{command}` at {results['written']}, commit {results['git']['commit']}"
        f"{' (uncommitted changes)' if results['git']['dirty'] else ''}.",
        ("Training seeds: one per agent, listed under Agents" if budget is None else f"Training seeds: {list(seeds)}")
        + f"; evaluation seeds: {list(eval_seeds)}. Evaluation: deterministic policy, "
        "the paper's protocol (fixed start θ(0) = (0.3, 0.3, 0.8), paper reference, 3000 steps), DFENV and DENV.",
        spread_note,
        "",
        "## Agents",
        "",
        *[f"- {label}: " + ", ".join(f"`{s}`" + (f" (training seed {seed_of[s]})" if s in seed_of else "") for s in sources)
          for label, sources in evaluation.sources.items()],
        "",
        all_tables(evaluation.cells, floor, spread="ci95"),
        "## Ours against the paper's SL-GAIL column (✓: ours is lower, i.e. better)",
        "",
        *_comparison_table({k: v for k, v in evaluation.cells.items() if k != LABELS["computed_torque"]}),
        "",
        "## Training (Fig. 5)",
        "",
        "Curves: env reward per step of the periodic deterministic evaluations. Convergence: first evaluation with "
        "90 % of the way from the first to the final value (mean of the last three evaluations); stability: std "
        "of the curve from then on (relative spread: that std over the curve's rise |final − first|); mean over seeds.",
        "",
        "| algorithm | seeds | trained steps | env reward | convergence (env steps) | (paper episodes) | post-convergence std | relative spread | final reward/step |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for label, row in training.items():
        conv = row["convergence_step"]
        lines.append(f"| {label} | {row['n_seeds']} | {row['trained_steps']:.0f} | `{row['reward']}` | {'n/a' if conv is None else f'{conv:.0f}'} | "
                     f"{'n/a' if conv is None else format(row['convergence_paper_episode'], '.1f')} | "
                     f"{'n/a' if row['post_convergence_std'] is None else format(row['post_convergence_std'], '.3f')} | "
                     f"{'n/a' if row['relative_spread'] is None else format(row['relative_spread'], '.3f')} | "
                     f"{'n/a' if row['final_return'] is None else format(row['final_return'], '.3f')} |")
    if not training:
        lines.append("| (no learning curves: the agents carry neither evaluations.npz nor protocol_curve.json) | | | | | | | | |")
    caution = []
    if len({row["reward"] for row in training.values()}) > 1:
        caution += ["", "Caution: the algorithms' curves are scored with different env rewards (column *env reward*), "
                    "so their rewards per step and spreads are not comparable across rewards (verdict (a) then compares "
                    "relative spreads); Fig. 5 draws one panel per reward. Convergence steps are relative to each "
                    "curve's own start and end."]
    if len({row["trained_steps"] for row in training.values()}) > 1:
        caution += ["", "Caution: the algorithms were trained for different numbers of steps (column *trained steps*), "
                   "so verdicts (a) and (b) compare curves of different lengths."]
    lines += ["", "## Verdicts on the paper's claims", "", *[f"- {text}" for text in claims.values()], *caution, ""]
    if suite is not None:
        lines += [*_suite_section(suite), ""]
    lines += ["## Figures", "",
              "- `fig5_learning_curves.png` — evaluation reward per step vs training steps (Fig. 5)",
              "- `fig6_tracking_dfenv.png` — tip vs reference, error and torque in DFENV (Fig. 6)",
              "- `fig7_9_dfenv_vs_denv.png` — errors in DFENV vs DENV and AAE per environment (Figs 7–9)",
              *([f"- `{SUITE}.png` — the generalisation suite, AAE per case, one panel per case family"] if suite is not None else []),
              f"- Rerun: {rerun_note}", ""]
    if stage_walls:
        lines += ["## Wall time per stage", "", "| stage | wall time (s) |", "|---|---|",
                  *[f"| {name} | {wall:.0f} |" for name, wall in stage_walls.items()], ""]
    lines += ["## Versions", "", *[f"- {k}: {v}" for k, v in results["versions"].items()], ""]
    (out / "report.md").write_text("\n".join(lines))
    echo(f"[report] wrote {out / 'report.md'} and {out / 'results.json'}")
    return results
