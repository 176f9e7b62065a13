"""What the ``pyrobocop`` commands print and write: escaped text, the solution's summary and report, its files and
figures."""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..examples.registry import Example
from ..results.files import write_json
from ..results.solution import Solution
from ..results.text import terminal_text
from .examples import accepted_keywords, has_animation


def echo(text: str = "") -> None:
    """Print ``text`` to stdout with control characters escaped (names come from user code)."""
    print(terminal_text(text))


def write_outputs(solution: Solution, out: Path) -> list[Path]:
    """``solution.npz`` (``Solution.save``) and ``summary.json`` (``Solution.metadata()``, strict JSON) in ``out``."""
    return [solution.save(out / "solution.npz"), write_json(out / "summary.json", solution.metadata())]


def write_plots(solution: Solution, example: Example, problem: Any, out: Path, gif: bool = False) -> list[Path]:
    """The generic figures, then the example's own (``example.plots(solution, problem, out)``, with ``gif=gif``
    when it takes that keyword), with a progress line before and a timing line after."""
    _headless_backend()
    from ..protocol.adapter import read_problem
    from ..viz.limits import Limits
    from ..viz.plots import plot_solution

    if gif and not has_animation(example):
        echo(f"{example.name} has no animation (`pyrobocop examples` marks those with one [--gif]); "
             "writing its figures only")
        gif = False
    echo(f"writing figures to {out}{' (with animation)' if gif else ''} ...")
    start = time.perf_counter()
    limits = Limits.of(read_problem(problem)) if problem is not None else None
    written = plot_solution(solution, out, labels=example.labels, limits=limits)
    if example.plots is not None:
        accepted = accepted_keywords(example.plots)
        extra = {"gif": gif} if accepted is None or "gif" in accepted else {}
        written += [Path(p) for p in example.plots(solution, problem, out, **extra) or ()]
    echo(f"wrote {len(written)} figures in {time.perf_counter() - start:.1f} s")
    return written


def _headless_backend() -> None:
    """Example plots may use pyplot: pick Agg unless pyplot is already live or MPLBACKEND chooses a backend."""
    if "matplotlib.pyplot" not in sys.modules and not os.environ.get("MPLBACKEND"):
        import matplotlib

        matplotlib.use("Agg")


def print_solution(solution: Solution, *, blank_line: bool = False) -> None:
    """The solution's summary and report on stdout."""
    echo(("\n" if blank_line else "") + solution.summary())
    for line in format_report(solution.report):
        echo(line)


def format_report(report: Mapping[str, Any], indent: int = 2) -> list[str]:
    """``solution.report`` as ``key: value`` lines (nested mappings indented); [] when empty."""
    if not report:
        return []
    lines = ["report:"] if indent == 2 else []
    pad = " " * indent
    for key, value in report.items():
        if isinstance(value, Mapping) and isinstance(value.get("text"), str):
            # reports that carry their own human-readable digest are shown as written
            lines += [pad + line for line in value["text"].splitlines()]
        elif isinstance(value, Mapping):
            lines.append(f"{pad}{key}:")
            lines += format_report(value, indent + 2)
        else:
            lines.append(f"{pad}{key}: {_format_value(value)}")
    return lines


def _format_value(value: Any) -> str:
    if isinstance(value, (bool, np.bool_)):
        return str(bool(value))
    if isinstance(value, (float, np.floating)):
        return f"{float(value):.6g}"
    if isinstance(value, np.ndarray) or (isinstance(value, (list, tuple)) and value
                                         and all(isinstance(v, (int, float, np.number)) for v in value)):
        return np.array2string(np.asarray(value), precision=6, threshold=20, max_line_width=100)
    if isinstance(value, (list, tuple)):
        return ", ".join(_format_value(v) for v in value)
    return str(value)

