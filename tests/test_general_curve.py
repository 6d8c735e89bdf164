"""benchmarks/general_curve.py: the generalisation suite's learning curve from a run's checkpoints."""

from __future__ import annotations

import json

import gymnasium as gym
import pytest

from benchmark_scripts import load_benchmark


@pytest.fixture(scope="module")
def general_curve():
    return load_benchmark("general_curve.py", "general_curve")


def _checkpoint_results(tmp_path, labels):
    """One short suite result per label (an untrained SAC evaluated under that label), as the script writes them."""
    from stable_baselines3 import SAC

    from slgail_paper.agents import load_agent
    from slgail_paper.general_suite import run_suite, write_suite

    import phantom_omni  # noqa: F401

    zip_path = tmp_path / "model.zip"
    SAC("MlpPolicy", gym.make("PhantomOmniTracking-v0"), buffer_size=10, seed=0).save(zip_path)
    output = tmp_path / "suite"
    for steps, label in zip((10_000, 20_000), labels):
        result = run_suite([load_agent(f"sac:{zip_path}", label)], n_steps=5)
        result["checkpoint"] = {"steps": steps, "path": str(zip_path), "wall_time_s": steps / 100, "vecnormalize": None}
        write_suite(result, output, f"checkpoint_{steps}")
    return output


def test_the_curve_joins_checkpoints_evaluated_under_other_labels(general_curve, tmp_path):
    output = _checkpoint_results(tmp_path, ["general SAC", "general SAC (reward exp)"])
    payload = general_curve.curve(output, "renamed")
    assert payload["label"] == "renamed" and [p["steps"] for p in payload["points"]] == [10_000, 20_000]
    assert payload["points"][0]["within_target"][1] == 66  # 22 cases x 3 axes
    assert json.loads((output / "curve.json").read_text()) == payload
    assert "# renamed:" in (output / "curve.md").read_text() and (output / "curve.png").is_file()


def test_a_checkpoint_result_with_several_learned_agents_is_named(general_curve, tmp_path):
    output = _checkpoint_results(tmp_path, ["a", "b"])
    path = output / "checkpoint_10000.json"
    result = json.loads(path.read_text())
    result["agents"]["other"] = result["agents"]["a"]
    path.write_text(json.dumps(result))
    with pytest.raises(ValueError, match=r"checkpoint_10000.json: expected one learned agent.*\['a', 'other'\]"):
        general_curve.curve(output, "a")
