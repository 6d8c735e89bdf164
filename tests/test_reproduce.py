"""The reproduce pipeline: ``--budget smoke`` end to end, resumability, shipped-agent mode, the analysis."""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sb3_slgail.files import BadFileError
from slgail_paper.agents import load_agent
from slgail_paper.reproduce.analysis import (Curve, aggregate_seeds, ci95_halfwidth, convergence_step, read_curve,
                                          training_summary, verdicts)
from slgail_paper.reproduce.budgets import ALGORITHMS, BUDGETS, LABELS
from slgail_paper.reproduce.report import FILES, SUITE_FILES

ENV_ID = "PhantomOmniTracking-v0"


def reproduce(*args: str, cwd: Path, timeout: int = 900) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "slgail_paper.reproduce", *args], cwd=cwd, text=True,
                          capture_output=True, timeout=timeout, env={**os.environ, "OMP_NUM_THREADS": "1"})


@pytest.fixture(scope="module")
def smoke(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, subprocess.CompletedProcess]:
    out = tmp_path_factory.mktemp("reproduce") / "smoke"
    result = reproduce("--train", "--budget", "smoke", "--jobs", "2", "--output", str(out), cwd=out.parent)
    assert result.returncode == 0, f"smoke run failed:\n{result.stdout[-4000:]}\n{result.stderr[-4000:]}"
    return out, result


def test_smoke_writes_every_file(smoke) -> None:
    out, result = smoke
    for name in FILES:
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    for algo in ALGORITHMS:
        assert (out / "runs" / "seed0" / algo / f"{ENV_ID}_1" / f"{ENV_ID}.zip").is_file()
    assert (out / "demos" / "seed0" / "sb3_slgail_meta.json").is_file()
    # progress: every stage announced and finished
    for stage in ("sac/seed0", "recurrent_sac/seed0", "demonstrations/seed0", "sac_gail/seed0", "slgail/seed0"):
        assert f"[done] {stage}" in result.stdout


def test_the_report_has_the_generalisation_suite(smoke) -> None:
    """Every agent and computed torque on the suite (the smoke budget: each case's first 200 steps)."""
    out, _ = smoke
    for name in SUITE_FILES:
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    suite = json.loads((out / "general_suite.json").read_text())
    assert set(suite["agents"]) == {LABELS[a] for a in (*ALGORITHMS, "computed_torque")} and suite["n_steps"] == 200
    report = (out / "report.md").read_text()
    section = report.split("## Generalisation suite", 1)[1].split("## Figures", 1)[0]
    rows = [line for line in section.splitlines() if line.startswith("| ") and not line.startswith("| family")]
    assert len(rows) == 5 * 5  # families x (4 agents + computed torque)
    assert "first 200 steps" in section and "general_suite.png" in section
    assert json.loads((out / "results.json").read_text())["general_suite"] == "general_suite.json"


def test_every_table_cell_is_a_finite_number(smoke) -> None:
    out, _ = smoke
    report = (out / "report.md").read_text()
    rows = [line for line in report.splitlines() if line.startswith("| ") and "ours:" in line.split("|")[1]]
    table2 = report.split("## Table 2")[1].split("## Table 3")[0]
    rows += [line for line in table2.splitlines() if re.match(r"\| (AAE|AAT|RMSE) ", line)]
    assert len(rows) >= 9 + 2 * 5
    for line in rows:
        cells = [c.strip() for c in line.strip("|").split("|")]
        numbers = [c for c in cells if re.match(r"^-?\d", c)]
        assert numbers, line
        for cell in numbers:
            for value in re.findall(r"-?\d+\.\d+", cell):
                assert math.isfinite(float(value)), line
        assert "nan" not in line.lower() and "–" not in cells, line
    results = json.loads((out / "results.json").read_text())
    for label, by_env in results["tables"].items():
        for env in ("DFENV", "DENV"):
            for metric in ("aae", "rmse", "aat"):
                assert np.all(np.isfinite(by_env[env][metric]["mean"])) and np.all(np.isfinite(by_env[env][metric]["ci95"]))
    assert results["budget"]["name"] == "smoke" and results["git"]["commit"]
    assert set(results["verdicts"]) == {"a", "b", "c", "d"}


