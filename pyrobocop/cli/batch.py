"""``pyrobocop batch``: run a study through the batch runner (local processes or a Dask cluster, resumable store)
and show a stored study without solving.

    pyrobocop batch run estimation [--realisations N] [--noise 1e-4,1e-2] [--sets 4] [--T 200] [--seed 0]
    pyrobocop batch run NAME|module:factory [--arg KEY=V1,V2 ...] [--seeds 0:10] [--scheme radau:3] [--coarse]
        common: [--store FILE] [--workers N | --scheduler ADDRESS] [--task-timeout S] [--retry-failed] [--quiet]
                [--out DIR]
    pyrobocop batch show STORE [--out DIR]

A study whose tasks did not all succeed exits 1 and says how many did not, and why; tasks that failed in an
earlier run are kept in the store and not run again unless ``--retry-failed``. ``batch show`` opens the store
read-only. A factory ``module:function`` is imported as ``python -m`` would: the working directory first.
"""

from __future__ import annotations

import argparse
import ast
import itertools
import math
import os
import shlex
import sys
import urllib.parse
from collections import Counter
from pathlib import Path
from typing import Any

from ..batch import STATUSES, BatchInterrupted, Store, Task, run_batch
from ..batch.task import resolve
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
    where.add_argument("--workers", type=_count(0), metavar="N",
                       help="local worker processes (default: the cores; 0 = in this process)")
    where.add_argument("--scheduler", type=_scheduler, metavar="ADDRESS",
                       help="a Dask scheduler, e.g. tcp://scheduler-host:8786 (pip install 'pyrobocop[dask]')")
    run.add_argument("--task-timeout", type=_seconds, metavar="S",
                     help="time limit of each task [s]: a task past it is recorded as 'timeout' and its worker "
                          "replaced (default: none)")
    run.add_argument("--retry-failed", action="store_true",
                     help="run again the stored tasks that did not succeed (without it they are kept as they are)")
    run.add_argument("--quiet", action="store_true", help="no progress bar or per-task lines")
    run.add_argument("--out", type=Path, metavar="DIR",
                     help=f"where the estimation study's table and figure go (default {default_out}/batch/STUDY)")
    est = run.add_argument_group("the estimation study")
    est.add_argument("--realisations", type=_count(1), default=10, metavar="N", help="noise draws per set and level")
    est.add_argument("--noise", type=_floats, metavar="S1,S2", help="noise std levels (default the paper's four)")
    est.add_argument("--sets", type=_count(1), default=4, metavar="N", help="parameter sets sampled")
    est.add_argument("--T", type=_count(1), default=200, metavar="T", help="elements of the estimation grid")
    est.add_argument("--seed", type=_count(0), default=0, help="seed of the parameter sets and the noise")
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
               "retry_failed": args.retry_failed, "quiet": args.quiet, "task_timeout_s": args.task_timeout}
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
    return _report_failures(study.tasks)


def _run_sweep(args, options, usage_error) -> int:
    from ..examples.registry import all_examples

    examples = all_examples()
    grid = _grid(args.arg, usage_error)
    seeds = args.seeds if args.seeds is not None else [None]
    if args.study in examples:
        reason = examples[args.study].unavailable()
        if reason and args.scheduler is None:  # a cluster's workers may have what this machine lacks
            raise usage_error(reason)
        base = dict(examples[args.study].coarse) if args.coarse else {}
        tasks = [Task.example(args.study, {**base, **point}, scheme=args.scheme, seed=seed)
                 for point in grid for seed in seeds]
    elif ":" in args.study:
        _import_like_python_m(args.study, usage_error, on_dask=args.scheduler is not None)
        tasks = [Task.problem(args.study, point, scheme=args.scheme, seed=seed) for point in grid for seed in seeds]
    else:
        raise usage_error(f"unknown study {args.study!r}: expected '{ESTIMATION}', an example name "
                          f"({', '.join(examples)}) or a factory 'package.module:function'")
    result = run_batch(tasks, **options, study={"study": args.study})
    _echo(_records_table(result.records))
    _echo(result.summary())
    return _report_failures(result.records)


