"""The install mechanism: imitation 1.0.1 goes in with ``pip install --no-deps`` (its pins are stale)."""

import subprocess
import sys

import pytest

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


def test_zoo_configs_are_package_data_and_the_default_config():
    tomllib = pytest.importorskip("tomllib")  # Python 3.11+
    from pathlib import Path

    import rl_zoo3

    import sb3_slgail
    from sb3_slgail.zoo import ZOO_CONFIGS, default_config

    assert ZOO_CONFIGS == Path(sb3_slgail.__file__).parent / "zoo_configs"
    for algo in ("sac", "recurrent_sac", "sac_gail", "slgail"):
        assert default_config(algo, "PhantomOmniTracking-v0", "zoo/x.yml") == str(ZOO_CONFIGS / f"{algo}.yml")
    assert default_config("sac", "HalfCheetah-v4", __file__) == __file__  # the zoo's own entry for other envs
    # CAPSSAC takes SAC's hyperparameters: ours for the Phantom Omni, the zoo's tuned SAC values elsewhere
    zoo = Path(rl_zoo3.__file__).parent / "hyperparams"
    assert not (zoo / "caps_sac.yml").exists()
    assert default_config("caps_sac", "PhantomOmniTracking-v0", str(zoo / "caps_sac.yml")) == str(ZOO_CONFIGS / "sac.yml")
    assert default_config("caps_sac", "HalfCheetah-v4", str(zoo / "caps_sac.yml")) == str(zoo / "sac.yml")
    # every config file is named by the wheel's package-data globs
    root = Path(__file__).resolve().parent.parent
    globs = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]["sb3_slgail"]
    shipped = {p for g in globs for p in ZOO_CONFIGS.parent.glob(g)}
    files = {p for p in ZOO_CONFIGS.rglob("*") if p.is_file() and "__pycache__" not in p.parts}
    assert files and files == shipped, sorted(map(str, files ^ shipped))


def test_the_build_backend_copies_every_package_and_the_readme():
    """``build_backend/out_of_tree.py`` builds from a copy of its ``SOURCES``: a package left out would be
    missing from the wheel (the wheel smoke in ``.ci/wheel_smoke.sh`` builds and runs the real thing)."""
    tomllib = pytest.importorskip("tomllib")  # Python 3.11+
    from pathlib import Path

    from setuptools import find_namespace_packages

    root = Path(__file__).resolve().parent.parent
    sys.path.insert(0, str(root / "build_backend"))
    try:
        import out_of_tree
    finally:
        sys.path.remove(str(root / "build_backend"))
    project = tomllib.loads((root / "pyproject.toml").read_text())
    find = project["tool"]["setuptools"]["packages"]["find"]
    sources = {Path(s) for s in out_of_tree.SOURCES}
    tops = {Path(where) / package.split(".")[0] for where in find["where"]
            for package in find_namespace_packages(str(root / where), include=find["include"])}
    assert tops and tops <= sources, tops - sources
    assert {Path(project["project"]["readme"]), Path("pyproject.toml"), Path("MANIFEST.in")} <= sources
    build = project["build-system"]
    assert build["build-backend"] == "out_of_tree" and build["backend-path"] == ["build_backend"]