def test_computed_torque_row_matches_a_direct_evaluation(smoke) -> None:
    from phantom_omni.controllers import ComputedTorqueController
    from slgail_paper.evaluation import evaluate_tracking

    out, _ = smoke
    results = json.loads((out / "results.json").read_text())
    direct = evaluate_tracking(ComputedTorqueController(), seeds=results["evaluation_seeds"])
    ours = results["tables"][LABELS["computed_torque"]]
    for env in ("DFENV", "DENV"):
        for metric in ("aae", "rmse", "aat"):
            np.testing.assert_allclose(ours[env][metric]["mean"], direct[env][metric]["mean"], rtol=1e-9)


def test_a_second_run_skips_finished_stages_and_shipped_mode_reads_the_zoo_layout(smoke, tmp_path: Path) -> None:
    out, _ = smoke
    again = reproduce("--train", "--budget", "smoke", "--output", str(out), "--no-rerun", cwd=tmp_path)
    assert again.returncode == 0, again.stderr[-3000:]
    assert again.stdout.count("[skip]") == 5 and "[start" not in again.stdout
    # The pipeline's run folders are the zoo layout the shipped trained-agents/ folder uses.
    shipped = tmp_path / "trained-agents"
    for algo in ("sac", "slgail"):
        shutil.copytree(out / "runs" / "seed0" / algo, shipped / algo)
    result = reproduce("--agents", str(shipped), "--eval-seeds", "0", "--output", str(tmp_path / "shipped"),
                       "--no-rerun", "--no-suite", cwd=tmp_path)
    assert result.returncode == 0, result.stderr[-3000:]
    assert not (tmp_path / "shipped" / "general_suite.json").exists()
    assert "## Generalisation suite" not in (tmp_path / "shipped" / "report.md").read_text()
    tables = json.loads((tmp_path / "shipped" / "results.json").read_text())["tables"]
    assert set(tables) == {"SAC", "SL-GAIL", LABELS["computed_torque"]}
    assert result.stdout.splitlines()[-1].startswith("[reproduce] report: ") and "'tables'" not in result.stderr


def test_shipped_mode_without_agents_says_where_they_are_expected_and_fails(tmp_path: Path) -> None:
    empty = reproduce("--eval-seeds", "0", "--output", str(tmp_path / "x"), "--no-rerun", cwd=tmp_path, timeout=120)
    assert empty.returncode == 1 and not (tmp_path / "x").exists()
    message = empty.stderr.strip().splitlines()
    assert len(message) == 1 and message[0].startswith("error: no shipped agents under ")
    assert str(tmp_path / "trained-agents") in message[0] and "--agents PATH" in message[0]


def test_budgets_cover_every_algorithm_and_the_paper_counts_episodes() -> None:
    for budget in BUDGETS.values():
        assert set(budget.timesteps) == set(ALGORITHMS)
    assert all(v == 300_000 for v in BUDGETS["paper"].timesteps.values())
    assert "demonstrations:" not in " ".join(BUDGETS["smoke"].zoo_params("slgail"))
    assert "sequence_length:8" in BUDGETS["smoke"].zoo_params("slgail")
    assert "sequence_length:8" not in BUDGETS["smoke"].zoo_params("sac")


def test_convergence_step_and_confidence_interval_by_hand() -> None:
    curve = Curve(np.array([1.0, 2, 3, 4, 5, 6]) * 1000, np.array([-100.0, -50, -12, -9, -10, -11]))
    # final = mean(-9, -10, -11) = -10; 90 % of the way from -100: -19 → first reached at step 3000
    assert convergence_step(curve) == 3000
    falling = Curve(np.array([1.0, 2, 3]), np.array([10.0, 0.0, 0.0]))
    assert convergence_step(falling) == 2
    values = np.array([[1.0, 2.0], [3.0, 2.0], [5.0, 2.0]])
    np.testing.assert_allclose(ci95_halfwidth(values), [4.303 * 2.0 / math.sqrt(3), 0.0])
    assert ci95_halfwidth(values[:1]).tolist() == [0.0, 0.0]


