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


def test_main_evaluates_computed_torque_once_and_skips_done_checkpoints(general_curve, tmp_path, monkeypatch):
    """Computed torque is the same at every checkpoint: one evaluation per invocation, and none (nor any model
    load) when every checkpoint already has its result."""
    from stable_baselines3 import SAC

    from slgail_paper import general_suite

    import phantom_omni  # noqa: F401

    run = tmp_path / "PhantomOmniTracking-v0_1"
    run.mkdir()
    model = SAC("MlpPolicy", gym.make("PhantomOmniTracking-v0"), buffer_size=10, seed=0)
    for steps in (10_000, 20_000, 25_000):
        model.save(run / f"rl_model_{steps}_steps.zip")
    calls = {"yardstick": 0, "load": 0}

    def yardstick():
        calls["yardstick"] += 1
        return general_suite.evaluate_yardstick(n_steps=5)

    def load(spec, label):
        calls["load"] += 1
        return real_load(spec, label)

    real_load = general_curve.load_agent
    monkeypatch.setattr(general_curve, "evaluate_yardstick", yardstick)
    monkeypatch.setattr(general_curve, "load_agent", load)
    monkeypatch.setattr(general_curve, "run_suite", lambda agents, yardstick_cases: general_suite.run_suite(
        agents, n_steps=5, yardstick_cases=yardstick_cases))
    output = tmp_path / "suite"
    argv = [str(run), "--algo", "sac", "--every", "10000", "--output", str(output)]
    general_curve.main(argv)
    assert calls == {"yardstick": 1, "load": 2}  # 25k is not a multiple of --every
    assert [p["steps"] for p in json.loads((output / "curve.json").read_text())["points"]] == [10_000, 20_000]
    general_curve.main(argv)
    assert calls == {"yardstick": 1, "load": 2}


def test_main_needs_one_wall_offset_per_run_folder(general_curve, tmp_path, capsys):
    with pytest.raises(SystemExit):
        general_curve.main([str(tmp_path / "a"), str(tmp_path / "b"), "--algo", "sac", "--wall-offset", "5",
                            "--output", str(tmp_path / "out")])
    assert "--wall-offset needs one value per run folder (2), got 1" in capsys.readouterr().err


def test_a_long_label_wraps_inside_the_curve_title(general_curve):
    label = "SAC-GAIL from the held MLP clone, AWAC's actor update (λ 1), hybrid reward, half of every batch from demos"
    lines = general_curve.curve_title(label).splitlines()
    assert len(lines) >= 3 and all(len(line) <= 75 for line in lines)
    assert " ".join(lines[:-1]) == f"{label} on the generalisation suite"
    assert general_curve.curve_title("SAC").splitlines()[0] == "SAC on the generalisation suite"
