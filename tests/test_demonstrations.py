"""Demonstrations: collect, save/load round trip, clear errors, and no code execution on load."""

import json

import datasets
import gymnasium as gym
import numpy as np
import pytest
from imitation.data.types import Trajectory

from pendulum_expert import PendulumExpert
from phantom_omni.controllers import ComputedTorqueController
from sb3_slgail.demonstrations import (
    META_FILE,
    DemonstrationError,
    collect_demonstrations,
    flatten_transitions,
    load_demonstrations,
    save_demonstrations,
)


@pytest.fixture(scope="module")
def pendulum_demos():
    return collect_demonstrations(PendulumExpert(), "Pendulum-v1", n_episodes=3, seed=0)


def test_collect_save_load_round_trip(tmp_path, pendulum_demos):
    assert len(pendulum_demos) == 3 and all(len(t.acts) == 200 for t in pendulum_demos)
    assert all(t.infos is None for t in pendulum_demos)
    path = save_demonstrations(pendulum_demos, tmp_path / "demos", env_id="Pendulum-v1")
    meta = json.loads((path / META_FILE).read_text())
    assert meta["n_transitions"] == 600 and meta["observation_shape"] == [3] and "provenance" not in meta
    made = save_demonstrations(pendulum_demos, tmp_path / "made", env_id="Pendulum-v1", provenance={"command": "make it"})
    assert json.loads((made / META_FILE).read_text())["provenance"] == {"command": "make it"}
    loaded = load_demonstrations(path, gym.make("Pendulum-v1"))
    for a, b in zip(pendulum_demos, loaded):
        np.testing.assert_allclose(a.obs, b.obs)
        np.testing.assert_allclose(a.acts, b.acts)
        np.testing.assert_allclose(a.rews, b.rews)


def test_recurrent_state_is_threaded_during_collection():
    """A stateful policy (the controller keeps its target history in ``state``) sees its own state back."""
    env = gym.make("PhantomOmniTracking-v0", max_episode_steps=50)
    seen = []

    class Spy(ComputedTorqueController):
        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            seen.append(state is not None)
            return super().predict(obs, state, episode_start, deterministic)

    demos = collect_demonstrations(Spy.for_env(env), "PhantomOmniTracking-v0", 1, env_kwargs={"max_episode_steps": 50})
    assert len(demos[0].acts) == 50 and seen[0] is False and all(seen[1:50])


def test_save_replaces_an_existing_set_atomically(tmp_path, pendulum_demos):
    path = save_demonstrations(pendulum_demos[:1], tmp_path / "d")
    save_demonstrations(pendulum_demos, path)
    assert len(load_demonstrations(path)) == 3
    assert [p.name for p in tmp_path.iterdir()] == ["d"]  # no temporary folders left behind


def test_flatten_transitions(pendulum_demos):
    flat = flatten_transitions(pendulum_demos[:2])
    assert flat["obs"].shape == (400, 3) and flat["next_obs"].shape == (400, 3)
    np.testing.assert_array_equal(flat["next_obs"][0], pendulum_demos[0].obs[1])
    np.testing.assert_array_equal(flat["obs"][200], pendulum_demos[1].obs[0])


def test_mismatched_env_is_rejected(tmp_path, pendulum_demos):
    path = save_demonstrations(pendulum_demos, tmp_path / "demos")
    with pytest.raises(DemonstrationError, match="another env"):
        load_demonstrations(path, gym.make("PhantomOmniTracking-v0"))


class _EndsAtStep(gym.Wrapper):
    """Pendulum whose episodes *terminate* (not truncate) at step ``n``."""

    def __init__(self, env, n=30):
        super().__init__(env)
        self.n, self.t = n, 0

    def reset(self, **kwargs):
        self.t = 0
        return self.env.reset(**kwargs)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.t += 1
        return obs, reward, terminated or self.t >= self.n, truncated, info


def test_time_limit_ends_are_not_terminal_and_true_ends_are(pendulum_demos):
    # Pendulum only ever stops at its 200-step time limit: no episode ended in a terminal state
    assert not any(t.terminal for t in pendulum_demos)
    assert not flatten_transitions(pendulum_demos)["dones"].any()
    ended = collect_demonstrations(PendulumExpert(), "Pendulum-v1", n_episodes=2, seed=0, env_wrapper=_EndsAtStep)
    assert all(t.terminal and len(t.acts) == 30 for t in ended)
    assert flatten_transitions(ended)["dones"].reshape(2, 30)[:, -1].all()