def test_aggregate_uses_training_seeds_when_there_are_several() -> None:
    def entry(v: float) -> dict:
        cell = {"mean": [v, v, v], "std": [0, 0, 0], "per_seed": [[v, v, v], [v + 2, v + 2, v + 2]]}
        return {"aae": cell, "rmse": cell, "aat": cell, "return": {"mean": v, "std": 0, "per_seed": [v, v + 2]}}

    many = aggregate_seeds([entry(1.0), entry(3.0)])
    assert many["aae"]["mean"] == [2.0] * 3 and many["aae"]["over"] == "training seeds" and many["aae"]["n"] == 2
    one = aggregate_seeds([entry(1.0)])
    assert one["aae"]["mean"] == [2.0] * 3 and one["aae"]["over"] == "evaluation seeds"


def test_verdicts_follow_the_numbers() -> None:
    def cell(aae_dfenv: float, aae_denv: float, aat: float) -> dict:
        return {"DFENV": {"aae": {"mean": [aae_dfenv] * 3}, "aat": {"mean": [aat] * 3}},
                "DENV": {"aae": {"mean": [aae_denv] * 3}}}

    results = {"SAC": cell(0.01, 0.02, 1.0), "SAC-LSTM": cell(0.01, 0.015, 0.8), "SL-GAIL": cell(0.005, 0.0055, 0.3)}
    training = {"SAC": {"post_convergence_std": 5.0, "convergence_step": 90_000},
                "SAC-LSTM": {"post_convergence_std": 2.0, "convergence_step": 60_000},
                "SL-GAIL": {"post_convergence_std": 1.0, "convergence_step": 30_000}}
    claims = verdicts(results, training)
    assert all("— holds" in claims[k] for k in "abcd"), claims
    training["SL-GAIL"]["convergence_step"] = 90_000
    results["SL-GAIL"] = cell(0.005, 0.01, 3.0)
    claims = verdicts(results, training)
    assert all("does not hold" in claims[k] for k in "bcd") and "10.0 paper episodes" not in claims["a"]
    assert "not measurable" in verdicts({}, {})["a"]
    assert verdicts({}, {})["c"].endswith("not measurable (no SL-GAIL agent).")
    # without SL-GAIL, (c) still gives the ratio of every agent it has
    without = verdicts({"SAC": cell(0.01, 0.02, 1.0), "computed torque": cell(0.002, 0.006, 1.0)}, training)["c"]
    assert "not measurable (no SL-GAIL agent); " in without and "SAC 2.00, computed torque 3.00" in without


def test_an_agent_without_evaluations_npz_has_its_protocol_curve(tmp_path: Path) -> None:
    import json

    folder = _zoo_run(tmp_path / "exported", "exp", [0.5])
    (folder / "evaluations.npz").unlink()
    assert read_curve(folder) is None  # neither file
    points = [{"step": 10_000, "wall_time": 1.0, "return": 300.0}, {"step": 20_000, "wall_time": 2.0, "return": 1500.0}]
    (folder / "protocol_curve.json").write_text(json.dumps({"start_step": 0, "curve": points, "complete": True}))
    curve = read_curve(folder)
    np.testing.assert_allclose(curve.timesteps, [10_000, 20_000])
    np.testing.assert_allclose(curve.returns, [0.1, 0.5])  # per step of the 3000-step protocol
    assert curve.reward == "exp"
    (folder / "protocol_curve.json").write_text(json.dumps({"curve": [{"step": 1}]}))
    with pytest.raises(ValueError, match="protocol_curve.json.*KeyError"):
        read_curve(folder)


def _zoo_run(folder: Path, reward: str | None, returns: list[float]) -> Path:
    from collections import OrderedDict

    import yaml

    (folder / ENV_ID).mkdir(parents=True)
    config = OrderedDict([("n_timesteps", 3000)] + ([] if reward is None else [("env_kwargs", {"reward": reward})]))
    (folder / ENV_ID / "config.yml").write_text(yaml.dump(config))  # as rl_zoo3 writes it
    steps = np.arange(1, len(returns) + 1) * 1000
    np.savez(folder / "evaluations.npz", timesteps=steps, results=np.array(returns)[:, None] * 500,
             ep_lengths=np.full((len(returns), 1), 500))
    return folder


