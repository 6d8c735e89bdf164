"""The one training path for ablations: zoo-config variants (``slgail_paper.sweep``, ``benchmarks/recipe.py``)
trained by ``train.py``, scored by :class:`slgail_paper.protocol_callback.ProtocolEvalCallback`."""

from __future__ import annotations

import copy
import importlib
import json
import shutil
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

from sb3_slgail.registry import algorithm_class
from sb3_slgail.runs import differing_keys
from sb3_slgail.zoo import ZOO_KEYS, constructor_arguments
from slgail_paper import sweep
from slgail_paper.agents import load_agent
from slgail_paper.protocol_callback import CURVE_FILE, ProtocolEvalCallback, join_curves, read_curve

from benchmark_scripts import load_benchmark

ROOT = Path(__file__).resolve().parent.parent
VARIANTS = sweep.load_variants(ROOT / "benchmarks" / "recipe_variants.yml")
GENERAL_VARIANTS = sweep.load_variants(ROOT / "benchmarks" / "general_variants.yml")
TINY = ["learning_starts:100", "buffer_size:10000"]


@pytest.fixture(scope="module")
def recipe():
    return load_benchmark("recipe.py", "recipe_sweep")


# ------------------------------------------------------------------------------------------------ variants

def test_a_variant_changes_keys_and_merges_env_kwargs_and_the_wrapper_options():
    entry = {"gamma": 0.98, "env_kwargs": {"reward": "exp", "max_episode_steps": 500},
             "env_wrapper": [{sweep.TRAINING_STARTS: {"initial_noise": 0.05, "start_near_reference": True}}]}
    out = sweep.apply_variant(entry, {"gamma": 0.9, "env_kwargs": {"reward": "negative_distance", "max_episode_steps": None},
                                      "training_starts": {"initial_noise": None, "protocol_start_probability": 0.25}})
    assert out["gamma"] == 0.9
    assert out["env_kwargs"] == {"reward": "negative_distance"}
    assert out["env_wrapper"] == [{sweep.TRAINING_STARTS: {"start_near_reference": True, "protocol_start_probability": 0.25}}]
    assert entry["env_kwargs"]["max_episode_steps"] == 500  # the base entry is not modified
    assert "env_wrapper" not in sweep.apply_variant(entry, {"training_starts": None})
    added = sweep.apply_variant({"gamma": 0.9}, {"training_starts": {"initial_noise": 0.1}, "gamma": None})
    assert added == {"env_wrapper": [{sweep.TRAINING_STARTS: {"initial_noise": 0.1}}]}


def test_the_empty_variant_is_the_packaged_config_plus_the_curve():
    entry = sweep.variant_config("sac", "vecnorm_exp_short", VARIANTS, eval_freq=5000)
    packaged = sweep.zoo_entry("sac")
    assert {k: v for k, v in entry.items() if k != "callback"} == {k: v for k, v in packaged.items() if k != "callback"}
    assert entry["callback"][-1] == {"slgail_paper.protocol_callback.ProtocolEvalCallback": {"eval_freq": 5000}}
    assert entry["callback"][:-1] == packaged["callback"]  # DivergenceCallback kept


def test_a_variant_trained_from_another_start_is_scored_from_it():
    entry = sweep.variant_config("sac", "vecnorm_negdist_short_pstart_flip3", VARIANTS, eval_freq=1000)
    assert entry["callback"][-1]["slgail_paper.protocol_callback.ProtocolEvalCallback"]["initial_theta"] == [0.3, 0.3, -0.8]


@pytest.mark.parametrize("file,algo,variant", [(name, a, v) for name, variants in (("recipe", VARIANTS), ("general", GENERAL_VARIANTS))
                                                for a, entries in variants.items() for v in entries])
def test_every_variant_is_a_config_the_zoo_and_the_env_accept(file, algo, variant):
    entry = sweep.variant_config(algo, variant, VARIANTS if file == "recipe" else GENERAL_VARIANTS, eval_freq=1000)
    unknown = set(entry) - constructor_arguments(algorithm_class(algo)) - ZOO_KEYS
    assert not unknown, f"{algo}/{variant}: keys the zoo would refuse: {unknown}"
    env = gym.make("PhantomOmniTracking-v0", **(entry.get("env_kwargs") or {}))
    for wrapper in entry.get("env_wrapper") or []:
        (name, options), = (wrapper.items() if isinstance(wrapper, dict) else [(wrapper, {})])
        module, cls = name.rsplit(".", 1)
        env = getattr(importlib.import_module(module), cls)(env, **(options or {}))
    env.reset(seed=0)
    env.step(env.action_space.sample())
    env.close()