def test_out_of_range_actions_are_rejected(pendulum_demos):
    t = pendulum_demos[0]
    scaled = Trajectory(obs=t.obs, acts=t.acts * 10, infos=None, terminal=True)
    with pytest.raises(DemonstrationError, match="env-scale actions"):
        load_demonstrations([scaled], gym.make("Pendulum-v1"))


@pytest.mark.parametrize("case", ["missing", "file", "empty_dir", "garbage", "nan", "short_obs"])
def test_bad_inputs_give_clear_errors(tmp_path, pendulum_demos, case):
    env = gym.make("Pendulum-v1")
    if case == "missing":
        source, message = tmp_path / "nope", "does not exist"
    elif case == "file":
        source = tmp_path / "demos.pkl"
        source.write_bytes(b"\x80\x04K\x01.")
        source, message = source, "not a demonstration folder"
    elif case == "empty_dir":
        (tmp_path / "empty").mkdir()
        source, message = tmp_path / "empty", "cannot read"
    elif case == "garbage":
        path = save_demonstrations(pendulum_demos, tmp_path / "demos")
        arrow = next(path.glob("*.arrow"))
        arrow.write_bytes(arrow.read_bytes()[:100])
        source, message = path, "demos"
    elif case == "nan":
        t = pendulum_demos[0]
        source, message = [Trajectory(obs=np.full_like(t.obs, np.nan), acts=t.acts, infos=None, terminal=True)], "NaN"
    else:
        t = pendulum_demos[0]
        short = type("Short", (), {"obs": t.obs[:-2], "acts": t.acts})()  # Trajectory itself refuses this shape
        source, message = [short], "len\\(obs\\)"
    with pytest.raises(DemonstrationError, match=message):
        load_demonstrations(source, env)


def test_malicious_jsonpickle_infos_are_never_decoded(tmp_path, pendulum_demos):
    marker = tmp_path / "pwned"
    payload = json.dumps({"py/reduce": [{"py/function": "pathlib.Path.touch"}, {"py/tuple": [{"py/reduce": [
        {"py/type": "pathlib.PosixPath"}, {"py/tuple": [str(marker)]}]}]}]})
    t = pendulum_demos[0]
    dataset = datasets.Dataset.from_dict({
        "obs": [t.obs.tolist()], "acts": [t.acts.tolist()], "infos": [[payload] * len(t.acts)],
        "terminal": [True], "rews": [t.rews.tolist()],
    })
    dataset.save_to_disk(str(tmp_path / "evil"))
    loaded = load_demonstrations(tmp_path / "evil", gym.make("Pendulum-v1"))
    assert loaded[0].infos is None and not marker.exists()
    # The payload is live: imitation's own loader executes it as soon as infos are read.
    from imitation.data import serialize

    _ = serialize.load(str(tmp_path / "evil"))[0].infos[0]
    assert marker.exists()


# ------------------------------------------------------------------------------ the episodes of the expert's run

def _zoo_run(folder, env_wrapper):
    """A zoo run folder of an (untrained) SAC whose config.yml trains with ``env_wrapper``."""
    import yaml
    from stable_baselines3 import SAC

    import phantom_omni  # noqa: F401  (registers the env)

    env_id = "PhantomOmniTracking-v0"
    folder.mkdir(parents=True)
    SAC("MlpPolicy", gym.make(env_id), buffer_size=1, seed=0).save(folder / f"{env_id}.zip")
    (folder / env_id).mkdir()
    config = {"env_kwargs": {"max_episode_steps": 20}, "policy": "MlpPolicy", "env_wrapper": env_wrapper}
    (folder / env_id / "config.yml").write_text(yaml.safe_dump(config))
    return folder


def _first_observations(path):
    return np.stack([t.obs[0] for t in load_demonstrations(path)])


