"""The ``pyrobocop`` command: list the bundled examples, solve one, re-plot a saved solution.

Thin by design: parse the arguments, call the public API, write files (each atomically, never through a symbolic
link: ``pyrobocop.results.files``). Exit codes:

* 0: solved;
* 1: the solve failed (its last iterate is still written, marked failed) or the problem raised a pyrobocop error;
* 2: bad input: usage, an unknown example, options the example cannot take, an output location that cannot be
  written (checked before solving), a file that is not a readable solution;
* 130: interrupted (Ctrl-C). Files are written only after the solve ends, so an interrupted solve writes nothing.

    pyrobocop examples
    pyrobocop solve NAME [--out DIR] [--coarse] [--original] [--quiet] [--scheme radau:3|legendre:2|explicit]
                         [--no-plots | --gif]
    pyrobocop show DIR | FILE.npz [--out DIR] [--force] [--gif]        (alias: pyrobocop plot)
    pyrobocop mpc [NAME] [--out DIR] [--coarse] [--quiet] [--no-plots]
    pyrobocop batch run STUDY [...] | pyrobocop batch show STORE    (see cli/batch.py)
"""

from __future__ import annotations

import argparse
import dataclasses
import inspect
import logging
import os
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .. import _solve
from . import batch
from ..errors import IncompatibleOptionsError, OutputPathError, PyRoboCOPError, SolutionFileError
from ..examples.registry import Example, all_examples, unknown_example_message
from ..results.files import json_safe, prepare_directory, replacing, write_json
from ..results.solution import Solution
from ..results.text import terminal_text
from ..transcription.schemes import MAX_DEGREE, ExplicitEuler, Legendre, Radau, Scheme

log = logging.getLogger("pyrobocop")

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130
DEFAULT_OUT = Path("pyrobocop-out")
#: ``pyrobocop show DIR`` draws into ``DIR/SHOW_DIR`` unless ``--out`` says otherwise.
SHOW_DIR = "show"
#: Files ``pyrobocop solve`` writes besides figures; a directory holding one is never drawn into without --force.
SOLVE_FILES = ("solution.npz", "summary.json")


class UsageError(Exception):
    """A command line that cannot be run; the message goes to stderr and the exit code is 2."""