def test_a_variant_can_start_from_another_packaged_config_folder():
    entry = sweep.variant_config("sac", "exp", GENERAL_VARIANTS, eval_freq=1000)
    assert entry["env_kwargs"]["reward"] == "exp"
    assert list(entry["env_wrapper"][0]) == ["phantom_omni.wrappers.RandomTasks"]
    with pytest.raises(ValueError, match="no packaged zoo config"):
        sweep.zoo_entry("sac", base="no_such_folder")


def test_a_variant_can_start_from_another_algorithms_packaged_config():
    """``config: sac`` trains CAPSSAC on the general SAC's file, with the variant's CAPS weights on top."""
    entry = sweep.variant_config("caps_sac", "exp_caps1", GENERAL_VARIANTS, eval_freq=1000)
    general_sac = sweep.zoo_entry("sac", base="general")
    assert "config" not in entry and "base" not in entry
    assert {key: entry[key] for key in general_sac if key != "callback"} == {k: v for k, v in general_sac.items() if k != "callback"}
    assert (entry["temporal_smoothness"], entry["spatial_smoothness"], entry["smoothness_noise_std"]) == (1.0, 1.0, 0.05)
    with pytest.raises(ValueError, match="no packaged zoo config for 'caps_sac'"):
        sweep.variant_config("caps_sac", "plain", {"caps_sac": {"plain": {"base": "general"}}}, eval_freq=1000)


@pytest.mark.parametrize("algo,variant", [(a, v) for a in ("sac", "caps_sac", "recurrent_sac") for v in GENERAL_VARIANTS[a]])
def test_the_general_variants_train_with_the_reward_they_are_named_after(algo, variant):
    reward = {"exp": "exp", "negdist": "negative_distance", "neglog": "negative_log"}[variant.split("_")[0]]
    assert sweep.variant_config(algo, variant, GENERAL_VARIANTS, eval_freq=1000)["env_kwargs"]["reward"] == reward


GENERAL_RECORDS = sorted((ROOT / "benchmarks" / "results" / "general" / "sweep").glob("*__seed*.json"))


@pytest.mark.parametrize("record_path", GENERAL_RECORDS, ids=lambda path: path.stem)
def test_the_committed_general_records_still_resolve_from_their_variants(record_path):
    """A change of a packaged general config must leave every variant with a record training what it trained
    (the variants spell out what they change), or resuming the run would be refused and the record mislead."""
    record = json.loads(record_path.read_text())
    algo = max((a for a in GENERAL_VARIANTS if record["algo"] == a or record["algo"].startswith(a + "_")), key=len)
    eval_freq = next(entry["slgail_paper.protocol_callback.ProtocolEvalCallback"]["eval_freq"]
                     for entry in record["settings"]["zoo_config"]["callback"] if isinstance(entry, dict)
                     and "slgail_paper.protocol_callback.ProtocolEvalCallback" in entry)
    run = sweep.SweepRun(algo, record["config"], record["seed"], Path("logs"))
    _, settings = sweep.sweep_settings(run, GENERAL_VARIANTS, eval_freq, record["demonstrations"])
    assert differing_keys(record["settings"]["zoo_config"], settings["zoo_config"]) == []


def test_bad_variants_are_named(tmp_path, recipe, capsys):
    with pytest.raises(ValueError, match="'nope'.*known"):
        sweep.variant_config("sac", "nope", VARIANTS, 1000)
    with pytest.raises(ValueError, match="algorithm 'ppo'"):
        sweep.variant_config("ppo", "x", VARIANTS, 1000)
    bad = tmp_path / "v.yml"
    bad.write_text("sac: [1, 2]\n")
    with pytest.raises(ValueError, match="must map each variant"):
        sweep.load_variants(bad)
    bad.write_text("sac: {a: 1\n")
    with pytest.raises(ValueError, match="not valid YAML"):
        sweep.load_variants(bad)
    with pytest.raises(SystemExit, match="no_such_variant"):
        recipe.main(["run", "--variants", "no_such_variant"])
    with pytest.raises(SystemExit, match="--tag"):
        recipe.main(["run", "--variants", "vecnorm_exp_short", "--params", "gamma:0.9"])
    with pytest.raises(SystemExit, match="--demonstrations"):
        recipe.main(["run", "--algo", "slgail", "--variants", "vecnorm_negdist_short", "--logs", str(tmp_path)])


