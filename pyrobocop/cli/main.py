"""The ``pyrobocop`` command: list the bundled examples, solve one, re-plot a saved solution.

Thin by design: parse the arguments, call the public API, write files. Exit codes: 0 solved, 1 the solve failed
(everything is still written) or the problem raised a pyrobocop error, 2 usage errors.

    pyrobocop examples
    pyrobocop solve NAME [--out DIR] [--coarse] [--quiet] [--scheme radau:3|legendre:2|explicit]
    pyrobocop show DIR | FILE.npz [--out DIR]        (alias: pyrobocop plot)
"""

from __future__ import annotations

import argparse
import inspect
import json
import logging
import os
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .. import _solve
from ..errors import PyRoboCOPError
from ..examples.registry import Example, all_examples
from ..results.solution import Solution
from ..transcription.schemes import ExplicitEuler, Legendre, Radau, Scheme

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2
DEFAULT_OUT = Path("pyrobocop-out")


class UsageError(Exception):
    """A command line that cannot be run; the message goes to stderr and the exit code is 2."""


# ---- argument parsing ----------------------------------------------------------------------------------------
def parse_scheme(text: str) -> Scheme:
    """``radau``, ``radau:3``, ``legendre:2``, ``explicit`` (case-insensitive) -> a scheme object."""
    name, _, degree = text.strip().lower().partition(":")
    builders: dict[str, Callable[[int], Scheme]] = {"radau": Radau, "legendre": Legendre}
    try:
        if name in ("explicit", "explicit-euler", "euler") and not degree:
            return ExplicitEuler()
        if name in builders:
            return builders[name](int(degree) if degree else 1)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"{text!r}: {exc}") from exc
    raise argparse.ArgumentTypeError(f"{text!r}: expected radau[:K], legendre[:K] or explicit")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pyrobocop", description="Optimal control of DAE systems with IPOPT.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    sub.add_parser("examples", help="list the bundled examples")
    solve = sub.add_parser("solve", help="solve a bundled example and write solution.npz, summary.json, plots")
    solve.add_argument("name", metavar="NAME", help="example name (see `pyrobocop examples`)")
    solve.add_argument("--out", type=Path, metavar="DIR", help=f"output directory (default {DEFAULT_OUT}/NAME)")
    solve.add_argument("--coarse", action="store_true", help="use the example's small test grid")
    solve.add_argument("--quiet", action="store_true", help="do not print IPOPT's iteration log")
    solve.add_argument("--scheme", type=parse_scheme, metavar="SCHEME",
                       help="radau:K, legendre:K or explicit (default: the example's own)")
    solve.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    show = sub.add_parser("show", aliases=["plot"], help="print a saved solution's summary and re-draw its plots")
    show.add_argument("path", type=Path, metavar="PATH", help="an output directory or a solution .npz file")
    show.add_argument("--out", type=Path, metavar="DIR", help="where to write the PNGs (default: beside the .npz)")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``pyrobocop`` console script; returns the exit code."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # argparse exits 2 on usage errors and 0 on --help
        return int(exc.code or 0)
    if not logging.getLogger().handlers:
        logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
        if not getattr(args, "quiet", True):  # progress of multi-solve work (homotopy stages, enumerations)
            logging.getLogger("pyrobocop").setLevel(logging.INFO)
    commands = {"examples": cmd_examples, "solve": cmd_solve, "show": cmd_show, "plot": cmd_show}
    try:
        return commands[args.command](args)
    except UsageError as exc:
        print(f"pyrobocop: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except PyRoboCOPError as exc:
        print(f"pyrobocop: {type(exc).__name__}: {exc}", file=sys.stderr)
        return EXIT_FAILED


# ---- commands ------------------------------------------------------------------------------------------------
def cmd_examples(args: argparse.Namespace) -> int:
    examples = all_examples()
    width = max((len(name) for name in examples), default=0)
    for name, example in examples.items():
        first = example.description.strip().splitlines()[0] if example.description.strip() else ""
        print(f"{name:<{width}}  {first}")
    return EXIT_OK


def cmd_solve(args: argparse.Namespace) -> int:
    examples = all_examples()
    if args.name not in examples:
        raise UsageError(f"unknown example {args.name!r}; known examples: {', '.join(examples)}")
    example = examples[args.name]
    kwargs = dict(example.coarse) if args.coarse else {}
    out = args.out if args.out is not None else DEFAULT_OUT / example.name
    problem, solution = solve_example(example, kwargs, scheme=args.scheme, verbose=not args.quiet)
    print(("\n" if not args.quiet else "") + solution.summary())
    for line in format_report(solution.report):
        print(line)
    written = write_outputs(solution, out)
    if not args.no_plots:
        if problem is None and example.plots is not None:  # ``run`` built its own; the example's plots want one
            problem = example.factory(**kwargs)
        written += write_plots(solution, example, problem, out)
    print(f"wrote {', '.join(p.name for p in written)} to {out}")
    return EXIT_OK if solution.success else EXIT_FAILED


def cmd_show(args: argparse.Namespace) -> int:
    path = args.path / "solution.npz" if args.path.is_dir() else args.path
    if not path.is_file():
        raise UsageError(f"{args.path}: no such solution file (expected a .npz written by `pyrobocop solve`)")
    try:
        solution = Solution.load(path)
    except (ValueError, KeyError, OSError) as exc:
        raise UsageError(f"{path}: cannot read a solution: {exc}") from exc
    print(solution.summary())
    for line in format_report(solution.report):
        print(line)
    from ..viz.plots import plot_solution

    out = args.out if args.out is not None else path.parent
    written = plot_solution(solution, out)
    print(f"wrote {', '.join(p.name for p in written)} to {out}")
    return EXIT_OK if solution.success else EXIT_FAILED


# ---- steps ---------------------------------------------------------------------------------------------------
def solve_example(example: Example, kwargs: Mapping[str, Any], *, scheme: Scheme | None,
                  verbose: bool) -> tuple[Any, Solution]:
    """Solve ``example`` with the factory's ``kwargs``; returns (problem or None when ``run`` builds its own, solution).

    ``example.run(**kwargs)`` also receives ``verbose`` and ``scheme`` when its signature accepts them.
    """
    if example.run is None:
        problem = example.factory(**kwargs)
        solution = _solve.solve(problem, scheme=scheme or example.scheme, ipopt_options=dict(example.ipopt_options),
                                verbose=verbose, **example.solve_kwargs)
        return problem, solution
    accepted = _accepted_keywords(example.run)
    extra: dict[str, Any] = {}
    if accepted is None or "verbose" in accepted:
        extra["verbose"] = verbose
    if scheme is not None:
        if accepted is not None and "scheme" not in accepted:
            raise UsageError(f"example {example.name!r} runs its own solves and does not take --scheme")
        extra["scheme"] = scheme
    return None, example.run(**kwargs, **extra)


def _accepted_keywords(fn: Callable[..., Any]) -> set[str] | None:
    """Keyword names ``fn`` accepts; None when it takes ``**kwargs`` (anything goes)."""
    params = inspect.signature(fn).parameters.values()
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params):
        return None
    return {p.name for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}