# ---- argument parsing ----------------------------------------------------------------------------------------
def parse_scheme(text: str) -> Scheme:
    """``radau``, ``radau:3``, ``legendre:2``, ``explicit`` (case-insensitive) -> a scheme object."""
    name, _, degree = text.strip().lower().partition(":")
    builders: dict[str, Callable[[int], Scheme]] = {"radau": Radau, "legendre": Legendre}
    expected = f"expected radau[:K], legendre[:K] (K = 1..{MAX_DEGREE} collocation points, default 1) or explicit"
    if name in ("explicit", "explicit-euler", "euler") and not degree:
        return ExplicitEuler()
    if name in builders and (not degree or degree.isdigit()):
        try:
            return builders[name](int(degree) if degree else 1)
        except ValueError:
            pass
    raise argparse.ArgumentTypeError(f"{text!r}: {expected}")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pyrobocop", description="Optimal control of DAE systems with IPOPT.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    sub.add_parser("examples", help="list the bundled examples")
    solve = sub.add_parser("solve", help="solve a bundled example and write solution.npz, summary.json, plots")
    solve.add_argument("name", metavar="NAME", help="example name (see `pyrobocop examples`)")
    solve.add_argument("--out", type=Path, metavar="DIR", help=f"output directory (default {DEFAULT_OUT}/NAME)")
    solve.add_argument("--coarse", action="store_true", help="use the example's small test grid")
    solve.add_argument("--original", action="store_true",
                       help="the original PyRoboCOP's model definition, quirks included (examples that have one)")
    solve.add_argument("--quiet", action="store_true", help="do not print IPOPT's iteration log")
    solve.add_argument("--scheme", type=parse_scheme, metavar="SCHEME",
                       help="radau:K, legendre:K or explicit (default: the example's own)")
    solve.add_argument("--no-plots", action="store_true", help="skip the figures (PNG and GIF)")
    solve.add_argument("--gif", action="store_true",
                       help="also write the example's animation (GIF), for examples that have one")
    mpc = sub.add_parser("mpc", help="run a closed-loop MPC example; write closed_loop.npz, summary.json, plots")
    mpc.add_argument("name", metavar="NAME", nargs="?", help="the example (omit to list them)")
    mpc.add_argument("--out", type=Path, metavar="DIR", help=f"output directory (default {DEFAULT_OUT}/mpc_NAME)")
    mpc.add_argument("--coarse", action="store_true", help="a short run (the tests' settings)")
    mpc.add_argument("--quiet", action="store_true", help="no progress lines")
    mpc.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    show = sub.add_parser("show", aliases=["plot"], help="print a saved solution's summary and re-draw its plots")
    show.add_argument("path", type=Path, metavar="PATH", help="an output directory or a solution .npz file")
    show.add_argument("--out", type=Path, metavar="DIR",
                      help=f"where to write the figures (default: {SHOW_DIR}/ beside the .npz)")
    show.add_argument("--force", action="store_true",
                      help="draw even into a directory holding `pyrobocop solve` output, replacing its figures")
    show.add_argument("--gif", action="store_true", help="also write the example's animation (GIF)")
    batch.add_parser(sub, parse_scheme, DEFAULT_OUT)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``pyrobocop`` console script; returns the exit code."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # argparse exits 2 on usage errors and 0 on --help
        return int(exc.code or 0)
    if not logging.getLogger().handlers:
        handler = logging.StreamHandler()
        handler.setFormatter(_TerminalFormatter("%(levelname)s %(name)s: %(message)s"))
        logging.basicConfig(level=logging.WARNING, handlers=[handler])
        if not getattr(args, "quiet", True):  # progress of multi-solve work (homotopy stages, enumerations)
            logging.getLogger("pyrobocop").setLevel(logging.INFO)
    args.argv = list(sys.argv[1:] if argv is None else argv)  # to say how to resume an interrupted batch
    commands = {"examples": cmd_examples, "solve": cmd_solve, "show": cmd_show, "plot": cmd_show, "mpc": cmd_mpc,
                "batch": lambda a: batch.cmd_batch(a, UsageError, DEFAULT_OUT)}
    try:
        return commands[args.command](args)
    except UsageError as exc:
        _error(f"error: {exc}")
        return EXIT_USAGE
    except (SolutionFileError, OutputPathError, IncompatibleOptionsError) as exc:
        _error(f"{type(exc).__name__}: {exc}")
        return EXIT_USAGE
    except PyRoboCOPError as exc:
        _error(f"{type(exc).__name__}: {exc}")
        return EXIT_FAILED
    except KeyboardInterrupt:
        _error("interrupted; an interrupted solve writes nothing, and no file is left half-written")
        return EXIT_INTERRUPTED


def _error(message: str) -> None:
    print(f"pyrobocop: {terminal_text(message)}", file=sys.stderr)


def echo(text: str = "") -> None:
    """Print ``text`` to stdout with control characters escaped (names come from user code)."""
    print(terminal_text(text))


class _TerminalFormatter(logging.Formatter):
    """Log records with control characters escaped, like ``echo``."""

    def format(self, record: logging.LogRecord) -> str:
        return terminal_text(super().format(record))


# ---- commands ------------------------------------------------------------------------------------------------
def cmd_examples(args: argparse.Namespace) -> int:
    examples = all_examples()
    width = max((len(name) for name in examples), default=0)
    for name, example in examples.items():
        first = example.description.strip().splitlines()[0] if example.description.strip() else ""
        if example.fixed_scheme:
            first += f" [{example.scheme!r} only: {example.fixed_scheme}]"
        if _has_original(example):
            first += " [--original]"
        echo(f"{name:<{width}}  {first}")
    return EXIT_OK


def cmd_solve(args: argparse.Namespace) -> int:
    example = find_example(args.name)
    kwargs = example_arguments(example, coarse=args.coarse, original=args.original)
    check_scheme(example, args.scheme)
    out = prepare_directory(args.out if args.out is not None else DEFAULT_OUT / example.name)
    problem, solution = solve_example(example, kwargs, scheme=args.scheme, verbose=not args.quiet)
    solution = dataclasses.replace(solution, example={"name": example.name, "arguments": kwargs})
    print_solution(solution, blank_line=not args.quiet)
    written = write_outputs(solution, out)
    if not args.no_plots:
        if problem is None and example.plots is not None:  # ``run`` built its own; the example's plots want one
            problem = example.factory(**kwargs)
        written += write_plots(solution, example, problem, out, gif=args.gif)
    echo(f"wrote {', '.join(p.name for p in written)} to {out}")
    return EXIT_OK if solution.success else EXIT_FAILED


