"""Loading agents by spec: zips, zoo run folders, the controller, and clear errors for bad files."""

import re

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import SAC
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from phantom_omni.controllers import ComputedTorqueController
from sb3_slgail.registry import algorithm_class
from slgail_paper.agents import load_agent

ENV = "PhantomOmniTracking-v0"


@pytest.fixture(scope="module")
def tiny_sac_zip(tmp_path_factory):
    path = tmp_path_factory.mktemp("agents") / "tiny.zip"
    SAC("MlpPolicy", ENV, buffer_size=10, policy_kwargs=dict(net_arch=[8]), seed=0).save(path)
    return path


def test_controller_spec():
    agent = load_agent("computed_torque")
    assert isinstance(agent.policy, ComputedTorqueController) and agent.label == "computed-torque"


def test_zip_spec_loads_without_a_full_buffer(tiny_sac_zip):
    agent = load_agent(f"sac:{tiny_sac_zip}", label="tiny")
    assert agent.label == "tiny" and agent.policy.buffer_size == 1 and agent.vec_normalize_path is None
    action, _ = agent.policy.predict(np.zeros(24, dtype=np.float32), deterministic=True)
    assert action.shape == (3,)


def test_zoo_run_folder_reads_env_kwargs_and_vecnormalize(tmp_path, tiny_sac_zip):
    run = tmp_path / "sac" / f"{ENV}_1"
    (run / ENV).mkdir(parents=True)
    (run / f"{ENV}.zip").write_bytes(tiny_sac_zip.read_bytes())
    VecNormalize(DummyVecEnv([lambda: gym.make(ENV)])).save(str(run / ENV / "vecnormalize.pkl"))
    (run / ENV / "config.yml").write_text(
        "!!python/object/apply:collections.OrderedDict\n"
        "- - - env_kwargs\n    - reward: negative_distance\n  - - gamma\n    - 0.98\n"
    )
    agent = load_agent(f"sac:{run}")
    assert agent.env_kwargs == {"reward": "negative_distance"}
    assert agent.vec_normalize_path == run / ENV / "vecnormalize.pkl"


def test_checkpoint_spec_takes_its_own_vecnormalize_and_the_runs_env_kwargs(tmp_path, tiny_sac_zip):
    run = tmp_path / "sac" / f"{ENV}_1"
    (run / ENV).mkdir(parents=True)
    (run / "rl_model_20_steps.zip").write_bytes(tiny_sac_zip.read_bytes())
    VecNormalize(DummyVecEnv([lambda: gym.make(ENV)])).save(str(run / ENV / "vecnormalize.pkl"))  # the final model's
    VecNormalize(DummyVecEnv([lambda: gym.make(ENV)])).save(str(run / "rl_model_vecnormalize_20_steps.pkl"))
    (run / ENV / "config.yml").write_text("!!python/object/apply:collections.OrderedDict\n"
                                          "- - - env_kwargs\n    - reward: negative_distance\n")
    agent = load_agent(f"sac:{run / 'rl_model_20_steps.zip'}")
    assert agent.vec_normalize_path == run / "rl_model_vecnormalize_20_steps.pkl"
    assert agent.env_kwargs == {"reward": "negative_distance"}


def test_zoo_config_python_tags_are_not_executed(tmp_path, tiny_sac_zip):
    run = tmp_path / "run"
    (run / ENV).mkdir(parents=True)
    (run / f"{ENV}.zip").write_bytes(tiny_sac_zip.read_bytes())
    marker = tmp_path / "pwned"
    (run / ENV / "config.yml").write_text(f"!!python/object/apply:os.system ['touch {marker}']\n")
    with pytest.raises(Exception, match="could not determine a constructor|cannot parse"):
        load_agent(f"sac:{run}")
    assert not marker.exists()


@pytest.mark.parametrize("case", ["no_colon", "unknown_algo", "missing", "truncated", "not_a_zip"])
def test_bad_specs_and_files_name_the_problem(tmp_path, tiny_sac_zip, case):
    if case == "no_colon":
        spec, message = "model.zip", "ALGO:PATH"
    elif case == "unknown_algo":
        spec, message = f"nope:{tiny_sac_zip}", "unknown algorithm 'nope'"
    elif case == "missing":
        spec, message = f"sac:{tmp_path / 'gone.zip'}", "does not exist"
    elif case == "truncated":
        bad = tmp_path / "cut.zip"
        bad.write_bytes(tiny_sac_zip.read_bytes()[:500])
        spec, message = f"sac:{bad}", "cannot load sac model from .*cut.zip"
    else:
        bad = tmp_path / "text.zip"
        bad.write_text("hello")
        spec, message = f"sac:{bad}", "cannot load sac model from .*text.zip"
    with pytest.raises(ValueError, match=message):
        load_agent(spec)


def test_algorithm_registry_resolves_ours():
    from sb3_slgail import SACGAIL, SLGAIL, RecurrentSAC

    assert algorithm_class("recurrent_sac") is RecurrentSAC
    assert algorithm_class("slgail") is SLGAIL and algorithm_class("sac_gail") is SACGAIL


