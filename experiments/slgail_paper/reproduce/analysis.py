"""Numbers behind the report: confidence intervals over seeds, learning curves, convergence, verdicts.

Definitions (stated in the report too):

* **Cells** of Tables 2–4 are the mean over training seeds of each agent's protocol metrics (each
  agent's value is its mean over the evaluation seeds) ± the half-width of a Student-t 95 %
  confidence interval over training seeds. With one training seed, the interval is over the
  evaluation seeds instead (0 in DFENV, which is deterministic).
* **Learning curve**: the env reward per step (return / episode length) of the periodic deterministic
  evaluations (the zoo's ``evaluations.npz``) against env steps, with the env's own reward (the GAIL
  algorithms never learn from it); per step, so that runs evaluated on episodes of different lengths
  (the zoo's 500-step training episodes, the recipe's 3000-step protocol) share one scale.
* **Convergence step** (Fig. 5's claim, verdict b): the first evaluation at which the curve has made
  90 % of its way from its first value to its final value (mean of the last three evaluations), in
  env steps and in the paper's 3000-step episodes.
* **Stability** (verdict a): the standard deviation of the evaluation return after the convergence
  step, mean over seeds; when SAC and SAC-LSTM were scored with different env rewards, that standard
  deviation as a fraction of each curve's rise (|final − first|), which does not depend on the reward's scale.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from slgail_paper.agents import zoo_env_kwargs
from slgail_paper.evaluation import PROTOCOL
from slgail_paper.protocol_callback import CURVE_FILE
from slgail_paper.protocol_callback import read_curve as read_protocol_curve
from slgail_paper.reproduce.budgets import PAPER_EPISODE_STEPS

__all__ = ["Curve", "read_curve", "run_reward", "aggregate_seeds", "convergence_step", "post_convergence_std",
           "relative_spread", "verdicts",
           "ci95_halfwidth"]

METRICS = ("aae", "rmse", "aat")

# Student-t 97.5 % quantiles for n − 1 = 1..30 degrees of freedom (beyond: the normal 1.96).
_T975 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131,
         2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042)


def ci95_halfwidth(values: np.ndarray) -> np.ndarray:
    """Half-width of the Student-t 95 % interval of the mean, per column of ``values`` (n, k); 0 if n = 1."""
    values = np.asarray(values, dtype=float)
    n = values.shape[0]
    if n < 2:
        return np.zeros(values.shape[1:])
    t = _T975[n - 2] if n - 1 <= len(_T975) else 1.96
    return t * values.std(axis=0, ddof=1) / math.sqrt(n)


def aggregate_seeds(per_seed: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """One env's cell values from several agents' :func:`~slgail_paper.evaluation.evaluate_tracking` entries.

    Returns ``{metric: {"mean", "ci95", "std", "n", "over", "per_seed"}}`` plus ``return``; ``over`` says
    whether the interval is over training seeds or (one agent) over evaluation seeds.
    """
    if not per_seed:
        raise ValueError("no evaluations to aggregate")
    out: dict[str, Any] = {}
    for key in (*METRICS, "return"):
        if len(per_seed) > 1:
            values, over = np.array([np.atleast_1d(e[key]["mean"]) for e in per_seed]), "training seeds"
        else:
            values, over = np.array([np.atleast_1d(v) for v in per_seed[0][key]["per_seed"]]), "evaluation seeds"
        out[key] = {"mean": values.mean(0).tolist(), "ci95": ci95_halfwidth(values).tolist(),
                    "std": values.std(0).tolist(), "n": int(values.shape[0]), "over": over,
                    "per_seed": values.tolist()}
    return out


@dataclass
class Curve:
    """Evaluations of one training run: ``timesteps`` (n,) and ``returns`` (n,): env reward per step, mean over episodes.

    ``reward`` names the env reward the evaluations were scored with (the run's ``env_kwargs["reward"]``):
    curves scored with different rewards are on different scales and are never compared with each other.
    """

    timesteps: np.ndarray
    returns: np.ndarray
    reward: str = "unknown"

    def as_dict(self) -> dict[str, Any]:
        return {"timesteps": self.timesteps.tolist(), "returns": self.returns.tolist(), "reward": self.reward}


def run_reward(run_folder: Path) -> str:
    """The env reward a zoo run folder was trained and evaluated with: ``env_kwargs["reward"]`` of its
    ``<env>/config.yml`` (the env's default ``"exp"`` when the config sets none), ``"unknown"`` without a config."""

    configs = sorted(Path(run_folder).glob("*/config.yml"))
    if not configs:
        return "unknown"
    reward = zoo_env_kwargs(configs[0]).get("reward", "exp")
    return reward if isinstance(reward, str) else type(reward).__name__


def read_curve(run_folder: Path) -> Curve | None:
    """The learning curve of a zoo run folder (``evaluations.npz``, read without pickle), or ``None``.

    A run resumed by the reproduce pipeline left its earlier part in ``<folder>.interrupted<k>``; those
    evaluations come first (the resumed run's step counter continues theirs). A folder without
    ``evaluations.npz`` but with the protocol curve of :class:`~slgail_paper.protocol_callback.ProtocolEvalCallback`
    (``protocol_curve.json``, e.g. an agent exported by a sweep) gives that curve: the protocol return per step.
    """
    run_folder = Path(run_folder)
    parts = sorted(run_folder.parent.glob(f"{run_folder.name}.interrupted*")) + [run_folder]
    steps, returns = [], []
    for folder in parts:
        path = folder / "evaluations.npz"
        if not path.exists():
            continue
        try:
            with np.load(path, allow_pickle=False) as data:
                timesteps, results = np.asarray(data["timesteps"], float), np.asarray(data["results"], float)
                lengths = np.asarray(data["ep_lengths"], float) if "ep_lengths" in data else np.ones_like(results)
        except (OSError, ValueError, KeyError) as exc:
            raise ValueError(f"cannot read the learning curve {path}: {type(exc).__name__}: {exc}") from exc
        if len(timesteps):
            keep = timesteps > (steps[-1][-1] if steps else -np.inf)
            per_step = (results / np.maximum(lengths, 1)).reshape(len(timesteps), -1).mean(axis=1)
            steps.append(timesteps[keep])
            returns.append(per_step[keep])
    if not steps:
        return _protocol_curve(run_folder)
    return Curve(np.concatenate(steps), np.concatenate(returns), run_reward(run_folder))


def _protocol_curve(run_folder: Path) -> Curve | None:
    if not (run_folder / CURVE_FILE).is_file():
        return None
    try:
        points = read_protocol_curve(run_folder)["curve"]
        timesteps = np.array([float(p["step"]) for p in points])
        returns = np.array([float(p["return"]) for p in points]) / PROTOCOL["max_episode_steps"]
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"cannot read the learning curve {run_folder / CURVE_FILE}: {type(exc).__name__}: {exc}") from exc
    if not len(timesteps):
        return None
    return Curve(timesteps, returns, run_reward(run_folder))


def convergence_step(curve: Curve, fraction: float = 0.9, final_window: int = 3) -> float | None:
    """First step at which the curve has covered ``fraction`` of the way from its first to its final value."""
    if len(curve.returns) < 2:
        return None
    start = curve.returns[0]
    final = curve.returns[-final_window:].mean()
    threshold = start + fraction * (final - start)
    rising = final >= start
    for step, value in zip(curve.timesteps, curve.returns):
        if (value >= threshold) if rising else (value <= threshold):
            return float(step)
    return float(curve.timesteps[-1])


def post_convergence_std(curve: Curve) -> float | None:
    """Standard deviation of the evaluation return from the convergence step on (None if < 2 points)."""
    step = convergence_step(curve)
    if step is None:
        return None
    after = curve.returns[curve.timesteps >= step]
    return float(after.std()) if len(after) >= 2 else None


def relative_spread(curve: Curve, final_window: int = 3) -> float | None:
    """:func:`post_convergence_std` as a fraction of the curve's rise ``|final − first|``: free of the reward's
    scale, so curves scored with different rewards can be compared (None if undefined)."""
    std = post_convergence_std(curve)
    rise = abs(float(curve.returns[-final_window:].mean() - curve.returns[0])) if len(curve.returns) else 0.0
    return None if std is None or rise == 0 else std / rise


def _mean_or_none(values: Sequence[float | None]) -> float | None:
    kept = [v for v in values if v is not None]
    return float(np.mean(kept)) if kept else None


def training_summary(curves: Mapping[str, Sequence[Curve]]) -> dict[str, dict[str, Any]]:
    """Per algorithm: convergence step (env steps, paper episodes) and post-convergence std, mean over seeds."""
    summary: dict[str, dict[str, Any]] = {}
    for label, runs in curves.items():
        step = _mean_or_none([convergence_step(c) for c in runs])
        summary[label] = {
            "convergence_step": step,
            "convergence_paper_episode": None if step is None else step / PAPER_EPISODE_STEPS,
            "post_convergence_std": _mean_or_none([post_convergence_std(c) for c in runs]),
            "relative_spread": _mean_or_none([relative_spread(c) for c in runs]),
            "final_return": _mean_or_none([float(c.returns[-3:].mean()) for c in runs]),
            "trained_steps": _mean_or_none([float(c.timesteps[-1]) for c in runs]),
            "n_seeds": len(runs),
            "reward": _common_reward(runs),
        }
    return summary


def _common_reward(runs: Sequence[Curve]) -> str:
    rewards = sorted({c.reward for c in runs})
    return rewards[0] if len(rewards) == 1 else "mixed (" + ", ".join(rewards) + ")"


def _fmt(value: float | None, spec: str = ".1f") -> str:
    return "n/a" if value is None else format(value, spec)


def verdicts(results: Mapping[str, Mapping[str, Any]], training: Mapping[str, Mapping[str, Any]]) -> dict[str, str]:
    """The paper's four claims, each judged by a number of ``results`` (Tables 2–4) or ``training``."""
    out: dict[str, str] = {}
    sac, lstm = training.get("SAC", {}), training.get("SAC-LSTM", {})
    s_sac, s_lstm = sac.get("post_convergence_std"), lstm.get("post_convergence_std")
    r_sac, r_lstm = sac.get("reward", "unknown"), lstm.get("reward", "unknown")
    if s_sac is None or s_lstm is None:
        out["a"] = "(a) LSTM stabilises training: not measurable here (SAC or SAC-LSTM has too few evaluations)."
    elif r_sac != r_lstm or r_sac.startswith("mixed"):
        q_sac, q_lstm = sac.get("relative_spread"), lstm.get("relative_spread")
        if q_sac is None or q_lstm is None:
            out["a"] = (f"(a) LSTM stabilises training: not measurable here (the curves are scored with different "
                        f"rewards, SAC: {r_sac}, SAC-LSTM: {r_lstm}, and a relative spread is undefined).")
        else:
            holds = "holds" if q_lstm < q_sac else "does not hold"
            out["a"] = (f"(a) LSTM stabilises training — {holds}: the curves are scored with different rewards (SAC: "
                        f"{r_sac}, SAC-LSTM: {r_lstm}), so the spread after convergence is compared as a fraction of "
                        f"each curve's rise: {q_lstm:.3f} for SAC-LSTM vs {q_sac:.3f} for SAC.")
    else:
        holds = "holds" if s_lstm < s_sac else "does not hold"
        out["a"] = (f"(a) LSTM stabilises training — {holds}: the standard deviation of the evaluation reward per "
                    f"step after convergence is {s_lstm:.3f} for SAC-LSTM vs {s_sac:.3f} for SAC.")
    gail = training.get("SL-GAIL", {})
    e_gail, e_lstm = gail.get("convergence_step"), lstm.get("convergence_step")
    if e_gail is None or e_lstm is None:
        out["b"] = "(b) GAIL speeds convergence: not measurable here (SL-GAIL or SAC-LSTM has too few evaluations)."
    else:
        holds = "holds" if e_gail < e_lstm else "does not hold"
        out["b"] = (f"(b) GAIL speeds convergence — {holds}: SL-GAIL's evaluation reward reaches 90 % of its way to "
                    f"its final value at "
                    f"{e_gail:.0f} steps ({e_gail / PAPER_EPISODE_STEPS:.1f} paper episodes) vs {e_lstm:.0f} "
                    f"({e_lstm / PAPER_EPISODE_STEPS:.1f}) for SAC-LSTM; the paper says about 20 vs more than 100 "
                    f"episodes.")

    def ratio(label: str) -> float | None:
        entry = results.get(label)
        if not entry or "DENV" not in entry or "DFENV" not in entry:
            return None
        return float(np.mean(np.array(entry["DENV"]["aae"]["mean"]) / np.array(entry["DFENV"]["aae"]["mean"])))

    ratios = {label: ratio(label) for label in results}
    r_gail = ratios.get("SL-GAIL")
    others = ", ".join(f"{label} {r:.2f}" for label, r in ratios.items() if r is not None and label != "SL-GAIL")
    if r_gail is None:
        out["c"] = "(c) SL-GAIL's tracking barely changes under disturbance: not measurable (no SL-GAIL agent)" + (
            f"; the DENV/DFENV AAE ratio, averaged over the axes, of the others: {others} (the paper's SL-GAIL: "
            f"1.04)." if others else ".")
    else:
        holds = "holds" if r_gail <= 1.25 else "does not hold"
        out["c"] = (f"(c) SL-GAIL's tracking barely changes under disturbance — {holds} (threshold: DENV/DFENV AAE "
                    f"ratio ≤ 1.25): its ratio averaged over the axes is {r_gail:.2f} (others: {others}; the "
                    f"paper's SL-GAIL: 1.04).")

    def aat(label: str) -> float | None:
        entry = results.get(label, {}).get("DFENV")
        return None if entry is None else float(np.sum(entry["aat"]["mean"]))

    a_gail = aat("SL-GAIL")
    learned = {label: aat(label) for label in ("SAC", "SAC-LSTM", "SAC-GAIL") if aat(label) is not None}
    if a_gail is None or not learned:
        out["d"] = "(d) SL-GAIL needs less torque: not measurable (SL-GAIL or the other learned agents are missing)."
    else:
        holds = "holds" if all(a_gail < v for v in learned.values()) else "does not hold"
        others = ", ".join(f"{label} {v:.2f}" for label, v in learned.items())
        out["d"] = (f"(d) SL-GAIL needs less torque — {holds}: its DFENV AAT summed over the joints is {a_gail:.2f} N·m "
                    f"(others: {others}; the paper: SL-GAIL 2.29, SAC-LSTM 5.14, SAC-GAIL 6.91, SAC 9.96).")
    return out
