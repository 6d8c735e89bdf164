"""The generalisation suite (issue 22): the paper protocol plus held-out references, speeds and starts.

    python -m slgail_paper.evaluate --suite general --agent SAC=sac:trained-agents/sac/PhantomOmniTracking-v0_2 \\
        --output results/general

Every case is one 3000-step episode (30 s, the protocol's length) of the paper's env (Eq. 20
observation, its reward and physics as the agent was trained with, see
:func:`~slgail_paper.evaluation.make_protocol_env`) reset with the case's options. The cases, by family:

* ``protocol``: the paper's protocol, DFENV and DENV (Eq. 26 disturbance, one episode per ``--seeds``
  entry; DFENV is deterministic and runs once);
* ``references``: each of :data:`~phantom_omni.tasks.HELD_OUT_REFERENCE_SEEDS` (12 seeds the training
  sampler refuses) as :func:`~phantom_omni.tasks.task_reference` builds it, entered at t0 = 0, the arm
  at rest at the inverse kinematics of x_d(0) (elbow up): tracking, not the start transient;
* ``figure-eight``: :class:`~phantom_omni.references.FigureEightReference` with its defaults (12 × 8 cm,
  ω = 0.8 rad/s, centred 0.17 m in front of the base), started the same way;
* ``speeds``: the paper's circle (Eq. 25) at 0.5× and 2× its speed
  (:class:`~phantom_omni.references.TimeScaledReference`) from the protocol's start θ(0) = (0.3, 0.3, 0.8);
* ``starts``: the paper's circle from each of :data:`~phantom_omni.tasks.HELD_OUT_STARTS` (at rest).

All but ``protocol/DENV`` are disturbance-free. Per case and agent: AAE, RMSE (mm) per axis, AAT (N·m)
per joint (Eqs. 27–29) and the torque rate (mean ``|Δτ|`` per control step, N·m: chatter), each the mean over the
case's seeds, and the ratio of each to computed torque's
(:class:`~phantom_omni.controllers.ComputedTorqueController`, run always). The issue's target for the
general agents is marked per cell: AAE ≤ max(2 × computed torque's, 3 mm).
:func:`write_suite` writes ``<name>.json``, ``<name>.md`` and ``<name>.png`` (one panel per family).
The issue's targets are on the median of 3 training seeds: :func:`median_over_seeds` combines the seeds'
suite results into one, per cell.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from phantom_omni import ResetOptions  # noqa: E402
from phantom_omni.controllers import ComputedTorqueController  # noqa: E402
from phantom_omni.env import PROTOCOL_INITIAL_THETA  # noqa: E402
from phantom_omni.metrics import METRICS  # noqa: E402
from phantom_omni.references import FigureEightReference, PaperReference, TimeScaledReference  # noqa: E402
from phantom_omni.tasks import HELD_OUT_REFERENCE_SEEDS, HELD_OUT_STARTS, task_reference  # noqa: E402

from slgail_paper.agents import LoadedAgent  # noqa: E402
from slgail_paper.evaluation import ENVIRONMENTS, make_protocol_env, rollout_envs, tracking_metrics  # noqa: E402
from slgail_paper.plots import color, seed_marker  # noqa: E402

__all__ = [
    "FAMILIES",
    "SPEEDS",
    "YARDSTICK",
    "TARGET_FACTOR",
    "TARGET_FLOOR",
    "Case",
    "general_cases",
    "evaluate_cases",
    "run_suite",
    "evaluate_yardstick",
    "ratios",
    "aae_bound",
    "within_target",
    "learned_agent",
    "cells_within_target",
    "median_over_seeds",
    "suite_table",
    "plot_suite",
    "write_suite",
]

FAMILIES: tuple[str, ...] = ("protocol", "references", "figure-eight", "speeds", "starts")
"""Case families, in table and figure order."""

SPEEDS: tuple[float, ...] = (0.5, 2.0)
"""Time-scale factors of the paper's circle in the ``speeds`` family."""

YARDSTICK = "computed torque"
"""Label of the model-based yardstick every ratio divides by."""

TARGET_FACTOR, TARGET_FLOOR = 2.0, 0.003
"""Issue 22's target for a general agent: AAE per axis ≤ max(TARGET_FACTOR × computed torque's, TARGET_FLOOR m)."""


