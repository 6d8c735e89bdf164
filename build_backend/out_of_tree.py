"""PEP 517 build backend: setuptools', building wheels and sdists in a temporary copy of the sources.

setuptools builds in the source tree and leaves ``build/`` and ``sb3_slgail.egg-info/`` there after a plain
``pip install .`` or ``python -m build``. This backend copies what the distribution is made of (:data:`SOURCES`)
into a temporary folder and runs setuptools there, so the tree stays as it was. Editable installs
(``pip install -e .``) build in place, as they must: their import hook points at the source tree.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from setuptools import build_meta as _setuptools
from setuptools.build_meta import build_editable, get_requires_for_build_editable  # noqa: F401  (in place)
from setuptools.build_meta import prepare_metadata_for_build_editable  # noqa: F401

SOURCES = ("pyproject.toml", "README.md", "MANIFEST.in", "build_backend", "sb3_slgail", "envs/phantom_omni",
           "experiments/slgail_paper")
"""What the distributions are built from, relative to the project root (the packages of
``[tool.setuptools.packages.find]``, the readme, the backend itself for builds from the sdist)."""

_IGNORE = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info")


@contextmanager
def _in_copy() -> Iterator[None]:
    """Run the block in a temporary copy of :data:`SOURCES` of the current folder (the project root)."""
    root = Path.cwd()
    previous = os.getcwd()
    with tempfile.TemporaryDirectory(prefix="sb3-slgail-build-") as tmp:
        for name in SOURCES:
            source, target = root / name, Path(tmp) / name
            if source.is_dir():
                shutil.copytree(source, target, ignore=_IGNORE)
            elif source.exists():
                target.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(source, target)
        os.chdir(tmp)
        try:
            yield
        finally:
            os.chdir(previous)


def _absolute(path: str | None) -> str | None:
    return None if path is None else os.path.abspath(path)


def get_requires_for_build_wheel(config_settings=None):
    with _in_copy():  # setuptools runs egg_info for it
        return _setuptools.get_requires_for_build_wheel(config_settings)


def get_requires_for_build_sdist(config_settings=None):
    with _in_copy():
        return _setuptools.get_requires_for_build_sdist(config_settings)


def prepare_metadata_for_build_wheel(metadata_directory, config_settings=None):
    metadata_directory = _absolute(metadata_directory)
    with _in_copy():
        return _setuptools.prepare_metadata_for_build_wheel(metadata_directory, config_settings)


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    wheel_directory, metadata_directory = _absolute(wheel_directory), _absolute(metadata_directory)
    with _in_copy():
        return _setuptools.build_wheel(wheel_directory, config_settings, metadata_directory)


def build_sdist(sdist_directory, config_settings=None):
    sdist_directory = _absolute(sdist_directory)
    with _in_copy():
        return _setuptools.build_sdist(sdist_directory, config_settings)
