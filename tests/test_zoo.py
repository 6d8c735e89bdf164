"""rl-baselines3-zoo integration: ``train.py`` / ``enjoy.py`` runs through rl_zoo3 with tiny budgets.

Every zoo command runs in its own process (the zoo parses ``sys.argv`` and exits through argparse).
Independent commands are started together by the module fixture ``zoo`` (the machine is shared, so
waiting on them one after another would cost minutes); the tests then check their results.
"""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
from pathlib import Path
from typing import Dict, List

import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent
ENV_ID = "PhantomOmniTracking-v0"
ALGOS = ("sac", "recurrent_sac", "sac_gail", "slgail")
TIMEOUT = 280

# Small nets and buffers (the YAML's Table A2 values are tested where the test says so).
SMALL = ["learning_starts:50", "buffer_size:1000", "batch_size:32"]
SMALL_RECURRENT = [*SMALL, "sequence_length:8"]
PARAMS: Dict[str, List[str]] = {
    "sac": [*SMALL, "policy_kwargs:dict(net_arch=[16])"],
    # policy_kwargs from the YAML (LSTM 128 x 1); qf_learning_rate from -params
    "recurrent_sac": [*SMALL_RECURRENT, "qf_learning_rate:0.002"],
    "sac_gail": [*SMALL, "disc_batch_size:32", "policy_kwargs:dict(net_arch=[16])"],
    # policy_kwargs from -params; qf_learning_rate from the YAML; a zoo schedule string for the α lr
    "slgail": [*SMALL_RECURRENT, "disc_batch_size:32", "policy_kwargs:dict(net_arch=[16],lstm_hidden_size=8)",
               "ent_coef_learning_rate:'lin_5e-4'"],
}
GAIL = ("sac_gail", "slgail")


class Runs:
    """Zoo commands started in the background, collected by name."""

    def __init__(self, tmp: Path):
        self.tmp, self.logs = tmp, tmp / "logs"
        self.processes: Dict[str, subprocess.Popen] = {}
        self.results: Dict[str, subprocess.CompletedProcess] = {}

    def start(self, name: str, *command: str, extra_env: Dict[str, str] | None = None) -> None:
        self.processes[name] = subprocess.Popen(
            [sys.executable, *command], cwd=self.tmp, text=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
            env={**os.environ, "OMP_NUM_THREADS": "1", **(extra_env or {})},
        )

    def start_train(self, name: str, *args: str, extra_env: Dict[str, str] | None = None) -> None:
        self.start(name, str(ROOT / "train.py"), "--env", ENV_ID, "--num-threads", "1", *args, extra_env=extra_env)

    def result(self, name: str) -> subprocess.CompletedProcess:
        if name not in self.results:
            process = self.processes[name]
            try:
                stdout, stderr = process.communicate(timeout=TIMEOUT)
            except subprocess.TimeoutExpired:
                process.kill()
                stdout, stderr = process.communicate()
            self.results[name] = subprocess.CompletedProcess(process.args, process.returncode, stdout, stderr)
        return self.results[name]

    def ok(self, name: str) -> subprocess.CompletedProcess:
        result = self.result(name)
        assert result.returncode == 0, f"{name} failed:\n{result.stdout[-3000:]}\n{result.stderr[-3000:]}"
        return result

    def kill_all(self) -> None:
        for process in self.processes.values():
            if process.poll() is None:
                process.kill()
                process.communicate()


