"""``run_batch``: run a study's tasks locally (worker processes) or on Dask, with an optional resumable store."""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import IncompatibleOptionsError
from .local import run_in_process, run_local
from .progress import Progress
from .store import Store, TaskRecord, UnstorableResult, storable, unstorable
from .task import CRASHED, ERROR, SOLVED, STATUSES, TIMEOUT, Outcome, Task, check_timeout

log = logging.getLogger("pyrobocop.batch")


class BatchInterrupted(KeyboardInterrupt):
    """Ctrl-C during ``run_batch``: the workers are ended, every finished task is in the store. ``done`` of
    ``total`` tasks are finished; ``store`` is the store's path (None without a store)."""

    def __init__(self, done: int, total: int, store: Path | None) -> None:
        self.done, self.total, self.store = done, total, store
        where = f"in {store}; run the same study with the same store again to resume" if store else \
            "(no store: nothing is kept; pass store= to make a study resumable)"
        super().__init__(f"interrupted: {done} of {total} tasks finished {where}")


@dataclass(frozen=True, eq=False)
class BatchResult:
    """Every task's record in the order of the tasks given. ``ran`` tasks ran in this call, the others came from
    the store; ``backend`` is ``"in-process"``, ``"local"`` or ``"dask"`` with ``workers`` workers."""

    records: tuple[TaskRecord, ...]
    wall_s: float
    workers: int
    backend: str
    ran: int
    store: Path | None = None

    def __len__(self) -> int:
        return len(self.records)

    def __iter__(self):
        return iter(self.records)

    def count(self, status: str) -> int:
        if status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}; got {status!r}")
        return sum(r.status == status for r in self.records)

    @property
    def succeeded(self) -> bool:
        return all(r.success for r in self.records)

    def get(self, key: str) -> TaskRecord:
        for r in self.records:
            if r.key == key:
                return r
        raise KeyError(f"no task with key {key!r}")

    def table(self) -> Any:
        """The records as a typed table: a pandas ``DataFrame`` when pandas is installed, otherwise a list of dicts
        (``TaskRecord.row()``)."""
        rows = [r.row() for r in self.records]
        try:
            import pandas
        except ImportError:
            return rows
        return pandas.DataFrame(rows)

    def summary(self) -> str:
        counts = ", ".join(f"{self.count(s)} {s}" for s in STATUSES)
        where = f"; store {self.store}" if self.store else ""
        if not self.ran:
            return f"{len(self.records)} tasks ({counts}); all {len(self.records)} tasks were in the store{where}"
        return (f"{len(self.records)} tasks ({counts}); {self.ran} ran in {self.wall_s:.1f} s on {self.workers} "
                f"{self.backend} worker{'s' if self.workers != 1 else ''}{where}")


