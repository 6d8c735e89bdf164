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
    rate = payload["points"][1]["protocol_dfenv_torque_rate"]
    assert len(rate) == 3 and " / ".join(f"{v:.3f}" for v in rate) in (output / "curve.md").read_text()


def test_the_curve_reads_results_saved_before_the_torque_rate(general_curve, tmp_path):
    output = _checkpoint_results(tmp_path, ["general SAC", "general SAC"])
    path = output / "checkpoint_10000.json"
    result = json.loads(path.read_text())
    for agent in result["agents"].values():
        for case in agent["cases"].values():
            del case["torque_rate"]
    path.write_text(json.dumps(result))
    payload = general_curve.curve(output, "general SAC")
    assert payload["points"][0]["protocol_dfenv_torque_rate"] is None
    rows = [line for line in (output / "curve.md").read_text().splitlines() if line.startswith("| 10000 |")]
    assert rows and rows[0].endswith("| – |")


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
    general_curve.main([str(run), "--algo", "sac", "--steps", "25000", "20000", "--output", str(output)])
    assert calls == {"yardstick": 2, "load": 3}  # only 25k was new
    assert [p["steps"] for p in json.loads((output / "curve.json").read_text())["points"]] == [10_000, 20_000, 25_000]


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


def _folder(root, name, start, checkpoints):
    """A zoo run folder: a monitor file starting at ``start`` and empty checkpoint files with the given times."""
    import os

    run = root / name
    run.mkdir()
    (run / "0.monitor.csv").write_text('#{"t_start": %r, "env_id": "x"}\nr,l,t\n' % start)
    for steps, when in checkpoints.items():
        path = run / f"rl_model_{steps}_steps.zip"
        path.write_bytes(b"")
        os.utime(path, (when, when))
    return run


def test_a_resumed_folder_adds_the_wall_time_at_the_checkpoint_it_was_resumed_from(general_curve, tmp_path):
    # the first folder got to 30k (300 s in), but the second's first checkpoint is 30k: it was resumed from 20k,
    # 200 s in; the third's first is 50k: resumed from the second's 40k, 150 s into the second
    first = _folder(tmp_path, "v0_1", 1000.0, {10_000: 1100.0, 20_000: 1200.0, 30_000: 1300.0})
    second = _folder(tmp_path, "v0_2", 5000.0, {30_000: 5100.0, 40_000: 5150.0})
    third = _folder(tmp_path, "v0_3", 9000.0, {50_000: 9100.0})
    assert general_curve.resumed_offsets([first, second, third]) == pytest.approx([0.0, 200.0, 350.0])
    assert general_curve.resumed_offsets([first]) == [0.0]
    (second / "0.monitor.csv").unlink()  # no start: its time cannot be told, the offset passes on
    assert general_curve.resumed_offsets([first, second, third]) == pytest.approx([0.0, 200.0, 200.0])
