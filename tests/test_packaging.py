"""The project's packaging: every package of the tree is listed, the metadata is in the forms
setuptools takes without a deprecation warning, and a build of it prints none."""
from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_every_package_of_the_tree_is_listed():
    """A folder with an __init__.py under longtake/ (or a mapped folder) is installed only when
    pyproject lists it."""
    tool = PYPROJECT["tool"]["setuptools"]
    found = {".".join((name, *init.parent.relative_to(ROOT / path).parts))
             for name, path in tool["package-dir"].items() for init in (ROOT / path).rglob("__init__.py")}
    assert sorted(found) == sorted(tool["packages"])


def test_the_license_is_an_spdx_expression():
    """setuptools >= 77 deprecates the license table (``{text = ...}``) with a warning on every
    build; the SPDX string form needs that setuptools in the build requirements."""
    assert PYPROJECT["project"]["license"] == "MIT"
    assert "setuptools>=77" in PYPROJECT["build-system"]["requires"]


@pytest.mark.slow
def test_a_build_prints_no_deprecation_warning(tmp_path):
    """A wheel built as ``pip install`` builds it (an isolated build environment) prints no
    warning of setuptools about this project's configuration."""
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-w", str(tmp_path), str(ROOT)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "Deprecat" not in r.stdout + r.stderr and "BuildBackendWarning" not in r.stdout + r.stderr