def test_config_prints_the_zoo_config_a_variant_trains_with(recipe, capsys):
    recipe.main(["config", "recurrent_sac", "vecnorm_exp_short"])
    printed = yaml.safe_load(capsys.readouterr().out)["PhantomOmniTracking-v0"]
    assert printed["env_kwargs"]["reward"] == "exp" and printed["policy"] == "MlpLstmPolicy"
    assert "protocol_start_probability" not in printed["env_wrapper"][0][sweep.TRAINING_STARTS]


# ------------------------------------------------------------------------------------------------ the callback

def test_the_callback_scores_the_policy_on_its_schedule_and_after_the_last_update(tmp_path):
    from stable_baselines3 import SAC

    model = SAC("MlpPolicy", gym.make("PhantomOmniTracking-v0", max_episode_steps=100), learning_starts=50,
                buffer_size=1000, batch_size=16, seed=0)
    callback = ProtocolEvalCallback(eval_freq=60, log_path=str(tmp_path), final_seeds=(0, 1), verbose=0)
    model.learn(150, callback=callback)
    record = read_curve(tmp_path)
    assert [p["step"] for p in record["curve"]] == [60, 120, 150]
    assert record["complete"] and record["start_step"] == 0
    assert set(record["final"]) == {"DFENV", "DENV"} and record["final"]["DENV"]["seeds"] == [0, 1]
    point = record["curve"][-1]
    assert np.allclose(point["aae"], record["final"]["DFENV"]["aae"]["per_seed"][0])  # the final model, same start
    assert record["env_kwargs"] == {}  # the training env's gym.make arguments
    assert all(len(p["aae"]) == 3 and p["aae"][0] > 0 for p in record["curve"])


@pytest.mark.parametrize("kwargs,match", [({"eval_freq": 0}, "eval_freq"), ({"eval_freq": 1.5}, "eval_freq"),
                                          ({"final_environments": ["XENV"]}, "XENV"), ({"seeds": []}, "seed")])
def test_the_callback_refuses_bad_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ProtocolEvalCallback(**kwargs)


def test_curves_of_a_resumed_run_join_at_the_resume_step():
    def point(step, wall):
        return {"step": step, "wall_time": wall, "aae": [step, 0, 0], "return": -step}

    first = {"start_step": 0, "curve": [point(100, 10.0), point(200, 20.0), point(300, 30.0)], "final": None,
             "complete": False, "eval_freq": 100}
    # resumed from the 200 checkpoint: the first folder's 300 is replaced, wall time continues from 20 s
    second = {"start_step": 200, "curve": [point(300, 5.0), point(400, 9.0)], "final": {"DFENV": {}},
              "complete": True, "eval_freq": 100}
    joined = join_curves([first, second])
    assert [p["step"] for p in joined["curve"]] == [100, 200, 300, 400]
    assert [p["wall_time"] for p in joined["curve"]] == [10.0, 20.0, 25.0, 29.0]
    assert joined["start_step"] == 0 and joined["resumed_at"] == [200] and joined["complete"]
    assert joined["final"] == {"DFENV": {}} and joined["eval_freq"] == 100
    assert join_curves([first])["curve"] == first["curve"] and not join_curves([first])["complete"]
    with pytest.raises(ValueError, match="no protocol curves"):
        join_curves([])


def test_a_corrupt_or_missing_curve_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match=CURVE_FILE):
        read_curve(tmp_path)
    (tmp_path / CURVE_FILE).write_text("{not json")
    with pytest.raises(ValueError, match="invalid JSON"):
        read_curve(tmp_path)
    (tmp_path / CURVE_FILE).write_text("[1, 2]")
    with pytest.raises(ValueError, match="no 'curve'"):
        read_curve(tmp_path)


# ------------------------------------------------------------------------------------------------ end to end