def _metrics_of(*entries: Mapping[str, Any]) -> list[str]:
    """The metrics of :data:`~phantom_omni.metrics.METRICS` every entry has (results saved before the torque rate
    was added have the paper's three)."""
    return [key for key in METRICS if all(key in entry for entry in entries)]


@dataclass(frozen=True)
class Case:
    """One evaluation case: an env (DFENV/DENV), its reset options and the seeds of its episodes."""

    name: str
    family: str
    env: str
    options: Mapping[str, Any] = field(hash=False, compare=False)
    seeds: tuple[int, ...] = (0,)
    reference_seed: int | None = None
    start: tuple[float, float, float] | None = None
    description: str = ""

    def make_env(self, env_kwargs: Mapping[str, Any] | None = None):
        """The protocol env of :attr:`env` (the agent's ``env_kwargs`` kept), reset with :attr:`options`."""
        return ResetOptions(make_protocol_env(ENVIRONMENTS[self.env], env_kwargs), **dict(self.options))

    def as_dict(self) -> dict[str, Any]:
        return {"name": self.name, "family": self.family, "env": self.env, "seeds": list(self.seeds),
                "reference_seed": self.reference_seed, "start": None if self.start is None else list(self.start),
                "description": self.description}


def general_cases(denv_seeds: Sequence[int] = (0, 1, 2), reference_seeds: Sequence[int] = HELD_OUT_REFERENCE_SEEDS,
                  starts: Sequence[Sequence[float]] = HELD_OUT_STARTS, speeds: Sequence[float] = SPEEDS) -> list[Case]:
    """The suite's cases (see the module docstring); the defaults are the suite."""
    denv_seeds = tuple(int(s) for s in denv_seeds)
    if not denv_seeds:
        raise ValueError("need at least one DENV seed")
    protocol_start = tuple(float(v) for v in PROTOCOL_INITIAL_THETA)
    cases = [
        Case("protocol DFENV", "protocol", "DFENV", {}, (0,), start=protocol_start,
             description="Eq. 25 from θ(0) = (0.3, 0.3, 0.8), no disturbance"),
        Case("protocol DENV", "protocol", "DENV", {}, denv_seeds, start=protocol_start,
             description="Eq. 25 from θ(0) = (0.3, 0.3, 0.8), Eq. 26 disturbance"),
    ]
    for seed in reference_seeds:
        cases.append(Case(f"reference {int(seed)}", "references", "DFENV",
                          {"reference": task_reference(int(seed)), "reference_time": 0.0, "start_near_reference": True},
                          reference_seed=int(seed), description=f"task_reference({int(seed)}) from IK(x_d(0)), at rest"))
    cases.append(Case("figure-eight", "figure-eight", "DFENV",
                      {"reference": FigureEightReference(), "reference_time": 0.0, "start_near_reference": True},
                      description="FigureEightReference() from IK(x_d(0)), at rest"))
    for speed in speeds:
        cases.append(Case(f"paper circle {speed:g}x", "speeds", "DFENV",
                          {"reference": TimeScaledReference(PaperReference(), float(speed)), "reference_time": 0.0,
                           "initial_theta": protocol_start},
                          start=protocol_start, description=f"Eq. 25 at {speed:g}× speed from θ(0) = (0.3, 0.3, 0.8)"))
    for theta in starts:
        theta = tuple(float(v) for v in theta)
        cases.append(Case("start (" + ", ".join(f"{v:g}" for v in theta) + ")", "starts", "DFENV",
                          {"reference": "paper", "reference_time": 0.0, "initial_theta": theta}, start=theta,
                          description="Eq. 25 from this θ(0), at rest"))
    return cases


