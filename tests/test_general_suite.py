"""The generalisation suite (issue 22): its cases, its ratios to computed torque, its runner and CLI."""

import json

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import SAC

from phantom_omni.controllers import ComputedTorqueController
from phantom_omni.references import PaperReference, TimeScaledReference
from phantom_omni.tasks import HELD_OUT_REFERENCE_SEEDS, HELD_OUT_STARTS, HeldOutError, TaskDistribution, task_reference
from slgail_paper import evaluate as evaluate_cli
from slgail_paper.agents import LoadedAgent
from slgail_paper.evaluation import evaluate_tracking
from slgail_paper.general_suite import (FAMILIES, YARDSTICK, evaluate_yardstick, general_cases, ratios, run_suite,
                                        suite_table, within_target, write_suite)


def test_cases_use_exactly_the_held_out_reference_seeds_and_starts():
    cases = general_cases()
    by_family = {f: [c for c in cases if c.family == f] for f in FAMILIES}
    seeds = [c.reference_seed for c in by_family["references"]]
    assert seeds == list(HELD_OUT_REFERENCE_SEEDS) and len(seeds) >= 10
    assert all(c.reference_seed is None for c in cases if c.family != "references")
    t = np.linspace(0.0, 30.0, 301)
    for case in by_family["references"]:
        np.testing.assert_array_equal(case.options["reference"].position(t), task_reference(case.reference_seed).position(t))
        with pytest.raises(HeldOutError):  # never a training reference
            TaskDistribution().reference(case.reference_seed)
    assert [c.start for c in by_family["starts"]] == [tuple(s) for s in HELD_OUT_STARTS]
    for case in by_family["starts"]:
        with pytest.raises(HeldOutError):
            TaskDistribution().check_start(case.start)
    speeds = [c.options["reference"] for c in by_family["speeds"]]
    assert [s.speed for s in speeds] == [0.5, 2.0] and all(isinstance(s, TimeScaledReference) for s in speeds)
    np.testing.assert_allclose(speeds[1].position(t), PaperReference().position(2.0 * t))
    assert [(c.name, c.env) for c in by_family["protocol"]] == [("protocol DFENV", "DFENV"), ("protocol DENV", "DENV")]
    assert len(by_family["figure-eight"]) == 1 and all(c.env == "DFENV" for c in cases if c.family != "protocol")
    assert len({c.name for c in cases}) == len(cases)


def test_case_envs_start_as_described():
    cases = {c.name: c for c in general_cases()}
    env = cases["start (1, -0.6, 2)"].make_env()
    obs, _ = env.reset(seed=0)
    np.testing.assert_allclose(obs[:3], [1.0, -0.6, 2.0], atol=1e-6)
    np.testing.assert_array_equal(obs[3:6], 0.0)
    obs, _ = cases["reference 3"].make_env().reset(seed=0)
    np.testing.assert_allclose(obs[18:21], 0.0, atol=2e-3)  # at rest on the curve's first point (IK margin)
    assert cases["protocol DENV"].make_env().unwrapped.disturbance_probability == pytest.approx(0.2)
    assert cases["reference 3"].make_env().spec.max_episode_steps == 3000


def test_ratios_are_the_agent_over_computed_torque_per_axis():
    agent = {"a": {"aae": {"mean": [0.004, 0.002, 0.01]}, "rmse": {"mean": [1.0, 2.0, 3.0]}, "aat": {"mean": [0.5, 0.0, 1.0]}}}
    yard = {"a": {"aae": {"mean": [0.002, 0.004, 0.001]}, "rmse": {"mean": [2.0, 2.0, 1.5]}, "aat": {"mean": [1.0, 1.0, 0.0]}}}
    r = ratios(agent, yard)["a"]
    np.testing.assert_allclose(r["aae"], [2.0, 0.5, 10.0])
    np.testing.assert_allclose(r["rmse"], [0.5, 1.0, 2.0])
    assert r["aat"][:2] == [0.5, 0.0] and r["aat"][2] == np.inf
    # target: AAE <= max(2 x computed torque's, 3 mm)
    assert within_target(agent, yard)["a"] == [True, True, False]


@pytest.fixture(scope="module")
def tiny_result():
    env = gym.make("PhantomOmniTracking-v0")
    tiny = SAC("MlpPolicy", env, policy_kwargs={"net_arch": [8]}, buffer_size=1, learning_starts=0, seed=0)
    return run_suite([LoadedAgent(tiny, "tiny", source="test")], n_steps=60)


def test_suite_runs_a_model_and_adds_computed_torque(tiny_result):
    assert list(tiny_result["agents"]) == ["tiny", YARDSTICK] and tiny_result["yardstick"] == YARDSTICK
    names = [c["name"] for c in tiny_result["cases"]]
    assert len(names) == 2 + len(HELD_OUT_REFERENCE_SEEDS) + 1 + 2 + len(HELD_OUT_STARTS)
    tiny, yard = tiny_result["agents"]["tiny"], tiny_result["agents"][YARDSTICK]
    for name in names:
        for key in ("aae", "rmse", "aat", "torque_rate"):
            np.testing.assert_allclose(tiny["ratios"][name][key],
                                       np.divide(tiny["cases"][name][key]["mean"], yard["cases"][name][key]["mean"]))
            np.testing.assert_allclose(yard["ratios"][name][key], 1.0)
    assert len(tiny["cases"]["protocol DENV"]["aae"]["per_seed"]) == 3
    assert all(len(tiny["cases"][n]["aae"]["per_seed"]) == 1 for n in names if n != "protocol DENV")