def test_a_sweep_trains_through_the_zoo_resumes_and_exports(recipe, tmp_path):
    """Two budgets in a row: the second resumes the first run's last checkpoint (a new zoo run folder) and the
    record joins both curves; the finished agent exports into the zoo layout and loads."""
    logs, results = tmp_path / "logs", tmp_path / "results"
    common = ["--results", str(results), "run", "--algo", "sac", "--variants", "vecnorm_exp_short", "--seeds", "0",
              "--eval-every", "300", "--params", *TINY, "--tag", "_t", "--logs", str(logs)]
    recipe.main([*common[:2], *common[2:], "--steps", "600"])
    run = sweep.SweepRun("sac", "vecnorm_exp_short", 0, logs, tag="_t")
    (first,) = run.run_folders()
    assert (first / CURVE_FILE).is_file()  # the zoo gave the callback its run folder
    recipe.main([*common, "--steps", "900"])
    record = json.loads((results / "sac_t__vecnorm_exp_short__seed0.json").read_text())
    assert [p["step"] for p in record["curve"]] == [300, 600, 900]
    assert record["resumed_at"] == [600] and record["complete"] and len(run.run_folders()) == 2
    walls = [p["wall_time"] for p in record["curve"]]
    assert walls == sorted(walls)
    assert record["settings"]["params"] == TINY and "-n 900" in record["command"]
    assert "| sac_t | vecnorm_exp_short | 900 | 1 |" in (results / "summary.md").read_text()
    # Finished: a third call trains nothing.
    recipe.main([*common, "--steps", "900"])
    assert len(run.run_folders()) == 2

    recipe.main(["--results", str(results), "export", "--algo", "sac", "--variants", "vecnorm_exp_short", "--seeds", "0",
                 "--steps", "900", "--tag", "_t", "--logs", str(logs), "--to", str(tmp_path / "agents")])
    exported = tmp_path / "agents" / "sac" / "PhantomOmniTracking-v0_1"
    assert (exported / "PhantomOmniTracking-v0" / "vecnormalize.pkl").is_file() and (exported / CURVE_FILE).is_file()
    assert not list(exported.glob("rl_model_*"))
    told = (exported / "command.txt").read_text()
    assert "python train.py --algo sac" in told and f"copied from LOGS/{run.run_folders()[-1].relative_to(logs)}" in told
    assert "demonstrations (" not in told  # this run learnt from none
    exported_curve = read_curve(exported)  # the whole run's, not only its last folder's
    assert [p["step"] for p in exported_curve["curve"]] == [300, 600, 900]
    assert exported_curve["start_step"] == 0 and exported_curve["resumed_at"] == [600] and exported_curve["complete"]
    assert exported_curve["curve"] == record["curve"]
    agent = load_agent(f"sac:{exported}")
    assert agent.vec_normalize_path == exported / "PhantomOmniTracking-v0" / "vecnormalize.pkl"
    with pytest.raises(SystemExit, match="exists"):
        recipe.main(["--results", str(results), "export", "--algo", "sac", "--variants", "vecnorm_exp_short", "--seeds",
                     "0", "--steps", "900", "--tag", "_t", "--logs", str(logs), "--to", str(tmp_path / "agents")])

    # A checkpoint instead of the final model (e.g. the final one lost): the resumed folder is not this agent's.
    export_args = ["--results", str(results), "export", "--algo", "sac", "--variants", "vecnorm_exp_short", "--seeds", "0",
                   "--steps", "900", "--tag", "_t", "--logs", str(logs), "--to", str(tmp_path / "at600")]
    recipe.main([*export_args, "--checkpoint", "600"])
    at600 = tmp_path / "at600" / "sac" / "PhantomOmniTracking-v0_1"
    assert (at600 / "PhantomOmniTracking-v0.zip").read_bytes() == (first / "rl_model_600_steps.zip").read_bytes()
    assert ((at600 / "PhantomOmniTracking-v0" / "vecnormalize.pkl").read_bytes()
            == (first / "rl_model_vecnormalize_600_steps.pkl").read_bytes())
    assert (at600 / "PhantomOmniTracking-v0" / "config.yml").is_file() and not list(at600.glob("rl_model_*"))
    curve600 = read_curve(at600)
    assert [p["step"] for p in curve600["curve"]] == [300, 600] and curve600["curve"] == record["curve"][:2]
    assert not curve600["complete"] and curve600["exported_checkpoint"] == 600 and curve600["final"] is None
    assert "the checkpoint at 600 steps (not the final model)" in (at600 / "command.txt").read_text()
    assert load_agent(f"sac:{at600}").vec_normalize_path == at600 / "PhantomOmniTracking-v0" / "vecnormalize.pkl"
    with pytest.raises(SystemExit, match="no checkpoint rl_model_450_steps.zip"):
        recipe.main([*export_args[:-1], str(tmp_path / "at450"), "--checkpoint", "450"])
    assert not (tmp_path / "at450").exists()