def test_curves_know_their_reward_and_different_rewards_are_not_compared(tmp_path: Path) -> None:
    from PIL import Image

    from slgail_paper import plots

    sac = read_curve(_zoo_run(tmp_path / "sac", "exp", [0.1, 0.6, 0.8, 0.8, 0.8]))
    lstm = read_curve(_zoo_run(tmp_path / "lstm", "negative_distance", [-9.0, -3.0, -1.0, -1.1, -0.9]))
    default = read_curve(_zoo_run(tmp_path / "default", None, [0.0, 0.5, 0.9, 1.0, 0.95]))
    assert (sac.reward, lstm.reward, default.reward) == ("exp", "negative_distance", "exp")
    np.testing.assert_allclose(sac.returns, [0.1, 0.6, 0.8, 0.8, 0.8])  # per step
    (tmp_path / "bare").mkdir()
    np.savez(tmp_path / "bare" / "evaluations.npz", timesteps=[1, 2], results=[[1.0], [2.0]])
    assert read_curve(tmp_path / "bare").reward == "unknown"

    training = training_summary({"SAC": [sac], "SAC-LSTM": [lstm], "SL-GAIL": [lstm]})
    assert training["SAC"]["reward"] == "exp" and training["SAC-LSTM"]["reward"] == "negative_distance"
    # different rewards: the spread after convergence is compared relative to each curve's rise
    # SAC: converged at 3000 (0.8 ≥ 0.1 + 0.9·0.7), std(0.8, 0.8, 0.8) = 0 → 0; SAC-LSTM: std(-1, -1.1, -0.9) / 8
    assert training["SAC"]["relative_spread"] == pytest.approx(0.0)
    assert training["SAC-LSTM"]["relative_spread"] == pytest.approx(np.std([-1.0, -1.1, -0.9]) / 8.0)
    claim = verdicts({}, training)["a"]
    assert "different rewards" in claim and "does not hold" in claim and "fraction of each curve's rise" in claim, claim
    assert training_summary({"SAC": [sac, lstm]})["SAC"]["reward"] == "mixed (exp, negative_distance)"
    same = training_summary({"SAC": [sac], "SAC-LSTM": [default]})
    assert "— " in verdicts({}, same)["a"] and "not measurable" not in verdicts({}, same)["a"]

    curves = {k: [(c.timesteps, c.returns)] for k, c in (("SAC", sac), ("SAC-LSTM", lstm))}
    one = plots.plot_learning_curves(curves, tmp_path / "one.png")
    two = plots.plot_learning_curves(curves, tmp_path / "two.png", rewards={"SAC": "exp", "SAC-LSTM": "negative_distance"})
    assert Image.open(two).size[0] > Image.open(one).size[0]  # one panel per reward


def test_the_seeds_of_one_algorithm_share_its_colour_and_differ_in_marker() -> None:
    """With several training seeds the report labels agents "SAC (seed 1)": each keeps its algorithm's colour
    (not a colour hashed from the label, which gave two algorithms one colour) and gets its own marker."""
    from slgail_paper import plots

    labels = ["SAC (seed 0)", "SAC (seed 1)", "SAC (seed 2)", "SL-GAIL (seed 0)", "SL-GAIL (seed 1)", "computed torque"]
    assert {plots.color(label) for label in labels[:3]} == {plots.COLORS["SAC"]}
    assert {plots.color(label) for label in labels[3:5]} == {plots.COLORS["SL-GAIL"]}
    assert [plots.seed_marker(label, labels) for label in labels[:3]] == list(plots.SEED_MARKERS[:3])
    assert plots.seed_marker("SL-GAIL (seed 1)", labels) == plots.SEED_MARKERS[1]
    assert plots.seed_marker("computed torque", labels) == plots.SEED_MARKERS[0]
    assert plots.color("my agent (seed 3)") == plots.color("my agent")  # names outside COLORS too


