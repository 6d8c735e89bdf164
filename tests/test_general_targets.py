"""benchmarks/general_targets.py: issue 22's targets on the median of the general agents' training seeds."""

from __future__ import annotations

import json

import pytest

from benchmark_scripts import load_benchmark
from slgail_paper.general_suite import YARDSTICK, ratios, within_target
from slgail_paper.paper import PAPER_RESULTS

targets = load_benchmark("general_targets.py", "general_targets_under_test")

CASES = [{"name": "protocol DFENV", "family": "protocol", "description": "Eq. 25"},
         {"name": "reference 0", "family": "references", "description": "task_reference(0)"}]


def _cells(aae, rmse=(0.005, 0.005, 0.005), aat=(0.1, 0.1, 0.1)):
    return {"aae": {"mean": list(aae)}, "rmse": {"mean": list(rmse)}, "aat": {"mean": list(aat)}}


def _suite(agents: dict) -> dict:
    """A reproduce report's general_suite.json: every seed's agent and computed torque on the same cases."""
    suite = {"suite": "general", "cases": CASES, "yardstick": YARDSTICK, "n_steps": 3000, "deterministic": True,
             "target": "t", "command": "reproduce",
             "agents": {label: {"source": label, "cases": {c["name"]: _cells(a) for c, a in zip(CASES, aae)}}
                        for label, aae in agents.items()}}
    yard = suite["agents"][YARDSTICK]["cases"]
    for entry in suite["agents"].values():
        entry["ratios"], entry["within_target"] = ratios(entry["cases"], yard), within_target(entry["cases"], yard)
    return suite


def _table(per_seed: dict) -> dict:
    """A report's ``tables[algo]`` entry from per-seed rows {(env, metric): [[x, y, z], ...]}."""
    out: dict = {}
    for (env, metric), rows in per_seed.items():
        mean = [sum(col) / len(col) for col in zip(*rows)]
        out.setdefault(env, {})[metric] = {"mean": mean, "per_seed": rows, "n": len(rows)}
    return out


PAPER_GAIL = PAPER_RESULTS["DFENV"]["SL-GAIL"]


@pytest.fixture
def reports():
    # DENV AAE X per seed 4, 5, 30 mm: the mean (13 mm) fails, the median (5 mm) passes both bounds (CT 7.1,
    # paper SL-GAIL 5.9); Y per seed 7, 7, 1 mm: the median 7 mm is over the paper's 6.6.
    sac = _table({("DENV", "aae"): [[0.004, 0.007, 0.003], [0.005, 0.007, 0.003], [0.030, 0.001, 0.003]],
                  # AAE X median 2.4 mm = 1.2 x the paper-curve 2.0 (passes), Y 2.5 > 2.4 (fails), Z fails too
                  ("DFENV", "aae"): [[0.0024, 0.0025, 0.0030]] * 3,
                  ("DFENV", "rmse"): [[0.004, 0.004, 0.006]] * 3,
                  ("DFENV", "aat"): [[0.01, 0.01, 0.01]] * 3})
    ct = _table({("DENV", "aae"): [[0.0071, 0.0052, 0.0060]], ("DFENV", "aae"): [[0.002, 0.002, 0.001]],
                 ("DFENV", "rmse"): [[0.006, 0.006, 0.007]], ("DFENV", "aat"): [[0.03, 0.1, 0.08]]})
    curve_sac = _table({("DFENV", "aae"): [[0.002, 0.002, 0.002]], ("DFENV", "rmse"): [[0.004, 0.004, 0.006]],
                        ("DFENV", "aat"): [[0.01, 0.01, 0.01]]})
    general = {"tables": {"SAC": sac, "SL-GAIL": sac, YARDSTICK: ct}, "general_suite": "general_suite.json",
               "agent_training_seeds": {"SAC": [0, 1, 2], "SL-GAIL": [0, 1, 2]},
               "verdicts": {"c": "(c) SL-GAIL's tracking barely changes under disturbance — holds"},
               "command": "python -m slgail_paper.reproduce --agents trained-agents/general"}
    # reference 0 (target max(2 x 0.1 mm, 3 mm) = 3 mm): X per seed 2, 4, 9 mm -> median 4 mm misses
    suite = _suite({"SAC (seed 0)": [(0.001, 0.001, 0.001), (0.002, 0.001, 0.001)],
                    "SAC (seed 1)": [(0.001, 0.001, 0.001), (0.004, 0.001, 0.001)],
                    "SAC (seed 2)": [(0.001, 0.001, 0.001), (0.009, 0.001, 0.001)],
                    YARDSTICK: [(0.002, 0.002, 0.002), (0.0001, 0.0001, 0.0001)]})
    paper_curve = {"tables": {"SAC": curve_sac, YARDSTICK: ct}, "command": "python -m slgail_paper.reproduce"}
    return general, paper_curve, suite