def test_shipped_legacy_run_folder_still_loads_for_enjoy_demonstrations_and_evaluation(tmp_path, capsys):
    """The shipped runs' config.yml / args.yml hold the former curriculum env_kwargs (initial_noise, ...)."""
    from pathlib import Path

    from slgail_paper import demonstrations
    from slgail_paper.evaluation import rollout
    from slgail_paper.zoo import enjoy

    agents = Path(__file__).resolve().parent.parent / "trained-agents"
    enjoy(["--algo", "sac", "--env", ENV, "-f", str(agents), "--exp-id", "2", "--no-render", "-n", "30", "--deterministic"])
    demonstrations.main(["--agent", f"sac:{agents / 'sac' / f'{ENV}_2'}", "--episodes", "1",
                         "--env-kwargs", '{"max_episode_steps": 40}', "--output", str(tmp_path / "demos")])
    assert "saved 1 episodes (40 transitions)" in capsys.readouterr().out
    agent = load_agent(f"sac:{agents / 'sac' / f'{ENV}_2'}")
    assert agent.env_kwargs["start_near_reference"] is True  # recorded as it was
    ro = rollout(agent.policy, env_kwargs=agent.env_kwargs, vec_normalize=agent.vec_normalize_path)
    assert ro.errors.shape == (1, 3000, 3)  # the protocol: 3000 steps from θ(0), whatever the training curriculum
    np.testing.assert_allclose(ro.joint_angles[0, 0], [0.3, 0.3, 0.8], atol=0.05)


# ------------------------------------------------------------------------------------------ statistics a run needs

NORMALIZED_CONFIG = ("!!python/object/apply:collections.OrderedDict\n"
                     "- - - normalize\n    - '{''norm_obs'': True, ''norm_reward'': False}'\n")


def _normalized_run(tmp_path, tiny_sac_zip, checkpoint: bool = False):
    """A zoo run folder whose config.yml says ``normalize`` but whose statistics file is missing."""
    run = tmp_path / "sac" / f"{ENV}_1"
    (run / ENV).mkdir(parents=True)
    (run / ENV / "config.yml").write_text(NORMALIZED_CONFIG)
    model = run / ("rl_model_20_steps.zip" if checkpoint else f"{ENV}.zip")
    model.write_bytes(tiny_sac_zip.read_bytes())
    missing = run / "rl_model_vecnormalize_20_steps.pkl" if checkpoint else run / ENV / "vecnormalize.pkl"
    return run, model, missing


@pytest.mark.parametrize("spec", ["run_folder", "model_in_run_folder", "checkpoint"])
def test_missing_statistics_of_a_normalised_run_are_an_error(tmp_path, tiny_sac_zip, spec):
    run, model, missing = _normalized_run(tmp_path, tiny_sac_zip, checkpoint=spec == "checkpoint")
    if spec == "checkpoint":  # the run's final statistics belong to another model: not a stand-in
        VecNormalize(DummyVecEnv([lambda: gym.make(ENV)])).save(str(run / ENV / "vecnormalize.pkl"))
    expected = f"{missing}: VecNormalize statistics file does not exist; {run / ENV / 'config.yml'} says the run normalises"
    with pytest.raises(ValueError, match="^" + re.escape(expected)):
        load_agent(f"sac:{run if spec == 'run_folder' else model}")


def test_a_run_without_normalisation_needs_no_statistics(tmp_path, tiny_sac_zip):
    run, _, _ = _normalized_run(tmp_path, tiny_sac_zip)
    (run / ENV / "config.yml").write_text("!!python/object/apply:collections.OrderedDict\n- - - normalize\n    - false\n")
    assert load_agent(f"sac:{run}").vec_normalize_path is None


@pytest.mark.parametrize("command", ["evaluate", "demonstrations", "replay"])
@pytest.mark.parametrize("case", ["missing", "other_env"])
def test_commands_refuse_missing_or_mismatched_statistics_in_one_line(tmp_path, tiny_sac_zip, command, case, capsys):
    from slgail_paper import demonstrations, evaluate, replay

    run, _, path = _normalized_run(tmp_path, tiny_sac_zip)
    if case == "other_env":
        VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")])).save(str(path))
        expected = f"{path}: VecNormalize statistics of another env"
    else:
        expected = f"{path}: VecNormalize statistics file does not exist"
    argv = {"evaluate": ["--agent", f"sac:{run}", "--seeds", "0"],
            "demonstrations": ["--agent", f"sac:{run}", "--output", str(tmp_path / "demos")],
            "replay": [f"sac:{run}", "--output", str(tmp_path / "replay.rrd")]}[command]
    main = {"evaluate": evaluate.main, "demonstrations": demonstrations.main, "replay": replay.main}[command]
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {expected}") and err.count("\n") == 1, err
    assert not (tmp_path / "demos").exists() and not (tmp_path / "replay.rrd").exists()


def test_pipeline_evaluation_refuses_missing_statistics(tmp_path, tiny_sac_zip):
    from slgail_paper.reproduce.report import AgentRun, evaluate_agents

    run, _, missing = _normalized_run(tmp_path, tiny_sac_zip)
    with pytest.raises(ValueError, match="^" + re.escape(f"{missing}: VecNormalize statistics file does not exist")):
        evaluate_agents([AgentRun("sac", 0, run)], [0], echo=lambda _: None)


@pytest.mark.parametrize(
    "command, argv, message",
    [
        ("evaluate", ["--seeds", "x"], "argument --seeds: invalid int value: 'x'"),
        ("evaluate", [], "give at least one --agent (or --controller computed_torque)"),
        ("demonstrations", ["--agent", "computed_torque"], "the following arguments are required: --output"),
        ("replay", [], "give at least one AGENT or --controller"),
        ("reproduce", ["--jobs", "two"], "argument --jobs: invalid int value: 'two'"),
    ],
)
def test_bad_options_are_one_line(command, argv, message, capsys):
    from slgail_paper import demonstrations, evaluate, replay
    from slgail_paper.reproduce import cli

    main = {"evaluate": evaluate.main, "demonstrations": demonstrations.main, "replay": replay.main,
            "reproduce": cli.run}[command]
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and err.startswith(f"error: {message} (see python -m slgail_paper.") and err.count("\n") == 1, err