def test_an_exported_agent_says_how_its_demonstrations_were_recorded(tmp_path):
    """``command.txt`` of an agent that learnt from demonstrations carries the command their metadata recorded, or
    says that the set does not record one, or that its metadata is unreadable; the export goes through either way."""
    from imitation.data.types import Trajectory

    from sb3_slgail.demonstrations import META_FILE, save_demonstrations

    one = [Trajectory(obs=np.zeros((3, 2)), acts=np.zeros((2, 1)), infos=None, terminal=True)]
    made = save_demonstrations(one, tmp_path / "made", provenance={"command": "python -m record --episodes 300"})
    assert sweep._demonstrations_line(str(made)) == f"demonstrations ({made}): python -m record --episodes 300"
    bare = save_demonstrations(one, tmp_path / "bare")
    assert "does not record the command" in sweep._demonstrations_line(str(bare))
    (bare / META_FILE).write_text("{not json")
    assert "metadata is unreadable" in sweep._demonstrations_line(str(bare))


def test_a_snapshot_without_replay_buffer_resumes_the_run_elsewhere(recipe, tmp_path):
    """``snapshot`` copies the newest checkpoint (model, VecNormalize) and the run's curves, not its replay buffer;
    copied into empty logs, the same ``run`` command resumes from it; a newer snapshot replaces the older
    checkpoint; a snapshot newer than the run is never overwritten."""
    logs, results, snap = tmp_path / "logs", tmp_path / "results", tmp_path / "snapshot"
    common = ["--results", str(results), "run", "--algo", "sac", "--variants", "vecnorm_exp_short", "--seeds", "0",
              "--eval-every", "300", "--params", *TINY, "--tag", "_t"]
    take = ["--results", str(results), "snapshot", "--algo", "sac", "--variants", "vecnorm_exp_short", "--seeds", "0",
            "--tag", "_t", "--to", str(snap)]
    recipe.main([*common, "--steps", "600", "--logs", str(logs)])
    recipe.main([*take, "--logs", str(logs)])
    run = sweep.SweepRun("sac", "vecnorm_exp_short", 0, logs, tag="_t")
    (first,) = run.run_folders()
    assert (first / "rl_model_replay_buffer_600_steps.pkl").is_file()
    kept = snap / run.name / "sac" / first.name
    assert sorted(p.name for p in kept.glob("rl_model_*")) == ["rl_model_600_steps.zip", "rl_model_vecnormalize_600_steps.pkl"]
    assert (kept / CURVE_FILE).is_file() and (kept / "0.monitor.csv").is_file()
    assert (kept / run.env_id / "config.yml").is_file() and (snap / run.name / "zoo_config.yml").is_file()

    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    shutil.copytree(snap / run.name, elsewhere / run.name)
    recipe.main([*common, "--steps", "900", "--logs", str(elsewhere)])
    record = json.loads((results / "sac_t__vecnorm_exp_short__seed0.json").read_text())
    assert [p["step"] for p in record["curve"]] == [300, 600, 900] and record["resumed_at"] == [600] and record["complete"]

    moved = sweep.SweepRun("sac", "vecnorm_exp_short", 0, elsewhere, tag="_t")
    assert sweep.snapshot(moved, snap).num_timesteps == 900
    assert sweep.snapshot(moved, snap) is None  # already held
    held = sorted(p.relative_to(snap / run.name).as_posix() for p in (snap / run.name).rglob("rl_model_*"))
    second = moved.run_folders()[-1].name
    assert held == [f"sac/{second}/rl_model_900_steps.zip", f"sac/{second}/rl_model_vecnormalize_900_steps.pkl"]
    assert (snap / run.name / "sac" / first.name / CURVE_FILE).is_file()  # every folder's curve stays
    with pytest.raises(SystemExit, match="holds step 900, newer than the run's newest checkpoint .step 600."):
        recipe.main([*take, "--logs", str(logs)])
    assert (snap / run.name / "sac" / second / "rl_model_900_steps.zip").is_file()
    with pytest.raises(SystemExit, match="no checkpoint under"):
        recipe.main([*take, "--logs", str(tmp_path / "empty")])