def test_demonstrations_follow_the_training_episodes_of_the_experts_run(tmp_path):
    """A run trained through a start wrapper (today's zoo configs) is demonstrated in those episodes, not in copies
    of one protocol episode; ``--env-wrapper null`` asks for the protocol's."""
    from slgail_paper.demonstrations import main

    run = _zoo_run(tmp_path / "run", [{"phantom_omni.wrappers.TrainingStarts": {
        "start_near_reference": True, "random_reference_phase": True, "initial_noise": 0.05}}])
    main(["--agent", f"sac:{run}", "--episodes", "3", "--output", str(tmp_path / "demos")])
    starts = _first_observations(tmp_path / "demos")
    assert not np.allclose(starts[0], starts[1]) and not np.allclose(starts[1], starts[2])
    main(["--agent", f"sac:{run}", "--episodes", "2", "--env-wrapper", "null", "--output", str(tmp_path / "protocol")])
    protocol = _first_observations(tmp_path / "protocol")
    np.testing.assert_allclose(protocol[0], protocol[1])
    np.testing.assert_allclose(protocol[0][:3], [0.3, 0.3, 0.8], rtol=1e-6)


def test_computed_torque_demonstrates_the_general_task_distribution(tmp_path):
    from slgail_paper.demonstrations import main

    main(["--agent", "computed_torque", "--episodes", "3", "--env-kwargs", '{"max_episode_steps": 30}',
          "--env-wrapper", '"phantom_omni.wrappers.RandomTasks"', "--output", str(tmp_path / "ct")])
    demos = load_demonstrations(tmp_path / "ct")
    targets = np.stack([t.obs[0][12:15] for t in demos])  # x_d(0): a new reference each episode
    assert len(demos) == 3 and not np.allclose(targets[0], targets[1])


def test_the_recording_envs_reward_wrappers_are_in_the_sets_metadata(tmp_path):
    from sb3_slgail.demonstrations import demonstration_meta
    from slgail_paper.demonstrations import main

    wrappers = '[{"phantom_omni.wrappers.RandomTasks": {}}, {"phantom_omni.wrappers.TorqueRatePenalty": {"weight": 0.3}}]'
    main(["--agent", "computed_torque", "--episodes", "1", "--env-kwargs", '{"max_episode_steps": 10}',
          "--env-wrapper", wrappers, "--output", str(tmp_path / "ct")])
    assert demonstration_meta(tmp_path / "ct")["reward_wrappers"] == [
        {"entry_point": "phantom_omni.wrappers:TorqueRatePenalty", "kwargs": {"weight": 0.3}}]
    main(["--agent", "computed_torque", "--episodes", "1", "--env-kwargs", '{"max_episode_steps": 10}',
          "--env-wrapper", "null", "--output", str(tmp_path / "plain")])
    assert demonstration_meta(tmp_path / "plain")["reward_wrappers"] == []


def test_the_set_records_the_command_that_made_it(tmp_path):
    """The CLI writes its own command line into the metadata's ``provenance``: run again, it makes the same set."""
    import shlex

    from sb3_slgail.demonstrations import demonstration_meta
    from slgail_paper.demonstrations import main

    args = ["--agent", "computed_torque", "--episodes", "2", "--seed", "7", "--env-kwargs", '{"max_episode_steps": 10}',
            "--output", str(tmp_path / "first")]
    main(args)
    command = demonstration_meta(tmp_path / "first")["provenance"]["command"]
    assert command.startswith("python -m slgail_paper.demonstrations ")
    again = shlex.split(command)[3:]
    assert again == args
    again[-1] = str(tmp_path / "second")
    main(again)
    first, second = load_demonstrations(tmp_path / "first"), load_demonstrations(tmp_path / "second")
    assert all(np.array_equal(a.acts, b.acts) for a, b in zip(first, second, strict=True))


def test_a_wrapper_that_does_not_exist_is_one_line(tmp_path, capsys):
    from slgail_paper.demonstrations import main

    with pytest.raises(SystemExit) as exit_:
        main(["--agent", "computed_torque", "--episodes", "1", "--env-wrapper", '"phantom_omni.wrappers.NoSuchWrapper"',
              "--output", str(tmp_path / "x")])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "NoSuchWrapper" in err and "\n" not in err
    assert not (tmp_path / "x").exists()