def cmd_show(args: argparse.Namespace) -> int:
    path = solution_path(args.path)
    solution = Solution.load(path)
    print_solution(solution)
    out = args.out if args.out is not None else path.parent / SHOW_DIR
    solved_here = [name for name in SOLVE_FILES if (out / name).exists()]
    if solved_here and not args.force:
        raise UsageError(f"{out} holds the output of `pyrobocop solve` ({', '.join(solved_here)}); `show` does not "
                         f"redraw over it: leave out --out (figures go to {path.parent / SHOW_DIR}), choose "
                         "another directory, or pass --force to replace its figures")
    prepare_directory(out)
    example, problem = example_of(solution)
    if example is None:
        from ..viz.plots import plot_solution

        written = plot_solution(solution, out)
    else:
        written = write_plots(solution, example, problem, out, gif=args.gif)
    echo(f"wrote {', '.join(p.name for p in written)} to {out}")
    return EXIT_OK if solution.success else EXIT_FAILED


def cmd_mpc(args: argparse.Namespace) -> int:
    from ..examples.mpc_examples import MPC_EXAMPLES

    if args.name is None:
        width = max(len(name) for name in MPC_EXAMPLES)
        for name, example in MPC_EXAMPLES.items():
            print(f"{name:<{width}}  {example.description}")
        return EXIT_OK
    if args.name not in MPC_EXAMPLES:
        raise UsageError(f"unknown MPC example {args.name!r}; known: {', '.join(MPC_EXAMPLES)}")
    example = MPC_EXAMPLES[args.name]
    out = prepare_directory(args.out if args.out is not None else DEFAULT_OUT / f"mpc_{example.name}")
    loop = (example.coarse if args.coarse else example.settings).run()
    summary = example.summary(loop)
    for line in format_report({f"closed loop {example.name}": summary}):
        echo(line)
    written = [out / "closed_loop.npz", out / "summary.json"]
    with replacing(written[0]) as handle:
        np.savez_compressed(handle, times=loop.times, states=loop.states, controls=loop.controls,
                            wall_s=loop.wall_s, iterations=loop.iterations,
                            fallback=np.array([s.fallback for s in loop.steps]))
    write_json(written[1], summary)
    if not args.no_plots:
        from ..viz.mpc import write_closed_loop_figures

        written += write_closed_loop_figures(example.figures(loop), out)
    echo(f"wrote {', '.join(p.name for p in written)} to {out}")
    return EXIT_OK


# ---- steps ---------------------------------------------------------------------------------------------------
def find_example(name: str) -> Example:
    """The bundled example ``name``; a ``UsageError`` suggesting the closest names otherwise."""
    examples = all_examples()
    if name not in examples:
        raise UsageError(unknown_example_message(name, examples))
    return examples[name]


def example_arguments(example: Example, *, coarse: bool, original: bool) -> dict[str, Any]:
    """The keyword arguments for the example's factory (and ``run``): its coarse grid, ``original=True``."""
    kwargs = dict(example.coarse) if coarse else {}
    if original:
        if not _has_original(example):
            having = [name for name, ex in all_examples().items() if _has_original(ex)]
            raise UsageError(f"example {example.name!r} has no original=True variant; examples with one: "
                             f"{', '.join(having)}")
        kwargs["original"] = True
    return kwargs


def check_scheme(example: Example, scheme: Scheme | None) -> None:
    """Refuse ``--scheme`` for examples that are valid with their own scheme only (``Example.fixed_scheme``)."""
    if scheme is not None and example.fixed_scheme and scheme != example.scheme:
        raise UsageError(f"example {example.name!r} works with {example.scheme!r} only ({example.fixed_scheme}); "
                         f"--scheme {scheme!r} is refused")