def test_an_interrupted_stage_resumes_from_its_checkpoint(tmp_path: Path) -> None:
    import dataclasses
    import signal
    import time

    from sb3_slgail.checkpoints import latest_checkpoint
    from slgail_paper.reproduce.analysis import read_curve
    from slgail_paper.reproduce.pipeline import plan, run_stages

    budget = dataclasses.replace(BUDGETS["smoke"], timesteps={a: 600 for a in ALGORITHMS}, save_freq=200, eval_freq=100)
    (stage,) = plan(tmp_path, budget, [0], algorithms=["sac"])
    process = subprocess.Popen(stage.command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                               env={**os.environ, "OMP_NUM_THREADS": "1"})
    deadline = time.time() + 300
    while (stage.work_folder is None or not stage.work_folder.exists() or latest_checkpoint(stage.work_folder) is None
           or latest_checkpoint(stage.work_folder).num_timesteps < 200):
        assert process.poll() is None and time.time() < deadline, "no checkpoint before the run ended"
        time.sleep(0.2)
    process.send_signal(signal.SIGKILL)
    process.wait()
    assert not stage.done()
    checkpoint_step = latest_checkpoint(stage.work_folder).num_timesteps
    lines: list[str] = []
    run_stages([stage], tmp_path, jobs=1, echo=lines.append)
    assert f"[resume] sac/seed0 from its checkpoint at step {checkpoint_step}" in lines, lines
    assert stage.done() and (stage.work_folder.parent / f"{stage.work_folder.name}.interrupted1").is_dir()
    curve = read_curve(stage.work_folder)
    assert curve is not None and curve.timesteps[0] == 100 and curve.timesteps[-1] == 600
    assert np.all(np.diff(curve.timesteps) > 0)


def _fake_run(root: Path, algo: str, n: int, seed: int, env_kwargs: dict, steps: int = 1000) -> Path:
    """A zoo run folder with what shipped_agents reads: the zip's presence, config.yml, args.yml."""
    import yaml
    from collections import OrderedDict

    run = root / algo / f"{ENV_ID}_{n}"
    (run / ENV_ID).mkdir(parents=True)
    (run / f"{ENV_ID}.zip").write_bytes(b"")
    config = OrderedDict([("gamma", 0.98), ("env_kwargs", env_kwargs), ("n_timesteps", 300000.0)])
    (run / ENV_ID / "config.yml").write_text(yaml.dump(config))
    (run / ENV_ID / "args.yml").write_text(yaml.dump(OrderedDict([("seed", seed), ("n_timesteps", steps)])))
    return run


def test_shipped_agents_pool_only_true_seeds_of_one_configuration(tmp_path: Path) -> None:
    from slgail_paper.reproduce.report import shipped_agents

    same = tmp_path / "same"
    _fake_run(same, "sac", 1, seed=3, env_kwargs={"reward": "exp"})
    _fake_run(same, "sac", 2, seed=4, env_kwargs={"reward": "exp"})
    agents = shipped_agents(same, ["sac"])
    assert [(a.algo, a.seed, a.folder.name) for a in agents] == [("sac", 3, f"{ENV_ID}_1"), ("sac", 4, f"{ENV_ID}_2")]

    mixed = tmp_path / "mixed"  # the old trained-agents/recurrent_sac/_1 and _2: another start mix
    _fake_run(mixed, "recurrent_sac", 1, seed=0, env_kwargs={"reward": "negative_distance"})
    _fake_run(mixed, "recurrent_sac", 2, seed=0, env_kwargs={"reward": "negative_distance",
                                                             "protocol_start_probability": 0.25})
    with pytest.raises(ValueError, match="two configurations of recurrent_sac.*differ in env_kwargs"):
        shipped_agents(mixed, ["recurrent_sac"])

    longer = tmp_path / "longer"  # same config.yml (the zoo writes the YAML's n_timesteps), other -n
    _fake_run(longer, "sac", 1, seed=0, env_kwargs={}, steps=20000)
    _fake_run(longer, "sac", 2, seed=1, env_kwargs={}, steps=60000)
    with pytest.raises(ValueError, match="differ in trained n_timesteps"):
        shipped_agents(longer, ["sac"])

    twice = tmp_path / "twice"
    _fake_run(twice, "sac", 1, seed=0, env_kwargs={})
    _fake_run(twice, "sac", 2, seed=0, env_kwargs={})
    with pytest.raises(ValueError, match="share a training seed"):
        shipped_agents(twice, ["sac"])


# ------------------------------------------------------------------------------------------ kills and leftovers


def _tiny_stage(root: Path, steps: int = 120, **budget_changes):
    import dataclasses

    from slgail_paper.reproduce.pipeline import plan

    budget = dataclasses.replace(BUDGETS["smoke"], timesteps={a: steps for a in ALGORITHMS}, eval_freq=-1,
                                 params=("learning_starts:50", "buffer_size:500", "batch_size:16",
                                         "policy_kwargs:dict(net_arch=[8])"), **budget_changes)
    (stage,) = plan(root, budget, [0], algorithms=["sac"])
    return stage