# Commands that must fail in one line naming the culprit: folder under the test's tmp, arguments, the message.
# "errors" must never be created (the command fails before the zoo makes a run folder); "late_errors" may
# hold the zoo's algorithm folders but no run folder (a failed run removes its own).
BAD_INPUTS = {
    "bad/params_type": ("errors", ["--algo", "sac", "-params", "batch_size:'abc'"],
                        "batch_size must be an integer >= 1, got 'abc' (from "),
    "bad/params_buffer_size": ("errors", ["--algo", "sac", "-params", "buffer_size:0"],
                               "buffer_size must be >= 1, got 0 (from "),
    "bad/params_gradient_steps": ("errors", ["--algo", "recurrent_sac", "-params", "gradient_steps:0"],
                                  "gradient_steps must be >= 1 or -1 (as many as env steps), got 0"),
    "bad/params_window": ("late_errors", ["--algo", "recurrent_sac", "-params", "buffer_size:4", "sequence_length:8",
                                          "batch_size:8"], "buffer_size (4) must be >= sequence_length (8)"),
    "bad/conf_learning_rate": ("errors", ["--algo", "sac", "-conf", "{tmp}/conf_learning_rate.yml"],
                               "learning_rate must be a number or a schedule 'lin_<number>', got 'fast'"),
    "bad/conf_type": ("errors", ["--algo", "sac", "-conf", "{tmp}/conf_type.yml"],
                      "gamma must be a number in [0, 1], got 'high'"),
    "bad/conf_yaml": ("errors", ["--algo", "sac", "-conf", "{tmp}/conf_yaml.yml"], "conf_yaml.yml: not valid YAML ("),
    "bad/conf_missing": ("errors", ["--algo", "sac", "-conf", "{tmp}/no_such.yml"], "no_such.yml: cannot read the config"),
    "bad/env_kwargs": ("late_errors", ["--algo", "sac", "--env-kwargs", "bogus:1"],
                       "cannot make PhantomOmniTracking-v0 with env_kwargs"),
    "bad/max_episode_steps": ("late_errors", ["--algo", "sac", "--env-kwargs", "max_episode_steps:0"],
                              "Expect the `max_episode_steps` to be positive, actually: 0"),
    "bad/env_id": ("errors", ["--algo", "sac", "--env", "PhantomOmniTraking-v0"],
                   "PhantomOmniTraking-v0 not found in gym registry, you maybe meant PhantomOmniTracking-v0?"),
    "traceback": ("errors", ["--algo", "sac", "-params", "buffer_size:0"], "Traceback (most recent call last)"),
}


def run_folder(logs: Path, algo: str, run_id: int = 1) -> Path:
    return logs / algo / f"{ENV_ID}_{run_id}"


@pytest.fixture(scope="module")
def zoo(tmp_path_factory: pytest.TempPathFactory):
    """Start every command (independent ones together), in three waves; yield the ``Runs``."""
    tmp = tmp_path_factory.mktemp("zoo")
    runs, demos = Runs(tmp), tmp / "demos"
    logs = runs.logs
    train_args = lambda algo: ["--algo", algo, "-n", "200", "-f", str(logs), "--eval-freq", "100",  # noqa: E731
                               "--eval-episodes", "1", "--env-kwargs", "max_episode_steps:100",
                               "-params", *PARAMS[algo], *([f"demonstrations:'{demos}'"] if algo in GAIL else [])]
    try:
        # Wave 1: demonstrations, the plain trainings, the sweep workers, the failing commands.
        runs.start("demos", "-m", "slgail_paper.demonstrations", "--agent", "computed_torque", "--episodes", "2",
                   "--output", str(demos), "--env-kwargs", '{"max_episode_steps": 100}')
        for algo in ("sac", "recurrent_sac"):
            runs.start_train(f"train/{algo}", *train_args(algo))
        for worker in (1, 2):
            runs.start_train(
                f"optimize/{worker}", "--algo", "recurrent_sac", "-n", "100", "-optimize", "--n-trials", "1",
                "--storage", f"sqlite:///{tmp / 'study.db'}", "--study-name", "shared", "--seed", str(worker),
                "--eval-episodes", "1", "--no-optim-plots", "-f", str(tmp / "optimize"),
                "--env-kwargs", "max_episode_steps:50", "-params", "learning_starts:90", "buffer_size:1000",
            )
        no_demos_conf = tmp / "no_demos.yml"
        no_demos_conf.write_text(yaml.safe_dump({ENV_ID: {"n_timesteps": 100, "policy": "MlpPolicy"}}))
        runs.start_train("error/algo", "--algo", "slgial", "-f", str(tmp / "errors"))
        runs.start("error/enjoy_algo", str(ROOT / "enjoy.py"), "--algo", "slgial", "--env", ENV_ID, "-f", str(logs))
        runs.start_train("error/demonstrations", "--algo", "slgail", "-f", str(tmp / "errors"),
                         "-params", "demonstrations:'no/such/demos'")
        runs.start_train("error/no_demonstrations", "--algo", "sac_gail", "-f", str(tmp / "errors"),
                         "-conf", str(no_demos_conf))
        runs.start_train("error/hyperparameter", "--algo", "recurrent_sac", "-f", str(tmp / "errors"),
                         "-params", "qf_learnig_rate:0.1")
        for name, (folder, args, _) in BAD_INPUTS.items():
            runs.start_train(name, "-f", str(tmp / folder), *[a.format(tmp=tmp) for a in args],
                             **({"extra_env": {"SB3_SLGAIL_TRACEBACK": "1"}} if name == "traceback" else {}))
        bad_conf = {"conf_learning_rate": {ENV_ID: {"n_timesteps": 100, "policy": "MlpPolicy", "learning_rate": "fast"}},
                    "conf_type": {ENV_ID: {"n_timesteps": 100, "policy": "MlpPolicy", "gamma": "high"}}}
        for name, entry in bad_conf.items():
            (tmp / f"{name}.yml").write_text(yaml.safe_dump(entry))
        (tmp / "conf_yaml.yml").write_text(f"{ENV_ID}:\n  n_timesteps: 100\n   policy: [MlpPolicy\n")
        runs.start_train("few_steps", "--algo", "sac", "-n", "60", "-f", str(tmp / "few_steps"), "--eval-freq", "-1",
                         "--env-kwargs", "max_episode_steps:50", "-params", "learning_starts:100", "buffer_size:1000")
        # Wave 2: the adversarial trainings, once the demonstrations exist.
        runs.ok("demos")
        runs.start_train("bad/reward_net_kwargs", "--algo", "sac_gail", "-f", str(tmp / "late_errors"), "-params",
                         f"demonstrations:'{demos}'", f"reward_net_kwargs:'__import__(\"os\").system(\"touch {tmp / 'pwned'}\")'")
        for algo in GAIL:
            runs.start_train(f"train/{algo}", *train_args(algo))
        # Wave 3: enjoy every trained agent; continue one.
        for algo in ALGOS:
            runs.ok(f"train/{algo}")
            runs.start("enjoy/" + algo, str(ROOT / "enjoy.py"), "--algo", algo, "--env", ENV_ID, "-f", str(logs),
                       "--exp-id", "1", "--no-render", "-n", "60", "--env-kwargs", "max_episode_steps:50")
        runs.start_train("continue/slgail", *train_args("slgail"), "-i", str(run_folder(logs, "slgail") / f"{ENV_ID}.zip"))
        yield runs
    finally:
        runs.kill_all()


