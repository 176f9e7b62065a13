"""The ``pyrobocop`` command: list the bundled examples, solve one, re-plot a saved solution.

Thin by design: parse the arguments, call the public API, write files (each atomically, never through a symbolic
link: ``pyrobocop.results.files``). This module parses and dispatches; ``cli.examples`` resolves the named example,
``cli.output`` prints and writes. Exit codes:

* 0: solved;
* 1: the solve failed (its last iterate is still written, marked failed) or the problem raised a pyrobocop error;
* 2: bad input: usage, an unknown example, options the example cannot take, an output location that cannot be
  written (checked before solving), a file that is not a readable solution;
* 130: interrupted (Ctrl-C). Files are written only after the solve ends, so an interrupted solve writes nothing.

    pyrobocop examples
    pyrobocop solve NAME [--out DIR] [--coarse] [--original] [--quiet] [--scheme radau:3|legendre:2|explicit]
                         [--no-plots | --gif] [--starts N [--workers W]] [--guess G] [--diagnose]
    pyrobocop show DIR | FILE.npz [--out DIR] [--force] [--gif]        (alias: pyrobocop plot)
    pyrobocop mpc [NAME] [--out DIR] [--coarse] [--quiet] [--no-plots] [--solver S]
    pyrobocop batch run STUDY [...] | pyrobocop batch show STORE    (see cli/batch.py)
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import os
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .._version import __version__
from ..errors import IncompatibleOptionsError, OutputPathError, PyRoboCOPError, SolutionFileError
from ..examples.registry import IMPORT_NAMES, all_examples, install_hint
from ..nlp.fatrop import Fatrop
from ..nlp.rti import RTI
from ..results.files import prepare_directory, replacing, write_json
from ..results.solution import Solution
from ..results.text import terminal_text
from ..transcription import schemes
from ..transcription.schemes import Scheme
from . import batch, search
from .examples import (
    check_available,
    check_scheme,
    example_arguments,
    example_of,
    find_example,
    has_animation,
    has_original,
    solve_example,
)
from .output import echo, format_report, print_solution, write_outputs, write_plots
from .usage import UsageError

#: packages of the extras (pyproject.toml) an example may need: missing, they are a message, not a traceback
OPTIONAL_PACKAGES = frozenset(IMPORT_NAMES.values())

#: ``pyrobocop mpc --solver`` choices (docs/mpc.md: which wins where).
MPC_SOLVERS = {"ipopt": None, "fatrop": Fatrop(), "rti-qpoases": RTI(), "rti-hpipm": RTI(qpsol="hpipm")}

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130
EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE, what a shell reports for a writer whose reader went away
DEFAULT_OUT = Path("pyrobocop-out")
#: ``pyrobocop show DIR`` draws into ``DIR/SHOW_DIR`` unless ``--out`` says otherwise.
SHOW_DIR = "show"
#: Files ``pyrobocop solve`` writes besides figures; a directory holding one is never drawn into without --force.
SOLVE_FILES = ("solution.npz", "summary.json")


# ---- argument parsing ----------------------------------------------------------------------------------------
def parse_scheme(text: str) -> Scheme:
    """``--scheme``: ``transcription.schemes.parse_scheme`` with argparse's error type."""
    try:
        return schemes.parse_scheme(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pyrobocop", description="Optimal control of DAE systems with IPOPT.")
    parser.add_argument("--version", action="version", version=f"pyrobocop {__version__}")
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
    solve.add_argument("--starts", type=int, metavar="N",
                       help="solve from N starts (the class's guess, perturbed and random ones) and keep the best")
    solve.add_argument("--workers", type=int, default=0, metavar="W", help="worker processes for --starts")
    solve.add_argument("--guess", choices=("class", "linear", "rollout", "continuation", "auto"),
                       help="the starting guess (docs/guesses.md; auto: class, then the others until one succeeds)")
    solve.add_argument("--diagnose", action="store_true",
                       help="say which constraints conflict (done anyway when the solve fails as infeasible)")
    solve.add_argument("--gif", action="store_true",
                       help="also write the example's animation (GIF), for examples that have one")
    mpc = sub.add_parser("mpc", help="run a closed-loop MPC example; write closed_loop.npz, summary.json, plots")
    mpc.add_argument("name", metavar="NAME", nargs="?", help="the example (omit to list them)")
    mpc.add_argument("--out", type=Path, metavar="DIR", help=f"output directory (default {DEFAULT_OUT}/mpc_NAME)")
    mpc.add_argument("--coarse", action="store_true", help="a short run (the tests' settings)")
    mpc.add_argument("--quiet", action="store_true", help="no progress lines")
    mpc.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    mpc.add_argument("--solver", choices=tuple(MPC_SOLVERS), default="ipopt",
                     help="the controller's solver (default ipopt; rti-*: one SQP step per sample)")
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
        code = commands[args.command](args)
        sys.stdout.flush()  # a closed pipe (`pyrobocop examples | head`) surfaces here, not at interpreter exit
        return code
    except BrokenPipeError:
        # The reader stopped listening: not an error of ours. Point stdout at devnull so the interpreter's final
        # flush does not print a second traceback.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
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
        if has_animation(example):
            first += " [--gif]"
        if has_original(example):
            first += " [--original]"
        missing = example.missing()
        if missing:
            first += f" [needs {', '.join(missing)}: {install_hint(missing)}]"
        echo(f"{name:<{width}}  {first}")
    return EXIT_OK


def cmd_solve(args: argparse.Namespace) -> int:
    example = find_example(args.name)
    check_available(example)
    kwargs = example_arguments(example, coarse=args.coarse, original=args.original)
    check_scheme(example, args.scheme)
    search.check_search(example, args.starts, args.diagnose, args.guess)
    out = prepare_directory(args.out if args.out is not None else DEFAULT_OUT / example.name)
    if args.starts is not None:
        problem, solution = search.multistart_example(example, kwargs, args.scheme, args.starts, args.workers)
    elif args.guess is not None:
        problem, solution = search.guessed_example(example, kwargs, args.scheme, args.guess, verbose=not args.quiet)
    else:
        problem, solution = solve_example(example, kwargs, scheme=args.scheme, verbose=not args.quiet)
    solution = dataclasses.replace(solution, example={"name": example.name, "arguments": kwargs})
    print_solution(solution, blank_line=not args.quiet)
    solution, diagnosed = search.maybe_diagnose(example, kwargs, args.scheme, problem, solution, args.diagnose, out)
    written = write_outputs(solution, out) + diagnosed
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
    settings = example.coarse if args.coarse else example.settings
    try:
        loop = dataclasses.replace(settings, solver=MPC_SOLVERS[args.solver]).run()
    except ImportError as exc:
        if exc.name not in OPTIONAL_PACKAGES:
            raise
        raise UsageError(f"the MPC example {example.name!r} cannot run here: {exc}") from None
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


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