def test_a_kill_during_the_final_save_leaves_the_stage_to_do(tmp_path: Path) -> None:
    """Killed right after the final save renamed each of its files into place: only once the last one (the
    model zip) is there is the stage done; before, a zip written first made a stage without statistics 'done'."""
    from fault_injection import DRIVER, KILLED_STATUS
    from sb3_slgail.runs import final_files, run_complete

    points = {"vecnormalize": "vecnormalize.pkl", "model": f"{ENV_ID}.zip"}
    stages, processes = {}, {}
    for name, suffix in points.items():
        stage = stages[name] = _tiny_stage(tmp_path / name)
        command = [*stage.command[:2], DRIVER, *stage.command[3:]]
        processes[name] = subprocess.Popen(command, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                           text=True, env={**os.environ, "OMP_NUM_THREADS": "1",
                                                           "FAULT_EXIT_AFTER_REPLACE_OF": suffix})
    for name, process in processes.items():
        _, err = process.communicate(timeout=300)
        assert process.returncode == KILLED_STATUS, err[-3000:]
    folder = stages["vecnormalize"].work_folder
    assert (folder / ENV_ID / "vecnormalize.pkl").is_file() and not (folder / f"{ENV_ID}.zip").exists()
    assert not stages["vecnormalize"].done() and not run_complete(folder, ENV_ID)
    with pytest.raises(BadFileError, match=f"model file {re.escape(str(folder / ENV_ID))}.zip does not exist"):
        load_agent(f"sac:{folder}")
    done = stages["model"].work_folder
    assert stages["model"].done() and [p.name for p in final_files(done, ENV_ID)] == ["vecnormalize.pkl", f"{ENV_ID}.zip"]
    # At no kill point does the model load without the statistics it was trained with.
    assert load_agent(f"sac:{done}").vec_normalize_path == done / ENV_ID / "vecnormalize.pkl"


def _children(pid: int) -> list[int]:
    path = Path(f"/proc/{pid}/task/{pid}/children")
    return [int(child) for child in path.read_text().split()] if path.exists() else []


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state not in ("Z", "X")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the parent-death signal is Linux's")
def test_a_killed_pipeline_takes_its_training_with_it(tmp_path: Path) -> None:
    import signal
    import time

    # The default budget's SAC takes many minutes: a training alive 10 s after the kill outlived the pipeline.
    pipeline = subprocess.Popen([sys.executable, "-m", "slgail_paper.reproduce", "--train", "--budget", "default",
                                 "--algorithms", "sac", "--jobs", "1", "--no-rerun", "--output", str(tmp_path / "out")],
                                cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                env={**os.environ, "OMP_NUM_THREADS": "1"})
    children: list[int] = []
    try:
        deadline = time.monotonic() + 120
        while not children:
            assert pipeline.poll() is None and time.monotonic() < deadline, "the pipeline started no training"
            children = _children(pipeline.pid)
            time.sleep(0.05)
        pipeline.send_signal(signal.SIGKILL)
        pipeline.wait()
        deadline = time.monotonic() + 10
        while any(_alive(child) for child in children) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not any(_alive(child) for child in children), f"training {children} outlived the pipeline"
    finally:
        for child in children:
            if _alive(child):
                os.kill(child, signal.SIGKILL)
        if pipeline.poll() is None:
            pipeline.kill()


def test_a_restarted_pipeline_refuses_to_race_a_stage_still_running(tmp_path: Path) -> None:
    import time

    from slgail_paper.reproduce.pipeline import StageError, run_stages

    stage = _tiny_stage(tmp_path)
    stage.work_folder.mkdir(parents=True)
    (stage.work_folder / "0.monitor.csv").write_text("written by the training still running\n")
    lock = tmp_path / "logs" / "sac_seed0.lock"
    lock.parent.mkdir(parents=True)
    holder = subprocess.Popen([sys.executable, "-c", (
        "import fcntl, os, sys, time\n"
        f"f = open({str(lock)!r}, 'a+'); fcntl.flock(f, fcntl.LOCK_EX)\n"
        "f.truncate(0); f.write(str(os.getpid())); f.flush(); time.sleep(120)")])
    try:
        deadline = time.monotonic() + 30
        while not (lock.exists() and lock.read_text().strip() == str(holder.pid)):
            assert time.monotonic() < deadline
            time.sleep(0.05)
        with pytest.raises(StageError, match=f"^stage sac/seed0 cannot start: process {holder.pid} still runs it"):
            run_stages([stage], tmp_path, jobs=1, echo=lambda _: None)
        assert (stage.work_folder / "0.monitor.csv").is_file()  # the folder was left alone
    finally:
        holder.kill()
        holder.wait()