def test_the_denv_target_is_the_median_over_the_seeds_against_both_bounds(reports):
    result = targets.check(*reports)
    denv = result["agents"]["SAC"]["denv"]
    assert denv["aae"] == pytest.approx([0.005, 0.007, 0.003])
    assert denv["pass"] == [True, False, True]
    assert denv["paper_slgail"] == list(PAPER_RESULTS["DENV"]["SL-GAIL"]["aae"])


def test_the_cost_of_generality_allows_twenty_percent_per_cell(reports):
    dfenv = targets.check(*reports)["agents"]["SAC"]["dfenv"]
    by_cell = {c["cell"]: c for c in dfenv["cells"]}
    assert [by_cell[f"AAE {a}"]["cost_pass"] for a in "XYZ"] == [True, False, False]
    assert all(by_cell[f"{m} {a}"]["cost_pass"] for m in ("RMSE", "AAT") for a in "XYZ123" if f"{m} {a}" in by_cell)
    assert dfenv["cost_pass"] == 7 and dfenv["cost_checked"]
    # against the paper's SL-GAIL column: RMSE Z 6 mm is over its 5.2 mm, every other cell below
    assert [c["cell"] for c in dfenv["cells"] if not c["paper_pass"]] == ["RMSE Z"]
    assert dfenv["paper_pass"] == 8


def test_an_agent_without_a_paper_curve_counterpart_is_not_checked_for_cost(reports):
    result = targets.check(*reports)
    gail = result["agents"]["SL-GAIL"]
    assert not gail["dfenv"]["cost_checked"] and all("cost_pass" not in c for c in gail["dfenv"]["cells"])
    assert gail["suite"] is None  # no SL-GAIL seeds in the suite
    assert "– (no paper-curve agent)" in targets.render(result, "cmd")


def test_the_suite_target_names_each_missed_cell_with_its_bound(reports):
    suite = targets.check(*reports)["agents"]["SAC"]["suite"]
    assert (suite["within"], suite["cells"], suite["seeds"]) == (5, 6, ["0", "1", "2"])
    (miss,) = suite["misses"]
    assert miss["case"] == "reference 0" and miss["axis"] == "X"
    assert miss["aae_mm"] == pytest.approx(4.0) and miss["bound_mm"] == pytest.approx(3.0)


def test_the_cli_writes_markdown_and_json_from_report_folders(reports, tmp_path, capsys):
    general, paper_curve, suite = reports
    (tmp_path / "general").mkdir()
    (tmp_path / "curve").mkdir()
    (tmp_path / "general" / "results.json").write_text(json.dumps(general))
    (tmp_path / "general" / "general_suite.json").write_text(json.dumps(suite))
    (tmp_path / "curve" / "results.json").write_text(json.dumps(paper_curve))
    out = tmp_path / "out" / "targets"
    targets.main(["--general", str(tmp_path / "general"), "--paper-curve", str(tmp_path / "curve"),
                  "--output", str(out)])
    md = out.with_suffix(".md").read_text()
    assert "| SAC | 0, 1, 2 | 5/6 | 5.0 / 7.0 / 3.0 | ✓ / ✗ / ✓ | 7/9 | 8/9 |" in md
    assert "reference 0 X: 4.00 mm against 3.00" in md and "Verdict (c)" in md
    assert json.loads(out.with_suffix(".json").read_text())["agents"]["SAC"]["dfenv"]["cost_pass"] == 7
    assert "| SAC | 0, 1, 2 | 5/6 |" in capsys.readouterr().out