def test_a_run_is_not_resumed_under_a_changed_variant(recipe, tmp_path):
    """A run folder holds training under the zoo config it was started with; when the variant has changed since,
    the sweep stops before training anything and names the keys, instead of joining two configurations."""
    logs, results = tmp_path / "logs", tmp_path / "results"
    run = sweep.SweepRun("sac", "vecnorm_exp_short", 0, logs)
    _, settings = sweep.sweep_settings(run, VARIANTS, eval_every=300)
    run.folder.mkdir(parents=True)
    run.config_path.write_text(yaml.safe_dump({run.env_id: settings["zoo_config"]}, sort_keys=False))
    (run.folder / "sac" / f"{run.env_id}_1").mkdir(parents=True)  # trained before
    sweep.check_same_config(run, settings["zoo_config"])  # same variant: goes on

    changed = copy.deepcopy(VARIANTS)
    changed["sac"]["vecnorm_exp_short"] = {"gamma": 0.9, "env_kwargs": {"reward": "reciprocal"}}
    with pytest.raises(ValueError, match=r"sac__vecnorm_exp_short__seed0.*differs: env_kwargs\.reward, gamma"):
        sweep.run_sweep([run], changed, steps=600, eval_every=300, results=results)
    assert not (run.folder / "train.log").exists() and not results.exists()  # nothing trained, nothing written
    assert yaml.safe_load(run.config_path.read_text())[run.env_id] == settings["zoo_config"]  # its config kept

    variants_file = tmp_path / "variants.yml"
    variants_file.write_text(yaml.safe_dump(changed))
    with pytest.raises(SystemExit, match="Give the changed variant a new name"):
        recipe.main(["--variants-file", str(variants_file), "--results", str(results), "run", "--algo", "sac",
                     "--variants", "vecnorm_exp_short", "--seeds", "0", "--steps", "600", "--logs", str(logs)])
    # Never trained (no zoo run folder yet): a rewritten config is only a new start.
    (run.folder / "sac" / f"{run.env_id}_1").rmdir()
    sweep.check_same_config(run, {"gamma": 0.5})


def test_a_behavior_cloning_warm_start_of_a_non_gail_algorithm_is_given_the_demonstrations(tmp_path):
    """A GAIL model clones its own demonstrations; SAC's or RecurrentSAC's BehaviorCloningCallback gets the sweep's
    --demonstrations in its zoo config (the record says which), and the sweep refuses to start without them."""
    variants = {"recurrent_sac": {"warm": {"callback": [{sweep.BC_CALLBACK: {"epochs": 3}}]},
                                  "bare": {"callback": [sweep.BC_CALLBACK]},
                                  "named": {"callback": [{sweep.BC_CALLBACK: {"demonstrations": "mine"}}]},
                                  "plain": {}}}
    demos = tmp_path / "demos"
    demos.mkdir()

    def bc_kwargs(variant, demonstrations):
        run = sweep.SweepRun("recurrent_sac", variant, 0, tmp_path / "logs")
        _, settings = sweep.sweep_settings(run, variants, 300, demonstrations)
        found = [c[sweep.BC_CALLBACK] for c in settings["zoo_config"]["callback"]
                 if isinstance(c, dict) and sweep.BC_CALLBACK in c]
        assert settings["params"] == []  # nothing on the command line: RecurrentSAC takes no demonstrations
        return found, sweep.needs_demonstrations(run, variants)

    assert bc_kwargs("warm", str(demos)) == ([{"epochs": 3, "demonstrations": str(demos)}], True)
    assert bc_kwargs("bare", str(demos)) == ([{"demonstrations": str(demos)}], True)
    assert bc_kwargs("named", str(demos)) == ([{"demonstrations": "mine"}], False)
    assert bc_kwargs("plain", str(demos)) == ([], False)
    assert bc_kwargs("warm", None) == ([{"epochs": 3}], True)
    with pytest.raises(ValueError, match="behaviour-cloning warm starts need --demonstrations"):
        sweep.run_sweep([sweep.SweepRun("recurrent_sac", "warm", 0, tmp_path / "logs")], variants, steps=600,
                        eval_every=300, results=tmp_path / "results")
    assert not (tmp_path / "logs").exists()


def test_differing_keys_names_nested_keys():
    assert sweep.differing_keys({"a": 1, "b": {"c": 2, "d": 3}}, {"a": 1, "b": {"c": 5}, "e": 0}) == ["b.c", "b.d", "e"]
    assert sweep.differing_keys({"a": [1, 2]}, {"a": [1, 2]}) == []
    assert sweep.differing_keys(None, {"a": 1}) == ["(the whole entry)"]


# ------------------------------------------------------------------------------------------------ report

def _fake_run(algo: str, config: str, seed: int, aae_mm: float) -> dict:
    point = lambda step, mm: {"step": step, "aae": [mm * 1e-3] * 3, "rmse": [2 * mm * 1e-3] * 3,  # noqa: E731
                              "aat": [0.1] * 3, "wall_time": 10.0 * step}
    return {"algo": algo, "config": config, "seed": seed, "complete": True, "budget": 2000,
            "curve": [point(1000, 2 * aae_mm), point(2000, aae_mm)], "final": None}