def evaluate_cases(policy: Any, cases: Sequence[Case], env_kwargs: Mapping[str, Any] | None = None,
                   vec_normalize: Any = None, deterministic: bool = True, n_steps: int | None = None) -> dict[str, Any]:
    """Every case's metrics for one policy: ``{case name: {"aae"|"rmse"|"aat"|"torque_rate": {"mean", "per_seed"}}}``.

    All episodes of all cases run side by side in one vectorised env (one ``predict`` per step).

    :param n_steps: record only the first ``n_steps`` steps of each episode (tests; the suite is 3000)
    """
    envs, seeds, owners = [], [], []
    for case in cases:
        for seed in case.seeds:
            envs.append(case.make_env(env_kwargs))
            seeds.append(seed)
            owners.append(case.name)
    ro = rollout_envs(policy, envs, seeds, vec_normalize, deterministic, n_steps=n_steps)
    per_episode = [tracking_metrics(e, t) for e, t in zip(ro.errors, ro.torques)]
    out: dict[str, Any] = {}
    for case in cases:
        mine = [m for m, owner in zip(per_episode, owners) if owner == case.name]
        entry: dict[str, Any] = {"seeds": list(case.seeds)}
        for key in METRICS:
            values = np.array([getattr(m, key) for m in mine])
            entry[key] = {"mean": values.mean(0).tolist(), "per_seed": values.tolist()}
        out[case.name] = entry
    return out


def ratios(cases: Mapping[str, Any], yardstick: Mapping[str, Any]) -> dict[str, dict[str, list[float]]]:
    """Per case and metric, the agent's mean divided by the yardstick's, per axis/joint (inf over a zero)."""
    out = {}
    for name, entry in cases.items():
        out[name] = {}
        for key in _metrics_of(entry, yardstick[name]):
            mine, theirs = np.asarray(entry[key]["mean"], float), np.asarray(yardstick[name][key]["mean"], float)
            with np.errstate(divide="ignore", invalid="ignore"):
                out[name][key] = np.where(theirs > 0, mine / np.where(theirs > 0, theirs, 1.0), np.inf).tolist()
    return out


def aae_bound(yardstick_aae: Sequence[float]) -> np.ndarray:
    """Issue 22's AAE bound per axis for a case (m): max(:data:`TARGET_FACTOR` × the yardstick's AAE, :data:`TARGET_FLOOR`)."""
    return np.maximum(TARGET_FACTOR * np.asarray(yardstick_aae, float), TARGET_FLOOR)


def within_target(cases: Mapping[str, Any], yardstick: Mapping[str, Any]) -> dict[str, list[bool]]:
    """Per case, per axis: AAE ≤ :func:`aae_bound` of the yardstick's AAE."""
    return {name: (np.asarray(entry["aae"]["mean"]) <= aae_bound(yardstick[name]["aae"]["mean"])).tolist()
            for name, entry in cases.items()}


