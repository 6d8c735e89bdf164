"""benchmarks/transient_bound.py: the start transient's share of the protocol RMSE, and its bounds."""

import json

import pytest

from benchmark_scripts import load_benchmark


@pytest.fixture(scope="module")
def transient_bound():
    return load_benchmark("transient_bound.py", "transient_bound")


def test_it_writes_where_asked_with_the_command_that_made_it(transient_bound, tmp_path):
    out = tmp_path / "sub" / "bound"
    result = transient_bound.main(["--horizon", "1", "--agents", "computed_torque", "--output", str(out)])
    assert json.loads(out.with_name("bound.json").read_text()) == result
    md = out.with_name("bound.md").read_text()
    assert f"--horizon 1 --agents computed_torque --output {out}`" in md
    ct, agent = result["computed_torque"], result["agents"]["computed_torque"]
    assert agent["total_rmse_mm"] == pytest.approx(ct["total_rmse_mm"])  # the same controller, the same split
    # the lower bound is below what any controller reaches, and the best open loop is one such controller
    for lower, best, reached in zip(result["per_step_minimum_transient_mm"], result["best_open_loop_transient_mm"],
                                    ct["transient_mm"]):
        assert lower <= best + 1e-9 and lower <= reached + 1e-9


def test_a_horizon_below_one_is_refused(transient_bound, tmp_path, capsys):
    with pytest.raises(SystemExit):
        transient_bound.main(["--horizon", "0", "--output", str(tmp_path / "x")])
    assert "--horizon must be >= 1" in capsys.readouterr().err