def write_outputs(solution: Solution, out: Path) -> list[Path]:
    """``solution.npz`` (``Solution.save``) and ``summary.json`` (``Solution.metadata()``) in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    npz = solution.save(out / "solution.npz")
    summary = out / "summary.json"
    summary.write_text(json.dumps(solution.metadata(), indent=2, default=_json_default) + "\n", encoding="utf-8")
    return [npz, summary]


def write_plots(solution: Solution, example: Example, problem: Any, out: Path) -> list[Path]:
    """The generic figures, then the example's own (``example.plots(solution, problem, out)``)."""
    _headless_backend()
    from ..viz.plots import plot_solution

    # An Example may carry variable labels ({"x": [...], "u": [...], "y": [...]}); the field is optional.
    written = plot_solution(solution, out, labels=getattr(example, "labels", None))
    if example.plots is not None:
        written += [Path(p) for p in example.plots(solution, problem, out) or ()]
    return written


def _headless_backend() -> None:
    """Example plots may use pyplot: pick Agg unless pyplot is already live or MPLBACKEND chooses a backend."""
    if "matplotlib.pyplot" not in sys.modules and not os.environ.get("MPLBACKEND"):
        import matplotlib

        matplotlib.use("Agg")


# ---- formatting ----------------------------------------------------------------------------------------------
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


def _json_default(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"summary.json: cannot write a {type(value).__name__} ({value!r})")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
