"""The paper's figures from our runs: learning curves (Fig. 5), tracking traces (Fig. 6), DFENV vs DENV (Figs 7–9).

Every algorithm has one colour in every figure (:data:`COLORS`); axes carry units. Matplotlib's
``Agg`` backend is used, so no display is needed.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from slgail_paper.evaluation import Rollout  # noqa: E402

__all__ = ["COLORS", "color", "seed_marker", "split_seed_label", "plot_learning_curves", "plot_tracking", "plot_dfenv_vs_denv"]

COLORS: dict[str, str] = {
    "SAC": "#1f77b4",
    "SAC-GAIL": "#2ca02c",
    "SAC-LSTM": "#ff7f0e",
    "SL-GAIL": "#d62728",
    "computed torque": "#555555",
    "reference": "#000000",
}
"""One colour per algorithm, the same in every figure."""

_EXTRA = ("#9467bd", "#8c564b", "#e377c2", "#17becf")


_SEED_LABEL = re.compile(r"^(?P<algorithm>.*) \((?:seed (?P<seed>\w+)|(?P<median>median))\)$")
"""How the reports label one training seed of an algorithm, ``"SAC (seed 1)"``, and the median over its seeds,
``"SAC (median)"``."""
MEDIAN_MARKER = "*"
"""The marker of an algorithm's median over seeds."""

SEED_MARKERS = ("o", "^", "v", "D", "P", "X", "<", ">")
"""The marker of each training seed of an algorithm, in the order of its seeds."""


def split_seed_label(label: str) -> tuple[str, str | None]:
    """``("SAC", "1")`` for ``"SAC (seed 1)"``; ``(label, None)`` for any other label (a median's included)."""
    match = _SEED_LABEL.match(label)
    return (match["algorithm"], match["seed"]) if match and match["seed"] else (label, None)


def _algorithm(label: str) -> str:
    match = _SEED_LABEL.match(label)
    return match["algorithm"] if match else label


def _is_median(label: str) -> bool:
    match = _SEED_LABEL.match(label)
    return bool(match and match["median"])


def color(label: str) -> str:
    """The colour of ``label``'s algorithm (``"SAC (seed 1)"`` is SAC's colour; a stable extra colour for names
    outside :data:`COLORS`)."""
    name = _algorithm(label)
    return COLORS.get(name, _EXTRA[sum(map(ord, name)) % len(_EXTRA)])


def seed_marker(label: str, labels: Sequence[str]) -> str:
    """The marker of ``label`` among ``labels``: the k-th seed of an algorithm gets :data:`SEED_MARKERS` [k], so the
    seeds of one algorithm share its colour and differ in marker; its median over seeds gets :data:`MEDIAN_MARKER`."""
    if _is_median(label):
        return MEDIAN_MARKER
    name = _algorithm(label)
    k = [other for other in labels if _algorithm(other) == name and not _is_median(other)].index(label)
    return SEED_MARKERS[k % len(SEED_MARKERS)]


