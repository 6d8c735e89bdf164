"""Issue 22's "median of 3 seeds": median_over_seeds and benchmarks/general_seeds.py."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from benchmark_scripts import load_benchmark
from slgail_paper.general_suite import YARDSTICK, median_over_seeds, ratios, within_target, write_suite
from slgail_paper.plots import MEDIAN_MARKER, SEED_MARKERS, color, seed_marker

CASES = [{"name": "protocol DFENV", "family": "protocol", "description": "Eq. 25"},
         {"name": "reference 0", "family": "references", "description": "task_reference(0)"}]


def _entry(aae, rmse=(1.0, 1.0, 1.0), aat=(0.5, 0.5, 0.5)):
    return {key: {"mean": list(map(float, v)), "per_seed": [list(map(float, v))]}
            for key, v in (("aae", aae), ("rmse", rmse), ("aat", aat))}


def _result(label, aae_by_case, yard_aae=((0.002, 0.002, 0.002), (0.0001, 0.0001, 0.0001))):
    """A suite result as run_suite makes it: one agent and computed torque, with their ratios and targets."""
    result = {"suite": "general", "cases": copy.deepcopy(CASES), "yardstick": YARDSTICK, "n_steps": 3000,
            "deterministic": True, "target": "t", "checkpoint": {"steps": 300000, "path": f"/runs/{label}.zip"},
            "command": "python benchmarks/general_curve.py ...",
            "agents": {label: {"source": f"sac:{label}.zip",
                               "cases": {c["name"]: _entry(a) for c, a in zip(CASES, aae_by_case)}},
                       YARDSTICK: {"source": "computed_torque",
                                   "cases": {c["name"]: _entry(a) for c, a in zip(CASES, yard_aae)}}}}
    reference = result["agents"][YARDSTICK]["cases"]
    for entry in result["agents"].values():
        entry["ratios"], entry["within_target"] = ratios(entry["cases"], reference), within_target(entry["cases"], reference)
    return result


@pytest.fixture
def three_seeds():
    # protocol DFENV X: 2, 9, 100 mm -> median 9 mm (over the 4 mm target); reference 0: 1, 2, 50 mm -> 2 mm (within)
    return [_result("s0", [(0.002, 0.001, 0.003), (0.001, 0.001, 0.001)]),
            _result("s1", [(0.009, 0.002, 0.001), (0.002, 0.002, 0.004)]),
            _result("s2", [(0.100, 0.100, 0.050), (0.050, 0.050, 0.050)])]


def test_the_median_is_per_case_metric_and_axis_over_the_seeds(three_seeds):
    combined = median_over_seeds(three_seeds, "general SAC", ["0", "1", "2"])
    assert list(combined["agents"]) == ["general SAC (seed 0)", "general SAC (seed 1)", "general SAC (seed 2)",
                                        "general SAC (median)", YARDSTICK]
    median = combined["agents"]["general SAC (median)"]
    np.testing.assert_allclose(median["cases"]["protocol DFENV"]["aae"]["mean"], [0.009, 0.002, 0.003])
    np.testing.assert_allclose(median["cases"]["reference 0"]["aae"]["mean"], [0.002, 0.002, 0.004])
    assert median["cases"]["protocol DFENV"]["aae"]["per_seed"][2] == [0.1, 0.1, 0.05]
    assert median["cases"]["reference 0"]["seeds"] == ["0", "1", "2"]
    # targets and ratios from the medians: max(2 x computed torque's, 3 mm)
    assert median["within_target"] == {"protocol DFENV": [False, True, True], "reference 0": [True, True, False]}
    np.testing.assert_allclose(median["ratios"]["protocol DFENV"]["aae"], [4.5, 1.0, 1.5])
    # each seed's agent is passed through unchanged, and the seeds' checkpoints are named
    assert combined["agents"]["general SAC (seed 2)"] == three_seeds[2]["agents"]["s2"]
    assert combined["combined"]["checkpoints"][1]["path"] == "/runs/s1.zip" and "command" not in combined


def test_the_median_renders_as_a_suite_result(three_seeds, tmp_path):
    combined = median_over_seeds(three_seeds, "general SAC")
    paths = write_suite(combined, tmp_path, "median")
    table = paths[1].read_text()
    assert "| protocol DFENV | general SAC (median) | 9.00 / 2.00 / 3.00 |" in table
    assert "| references | general SAC (median) | 2.00 / 2.00 / 4.00 |" in table


def test_the_median_has_its_algorithms_colour_and_its_own_marker():
    labels = ["SAC (seed 0)", "SAC (seed 1)", "SAC (median)", "computed torque"]
    assert color("SAC (median)") == color("SAC (seed 1)") == color("SAC")
    assert seed_marker("SAC (median)", labels) == MEDIAN_MARKER
    assert [seed_marker(label, labels) for label in labels[:2]] == list(SEED_MARKERS[:2])


def test_results_of_different_suites_are_refused(three_seeds):
    other = copy.deepcopy(three_seeds)
    other[1]["agents"][YARDSTICK]["cases"]["reference 0"]["aae"]["mean"] = [0.01, 0.01, 0.01]
    with pytest.raises(ValueError, match="seed 1: its computed torque numbers differ"):
        median_over_seeds(other, "x")
    other = copy.deepcopy(three_seeds)
    other[2]["cases"] = other[2]["cases"][:1]
    with pytest.raises(ValueError, match="seed 2: its cases / episode length differ"):
        median_over_seeds(other, "x")
    other = copy.deepcopy(three_seeds)
    other[0]["agents"]["extra"] = other[0]["agents"]["s0"]
    with pytest.raises(ValueError, match=r"seed 0: a suite result with one agent besides 'computed torque'"):
        median_over_seeds(other, "x")
    with pytest.raises(ValueError, match="one distinct seed label per result"):
        median_over_seeds(three_seeds, "x", ["0", "0", "1"])
    with pytest.raises(ValueError, match="at least one"):
        median_over_seeds([], "x")


@pytest.fixture(scope="module")
def general_seeds():
    return load_benchmark("general_seeds.py", "general_seeds")


def test_the_script_writes_the_median_and_prints_cells(general_seeds, three_seeds, tmp_path, capsys):
    paths = []
    for k, result in enumerate(three_seeds):
        path = tmp_path / f"seed{k}.json"
        path.write_text(json.dumps(result))
        paths.append(f"{k + 3}={path}")
    general_seeds.main(["--label", "general SAC", "--output", str(tmp_path / "out"), "--name", "m", *paths])
    out = capsys.readouterr().out
    assert "general SAC (median): 4/6 cells within target" in out and "general SAC (seed 5): 0/6" in out
    written = json.loads((tmp_path / "out" / "m.json").read_text())
    assert written["combined"]["seeds"] == ["3", "4", "5"] and "general_seeds.py" in written["command"]
    assert (tmp_path / "out" / "m.png").is_file()


def test_the_script_names_bad_input(general_seeds, three_seeds, tmp_path):
    good = tmp_path / "good.json"
    good.write_text(json.dumps(three_seeds[0]))
    corrupt = tmp_path / "corrupt.json"
    corrupt.write_text('{"suite": ')
    out = str(tmp_path / "out")
    with pytest.raises(SystemExit, match="corrupt.json is not a suite result"):
        general_seeds.main(["--label", "x", "--output", out, str(good), str(corrupt)])
    with pytest.raises(SystemExit, match="no suite result at .*missing.json"):
        general_seeds.main(["--label", "x", "--output", out, str(good), str(tmp_path / "missing.json")])
    with pytest.raises(SystemExit, match="every result as SEED=PATH, or none"):
        general_seeds.main(["--label", "x", "--output", out, f"0={good}", str(good)])
    (tmp_path / "notsuite.json").write_text('{"a": 1}')
    with pytest.raises(SystemExit, match="not a generalisation-suite JSON"):
        general_seeds.main(["--label", "x", "--output", out, str(good), str(tmp_path / "notsuite.json")])


def test_the_median_has_the_torque_rate_only_where_every_seed_has_it(three_seeds):
    for rate, result in zip((0.1, 0.5, 0.2), three_seeds):
        for case in result["agents"][next(iter(result["agents"]))]["cases"].values():
            case["torque_rate"] = {"mean": [rate] * 3, "per_seed": [[rate] * 3]}
    median = median_over_seeds(three_seeds, "general SAC")["agents"]["general SAC (median)"]
    np.testing.assert_allclose(median["cases"]["reference 0"]["torque_rate"]["mean"], [0.2] * 3)
    del three_seeds[1]["agents"]["s1"]["cases"]["reference 0"]["torque_rate"]  # a seed scored before it existed
    median = median_over_seeds(three_seeds, "general SAC")["agents"]["general SAC (median)"]
    assert "torque_rate" not in median["cases"]["reference 0"] and "torque_rate" in median["cases"]["protocol DFENV"]