def test_missing_or_corrupt_reports_are_named(tmp_path):
    with pytest.raises(SystemExit, match="no results.json in"):
        targets.main(["--general", str(tmp_path), "--output", str(tmp_path / "t")])
    (tmp_path / "results.json").write_text("{not json")
    with pytest.raises(SystemExit, match="invalid JSON"):
        targets.main(["--general", str(tmp_path), "--output", str(tmp_path / "t")])
    (tmp_path / "results.json").write_text(json.dumps({"verdicts": {}}))
    with pytest.raises(SystemExit, match="without tables"):
        targets.main(["--general", str(tmp_path), "--output", str(tmp_path / "t")])


def _evaluated(agents: dict) -> dict:
    """A ``python -m slgail_paper.evaluate`` results.json from the secondary start: DFENV cells per label."""
    return {"initial_theta": [0.3, 0.3, -0.8], "command": "python -m slgail_paper.evaluate --initial-theta 0.3 0.3 -0.8",
            "agents": {label: {"DFENV": _cells(aae, rmse)} for label, (aae, rmse) in agents.items()}}


def test_the_secondary_reading_pools_seeds_and_counts_the_paper_cells(reports, tmp_path):
    # RMSE Z per seed 4, 6, 7 mm: the median 6 mm is over the paper SL-GAIL's 5.2; every other cell below it
    evaluated = _evaluated({f"SL-GAIL (seed {s})": ((0.002, 0.002, 0.001), (0.005, 0.005, z))
                            for s, z in enumerate((0.004, 0.006, 0.007))} | {
                           "computed-torque": ((0.002, 0.002, 0.001), (0.007, 0.006, 0.002))})
    secondary = targets.secondary_check(evaluated)
    gail = secondary["agents"]["SL-GAIL"]
    assert gail["seeds"] == ["0", "1", "2"] and gail["paper_pass"] == 8
    assert [c["cell"] for c in gail["cells"] if not c["paper_pass"]] == ["RMSE Z"]
    assert secondary["agents"]["computed-torque"]["paper_pass"] == 9
    general, paper_curve, suite = reports
    for name, payload in (("general", general), ("curve", paper_curve), ("flipped", evaluated)):
        (tmp_path / name).mkdir()
        (tmp_path / name / "results.json").write_text(json.dumps(payload))
    (tmp_path / "general" / "general_suite.json").write_text(json.dumps(suite))
    out = tmp_path / "targets"
    targets.main(["--general", str(tmp_path / "general"), "--paper-curve", str(tmp_path / "curve"),
                  "--secondary", str(tmp_path / "flipped"), "--output", str(out)])
    md = out.with_suffix(".md").read_text()
    assert "## Secondary reading: θ(0) = (0.3, 0.3, -0.8), not the protocol's" in md
    assert "| SL-GAIL | 0, 1, 2 | 2.0 / 2.0 / 1.0 | 5.0 / 5.0 / 6.0 | 0.100 / 0.100 / 0.100 | 8/9 | RMSE Z 0.0060 against 0.0052 |" in md
    assert json.loads(out.with_suffix(".json").read_text())["secondary"]["agents"]["SL-GAIL"]["paper_pass"] == 8


def test_secondary_results_without_dfenv_or_missing_are_named(tmp_path):
    with pytest.raises(SystemExit, match="no DFENV agent"):
        targets.secondary_check({"agents": {"SAC (seed 0)": {"DENV": {}}}})
    (tmp_path / "g").mkdir()
    (tmp_path / "g" / "results.json").write_text(json.dumps({"tables": {}}))
    with pytest.raises(SystemExit, match=r"no results.json in .* \(make it with python -m slgail_paper.evaluate\)"):
        targets.main(["--general", str(tmp_path / "g"), "--secondary", str(tmp_path / "none"), "--output", str(tmp_path / "t")])
