"""``pyrobocop batch``: run a study through the batch runner (local processes or a Dask cluster, resumable store)
and show a stored study without solving.

    pyrobocop batch run estimation [--realisations N] [--noise 1e-4,1e-2] [--sets 4] [--T 200] [--seed 0]
    pyrobocop batch run NAME|module:factory [--arg KEY=V1,V2 ...] [--seeds 0:10] [--scheme radau:3] [--coarse]
        common: [--store FILE] [--workers N | --scheduler ADDRESS] [--retry-failed] [--quiet] [--out DIR]
    pyrobocop batch show STORE [--out DIR]
"""

from __future__ import annotations

import argparse
import ast
import itertools
import shlex
from pathlib import Path
from typing import Any

from ..batch import BatchInterrupted, Store, Task, run_batch
from ..results.files import prepare_directory
from ..results.text import terminal_text

EXIT_OK, EXIT_FAILED, EXIT_INTERRUPTED = 0, 1, 130
ESTIMATION = "estimation"


def add_parser(sub: Any, parse_scheme: Any, default_out: Path) -> None:
    batch = sub.add_parser("batch", help="run a study of many solves (resumable store, local workers or Dask)")
    commands = batch.add_subparsers(dest="batch_command", required=True, metavar="SUBCOMMAND")
    run = commands.add_parser("run", help="run a study (again: finished tasks in the store are skipped)")
    run.add_argument("study", metavar="STUDY",
                     help=f"'{ESTIMATION}' (the Monte Carlo estimation study), an example name, or a problem "
                          "factory 'package.module:function'")
    run.add_argument("--store", type=Path, metavar="FILE",
                     help=f"SQLite store (default {default_out}/batch/STUDY.sqlite); the same store resumes")
    where = run.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, metavar="N", help="local worker processes (default: the cores)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="a Dask scheduler, e.g. tcp://10.0.0.5:8786 (pip install 'pyrobocop[dask]')")
    run.add_argument("--retry-failed", action="store_true", help="run again the tasks that did not succeed")
    run.add_argument("--quiet", action="store_true", help="no progress bar or per-task lines")
    run.add_argument("--out", type=Path, metavar="DIR",
                     help=f"where the estimation study's table and figure go (default {default_out}/batch/STUDY)")
    est = run.add_argument_group("the estimation study")
    est.add_argument("--realisations", type=int, default=10, metavar="N", help="noise draws per set and level")
    est.add_argument("--noise", type=_floats, metavar="S1,S2", help="noise std levels (default the paper's four)")
    est.add_argument("--sets", type=int, default=4, metavar="N", help="parameter sets sampled")
    est.add_argument("--T", type=int, default=200, metavar="T", help="elements of the estimation grid")
    est.add_argument("--seed", type=int, default=0, help="seed of the parameter sets and the noise")
    sweep = run.add_argument_group("an example or a factory")
    sweep.add_argument("--arg", action="append", default=[], metavar="KEY=V1,V2",
                       help="factory argument values (Python literals); several --arg sweep their product")
    sweep.add_argument("--seeds", type=_seeds, metavar="A:B", help="seeds A..B-1 (or a list 1,5,7), one task each")
    sweep.add_argument("--scheme", type=parse_scheme, metavar="SCHEME", help="radau:K, legendre:K or explicit")
    sweep.add_argument("--coarse", action="store_true", help="an example's small test grid")
    show = commands.add_parser("show", help="print a stored study's results and redraw its figure; no solving")
    show.add_argument("store", type=Path, metavar="STORE")
    show.add_argument("--out", type=Path, metavar="DIR", help=f"figure directory (default {default_out}/batch/NAME)")


def cmd_batch(args: argparse.Namespace, usage_error: type[Exception], default_out: Path) -> int:
    if args.batch_command == "show":
        return _show(args, usage_error, default_out)
    study_name = args.study.replace(":", "_").replace(".", "_")
    store = args.store if args.store is not None else default_out / "batch" / f"{study_name}.sqlite"
    out = args.out if args.out is not None else default_out / "batch" / study_name
    options = {"store": store, "workers": args.workers, "scheduler": args.scheduler,
               "retry_failed": args.retry_failed, "quiet": args.quiet}
    try:
        if args.study == ESTIMATION:
            prepare_directory(out)  # an unusable --out fails before solving
            return _run_estimation(args, options, out)
        return _run_sweep(args, options, usage_error)
    except BatchInterrupted as exc:
        command = shlex.join(["pyrobocop", *getattr(args, "argv", [])])
        _echo(f"\n{exc}.\nresume with: {command}")
        return EXIT_INTERRUPTED


def _run_estimation(args, options, out: Path) -> int:
    from ..examples import cartpole_softwalls_study as mc

    noise = args.noise if args.noise is not None else mc.NOISE_LEVELS
    study = mc.estimation_study(args.realisations, noise, n_sets=args.sets, seed=args.seed, T=args.T,
                                **{**options, "workers": 2 if options["workers"] is None else options["workers"]})
    _echo(f"store: {options['store']}")
    _print_estimation(study, out)
    return EXIT_OK if all(r.success for r in study.records + study.noise_free) else EXIT_FAILED