def run_batch(tasks: Sequence[Task], *, store: str | Path | Store | None = None, workers: int | None = None,
              scheduler: Any = None, retry_failed: bool = False, study: Mapping[str, Any] | None = None,
              progress: bool | None = None, quiet: bool = False, task_timeout_s: float | None = None) -> BatchResult:
    """Run every task; returns a ``BatchResult`` (records in task order).

    ``workers``: local worker processes (default: the cores, ``os.cpu_count()``, no more than there are tasks);
    ``workers=0`` runs the tasks one by one in this process (no isolation from crashes; for debugging).
    ``scheduler``: a Dask scheduler address or ``distributed.Client``: run on that cluster instead
    (``pip install 'pyrobocop[dask]'``). ``store``: a SQLite file (or ``Store``) that receives each task's row as it
    finishes; tasks already in it are skipped (those that did not succeed too, unless ``retry_failed``), so a study
    interrupted at any moment resumes where it stopped. ``study``: JSON-able identity of the study recorded in the
    store (a store of another study is refused). ``progress``: live bar (True), log lines (False), or a bar only on a
    terminal (None); ``quiet``: neither, only a line when the study starts and a heartbeat at most every
    ``progress.HEARTBEAT_S`` seconds (logger ``pyrobocop.batch``, INFO). Ctrl-C raises ``BatchInterrupted`` after
    ending the workers.
    ``task_timeout_s``: the time limit of every task without its own ``Task.timeout_s`` (None: no limit). A task
    past its limit is recorded as ``TIMEOUT``; its local worker process is killed and replaced. On Dask the limit
    counts from the task's start on a worker; the task is cancelled and its worker restarted (by its nanny; tasks
    running beside it on that worker are rescheduled by Dask). ``workers=0`` cannot stop a task: a time limit
    there is refused. A task's outcome that the store cannot hold (``store.UnstorableResult``) is recorded as that
    task's ``ERROR``; the study carries on.
    """
    tasks = list(tasks)
    for t in tasks:
        if not isinstance(t, Task):
            raise TypeError(f"run_batch takes Task objects (Task.problem, Task.example, Task.call); got {t!r}")
    keys = [t.key for t in tasks]
    seen: dict[str, str] = {}
    for t, k in zip(tasks, keys, strict=True):
        if k in seen:
            raise ValueError(f"tasks {seen[k]!r} and {t.label!r} have the same inputs (key {k}); a study runs each "
                             "task once")
        seen[k] = t.label
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, (int, np.integer))
                                or workers < 0):
        raise ValueError(f"workers must be an integer >= 0 (0 = in this process); got {workers!r}")
    default = check_timeout(task_timeout_s, "run_batch")
    limits = [t.timeout_s if t.timeout_s is not None else default for t in tasks]
    if workers == 0 and scheduler is None and any(v is not None for v in limits):
        raise IncompatibleOptionsError(
            "run_batch: workers=0 runs the tasks in this process, where a task cannot be stopped; a time limit "
            "(task_timeout_s or Task.timeout_s) needs worker processes (workers >= 1) or Dask")
    own_store = store is not None and not isinstance(store, Store)
    db = Store(store) if own_store else store
    try:
        if db is not None and study is not None:
            db.claim(study)
        return _run(tasks, keys, limits, db, workers, scheduler, retry_failed, progress, quiet)
    finally:
        if own_store:
            db.close()


def _run(tasks, keys, limits, db, workers, scheduler, retry_failed, progress, quiet) -> BatchResult:
    start = time.perf_counter()
    stored = db.statuses() if db is not None else {}
    todo = [i for i, k in enumerate(keys)
            if k not in stored or (retry_failed and stored[k] != SOLVED)]
    fresh: dict[int, TaskRecord] = {}
    bar = Progress(len(tasks), len(tasks) - len(todo), bar=progress, quiet=quiet)

    def done(i: int, outcome: Outcome) -> None:
        key, label, inputs = keys[i], tasks[i].label, tasks[i].inputs()
        record, row = storable(key, label, inputs, outcome)
        if db is not None:
            try:
                db.put(record, row)
            except UnstorableResult as exc:  # e.g. above SQLite's size limit: the task's error, the study goes on
                record = unstorable(key, label, inputs, outcome, exc)
                db.put(record)
        fresh[i] = record
        for text in record.warnings:
            bar.log(logging.WARNING, "%s", text)
        if record.status in (ERROR, CRASHED, TIMEOUT):
            bar.log(logging.WARNING, "%s %s: %s", record.label, record.status,
                    record.error.splitlines()[-1] if record.error else "")
        bar.update(record)

    if scheduler is not None:
        from .dask import run_dask

        backend, n = "dask", 0
    else:
        n = min((os.cpu_count() or 1) if workers is None else int(workers), len(todo))
        backend = "in-process" if n == 0 or workers == 0 else "local"
    try:
        if not todo:
            pass
        elif backend == "dask":
            n = run_dask(tasks, todo, done, scheduler, limits)
        elif backend == "in-process":
            run_in_process(tasks, todo, done)
        else:
            run_local(tasks, todo, done, n, limits)
    except KeyboardInterrupt:
        bar.close()
        raise BatchInterrupted(len(tasks) - len(todo) + len(fresh), len(tasks),
                               db.path if db is not None else None) from None
    bar.close()
    if db is not None:  # every returned record as stored: a resumed study returns what an uninterrupted one does
        # (read in one pass; the tasks that ran now keep this run's payload)
        from_store = {r.key: r for r in db.records(keys)}
        records = [replace(from_store[k], stored=False, payload=fresh[i].payload) if i in fresh else from_store[k]
                   for i, k in enumerate(keys)]
    else:
        records = [fresh[i] for i in range(len(tasks))]
    result = BatchResult(tuple(records), time.perf_counter() - start, max(n, 1) if backend != "in-process" else 1,
                         backend, len(fresh), db.path if db is not None else None)
    if not quiet and todo:
        log.info("%s", result.summary())
    return result
