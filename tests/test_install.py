"""The install mechanism: imitation 1.0.1 goes in with ``pip install --no-deps`` (its pins are stale)."""

import subprocess
import sys

BLOCK_IMITATION = """
import importlib.abc, sys
class NoImitation(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name.split(".")[0] == "imitation":
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
sys.meta_path.insert(0, NoImitation())
import sb3_slgail
"""


def test_without_imitation_the_import_error_says_how_to_install_it():
    out = subprocess.run([sys.executable, "-c", BLOCK_IMITATION], capture_output=True, text=True)
    assert out.returncode != 0
    assert "pip install --no-deps imitation==1.0.1" in out.stderr.splitlines()[-1], out.stderr[-2000:]


def test_the_imitation_modules_we_use_import_on_this_stack():
    code = ("import imitation.rewards.reward_nets, imitation.data.rollout, imitation.data.serialize, "
            "imitation.data.types, imitation.data.wrappers")
    subprocess.run([sys.executable, "-c", code], check=True)