def load(algo: str, folder: Path):
    """The saved model, loaded as enjoy.py loads it (one-slot replay buffer)."""
    from sb3_slgail.zoo import register, replay_free_algorithms

    register()
    return replay_free_algorithms()[algo].load(str(folder / f"{ENV_ID}.zip"), device="cpu")


@pytest.mark.parametrize("algo", ALGOS)
def test_train_leaves_the_zoo_layout(zoo: Runs, algo: str) -> None:
    zoo.ok(f"train/{algo}")
    folder = run_folder(zoo.logs, algo)
    for path in (f"{ENV_ID}.zip", f"{ENV_ID}/config.yml", f"{ENV_ID}/args.yml", f"{ENV_ID}/vecnormalize.pkl",
                 "evaluations.npz"):
        assert (folder / path).is_file(), f"{algo}: {path} missing in {folder}"


@pytest.mark.parametrize("algo", ALGOS)
def test_enjoy_runs_an_episode(zoo: Runs, algo: str) -> None:
    out = zoo.ok(f"enjoy/{algo}").stdout
    assert "Episode Length 50" in out and "Loading running average" in out, out[-2000:]


def test_yaml_and_params_reach_the_constructor(zoo: Runs) -> None:
    zoo.ok("train/recurrent_sac")
    zoo.ok("train/slgail")
    recurrent = load("recurrent_sac", run_folder(zoo.logs, "recurrent_sac"))
    assert recurrent.critic.optimizer.param_groups[0]["lr"] == pytest.approx(0.002)  # -params
    assert recurrent.actor.optimizer.param_groups[0]["lr"] == pytest.approx(3e-4)  # YAML (Table A2)
    assert recurrent.ent_coef_optimizer.param_groups[0]["lr"] == pytest.approx(3e-4)
    assert (recurrent.actor.lstm.hidden_size, recurrent.actor.lstm.num_layers) == (128, 1)
    assert (recurrent.gamma, recurrent.tau, recurrent.sequence_length) == (0.98, 0.005, 8)

    slgail = load("slgail", run_folder(zoo.logs, "slgail"))
    assert slgail.critic.optimizer.param_groups[0]["lr"] == pytest.approx(3e-3)  # YAML (Table A2)
    assert slgail.adversarial.optimizer.param_groups[0]["lr"] == pytest.approx(1e-3)
    assert slgail.actor.lstm.hidden_size == 8  # -params policy_kwargs
    assert slgail.ent_coef_lr_schedule(1.0) == pytest.approx(5e-4)  # 'lin_5e-4'
    assert slgail.ent_coef_lr_schedule(0.5) == pytest.approx(2.5e-4)

    config = yaml.load((run_folder(zoo.logs, "slgail") / ENV_ID / "config.yml").read_text(), Loader=yaml.UnsafeLoader)
    assert config["env_kwargs"] == {"reward": "negative_distance", "max_episode_steps": 100}  # YAML, one key from --env-kwargs
    assert config["env_wrapper"] == [{"phantom_omni.wrappers.TrainingStarts": {
        "random_reference_phase": True, "start_near_reference": True, "initial_noise": 0.05, "protocol_start_probability": 0.25}}]


