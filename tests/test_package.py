"""The package's metadata: one version, read by the build, the module and the command line."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import pyrobocop
from pyrobocop import _version
from pyrobocop.cli.main import main

tomllib = pytest.importorskip("tomllib", reason="tomllib is in the standard library from Python 3.11")
ROOT = Path(__file__).resolve().parents[1]


def test_version_has_one_source():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "version" not in project["project"] and "version" in project["project"]["dynamic"]
    assert project["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "pyrobocop._version.__version__"}
    assert pyrobocop.__version__ is _version.__version__
    assert re.fullmatch(r"\d+\.\d+\.\d+", pyrobocop.__version__)


def test_test_extra_reuses_the_dask_extra():
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    assert "pyrobocop[dask]" in extras["test"]
    assert not any(req.startswith("dask") for req in extras["test"])


def test_the_extras_of_the_registry_are_those_of_pyproject():
    """``EXTRAS`` (distribution -> the extra that installs it) says what pyproject.toml says, and every
    distribution an example requires is in it, so the missing-extra message always names an extra."""
    from pyrobocop.examples.registry import EXTRAS, all_examples

    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    for distribution, extra in EXTRAS.items():
        names = {re.match(r"[A-Za-z0-9._-]+", r).group(0).lower() for r in extras[extra]}
        assert distribution in names, f"{distribution} is not in the extra {extra!r}: {extras[extra]}"
    for example in all_examples().values():
        assert set(example.requires) <= set(EXTRAS), example.name


def test_each_optional_distribution_has_its_import_name():
    """``IMPORT_NAMES`` names distributions of ``EXTRAS`` (all but the data-only example-robot-data), and an
    installed one provides the module by that name (its files, or cmeel's prefix for pin, hold it), so a missing
    one is recognised by its ``ModuleNotFoundError``."""
    from importlib import metadata, util

    from pyrobocop.examples.registry import EXTRAS, IMPORT_NAMES

    assert set(IMPORT_NAMES) == set(EXTRAS) - {"example-robot-data"}
    for distribution, module in IMPORT_NAMES.items():
        try:
            files = metadata.distribution(distribution).files or []
        except metadata.PackageNotFoundError:
            continue
        assert util.find_spec(module) is not None, (distribution, module)
        assert any(module in f.parts[:6] for f in files), (distribution, module)


def test_command_line_prints_the_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"pyrobocop {pyrobocop.__version__}"
