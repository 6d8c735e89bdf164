"""benchmarks/time_to_quality.py: the first evaluation below the threshold on every axis, medians over seeds."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from benchmark_scripts import load_benchmark

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def ttq():
    return load_benchmark("time_to_quality.py", "time_to_quality")


def _record(algo, seed, aae_mm_per_step):
    curve = [{"step": step, "wall_time": step / 10, "aae": [v * 1e-3 for v in aae]} for step, aae in aae_mm_per_step]
    return {"algo": algo, "config": "c", "seed": seed, "curve": curve}


def test_every_axis_must_be_below_and_the_first_such_point_counts(ttq):
    curve = _record("sac", 0, [(1000, (4, 6, 4)), (2000, (4, 4, 4)), (3000, (1, 1, 1))])["curve"]
    assert ttq.steps_to_quality(curve, 5e-3)["step"] == 2000
    assert ttq.steps_to_quality(curve, 0.5e-3) is None


def test_medians_over_the_seeds_that_got_there_and_benchmark_seconds(ttq):
    records = [_record("slgail_ct", 0, [(1000, (9, 9, 9)), (2000, (4, 4, 4))]),
               _record("slgail_ct", 1, [(1000, (4, 4, 4))]),
               _record("slgail_ct", 2, [(1000, (9, 9, 9))])]
    (row,) = ttq.analyse(records, 5e-3, {"SLGAIL": 50.0})
    assert row["speed_label"] == "SLGAIL" and row["reached"] == 2
    assert row["median_steps"] == 1500 and row["median_benchmark_s"] == 30.0 and row["median_wall_s"] == 150.0
    assert row["seeds"][2]["steps"] is None and row["seeds"][2]["trained"] == 1000
    assert ttq.speed_label("sac_gail_rsac_gp10") == "SACGAIL" and ttq.speed_label("sac") == "SB3 SAC"


def test_the_command_writes_its_table(ttq, tmp_path):
    results = tmp_path / "records"
    results.mkdir()
    (results / "sac__c__seed0.json").write_text(json.dumps(_record("sac", 0, [(1000, (4, 4, 4))])))
    speed = tmp_path / "speed.json"
    speed.write_text(json.dumps({"summary": {"plant": {"SB3 SAC": {"median": 100.0}}}}))
    ttq.main(["--results", str(results), "--speed", str(speed), "--output", str(tmp_path / "out" / "ttq")])
    table = (tmp_path / "out" / "ttq.md").read_text()
    assert "| sac | c | 1/1 | 1000 (0: 1000) | 100 | 10 | 100.0 |" in table
    with pytest.raises(SystemExit, match="no sweep records"):
        ttq.main(["--results", str(tmp_path), "--speed", str(speed), "--output", str(tmp_path / "x")])