def test_a_restarted_stage_cleans_what_a_killed_save_left(tmp_path: Path) -> None:
    stage = _tiny_stage(tmp_path)
    folder = stage.work_folder
    (folder / ENV_ID).mkdir(parents=True)
    (folder / ENV_ID / "config.yml").write_text("normalize: true\n")
    dead = subprocess.Popen(["true"])
    dead.wait()
    kept = ["rl_model_100_steps.zip", "rl_model_replay_buffer_100_steps.pkl", "rl_model_vecnormalize_100_steps.pkl"]
    left = [f".rl_model_replay_buffer_200_steps.pkl.{dead.pid}.tmp", "rl_model_vecnormalize_200_steps.pkl",
            f"{ENV_ID}/.vecnormalize.pkl.{dead.pid}.tmp"]
    for name in kept + left:
        (folder / name).write_bytes(b"")
    command = stage.resume_command()
    aside = folder.with_name(f"{folder.name}.interrupted1")
    assert command[-2:] == ["-i", str(aside / "rl_model_100_steps.zip")]
    remaining = sorted(str(p.relative_to(aside)) for p in aside.rglob("*") if p.is_file())
    assert remaining == sorted([*kept, f"{ENV_ID}/config.yml"]), remaining
    assert sorted(p.name for p in stage.cleaned) == sorted(Path(name).name for name in left)


def test_leftovers_of_a_live_process_are_left_alone(tmp_path: Path) -> None:
    from sb3_slgail.runs import leftovers

    (tmp_path / "rl_model_vecnormalize_200_steps.pkl").write_bytes(b"")
    (tmp_path / f".rl_model_200_steps.zip.{os.getpid()}.tmp").write_bytes(b"")  # a save in progress
    assert leftovers(tmp_path) == []
    (tmp_path / f".rl_model_200_steps.zip.{os.getpid()}.tmp").unlink()
    assert leftovers(tmp_path) == [tmp_path / "rl_model_vecnormalize_200_steps.pkl"]


def test_a_failed_stage_is_one_line_with_the_trainings_own_error(tmp_path: Path) -> None:
    from slgail_paper.reproduce.pipeline import StageError, run_stages

    stage = _tiny_stage(tmp_path, env_kwargs=("bogus:1",))
    with pytest.raises(StageError) as info:
        run_stages([stage], tmp_path, jobs=1, echo=lambda _: None)
    message = str(info.value)
    assert "\n" not in message and message.startswith("stage sac/seed0 failed (exit code 1): error: cannot make "
                                                      f"{ENV_ID} with env_kwargs"), message
    assert message.endswith(f"(its log: {tmp_path / 'logs' / 'sac_seed0.log'})")
    assert not list((tmp_path / "runs").rglob(f"{ENV_ID}_*"))  # no run folder left by the failed training


def test_the_report_records_the_checkout_as_it_was_when_the_run_started(monkeypatch, tmp_path: Path) -> None:
    """Edits made while a run evaluates (or trains) are not what made its numbers: the report keeps the start state."""
    from slgail_paper.reproduce import cli

    states = iter([{"commit": "a" * 40, "dirty": False}])
    monkeypatch.setattr(cli, "git_state", lambda: next(states, {"commit": "b" * 40, "dirty": True}))
    from types import SimpleNamespace

    monkeypatch.setattr(cli, "shipped_agents", lambda folder, algorithms: [SimpleNamespace(seed=0)])

    def evaluate(agents, eval_seeds, echo):
        cli.git_state()  # the tree changes during the run
        return "the evaluation"

    recorded = {}

    def write_report(out, evaluation, agents, **kwargs):
        recorded.update(kwargs)
        return {"verdicts": {}}

    monkeypatch.setattr(cli, "evaluate_agents", evaluate)
    monkeypatch.setattr(cli, "write_report", write_report)
    cli.run(["--agents", str(tmp_path), "--output", str(tmp_path / "out"), "--no-rerun", "--no-suite"])
    assert recorded["git"] == {"commit": "a" * 40, "dirty": False}