def solution_path(path: Path) -> Path:
    """The ``.npz`` that ``pyrobocop show PATH`` reads: PATH itself or ``PATH/solution.npz``."""
    expected = "expects a directory written by `pyrobocop solve` or the solution.npz in it"
    if path.is_dir():
        path = path / "solution.npz"
        if not path.is_file():
            raise UsageError(f"{path.parent} holds no solution.npz; `pyrobocop show` {expected}")
    elif not path.is_file():
        raise UsageError(f"{path}: no such file or directory; `pyrobocop show` {expected}")
    elif path.suffix.lower() == ".json":
        raise UsageError(f"{path} is a JSON summary, which holds no trajectories; `pyrobocop show` {expected} "
                         "(a .npz file)")
    elif path.suffix.lower() != ".npz":
        raise UsageError(f"{path} is not a .npz file; `pyrobocop show` {expected}")
    return path


def example_of(solution: Solution) -> tuple[Example | None, Any]:
    """The bundled example recorded in ``solution.example`` and its problem rebuilt from the recorded arguments;
    (None, None) with a warning when the solution records none, an unknown one, or arguments ``pyrobocop solve``
    does not write (the file is untrusted: only the example's own grids reach its factory): then generic figures."""
    name = solution.example.get("name")
    examples = all_examples()
    if name not in examples:
        what = f"names the unknown example {name!r}" if name else "records no bundled example"
        log.warning("the solution %s: drawing the generic figures only", what)
        return None, None
    example = examples[name]
    arguments = solution.example.get("arguments")
    if arguments not in _recordable_arguments(example):
        log.warning("the solution records arguments %r for example %r, which `pyrobocop solve` does not write: "
                    "drawing the generic figures only", arguments, name)
        return None, None
    return example, example.factory(**arguments)


def _recordable_arguments(example: Example) -> list[dict[str, Any]]:
    """Every ``example_arguments`` the command line can record for ``example``, as JSON gives them back."""
    found = []
    for coarse in (False, True):
        for original in (False, True):
            try:
                found.append(json_safe(example_arguments(example, coarse=coarse, original=original)))
            except UsageError:  # no original=True variant
                pass
    return found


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


def _has_original(example: Example) -> bool:
    """Whether the example's factory (and ``run``) take ``original=``: it has the original's model variant."""
    return all(_takes(fn, "original") for fn in (example.factory, example.run) if fn is not None)


def _takes(fn: Callable[..., Any], keyword: str) -> bool:
    accepted = _accepted_keywords(fn)
    return accepted is None or keyword in accepted


def _accepted_keywords(fn: Callable[..., Any]) -> set[str] | None:
    """Keyword names ``fn`` accepts; None when it takes ``**kwargs`` (anything goes)."""
    params = inspect.signature(fn).parameters.values()
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params):
        return None
    return {p.name for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}


def write_outputs(solution: Solution, out: Path) -> list[Path]:
    """``solution.npz`` (``Solution.save``) and ``summary.json`` (``Solution.metadata()``, strict JSON) in ``out``."""
    return [solution.save(out / "solution.npz"), write_json(out / "summary.json", solution.metadata())]


def write_plots(solution: Solution, example: Example, problem: Any, out: Path, gif: bool = False) -> list[Path]:
    """The generic figures, then the example's own (``example.plots(solution, problem, out)``, with ``gif=gif``
    when it takes that keyword), with a progress line before and a timing line after."""
    _headless_backend()
    from ..viz.plots import plot_solution

    echo(f"writing figures to {out}{' (with animation)' if gif else ''} ...")
    start = time.perf_counter()
    # An Example may carry variable labels ({"x": [...], "u": [...], "y": [...]}); the field is optional.
    written = plot_solution(solution, out, labels=getattr(example, "labels", None))
    if example.plots is not None:
        accepted = _accepted_keywords(example.plots)
        extra = {"gif": gif} if accepted is None or "gif" in accepted else {}
        written += [Path(p) for p in example.plots(solution, problem, out, **extra) or ()]
    echo(f"wrote {len(written)} figures in {time.perf_counter() - start:.1f} s")
    return written


def _headless_backend() -> None:
    """Example plots may use pyplot: pick Agg unless pyplot is already live or MPLBACKEND chooses a backend."""
    if "matplotlib.pyplot" not in sys.modules and not os.environ.get("MPLBACKEND"):
        import matplotlib

        matplotlib.use("Agg")


# ---- formatting ----------------------------------------------------------------------------------------------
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


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
