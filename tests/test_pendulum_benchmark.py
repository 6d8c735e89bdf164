"""The PendulumNoVel benchmark's summary (``benchmarks/pendulum_novel.py``): medians over seeds, curves."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from benchmark_scripts import load_benchmark

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def pendulum():
    return load_benchmark("pendulum_novel.py", "pendulum_benchmark")


def _run_file(folder: Path, algo: str, seed: int, curve: list[float]) -> None:
    record = {"algo": algo, "seed": seed, "steps": 50_000, "mean_return": curve[-1], "std_return": 1.0,
              "train_seconds": 120.0, "curve": [{"step": 10_000 * (i + 1), "mean_return": v} for i, v in enumerate(curve)]}
    (folder / f"{algo}_seed{seed}_50000.json").write_text(json.dumps(record))


def test_summary_gives_medians_over_seeds_and_curve_points(pendulum, tmp_path: Path) -> None:
    runs = tmp_path / "runs"
    runs.mkdir()
    _run_file(runs, "recurrent_sac", 0, [-400.0, -200.0])
    _run_file(runs, "recurrent_sac", 1, [-300.0, -250.0])
    _run_file(runs, "recurrent_sac", 2, [-500.0])  # stopped early: its curve has one point
    (runs / "notes.json").write_text("{}")  # a stray file is not a run
    pendulum.summarise(runs, tmp_path / "summary")

    summary = json.loads((tmp_path / "summary.json").read_text())["summary"]["recurrent_sac @ 50000 steps"]
    assert summary["seeds"] == [0, 1, 2]
    assert summary["median_return"] == pytest.approx(-250.0)
    assert summary["curve_median"] == [{"step": 10_000, "median": -400.0, "n": 3}, {"step": 20_000, "median": -225.0, "n": 2}]
    table = (tmp_path / "summary.md").read_text()
    assert "| recurrent_sac @ 50000 steps | 0, 1, 2 | -200, -250, -500 | -250 |" in table
    assert "10k: -400 (n=3); 20k: -225 (n=2)" in table