def test_report_tabulates_every_run_and_draws_one_row_per_family(tmp_path):
    """Medians over seeds in the table and the curves; SAC, RecurrentSAC and GAIL runs each get a row of panels."""
    from PIL import Image

    runs = [("sac", "vecnorm_exp_short", 0, 3.0), ("sac", "vecnorm_exp_short", 1, 5.0), ("sac", "vecnorm_exp_short", 2, 4.0),
            ("recurrent_sac", "vecnorm_negdist_short", 0, 6.0), ("slgail_rsac_gp10", "vecnorm_negdist_short", 0, 7.0)]
    for algo, config, seed, mm in runs:
        (tmp_path / f"{algo}__{config}__seed{seed}.json").write_text(json.dumps(_fake_run(algo, config, seed, mm)))
    summary = sweep.report(tmp_path)
    assert "| sac | vecnorm_exp_short | 2000 | 3 | 4.0 | 4.0 | 4.0 | 8.0 |" in summary
    assert "| slgail_rsac_gp10 | vecnorm_negdist_short | 2000 | 1 | 7.0 |" in summary
    width, height = Image.open(tmp_path / "curves.png").size
    assert height > 0.4 * width  # three rows of panels, not one


def test_summary_uses_the_final_models_evaluation(tmp_path):
    run = _fake_run("sac", "vecnorm_exp_short", 0, 3.0)
    run["final"] = {"DFENV": {k: {"mean": [v] * 3} for k, v in (("aae", 2.5e-3), ("rmse", 6e-3), ("aat", 0.2))},
                    "DENV": {"aae": {"mean": [9e-3] * 3}}}
    (tmp_path / "sac__vecnorm_exp_short__seed0.json").write_text(json.dumps(run))
    assert "| sac | vecnorm_exp_short | 2000 | 1 | 2.5 | 2.5 | 2.5 | 6.0 | 6.0 | 6.0 | 0.20 |" in sweep.report(tmp_path)


def test_the_committed_recipe_results_stay_readable(tmp_path):
    """Every JSON the old harness wrote is a record the report reads (copied, so the committed summary stays)."""
    committed = sorted((ROOT / "benchmarks" / "results" / "recipe").glob("*__*__seed*.json"))
    assert len(committed) > 30
    for path in committed:
        (tmp_path / path.name).write_text(path.read_text())
    summary = sweep.report(tmp_path)
    assert summary.count("\n| ") - 1 == len({(json.loads(p.read_text())["algo"], json.loads(p.read_text())["config"])
                                             for p in committed})


def _curve_folder(folder: Path, start: int, steps: list[int], complete: bool) -> None:
    folder.mkdir(parents=True)
    point = lambda s: {"step": s, "wall_time": s / 100, "aae": [1e-3] * 3, "rmse": [2e-3] * 3, "aat": [0.1] * 3,  # noqa: E731
                       "return": -1.0}
    (folder / CURVE_FILE).write_text(json.dumps({"start_step": start, "curve": [point(s) for s in steps],
                                                 "final": None, "complete": complete}))


def test_collect_joins_the_curves_of_a_run_still_going_or_killed(recipe, tmp_path):
    """A resumed folder's points replace the older folder's from its start step; wall time runs on; collect writes
    the record of a run that has not finished (the sweep that trained it may have been killed)."""
    logs = tmp_path / "logs"
    run = sweep.SweepRun("sac", "vecnorm_exp_short", 3, logs)
    parent = run.folder / "sac"
    _curve_folder(parent / "PhantomOmniTracking-v0_1", 0, [100, 200, 300], complete=False)  # killed after 300
    _curve_folder(parent / "PhantomOmniTracking-v0_2", 200, [300, 400], complete=False)  # resumed from 200
    recipe.main(["--results", str(tmp_path / "results"), "collect", "--variants", "vecnorm_exp_short", "--seeds", "3",
                 "--steps", "1000", "--logs", str(logs)])
    record = json.loads((tmp_path / "results" / "sac__vecnorm_exp_short__seed3.json").read_text())
    assert [p["step"] for p in record["curve"]] == [100, 200, 300, 400]
    assert [p["wall_time"] for p in record["curve"]] == [1.0, 2.0, 5.0, 6.0]  # 2 s to the resume point, then its own
    assert record["resumed_at"] == [200] and not record["complete"]
    assert "| sac | vecnorm_exp_short | 400 | 1 (0 complete) |" in (tmp_path / "results" / "summary.md").read_text()