def _report_failures(records, *, hint: bool = True) -> int:
    """Say how many tasks did not succeed and why (the first few), and that stored ones are not run again without
    --retry-failed; EXIT_FAILED when any did not succeed."""
    bad = [r for r in records if not r.success]
    if not bad:
        return EXIT_OK
    counts = Counter(r.status for r in bad)
    _echo(f"{len(bad)} of {len(records)} tasks did not succeed "
          f"({', '.join(f'{counts[s]} {s}' for s in STATUSES if counts[s])}):")
    shown = 5
    for r in bad[:shown]:
        _echo(f"  {r.label}: {r.status}: {_reason(r)}")
    if len(bad) > shown:
        _echo(f"  ... and {len(bad) - shown} more (`pyrobocop batch show STORE` lists every task)")
    stored = sum(r.stored for r in bad)
    if stored and hint:
        what = "all of them were" if stored == len(bad) else f"{stored} of them were"
        _echo(f"{what} in the store from an earlier run and not run again: --retry-failed runs them again")
    return EXIT_FAILED


def _reason(record) -> str:
    if record.status in ("solved", "failed"):
        return record.solver_status
    lines = [line for line in record.error.splitlines() if line.strip()]
    return lines[-1].strip() if lines else "(no error text)"


def _import_like_python_m(target: str, usage_error, *, on_dask: bool) -> None:
    """Put the working directory first on the import path, as ``python -m`` does (the ``pyrobocop`` script's own
    directory is there instead), so that local workers (forked, or spawned with this ``sys.path``) import the
    user's ``module:function`` from where the command runs; check that it imports here."""
    cwd = os.getcwd()
    if not any(os.path.abspath(p or os.curdir) == cwd for p in sys.path[:1]):
        sys.path.insert(0, cwd)
    try:
        resolve(target)
    except (ImportError, AttributeError, TypeError, ValueError) as exc:
        where = ("; Dask workers import it in their own processes as well: install it there or upload it with "
                 "Client.upload_file") if on_dask else ""
        raise usage_error(f"cannot import the factory {target!r} ({type(exc).__name__}: {exc}){where}") from None


def _show(args, usage_error, default_out: Path) -> int:
    if not args.store.is_file():
        raise usage_error(f"{args.store}: no such store (a SQLite file written by `pyrobocop batch run`)")
    with Store(args.store, readonly=True) as store:  # never modifies the file
        identity = store.get_meta("study") or {}
        records = store.records()
    if not isinstance(identity, dict):
        raise usage_error(f"{args.store}: its study identity is not a JSON object")
    name = str(identity.get("study", args.store.stem))
    out = args.out if args.out is not None else default_out / "batch" / args.store.stem
    from ..examples import cartpole_softwalls_study as mc

    if name == mc.STUDY_NAME:
        study = mc.EstimationStudy.from_store(args.store)
        total = len(study.params) * (1 + len(study.noise_levels) * study.n_realisations)
        _echo(f"{args.store}: {len(study.records) + len(study.noise_free)} of {total} estimates stored "
              f"({len(study.tasks)} tasks stored)")
        _print_estimation(study, out)
        _report_failures(study.tasks)
        return EXIT_OK
    _echo(_records_table(records))
    counts = {s: sum(r.status == s for r in records) for s in STATUSES}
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
    """Noise levels: finite numbers > 0 separated by commas."""
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"{text!r}: expected numbers separated by commas") from exc
    if not all(math.isfinite(v) and v > 0 for v in values):
        raise argparse.ArgumentTypeError(f"{text!r}: expected finite numbers > 0 (noise standard deviations)")
    return values


def _count(least: int):
    """An argparse type: an integer >= ``least``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < least:
            raise argparse.ArgumentTypeError(f"{text!r}: expected an integer >= {least}")
        return value

    parse.__name__ = f"integer >= {least}"
    return parse


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{text!r}: expected a number of seconds > 0")
    return value


#: what a Dask scheduler address may start with (distributed's comm protocols)
_PROTOCOLS = ("tcp", "tls", "ws", "wss", "ucx", "inproc")


def _scheduler(text: str) -> str:
    """A Dask scheduler address ``PROTOCOL://HOST:PORT`` (or ``HOST:PORT``, TCP)."""
    expected = f"{text!r}: expected a Dask scheduler address PROTOCOL://HOST:PORT such as tcp://scheduler-host:8786"
    address = text.strip()
    if "://" not in address:
        address = "tcp://" + address
    try:
        parts = urllib.parse.urlsplit(address)
        port = parts.port
    except ValueError:
        raise argparse.ArgumentTypeError(expected) from None
    if parts.scheme == "inproc":
        return text.strip()
    if parts.scheme not in _PROTOCOLS or not parts.hostname or port is None or parts.path not in ("", "/") \
            or any(c.isspace() for c in address):
        raise argparse.ArgumentTypeError(expected)
    return text.strip()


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
