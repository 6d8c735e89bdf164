"""The README's and the documentation's Python examples run, and the README's numbers are the committed ones.

Every ```` ```python ```` block of ``README.md`` and every ``.. code-block:: python`` of ``docs/**/*.rst``
runs in a fresh interpreter, in order, in one scratch folder (a block may use the files an earlier one
saved), each in a namespace of its own, with the budgets shrunk (:data:`SHRINK`) so that they take
seconds. The README's results table must hold the numbers of ``benchmarks/results/shipped/results.json``
and of the paper (``slgail_paper.paper``), rounded as printed.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
DOCS = ROOT / "docs"
SHIPPED_RESULTS = ROOT / "benchmarks" / "results" / "shipped" / "results.json"
MAX_README_LINES = 250

SHRINK = [
    (r"total_timesteps=[\d_]+", "total_timesteps=120"),
    (r"learning_starts=[\d_]+", "learning_starts=100"),
    (r"n_episodes=[\d_]+", "n_episodes=1"),
    (r"range\(3000\)", "range(100)"),
    (r"save_freq=[\d_]+", "save_freq=50"),
    (r"\"max_episode_steps\": [\d_]+", "\"max_episode_steps\": 50"),
]
"""Budgets of the examples and what they become here (step and episode counts, not settings)."""


def readme_blocks() -> list[str]:
    return re.findall(r"^```python\n(.*?)^```\n", README.read_text(encoding="utf-8"), flags=re.S | re.M)


def docs_blocks() -> list[tuple[str, str]]:
    """``(file, code)`` of every ``.. code-block:: python`` in the documentation's reStructuredText."""
    blocks = []
    for page in sorted(DOCS.rglob("*.rst")):
        text = page.read_text(encoding="utf-8")
        for match in re.finditer(r"^( *)\.\. code-block:: python\n((?:\1 +:.*\n)*)\n((?:(?:\1 +.*)?\n)+)", text, flags=re.M):
            blocks.append((str(page.relative_to(ROOT)), textwrap.dedent(match.group(3)).strip() + "\n"))
    return blocks


def shrink(code: str) -> str:
    for pattern, replacement in SHRINK:
        code = re.sub(pattern, replacement, code)
    return code


def run_blocks(blocks: list[tuple[str, str]], folder: Path) -> None:
    """Run the blocks in one fresh interpreter in ``folder``, each in its own namespace."""
    runner = ["import torch", "torch.set_num_threads(1)"]
    for name, code in blocks:
        runner.append(f"exec(compile({shrink(code)!r}, {name!r}, 'exec'), {{'__name__': '__main__'}})")
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    result = subprocess.run([sys.executable, "-c", "\n".join(runner)], cwd=folder, env=env,
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, f"an example failed:\n{result.stdout[-3000:]}\n{result.stderr[-6000:]}"


def test_readme_is_short():
    lines = len(README.read_text(encoding="utf-8").splitlines())
    assert lines <= MAX_README_LINES, f"README.md has {lines} lines; it is a user's document of at most {MAX_README_LINES}"


def test_readme_examples_run(tmp_path):
    blocks = readme_blocks()
    names = [block.splitlines()[0] for block in blocks]
    assert names == ["# Example: RecurrentSAC", "# Example: SLGAIL", "# Example: SACGAIL"], names
    run_blocks([(f"README.md, {name[2:]}", code) for name, code in zip(names, blocks)], tmp_path)
    assert (tmp_path / "demos" / "computed_torque").is_dir()
    assert {"recurrent_sac_phantom_omni.zip", "slgail_phantom_omni.zip", "sac_gail_phantom_omni.zip"} <= {
        p.name for p in tmp_path.iterdir()}


def test_docs_examples_run(tmp_path):
    blocks = docs_blocks()
    if not blocks:
        pytest.skip("the documentation has no Python code blocks of its own (it includes the README's)")
    run_blocks(blocks, tmp_path)


TRIPLET = r"\d[\d.]* / [\d.]+ / [\d.]+"
DOCS_NAMES = {"RecurrentSAC": "SAC-LSTM", "SLGAIL": "SL-GAIL", "SACGAIL": "SAC-GAIL"}


def _readme_rows(text: str) -> dict[str, list]:
    """Rows of the README's results table: label -> [AAE X/Y/Z, RMSE ..., AAT ...] (``None`` for '–')."""
    rows = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 4 and re.fullmatch(TRIPLET, cells[1]):
            rows[cells[0]] = [None if c == "–" else [float(v) for v in c.split(" / ")] for c in cells[1:]]
    return rows


def _docs_rows(text: str) -> dict[str, list]:
    """Rows ``paper, ALGO`` / ``ours, ALGO ...`` of the algorithm pages' simple tables, named as the README's."""
    rows = {}
    for match in re.finditer(rf"^(paper|ours), (\S+).*?  ({TRIPLET}) +({TRIPLET}) +({TRIPLET})\s*$", text, flags=re.M):
        source, name = match.group(1), DOCS_NAMES.get(match.group(2), match.group(2))
        rows[f"{name}, {source}"] = [[float(v) for v in match.group(i).split(" / ")] for i in (3, 4, 5)]
    return rows


def _check_rows(rows: dict[str, list], where: str) -> int:
    """Compare each row with the committed shipped report or the paper; the number of cells checked."""
    from slgail_paper.paper import PAPER_RESULTS

    results = json.loads(SHIPPED_RESULTS.read_text(encoding="utf-8"))
    checked = 0
    for label, (aae, rmse, aat) in rows.items():
        if label.startswith("computed torque"):
            ours, source = results["tables"]["computed torque"]["DFENV"], "ours"
        elif label.startswith("geometric floor"):
            floor = results["geometric_floor"]
            ours, source = {"aae": {"mean": floor["aae"]}, "rmse": {"mean": floor["rmse"]}}, "ours"
        else:
            algorithm, source = re.match(r"(SAC|SAC-LSTM|SAC-GAIL|SL-GAIL), (paper|ours)", label).groups()
            ours = results["tables"][algorithm]["DFENV"] if source == "ours" else None
        for metric, printed, scale, tolerance in (("aae", aae, 1e3, 0.05), ("rmse", rmse, 1e3, 0.05), ("aat", aat, 1.0, 0.005)):
            if printed is None:
                continue
            values = ours[metric]["mean"] if source == "ours" else PAPER_RESULTS["DFENV"][algorithm][metric]
            for shown, value in zip(printed, values):
                assert abs(shown - value * scale) <= tolerance + 1e-9, \
                    f"{where}, row {label!r}, {metric}: {shown} printed, {value * scale:.4f} in the source"
                checked += 1
    return checked


def test_readme_results_table_is_the_committed_report():
    checked = _check_rows(_readme_rows(README.read_text(encoding="utf-8")), "README.md")
    assert checked == 8 * 9 + 9 + 6, f"the README's results table has {checked} checked cells; expected 4 algorithms " \
                                     "x (paper, ours), computed torque and the floor"


def test_docs_results_tables_are_the_committed_report():
    for page, expected_rows in (("recurrent_sac", 2), ("slgail", 2)):
        path = DOCS / "modules" / f"{page}.rst"
        rows = _docs_rows(path.read_text(encoding="utf-8"))
        assert len(rows) == expected_rows, (page, sorted(rows))
        assert _check_rows(rows, str(path.relative_to(ROOT))) == 9 * expected_rows