@pytest.mark.parametrize("variant", list(GENERAL_VARIANTS["sac"]))
def test_general_sac_variants_keep_the_divergence_guard(variant):
    """A variant's ``callback`` list replaces the base config's: SAC's must still hold its DivergenceCallback."""
    names = [c if isinstance(c, str) else next(iter(c))
             for c in sweep.variant_config("sac", variant, GENERAL_VARIANTS, eval_freq=1000)["callback"]]
    assert names[0] == "sb3_slgail.callbacks.DivergenceCallback" and names[-1].endswith("ProtocolEvalCallback")


def test_the_packaged_general_sac_gail_is_the_variant_it_was_measured_as():
    """zoo_configs/general/sac_gail.yml trains what sac_gail/negdist_awac10_ent0_trunkfrozen_warm_frozen_ls1k_exp50
    trained (the shipped agents' runs, `-n 60000`), and the from-scratch variants keep the recipe they were measured
    with."""
    packaged = sweep.zoo_entry("sac_gail", base="general")
    variant = sweep.variant_config("sac_gail", "negdist_awac10_ent0_trunkfrozen_warm_frozen_ls1k_exp50", GENERAL_VARIANTS,
                                   eval_freq=1000)
    assert variant["callback"][-1] == {"slgail_paper.protocol_callback.ProtocolEvalCallback": {"eval_freq": 1000}}
    variant["callback"] = variant["callback"][:-1]
    # the variant sets env_reward_weight 0 explicitly (it derives from the hybrid one); the packaged config omits it
    assert variant.pop("env_reward_weight") == 0.0 and "env_reward_weight" not in packaged
    assert differing_keys(packaged, variant) == ["n_timesteps"]
    assert (packaged["n_timesteps"], variant["n_timesteps"]) == (6e4, 1e6)
    assert packaged["callback"][-1] == {"sb3_slgail.callbacks.FreezeParametersCallback": {"modules": ["actor.latent_pi"]}}
    hybrid = sweep.variant_config("sac_gail", "exp_hybrid_awac1_warm_frozen_ls1k_exp50", GENERAL_VARIANTS, eval_freq=1000)
    assert (hybrid["env_reward_weight"], hybrid["ent_coef"], hybrid["advantage_temperature"]) == (1.0, "auto", 1.0)
    scratch = sweep.variant_config("sac_gail", "negdist", GENERAL_VARIANTS, eval_freq=1000)
    assert scratch["env_kwargs"]["reward"] == "negative_distance" and scratch["learning_starts"] == 5000
    assert not {"actor_update", "expert_batch_fraction", "critic_warmup_steps", "env_reward_weight"} & set(scratch)
    assert scratch["callback"] == [{"slgail_paper.protocol_callback.ProtocolEvalCallback": {"eval_freq": 1000}}]


def test_the_packaged_general_slgail_is_the_variant_it_was_measured_as():
    """zoo_configs/general/slgail.yml trains what slgail/negdist_qflr_awac10_ent0_lstmfrozen_warm_frozen_ls1k_exp50
    trained (the shipped agents' runs, `-n 60000`), and the from-scratch variants keep the recipe they were
    measured with."""
    packaged = sweep.zoo_entry("slgail", base="general")
    variant = sweep.variant_config("slgail", "negdist_qflr_awac10_ent0_lstmfrozen_warm_frozen_ls1k_exp50",
                                   GENERAL_VARIANTS, eval_freq=1000)
    assert variant["callback"][-1] == {"slgail_paper.protocol_callback.ProtocolEvalCallback": {"eval_freq": 1000}}
    variant["callback"] = variant["callback"][:-1]
    assert differing_keys(packaged, variant) == ["n_timesteps"]
    assert (packaged["n_timesteps"], variant["n_timesteps"]) == (6e4, 1e6)
    assert packaged["callback"][-1] == {"sb3_slgail.callbacks.FreezeParametersCallback": {"modules": ["actor.lstm"]}}
    scratch = sweep.variant_config("slgail", "negdist", GENERAL_VARIANTS, eval_freq=1000)
    assert (scratch["learning_starts"], scratch["qf_learning_rate"], scratch["ent_coef"]) == (5000, 3e-3, "auto")
    assert not {"actor_update", "expert_batch_fraction", "critic_warmup_steps", "advantage_temperature"} & set(scratch)
    assert scratch["callback"] == [{"slgail_paper.protocol_callback.ProtocolEvalCallback": {"eval_freq": 1000}}]
