"""The committed shipped reports are what the shipped zips score now.

``benchmarks/results/shipped/results.json`` (written with ``report.md`` by ``python -m slgail_paper.reproduce``)
records every agent's DFENV metrics per evaluation seed; ``benchmarks/results/shipped-general/results.json``
the same for the general agents of ``trained-agents/general/`` (``--agents trained-agents/general``). DFENV is deterministic (deterministic policy,
no disturbance, fixed start), so a fresh DFENV evaluation of each shipped zip on the report's seeds must
give the same numbers: these tests fail when a shipped zip, its ``vecnormalize.pkl`` or
``config.yml``, the env or the evaluation changes without the report being regenerated. The seeds are
evaluated side by side as the report did: a recurrent policy's float32 arithmetic depends on the batch
(one seed alone moves SAC-LSTM's AAT by ~6e-6 N·m). It also depends on the CPU: torch picks other float32
kernels on an AVX-512 machine than on an AVX2 one, and over 3000 closed-loop steps SAC-LSTM's AAT moves
by 4e-5 of its value (7e-6 N·m). So a fresh number must equal the recorded one within 0.1 % (plus 1e-6
for values near zero): far tighter than the report prints (0.1 mm, 0.01 N·m), far looser than the
CPU's rounding, and far from what a changed zip, env or evaluation does to a 3000-step rollout.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from slgail_paper.reproduce.budgets import LABELS
from slgail_paper.reproduce.report import shipped_agents, shown_path

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "benchmarks" / "results" / "shipped" / "results.json"
AGENTS = REPO / "trained-agents"
# report -> the agents folder it was made from
REPORTS = {RESULTS: AGENTS,
           REPO / "benchmarks" / "results" / "shipped-general" / "results.json": AGENTS / "general"}
ENV_ID = "PhantomOmniTracking-v0"
ALGO_OF = {label: algo for algo, label in LABELS.items()}
RELATIVE_TOLERANCE = 1e-3  # of the recorded value: float32 kernels differ between CPUs
ABSOLUTE_TOLERANCE = 1e-6  # m (errors) and N·m (torques), for values near zero

pytestmark = pytest.mark.skipif(not all(path.exists() and agents.is_dir() for path, agents in REPORTS.items()),
                                reason="needs the source checkout (benchmarks/results/shipped*, trained-agents/)")


@pytest.fixture(scope="module", params=list(REPORTS), ids=lambda path: path.parent.name)
def report(request) -> tuple[dict, Path]:
    """A committed report and the agents folder it was made from."""
    return json.loads(request.param.read_text()), REPORTS[request.param]


def test_the_report_was_made_from_a_clean_tree_from_the_shipped_agents(report) -> None:
    report, agents = report
    assert report["mode"] == "shipped agents"
    assert report["git"]["commit"] and report["git"]["dirty"] is False, "regenerate the report from a committed tree"
    shipped: dict[str, list[str]] = {}
    for agent in shipped_agents(agents):
        shipped.setdefault(agent.label, []).append(shown_path(agent.folder))
    reported = {label: sources for label, sources in report["agents"].items() if label != LABELS["computed_torque"]}
    assert reported == shipped, f"{shown_path(agents)} changed since the report was made: regenerate it"
    if agents == AGENTS:
        assert all(len(sources) == 1 for sources in reported.values()), "one shipped agent per algorithm"


@pytest.mark.parametrize("label", [LABELS[a] for a in ("sac", "recurrent_sac", "sac_gail", "slgail", "computed_torque")])
def test_dfenv_numbers_equal_a_fresh_evaluation_of_the_shipped_zip(report, label: str) -> None:
    from slgail_paper.agents import load_agent
    from slgail_paper.evaluation import evaluate_tracking

    report, _ = report
    if label not in report["per_agent"]:
        pytest.skip(f"no shipped {label}")
    seeds = report["evaluation_seeds"]
    for source, entry in zip(report["agents"][label], report["per_agent"][label], strict=True):
        recorded = entry["DFENV"]
        assert recorded["seeds"] == seeds
        spec = "computed_torque" if source == "computed_torque" else f"{ALGO_OF[label]}:{REPO / source}"
        agent = load_agent(spec, label=label, env_id=ENV_ID)
        fresh = evaluate_tracking(agent.policy, seeds, ["DFENV"], agent.env_kwargs, agent.vec_normalize_path)["DFENV"]
        for metric in ("aae", "rmse", "aat"):
            per_seed = np.array(recorded[metric]["per_seed"])
            np.testing.assert_allclose(per_seed, per_seed[:1].repeat(len(per_seed), 0), rtol=0, atol=1e-12,
                                       err_msg=f"{source} {metric}: DFENV differs between evaluation seeds")
            np.testing.assert_allclose(fresh[metric]["per_seed"], per_seed, rtol=RELATIVE_TOLERANCE,
                                       atol=ABSOLUTE_TOLERANCE,
                                       err_msg=f"{source} DFENV {metric}: the shipped zip no longer scores what "
                                               "its committed report says; regenerate the report")


def test_every_shipped_zip_loads_without_a_deserialization_warning() -> None:
    from sb3_slgail.files import load_model
    from sb3_slgail.registry import algorithm_class

    for agent in [*shipped_agents(AGENTS), *shipped_agents(AGENTS / "general")]:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            load_model(algorithm_class(agent.algo), agent.folder / f"{ENV_ID}.zip", device="cpu",
                       custom_objects={"buffer_size": 1})
        messages = [str(w.message) for w in caught if "deserialize" in str(w.message)]
        assert not messages, f"{agent.folder}: {messages} (python benchmarks/migrate_shipped_zips.py)"
