"""The documentation builds with Sphinx, warnings as errors (``sphinx-build -W -b html docs <dir>``).

Part of ``make test`` (which installs the ``docs`` extra); skipped, saying why, only where Sphinx or
the docs extra is not installed.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS_EXTRA = ("sphinx", "myst_parser", "furo")


def test_docs_build_without_warnings(tmp_path):
    missing = [name for name in DOCS_EXTRA if importlib.util.find_spec(name) is None]
    if missing:
        reason = f"the docs extra is not installed ({', '.join(missing)} missing): pip install -e '.[docs]'"
        print(reason)
        pytest.skip(reason)
    command = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html", "-d", str(tmp_path / "doctrees"),
               str(ROOT / "docs"), str(tmp_path / "html")]
    result = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=300,
                            env={**os.environ, "OMP_NUM_THREADS": "1"})
    assert result.returncode == 0, f"sphinx-build -W failed:\n{result.stdout[-3000:]}\n{result.stderr[-6000:]}"
    assert (tmp_path / "html" / "index.html").exists()
    for page in ("modules/recurrent_sac", "modules/slgail", "modules/sac_gail", "envs/phantom_omni",
                 "guide/integrations", "experiments", "api"):
        assert (tmp_path / "html" / f"{page}.html").exists(), page