def _run_sweep(args, options, usage_error) -> int:
    from ..examples.registry import all_examples

    examples = all_examples()
    grid = _grid(args.arg, usage_error)
    seeds = args.seeds if args.seeds is not None else [None]
    if args.study in examples:
        base = dict(examples[args.study].coarse) if args.coarse else {}
        tasks = [Task.example(args.study, {**base, **point}, scheme=args.scheme, seed=seed)
                 for point in grid for seed in seeds]
    elif ":" in args.study:
        tasks = [Task.problem(args.study, point, scheme=args.scheme, seed=seed) for point in grid for seed in seeds]
    else:
        raise usage_error(f"unknown study {args.study!r}: expected '{ESTIMATION}', an example name "
                          f"({', '.join(examples)}) or a factory 'package.module:function'")
    result = run_batch(tasks, **options, study={"study": args.study})
    _echo(_records_table(result.records))
    _echo(result.summary())
    return EXIT_OK if result.succeeded else EXIT_FAILED


def _show(args, usage_error, default_out: Path) -> int:
    if not args.store.is_file():
        raise usage_error(f"{args.store}: no such store (a SQLite file written by `pyrobocop batch run`)")
    with Store(args.store) as store:
        identity = store.get_meta("study") or {}
        records = store.records()
    name = str(identity.get("study", args.store.stem))
    out = args.out if args.out is not None else default_out / "batch" / args.store.stem
    from ..examples import cartpole_softwalls_study as mc

    if name == mc.STUDY_NAME:
        study = mc.EstimationStudy.from_store(args.store)
        total = len(study.params) * (1 + len(study.noise_levels) * study.n_realisations)
        _echo(f"{args.store}: {len(study.records) + len(study.noise_free)} of {total} estimates stored")
        _print_estimation(study, out)
        return EXIT_OK
    _echo(_records_table(records))
    counts = {s: sum(r.status == s for r in records) for s in ("solved", "failed", "error", "crashed")}
    _echo(f"{args.store}: study {name!r}, {len(records)} tasks stored "
          f"({', '.join(f'{n} {s}' for s, n in counts.items())})")
    return EXIT_OK


def _print_estimation(study, out: Path) -> None:
    from ..viz.figure import save_figure

    _echo("Relative errors |p̂ − p|/p per set and noise level:\n")
    _echo(study.table())
    _echo("\nAll sets pooled:\n")
    _echo(study.pooled_table())
    n = study.n_realisations
    path = save_figure(study.figure(title=f"cart-pole with soft walls: relative estimation errors, "
                                   f"{n} noise realisation{'s' if n != 1 else ''} per box"),
                       Path(out) / "estimation_errors.png")
    _echo(f"wrote {path}")


def _records_table(records) -> str:
    width = max([len(r.label) for r in records] + [4])
    lines = [f"{'task':<{width}}  {'status':<8} {'objective':>12} {'iter':>5} {'wall s':>7}  solver status / error"]
    for r in records:
        detail = r.solver_status if r.status in ("solved", "failed") else (r.error.splitlines() or [""])[-1]
        lines.append(f"{r.label:<{width}}  {r.status:<8} {r.objective:>12.6g} {r.iterations:>5} {r.wall_s:>7.2f}  "
                     f"{detail}")
    return "\n".join(lines)


def _grid(specs: list[str], usage_error) -> list[dict[str, Any]]:
    """``["x0=1,2", "T=20"]`` -> the product [{x0: 1, T: 20}, {x0: 2, T: 20}]."""
    axes = []
    for spec in specs:
        key, sep, values = spec.partition("=")
        if not sep or not key.isidentifier():
            raise usage_error(f"--arg {spec!r}: expected KEY=V1,V2 (Python literals)")
        try:
            parsed = [ast.literal_eval(v) for v in _split(values)]
        except (ValueError, SyntaxError):
            parsed = None
        if not parsed:
            raise usage_error(f"--arg {spec!r}: values must be Python literals separated by commas")
        axes.append([(key, v) for v in parsed])
    return [dict(point) for point in itertools.product(*axes)]


def _split(text: str) -> list[str]:
    """Commas split values, except inside brackets: ``(1, 2),(3, 4)`` is two values."""
    parts, depth, cur = [], 0, ""
    for ch in text:
        depth += ch in "([{"
        depth -= ch in ")]}"
        if ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
        else:
            cur += ch
    return [p for p in parts + [cur] if p.strip()]


def _floats(text: str) -> tuple[float, ...]:
    try:
        return tuple(float(v) for v in text.split(","))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"{text!r}: expected numbers separated by commas") from exc


def _seeds(text: str) -> list[int]:
    try:
        if ":" in text:
            a, b = text.split(":")
            return list(range(int(a), int(b)))
        return [int(v) for v in text.split(",")]
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"{text!r}: expected A:B (seeds A..B-1) or a list 1,5,7") from exc


def _echo(text: str = "") -> None:
    """Print for a terminal: labels and errors read from a store are shown literally (escapes neutralised)."""
    print(terminal_text(text))
