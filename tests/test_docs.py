"""The documentation in docs/: it builds without warnings, its links to repository files resolve, and no docstring
cites a document that is not in the repository."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.skipif(importlib.util.find_spec("mkdocs") is None, reason="mkdocs not installed (pip install '.[docs]')")
def test_docs_build_strict(tmp_path):
    result = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path)],
                            cwd=ROOT, capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
    assert (tmp_path / "reference" / "protocol" / "index.html").is_file()


def test_cited_docs_pages_exist():
    """Every ``docs/....md`` a source file, test or benchmark cites is a page of docs/."""
    cited = set()
    for folder in ("pyrobocop", "tests", "bench"):
        for path in (ROOT / folder).rglob("*.py"):
            cited |= {(path.relative_to(ROOT), m) for m in re.findall(r"docs/[\w/-]+\.md", path.read_text("utf-8"))}
    assert cited, "no docstring cites docs/ (the pattern is wrong?)"
    missing = sorted(f"{src}: {page}" for src, page in cited if not (ROOT / page).is_file())
    assert not missing, missing


def test_no_citation_of_documents_outside_the_repository():
    stale = re.compile("|".join(["examples" + r"\.md §", "pyrobocop" + "-protocol", "shared" + "/reference"]))
    hits = [f"{p.relative_to(ROOT)}:{n}" for folder in ("pyrobocop", "tests", "bench", "docs")
            for p in (ROOT / folder).rglob("*") if p.suffix in (".py", ".md")
            for n, line in enumerate(p.read_text("utf-8").splitlines(), 1) if stale.search(line)]
    assert not hits, hits


def _python_blocks(page: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", page.read_text("utf-8"), flags=re.S)


PAGES_WITH_CODE = sorted(p.relative_to(ROOT / "docs").as_posix() for p in (ROOT / "docs").rglob("*.md")
                         if _python_blocks(p))


def test_tutorial_has_the_four_problems():
    assert "tutorial.md" in PAGES_WITH_CODE
    assert len(_python_blocks(ROOT / "docs" / "tutorial.md")) == 4


@pytest.mark.parametrize("page", PAGES_WITH_CODE)
def test_docs_code_runs(page, capsys):
    """Every python block of a page, in order, in one namespace; the blocks assert their own results."""
    namespace: dict = {"__name__": "__docs__"}
    for n, code in enumerate(_python_blocks(ROOT / "docs" / page)):
        exec(compile(code, f"docs/{page} (block {n + 1})", "exec"), namespace)  # noqa: S102 - our own docs
    assert capsys.readouterr().out  # every page prints what it found