@pytest.mark.parametrize("algo", ALGOS)
def test_enjoy_loads_without_a_replay_buffer(zoo: Runs, algo: str) -> None:
    zoo.ok(f"train/{algo}")
    assert load(algo, run_folder(zoo.logs, algo)).replay_buffer.buffer_size == 1


def test_trained_agent_continues(zoo: Runs) -> None:
    out = zoo.ok("continue/slgail").stdout
    assert "Loading pretrained agent" in out and "Loading saved VecNormalize stats" in out
    first, second = run_folder(zoo.logs, "slgail", 1), run_folder(zoo.logs, "slgail", 2)
    assert (second / f"{ENV_ID}.zip").is_file()
    counts = [pickle.loads((f / ENV_ID / "vecnormalize.pkl").read_bytes()).obs_rms.count for f in (first, second)]
    assert counts[1] > counts[0] + 100  # the normalisation statistics went on from the first run's


def test_optimize_workers_share_one_study(zoo: Runs) -> None:
    import optuna

    for worker in (1, 2):
        zoo.ok(f"optimize/{worker}")
    study = optuna.load_study(study_name="shared", storage=f"sqlite:///{zoo.tmp / 'study.db'}")
    complete = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    # each worker ran one trial (--n-trials 1): two trials in the study means one from each
    assert len(complete) == 2, study.trials
    assert {"qf_learning_rate", "sequence_length", "lstm_hidden_size"} <= set(complete[0].params)


@pytest.mark.parametrize(
    "name, expected",
    [
        ("error/algo", "invalid choice: 'slgial'"),
        ("error/enjoy_algo", "invalid choice: 'slgial'"),
        ("error/demonstrations", "demonstrations folder 'no/such/demos' for slgail"),
        ("error/no_demonstrations", "sac_gail on PhantomOmniTracking-v0 needs a demonstrations folder"),
        ("error/hyperparameter", "unknown hyperparameter 'qf_learnig_rate' for recurrent_sac"),
    ],
)
def test_errors_name_the_culprit(zoo: Runs, name: str, expected: str) -> None:
    result = zoo.result(name)
    assert result.returncode != 0
    assert expected in result.stderr, result.stderr[-3000:]
    assert "Traceback" not in result.stderr and "usage:" not in result.stderr  # one line, no usage block
    assert not (zoo.tmp / "errors").exists()  # failed before the zoo made a run folder


@pytest.mark.parametrize("name", [name for name in BAD_INPUTS if name != "traceback"] + ["bad/reward_net_kwargs"])
def test_bad_inputs_fail_in_one_line_and_leave_no_run_folder(zoo: Runs, name: str) -> None:
    folder, _, expected = BAD_INPUTS.get(name, ("late_errors", [], "reward_net_kwargs must be a Python literal"))
    result = zoo.result(name)
    errors = [line for line in result.stderr.splitlines() if "error" in line.lower()]
    assert result.returncode != 0 and "Traceback" not in result.stderr, result.stderr[-3000:]
    assert len(errors) == 1 and errors[0].startswith("error: ") and expected in errors[0], result.stderr[-3000:]
    if folder == "errors":
        assert not (zoo.tmp / folder).exists()
    else:
        assert not [path for path in (zoo.tmp / folder).rglob(f"{ENV_ID}_*")], list((zoo.tmp / folder).rglob("*"))
    assert not (zoo.tmp / "pwned").exists()  # reward_net_kwargs are read as a literal, never run


def test_the_traceback_is_shown_on_request(zoo: Runs) -> None:
    result = zoo.result("traceback")
    assert result.returncode != 0 and BAD_INPUTS["traceback"][2] in result.stderr
    assert "buffer_size must be >= 1, got 0" in result.stderr.splitlines()[-1]


def test_a_budget_below_learning_starts_warns(zoo: Runs) -> None:
    result = zoo.ok("few_steps")
    assert "-n 60 does not reach learning_starts 100: sac makes no gradient step" in result.stderr, result.stderr[-2000:]


def test_a_stored_trial_converts_back_to_constructor_arguments() -> None:
    """``train.py --trial-id N`` (rl_zoo3 >= 2.3) turns trial N's params into our constructor's arguments."""
    import optuna
    from rl_zoo3.hyperparams_opt import HYPERPARAMS_CONVERTER

    from sb3_slgail.zoo import SAMPLERS, register

    register()
    for algo, sampler in SAMPLERS.items():
        trial = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0)).ask()
        sampled = sampler(trial, 3, 1, {})
        assert HYPERPARAMS_CONVERTER[algo](trial.params) == sampled, algo