def test_suite_writes_json_table_and_figure(tiny_result, tmp_path):
    paths = write_suite(tiny_result, tmp_path, "suite", command="python -m slgail_paper.evaluate --suite general")
    assert [p.name for p in paths] == ["suite.json", "suite.md", "suite.png"]
    assert json.loads(paths[0].read_text())["agents"]["tiny"]["cases"].keys() == tiny_result["agents"]["tiny"]["cases"].keys()
    table = paths[1].read_text()
    assert "--suite general" in table
    for case in tiny_result["cases"]:
        assert f"| {case['name']} | tiny |" in table
    assert "torque rate 1 / 2 / 3 (N·m per step)" in table
    rate = tiny_result["agents"][YARDSTICK]["cases"]["reference 3"]["torque_rate"]["mean"]
    assert " / ".join(f"{v:.3f}" for v in rate) in table
    for family in FAMILIES:
        assert f"| {family} | {YARDSTICK} | " in table
    assert paths[2].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and paths[2].stat().st_size < 200_000


def test_ratios_of_a_result_saved_without_the_torque_rate_skip_it():
    agent = {"a": {"aae": {"mean": [0.004, 0.002, 0.01]}, "rmse": {"mean": [1.0, 2.0, 3.0]}, "aat": {"mean": [0.5, 0.5, 1.0]},
                   "torque_rate": {"mean": [0.1, 0.1, 0.1]}}}
    older = {"a": {key: agent["a"][key] for key in ("aae", "rmse", "aat")}}
    assert set(ratios(agent, older)["a"]) == {"aae", "rmse", "aat"}
    assert ratios(agent, agent)["a"]["torque_rate"] == [1.0, 1.0, 1.0]


def test_precomputed_computed_torque_gives_the_same_result(tiny_result):
    env = gym.make("PhantomOmniTracking-v0")
    tiny = SAC("MlpPolicy", env, policy_kwargs={"net_arch": [8]}, buffer_size=1, learning_starts=0, seed=0)
    yardstick = evaluate_yardstick(n_steps=60)
    reused = run_suite([LoadedAgent(tiny, "tiny", source="test")], n_steps=60, yardstick_cases=yardstick)
    assert json.dumps(reused, sort_keys=False) == json.dumps(tiny_result, sort_keys=False)  # same numbers, same order


def test_precomputed_computed_torque_must_cover_the_cases():
    cases = [c for c in general_cases() if c.name in ("protocol DFENV", "reference 0")]
    yardstick = evaluate_yardstick(cases[:1], n_steps=5)
    with pytest.raises(ValueError, match=r"yardstick_cases hold cases \['protocol DFENV'\].*'reference 0'"):
        run_suite([], cases, n_steps=5, yardstick_cases=yardstick)
    ct = LoadedAgent(ComputedTorqueController(), YARDSTICK, source="computed_torque")
    with pytest.raises(ValueError, match="is computed torque itself"):
        run_suite([ct], cases[:1], n_steps=5, yardstick_cases=yardstick)


def test_computed_torque_in_the_suite_matches_the_protocol_evaluator():
    cases = [c for c in general_cases() if c.name in ("protocol DFENV", "reference 0", "start (0, 1, 0.3)")]
    result = run_suite([], cases)
    entry = result["agents"][YARDSTICK]["cases"]
    protocol = evaluate_tracking(ComputedTorqueController(), seeds=[0], environments=["DFENV"])["DFENV"]
    np.testing.assert_allclose(entry["protocol DFENV"]["aae"]["mean"], protocol["aae"]["mean"])
    assert max(entry["reference 0"]["aae"]["mean"]) < 1e-3  # reachable reference: sub-millimetre
    assert "| reference 0 | computed torque |" in suite_table(result)


def test_cli_general_suite(tmp_path, capsys):
    with pytest.raises(SystemExit):
        evaluate_cli.main(["--suite", "general", "--controller", "computed_torque", "--initial-theta", "0", "0", "1"])
    assert "general suite has its own cases" in capsys.readouterr().err
    result = evaluate_cli.main(["--suite", "general", "--controller", "computed_torque", "--seeds", "4",
                                "--output", str(tmp_path), "--name", "ct"])
    assert list(result["agents"]) == ["computed-torque"]  # the yardstick given is the one used
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ct.json", "ct.md", "ct.png"]
    payload = json.loads((tmp_path / "ct.json").read_text())
    assert payload["command"].startswith("python -m slgail_paper.evaluate --suite general")
    assert payload["agents"]["computed-torque"]["cases"]["protocol DENV"]["seeds"] == [4]
