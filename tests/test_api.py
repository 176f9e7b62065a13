"""The public API: every package face's ``__all__`` is exactly the names docs/reference/api.md lists for it."""

from __future__ import annotations

import importlib
import re
import subprocess
import sys
from pathlib import Path

import pytest

import pyrobocop

API = Path(__file__).resolve().parents[1] / "docs" / "reference" / "api.md"
PACKAGE = Path(pyrobocop.__file__).parent


def documented() -> dict[str, set[str]]:
    """``{package: names}`` from api.md: a ``## `package` `` heading, then bullets whose text before the first
    ``: `` names one or more backticked names (a bullet may continue on indented lines)."""
    sections: dict[str, set[str]] = {}
    current = None
    bullets: list[str] = []
    for line in API.read_text().splitlines():
        heading = re.fullmatch(r"## `(pyrobocop[\w.]*)`", line)
        if heading:
            current = heading.group(1)
            sections[current] = set()
        elif current and line.startswith("- "):
            bullets.append(line[2:])
            sections[current].update(re.findall(r"`(\w+)`", line[2:].split(": ", 1)[0]))
        elif current and line.startswith("  ") and bullets and ": " not in bullets[-1]:
            bullets[-1] += " " + line.strip()
            sections[current].update(re.findall(r"`(\w+)`", line.strip().split(": ", 1)[0]))
    return sections


DOCUMENTED = documented()
FACES = ["pyrobocop"] + sorted(f"pyrobocop.{p.name}" for p in PACKAGE.iterdir() if (p / "__init__.py").exists())


def test_every_package_face_is_documented():
    assert sorted(DOCUMENTED) == sorted(FACES)


@pytest.mark.parametrize("face", FACES)
def test_documented_names_are_exactly_the_exports(face):
    module = importlib.import_module(face)
    exported = getattr(module, "__all__", None)
    assert exported is not None, f"{face} has no __all__"
    assert len(exported) == len(set(exported)), f"{face}.__all__ lists a name twice"
    assert set(exported) == DOCUMENTED[face], (
        f"{face}: exported but not in api.md: {sorted(set(exported) - DOCUMENTED[face])}; "
        f"in api.md but not exported: {sorted(DOCUMENTED[face] - set(exported))}")
    missing = [name for name in exported if not hasattr(module, name)]
    assert not missing, f"{face}.__all__ names what it does not define: {missing}"


def test_star_import_gives_the_exports_and_keeps_the_builtin_compile():
    namespace: dict = {}
    exec("from pyrobocop import *", namespace)
    assert set(namespace) - {"__builtins__"} == set(pyrobocop.__all__)
    assert "compile" not in namespace  # the builtin stays reachable
    assert pyrobocop.compile is pyrobocop.compile_problem


def test_mpc_and_estimation_are_reachable_from_the_top():
    # a fresh interpreter: here another test may have imported the subpackages already
    code = ("import pyrobocop; assert pyrobocop.mpc.Plant is pyrobocop.mpc.plant.Plant; "
            "assert pyrobocop.estimation.estimate is pyrobocop.estimation.solve.estimate")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=PACKAGE.parent, timeout=120)