def evaluate_yardstick(cases: Sequence[Case] | None = None, n_steps: int | None = None,
                       env_kwargs: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Computed torque's :func:`evaluate_cases` on ``cases`` (default: the suite), for ``run_suite(yardstick_cases=)``."""
    cases = list(general_cases() if cases is None else cases)
    return evaluate_cases(ComputedTorqueController(), cases, dict(env_kwargs or {}), None, True, n_steps)


def run_suite(agents: Sequence[LoadedAgent], cases: Sequence[Case] | None = None, deterministic: bool = True,
              n_steps: int | None = None, env_kwargs: Mapping[str, Any] | None = None,
              yardstick_cases: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Evaluate ``agents`` and computed torque (added if no agent is it) on ``cases`` (default: the suite).

    :param env_kwargs: env options on top of each agent's own (``LoadedAgent.env_kwargs``)
    :param yardstick_cases: computed torque's :func:`evaluate_cases` result on the same ``cases``, ``n_steps``
        and ``env_kwargs``, to reuse instead of evaluating it again (it is deterministic and the same for every
        agent, so a learning curve over checkpoints computes it once); only when no agent is computed torque
    :returns: ``{"cases": [...], "yardstick": label, "agents": {label: {"source", "cases", "ratios", "within_target"}}}``
    """
    cases = list(general_cases() if cases is None else cases)
    names = [c.name for c in cases]
    if len(set(names)) != len(names):
        raise ValueError(f"case names must be unique, got {names}")
    agents = list(agents)
    yardstick = next((a for a in agents if isinstance(a.policy, ComputedTorqueController)), None)
    if yardstick is not None and yardstick_cases is not None:
        raise ValueError(f"yardstick_cases given but agent {yardstick.label!r} is computed torque itself")
    if yardstick is None:
        yardstick = LoadedAgent(ComputedTorqueController(), YARDSTICK, source="computed_torque")
        if yardstick_cases is None:
            yardstick_cases = evaluate_yardstick(cases, n_steps, env_kwargs)
        elif sorted(yardstick_cases) != sorted(names):
            raise ValueError(f"yardstick_cases hold cases {sorted(yardstick_cases)}, the suite runs {sorted(names)}")
    results: dict[str, Any] = {}
    for agent in agents:
        kwargs = {**agent.env_kwargs, **(env_kwargs or {})}
        results[agent.label] = {"source": agent.source,
                                "cases": evaluate_cases(agent.policy, cases, kwargs, agent.vec_normalize_path,
                                                        deterministic, n_steps)}
    if yardstick_cases is not None:
        results[yardstick.label] = {"source": yardstick.source, "cases": dict(yardstick_cases)}
    reference = results[yardstick.label]["cases"]
    for entry in results.values():
        entry["ratios"] = ratios(entry["cases"], reference)
        entry["within_target"] = within_target(entry["cases"], reference)
    return {"suite": "general", "cases": [c.as_dict() for c in cases], "yardstick": yardstick.label,
            "n_steps": n_steps or 3000, "deterministic": deterministic, "agents": results,
            "target": f"AAE per axis <= max({TARGET_FACTOR:g} x {yardstick.label}'s, {TARGET_FLOOR * 1e3:g} mm)"}


def learned_agent(result: Mapping[str, Any]) -> str:
    """The label of the one learned agent (not the yardstick) of a suite result.

    :raises ValueError: the result has no learned agent or several
    """
    labels = [name for name in result["agents"] if name != result["yardstick"]]
    if len(labels) != 1:
        raise ValueError(f"expected one learned agent beside {result['yardstick']!r}, found {labels}")
    return labels[0]


def cells_within_target(entry: Mapping[str, Any]) -> tuple[int, int]:
    """``(cells within target, cells)`` of one agent's entry of a suite result (its ``within_target``)."""
    cells = [ok for axes in entry["within_target"].values() for ok in axes]
    return int(sum(cells)), len(cells)


def median_over_seeds(results: Sequence[Mapping[str, Any]], label: str,
                      seed_labels: Sequence[str] | None = None) -> dict[str, Any]:
    """Combine the suite results of one configuration's training seeds into one, per cell (issue 22's
    "median of 3 seeds"): for every case, metric and axis, the median over the seeds of each seed's
    mean over the case's episodes.

    :param results: :func:`run_suite` results (or their JSON), one per training seed, each with exactly one
        agent besides the yardstick, all on the same cases, episode length and yardstick numbers
    :param label: the configuration's name; the combined agent is ``"<label> (median)"`` and each seed's
        agent ``"<label> (seed <s>)"``
    :param seed_labels: the seeds' names ``s`` (default ``0, 1, …``)
    :returns: a :func:`run_suite`-shaped result with each seed's agent, the median agent (its ``"mean"`` entries
        are the medians, its ``"per_seed"`` entries each seed's mean, its ``"seeds"`` the seed labels) and the
        yardstick; ratios and targets of the median agent are recomputed from its medians; ``"combined"`` names
        the seeds and the checkpoint each result scored (when the result says)
    """
    results = list(results)
    if not results:
        raise ValueError("median_over_seeds needs at least one suite result")
    seed_labels = [str(s) for s in (range(len(results)) if seed_labels is None else seed_labels)]
    if len(seed_labels) != len(results) or len(set(seed_labels)) != len(seed_labels):
        raise ValueError(f"need one distinct seed label per result: {len(results)} results, labels {seed_labels}")
    first = results[0]
    yard = first["yardstick"]
    names = [c["name"] for c in first["cases"]]
    agents: dict[str, Any] = {}
    for seed, result in zip(seed_labels, results):
        try:
            mine = learned_agent(result)
        except ValueError:
            raise ValueError(f"seed {seed}: a suite result with one agent besides {result['yardstick']!r} is needed, "
                             f"got {list(result['agents'])}") from None
        if [c["name"] for c in result["cases"]] != names or result["n_steps"] != first["n_steps"]:
            raise ValueError(f"seed {seed}: its cases / episode length differ from seed {seed_labels[0]}'s")
        if result["yardstick"] != yard or not all(
                np.allclose(result["agents"][yard]["cases"][n][key]["mean"], first["agents"][yard]["cases"][n][key]["mean"])
                for n in names
                for key in _metrics_of(result["agents"][yard]["cases"][n], first["agents"][yard]["cases"][n])):
            raise ValueError(f"seed {seed}: its {yard} numbers differ from seed {seed_labels[0]}'s, so the results were "
                             f"not made on the same suite")
        agents[f"{label} (seed {seed})"] = result["agents"][mine]
    cases: dict[str, Any] = {}
    for name in names:
        entry: dict[str, Any] = {"seeds": seed_labels}
        for key in _metrics_of(*(agent["cases"][name] for agent in agents.values())):
            per_seed = np.array([agent["cases"][name][key]["mean"] for agent in agents.values()], float)
            entry[key] = {"mean": np.median(per_seed, axis=0).tolist(), "per_seed": per_seed.tolist()}
        cases[name] = entry
    reference = first["agents"][yard]["cases"]
    median = {"source": "median of " + ", ".join(str(a.get("source")) for a in agents.values()), "cases": cases,
              "ratios": ratios(cases, reference), "within_target": within_target(cases, reference)}
    return {**{k: v for k, v in first.items() if k not in ("agents", "command", "checkpoint")},
            "combined": {"statistic": "median", "seeds": seed_labels,
                         "checkpoints": [r.get("checkpoint") for r in results]},
            "agents": {**agents, f"{label} (median)": median, yard: first["agents"][yard]}}


# ---------------------------------------------------------------------------------------------- report

def _fmt(values: Sequence[float], scale: float = 1.0, digits: int = 1) -> str:
    return " / ".join("inf" if not np.isfinite(v) else f"{v * scale:.{digits}f}" for v in values)


def _ratio(values: Sequence[float]) -> str:
    return " / ".join("inf" if not np.isfinite(v) else f"{v:.2f}" if v < 10 else f"{v:.0f}" for v in values)


def _family_cases(result: Mapping[str, Any], family: str) -> list[str]:
    return [c["name"] for c in result["cases"] if c["family"] == family]


def suite_table(result: Mapping[str, Any], command: str | None = None) -> str:
    """The suite's markdown: a summary per family, then every case (AAE/RMSE in mm, AAT and torque rate in N·m)."""
    labels = list(result["agents"])
    yard = result["yardstick"]
    lines = ["# Generalisation suite", ""]
    if command:
        lines += [f"Command: `{command}`", ""]
    lines += [f"{len(result['cases'])} cases of {result['n_steps']} steps (see `slgail_paper.general_suite`): "
              + "; ".join(f"{family} {len(_family_cases(result, family))}" for family in FAMILIES
                          if _family_cases(result, family)) + ". "
              f"Ratios divide by {yard}'s value in the same case. Target (issue 22): {result['target']}.", "",
              "## Summary per family", "",
              "AAE mean over the family's cases; ratio to computed torque per axis, median over the cases "
              "(worst case in brackets); cells: AAE cells (case × axis) within the target.", "",
              "| family | agent | AAE X / Y / Z (mm) | AAE ratio X / Y / Z, median | worst ratio | cells within target |",
              "|---|---|---|---|---|---|"]
    for family in FAMILIES:
        names = _family_cases(result, family)
        if not names:
            continue
        for label in labels:
            entry = result["agents"][label]
            aae = np.mean([entry["cases"][n]["aae"]["mean"] for n in names], axis=0)
            r = np.array([entry["ratios"][n]["aae"] for n in names])
            ok = np.array([entry["within_target"][n] for n in names])
            worst = names[int(np.argmax(r.max(axis=1)))]
            lines.append(f"| {family} | {label} | {_fmt(aae, 1e3, 2)} | {_ratio(np.median(r, axis=0))} | "
                         f"{_ratio([r.max()])} ({worst}) | {int(ok.sum())}/{ok.size} |")
    lines += ["", "## Every case", "",
              "| case | agent | AAE X / Y / Z (mm) | RMSE X / Y / Z (mm) | AAT 1 / 2 / 3 (N·m) | "
              "torque rate 1 / 2 / 3 (N·m per step) | AAE ratio X / Y / Z | RMSE ratio X / Y / Z |",
              "|---|---|---|---|---|---|---|---|"]
    for case in result["cases"]:
        name = case["name"]
        for label in labels:
            entry = result["agents"][label]
            c, r = entry["cases"][name], entry["ratios"][name]
            rate = _fmt(c["torque_rate"]["mean"], digits=3) if "torque_rate" in c else "–"
            lines.append(f"| {name} | {label} | {_fmt(c['aae']['mean'], 1e3, 2)} | {_fmt(c['rmse']['mean'], 1e3, 2)} | "
                         f"{_fmt(c['aat']['mean'], digits=2)} | {rate} | {_ratio(r['aae'])} | {_ratio(r['rmse'])} |")
    lines += ["", "Cases: " + "; ".join(f"{c['name']}: {c['description']}" for c in result["cases"]
                                        if c["family"] != "references")
              + f"; reference N: task_reference(N) (phantom_omni.tasks) from IK(x_d(0)), at rest.", ""]
    return "\n".join(lines)


def plot_suite(result: Mapping[str, Any], path: Path, title: str = "") -> Path:
    """One panel per family: AAE (mean over the 3 axes, mm, log scale) per case, one marker series per agent
    (the seeds of one algorithm in its colour, one marker each)."""
    families = [f for f in FAMILIES if _family_cases(result, f)]
    widths = [max(len(_family_cases(result, f)), 2.0) for f in families]
    fig, axes = plt.subplots(1, len(families), figsize=(13.5, 3.9), sharey=True, squeeze=False,
                             gridspec_kw={"width_ratios": widths}, layout="constrained")
    labels = list(result["agents"])
    offsets = np.linspace(-0.25, 0.25, len(labels)) if len(labels) > 1 else [0.0]
    for ax, family in zip(axes[0], families):
        names = _family_cases(result, family)
        x = np.arange(len(names))
        for off, label in zip(offsets, labels):
            aae = np.array([np.mean(result["agents"][label]["cases"][n]["aae"]["mean"]) for n in names]) * 1e3
            yard = label == result["yardstick"]
            ax.plot(x + off, aae, "s" if yard else seed_marker(label, labels), ms=5, color=color(label), label=label,
                    mfc="none" if yard else color(label), mew=1.4, ls="")
        ax.axhline(TARGET_FLOOR * 1e3, color="#999999", lw=0.8, ls=":")
        ax.set_xticks(x, [n.replace("reference ", "").replace("paper circle ", "").replace("protocol ", "")
                          .replace("start ", "") for n in names],
                      rotation=45 if family == "starts" else 0, fontsize=7, ha="right" if family == "starts" else "center")
        ax.set_xlim(-0.6, len(names) - 0.4)
        ax.set_title({"references": "held-out references (seed)", "starts": "held-out starts θ(0) (rad)",
                      "speeds": "circle speed"}.get(family, family), fontsize=9)
        ax.set_yscale("log")
        ax.grid(True, axis="y", which="both", alpha=0.25)
    axes[0][0].set_ylabel("AAE, mean of X/Y/Z (mm)")
    handles, names = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, names, loc="outside right upper", fontsize=8, frameon=False)
    fig.suptitle(title or f"Generalisation suite (dotted: {TARGET_FLOOR * 1e3:g} mm)", fontsize=10)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def write_suite(result: Mapping[str, Any], folder: Path, name: str = "general_suite", command: str | None = None) -> list[Path]:
    """Write ``<name>.json`` (all numbers), ``<name>.md`` (:func:`suite_table`) and ``<name>.png`` (:func:`plot_suite`)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    payload = dict(result)
    if command:
        payload["command"] = command
    paths = [folder / f"{name}.json", folder / f"{name}.md", folder / f"{name}.png"]
    paths[0].write_text(json.dumps(payload, indent=1, allow_nan=True))
    paths[1].write_text(suite_table(result, command))
    plot_suite(result, paths[2])
    return paths