def plot_learning_curves(curves: Mapping[str, Sequence[tuple[np.ndarray, np.ndarray]]], path: Path,
                         paper_episode_steps: int = 3000, title: str = "",
                         rewards: Mapping[str, str] | None = None) -> Path:
    """Fig. 5: evaluation reward per step vs env steps, mean over seeds with the min–max band across seeds.

    :param curves: per algorithm, one ``(timesteps, returns)`` per seed
    :param path: PNG to write
    :param paper_episode_steps: steps of one paper episode (the secondary x axis)
    :param title: figure title
    :param rewards: per algorithm, the env reward its curves are scored with; algorithms with different
        rewards are drawn in separate panels (their scales differ), each panel's y axis naming its reward
    """
    rewards = dict(rewards or {})
    groups: dict[str, list[str]] = {}
    for label in curves:
        groups.setdefault(rewards.get(label, ""), []).append(label)
    if not groups:
        groups = {"": []}
    fig, axes = plt.subplots(1, len(groups), figsize=(8 if len(groups) == 1 else 5.5 * len(groups), 4.8), squeeze=False,
                             layout="constrained")
    for ax, (reward, labels) in zip(axes[0], sorted(groups.items())):
        for label in labels:
            runs = [(np.asarray(t, float), np.asarray(r, float)) for t, r in curves[label] if len(t)]
            if not runs:
                continue
            n = min(len(t) for t, _ in runs)
            steps = runs[0][0][:n]
            values = np.array([r[:n] for _, r in runs])
            ax.plot(steps, values.mean(0), color=color(label), label=f"{label} (n={len(runs)})", lw=1.8)
            if len(runs) > 1:
                ax.fill_between(steps, values.min(0), values.max(0), color=color(label), alpha=0.2, lw=0)
        ax.set_xlabel("training env steps")
        ax.set_ylabel("evaluation reward per step (deterministic)")
        if reward:
            ax.set_title(f"env reward: {reward}", fontsize=10)
        top = ax.secondary_xaxis("top", functions=(lambda s: s / paper_episode_steps, lambda e: e * paper_episode_steps))
        top.set_xlabel(f"paper episodes ({paper_episode_steps} steps)")
        ax.grid(True, alpha=0.3)
        if labels:
            ax.legend(loc="lower right")
    if title:
        fig.suptitle(title)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def plot_tracking(rollouts: Mapping[str, Rollout], path: Path, title: str = "") -> Path:
    """Fig. 6: tip vs reference position, tracking error and applied torque over time, one episode each.

    Columns: position per axis (m) with the reference dashed, error per axis (mm), torque per joint (N·m).
    """
    fig, axes = plt.subplots(3, 3, figsize=(15, 9), sharex=True)
    first = next(iter(rollouts.values()))
    times = first.times if first.times is not None else np.arange(first.errors.shape[1]) * 0.01
    for k, axis in enumerate("XYZ"):
        axes[k, 0].plot(times, first.target[0, :, k], color=COLORS["reference"], ls="--", lw=1.2, label="reference")
    for label, ro in rollouts.items():
        t = ro.times if ro.times is not None else times
        for k in range(3):
            axes[k, 0].plot(t, ro.tip[0, :, k], color=color(label), lw=1.0, label=label)
            axes[k, 1].plot(t, ro.errors[0, :, k] * 1e3, color=color(label), lw=0.8, label=label)
            axes[k, 2].plot(t, ro.torques[0, :, k], color=color(label), lw=0.6, label=label)
    for k, axis in enumerate("XYZ"):
        axes[k, 0].set_ylabel(f"{axis} position (m)")
        axes[k, 1].set_ylabel(f"{axis} error (mm)")
        axes[k, 2].set_ylabel(f"joint {k + 1} torque (N·m)")
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize=8, loc="upper right")
    axes[0, 1].set_title("tracking error e = x − x_d")
    axes[0, 2].set_title("applied torque τ")
    axes[0, 0].set_title("tip and reference")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def plot_dfenv_vs_denv(results: Mapping[str, Mapping[str, Mapping]], rollouts: Mapping[str, Mapping[str, Rollout]],
                       path: Path, paper: Mapping[str, Mapping[str, Mapping]] | None = None) -> Path:
    """Figs 7–9: per axis, the error over time in DFENV and DENV, and AAE bars (ours and the paper's).

    :param results: per algorithm, ``{"DFENV": cell, "DENV": cell}`` with ``aae["mean"]`` in m
    :param rollouts: per algorithm, ``{"DFENV": Rollout, "DENV": Rollout}`` (the first seed is drawn)
    :param paper: the paper's numbers (:data:`slgail_paper.paper.PAPER_RESULTS`) for hollow markers
    """
    fig, axes = plt.subplots(3, 3, figsize=(15, 9), gridspec_kw={"width_ratios": [2, 2, 1.3]})
    for label, by_env in rollouts.items():
        for col, env in enumerate(("DFENV", "DENV")):
            ro = by_env.get(env)
            if ro is None:
                continue
            t = ro.times if ro.times is not None else np.arange(ro.errors.shape[1]) * 0.01
            for k in range(3):
                axes[k, col].plot(t, ro.errors[0, :, k] * 1e3, color=color(label), lw=0.7, label=label)
    labels = list(results)
    width = 0.8 / max(len(labels), 1)
    for k, axis in enumerate("XYZ"):
        ax = axes[k, 2]
        for i, label in enumerate(labels):
            for j, env in enumerate(("DFENV", "DENV")):
                cell = results[label].get(env)
                if cell is None:
                    continue
                x = j + (i - (len(labels) - 1) / 2) * width
                ax.bar(x, cell["aae"]["mean"][k] * 1e3, width, color=color(label), alpha=1.0 if j == 0 else 0.55,
                       hatch=None if j == 0 else "//", edgecolor="white", label=label if (k == 0 and j == 0) else None)
                if paper and label in paper.get(env, {}):
                    ax.plot(x, paper[env][label]["aae"][k] * 1e3, marker="o", mfc="none", mec="black", ms=6,
                            label="paper" if (k == 0 and j == 0 and i == 0) else None)
        ax.set_xticks([0, 1], ["DFENV", "DENV (hatched)"])
        ax.set_ylabel(f"AAE {axis} (mm)")
        ax.grid(True, axis="y", alpha=0.3)
        axes[k, 0].set_ylabel(f"{axis} error (mm)")
    axes[0, 0].set_title("DFENV (no disturbance)")
    axes[0, 1].set_title("DENV (Eq. 26 disturbance)")
    axes[0, 2].set_title("AAE per environment")
    for ax in axes[-1, :2]:
        ax.set_xlabel("time (s)")
    for ax in axes[:, :2].flat:
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize=8, loc="upper right")
    axes[0, 2].legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
