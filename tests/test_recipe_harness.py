"""The recipe harness's command line (``benchmarks/recipe.py``): argument checks and override merging."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def recipe():
    spec = importlib.util.spec_from_file_location("recipe_harness", ROOT / "benchmarks" / "recipe.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["recipe_harness"] = module
    spec.loader.exec_module(module)
    return module


def test_algo_kwargs_need_a_tag(recipe):
    with pytest.raises(SystemExit, match="--tag"):
        recipe.main(["run", "--algo", "sac", "--configs", "vecnorm_exp_short", "--algo-kwargs", '{"gamma": 0.9}'])


def test_algo_kwargs_must_be_an_object(recipe):
    with pytest.raises(SystemExit, match="JSON object"):
        recipe.main(["run", "--configs", "vecnorm_exp_short", "--algo-kwargs", "[1, 2]", "--tag", "_x"])


def test_unknown_configuration_is_named(recipe):
    with pytest.raises(SystemExit, match="no_such_config"):
        recipe.main(["run", "--configs", "no_such_config"])


def test_algo_kwargs_override_the_configuration(recipe, tmp_path, monkeypatch):
    """The override reaches the algorithm's constructor; CONFIGS stays as it was."""
    seen: dict = {}

    class Stop(Exception):
        pass

    class FakeAlgo:
        def __init__(self, policy, env, **kwargs):
            seen.update(kwargs)
            raise Stop

    monkeypatch.setattr(recipe, "RESULTS", tmp_path)
    monkeypatch.setattr(recipe, "CHECKPOINTS", tmp_path / "checkpoints")
    monkeypatch.setattr(recipe, "_algos", lambda: {"sac": (FakeAlgo, "MlpPolicy", {"learning_rate": 1.0})})
    before = dict(recipe.CONFIGS["vecnorm_exp_short"]["algo_kwargs"])
    with pytest.raises(Stop):
        recipe.run_one("vecnorm_exp_short", 0, 100, 50, "sac", tag="_g9", algo_kwargs={"gamma": 0.9, "learning_rate": 2.0})
    assert seen["gamma"] == 0.9 and seen["learning_rate"] == 2.0 and seen["batch_size"] == 256
    assert recipe.CONFIGS["vecnorm_exp_short"]["algo_kwargs"] == before


def _fake_run(algo: str, config: str, seed: int, aae_mm: float) -> dict:
    point = lambda step, mm: {"step": step, "aae": [mm * 1e-3] * 3, "rmse": [2 * mm * 1e-3] * 3,  # noqa: E731
                              "aat": [0.1] * 3, "wall_time": 10.0 * step}
    return {"algo": algo, "config": config, "seed": seed, "complete": True, "budget": 2000,
            "curve": [point(1000, 2 * aae_mm), point(2000, aae_mm)], "final": None}


def test_report_tabulates_every_run_and_draws_one_row_per_family(recipe, tmp_path, monkeypatch):
    """Medians over seeds in the table and the curves; SAC, RecurrentSAC and GAIL runs each get a row of panels."""
    import json

    from PIL import Image

    monkeypatch.setattr(recipe, "RESULTS", tmp_path)
    runs = [("sac", "vecnorm_exp_short", 0, 3.0), ("sac", "vecnorm_exp_short", 1, 5.0), ("sac", "vecnorm_exp_short", 2, 4.0),
            ("recurrent_sac", "vecnorm_negdist_short", 0, 6.0), ("slgail_rsac_gp10", "vecnorm_negdist_short", 0, 7.0)]
    for algo, config, seed, mm in runs:
        (tmp_path / f"{algo}__{config}__seed{seed}.json").write_text(json.dumps(_fake_run(algo, config, seed, mm)))
    recipe.report()
    summary = (tmp_path / "summary.md").read_text()
    assert "| sac | vecnorm_exp_short | 2000 | 3 | 4.0 | 4.0 | 4.0 | 8.0 |" in summary
    assert "| slgail_rsac_gp10 | vecnorm_negdist_short | 2000 | 1 | 7.0 |" in summary
    width, height = Image.open(tmp_path / "curves.png").size
    assert height > 0.4 * width  # three rows of panels, not one


def test_summary_uses_the_final_models_evaluation(recipe, tmp_path, monkeypatch):
    import json

    monkeypatch.setattr(recipe, "RESULTS", tmp_path)
    run = _fake_run("sac", "vecnorm_exp_short", 0, 3.0)
    run["final"] = {"DFENV": {k: {"mean": [v] * 3} for k, v in (("aae", 2.5e-3), ("rmse", 6e-3), ("aat", 0.2))},
                    "DENV": {"aae": {"mean": [9e-3] * 3}}}
    (tmp_path / "sac__vecnorm_exp_short__seed0.json").write_text(json.dumps(run))
    recipe.report()
    assert "| sac | vecnorm_exp_short | 2000 | 1 | 2.5 | 2.5 | 2.5 | 6.0 | 6.0 | 6.0 | 0.20 |" in (tmp_path / "summary.md").read_text()


def test_last_curve_point_evaluates_the_saved_model(recipe, tmp_path, monkeypatch):
    """The evaluation at the budget runs after learn() returns, i.e. after the last gradient update."""
    import slgail_paper.evaluation as evaluation

    seen, starts = [], []

    def fake_evaluate(model, seeds, environments, env_kwargs=None, vec_normalize=None, initial_theta=None, **_):
        seen.append((model.num_timesteps, model._n_updates))
        starts.append(initial_theta)
        entry = {k: {"mean": [1e-3] * 3, "std": [0.0] * 3, "per_seed": [[1e-3] * 3]} for k in ("aae", "rmse", "aat")}
        return {env: {**entry, "return": {"mean": -1.0}} for env in environments}

    monkeypatch.setattr(evaluation, "evaluate_tracking", fake_evaluate)
    monkeypatch.setattr(recipe, "RESULTS", tmp_path)
    monkeypatch.setattr(recipe, "CHECKPOINTS", tmp_path / "checkpoints")
    record = recipe.run_one("vecnorm_exp_short", 0, 40, 20, "sac", tag="_tiny",
                            algo_kwargs={"learning_starts": 10, "buffer_size": 1000, "batch_size": 8})
    final_updates = seen[-1][1]  # the 3-seed final evaluation, after learn()
    assert [p["step"] for p in record["curve"]] == [20, 40]
    assert seen[0] == (20, 9) and seen[1] == (40, final_updates) and final_updates == 30
    assert (tmp_path / "checkpoints" / "sac_tiny__vecnorm_exp_short__seed0.final" / "model.zip").exists()

    assert starts == [None, None, None]  # SPEC's reading of θ(0)


def test_a_configuration_with_another_start_is_evaluated_from_it(recipe):
    assert recipe.evaluation_start(recipe.CONFIGS["vecnorm_negdist_short_pstart"]["env_kwargs"]) is None
    assert recipe.evaluation_start(recipe.CONFIGS["vecnorm_negdist_short_pstart_flip3"]["env_kwargs"]) == (0.3, 0.3, -0.8)
