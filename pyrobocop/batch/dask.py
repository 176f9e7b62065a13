"""Dask distributed: the same tasks on a cluster's workers (``scheduler=`` an address such as
``tcp://host:8786``, or a ``distributed.Client``). Optional: ``pip install 'pyrobocop[dask]'``; imported only here.

Tasks travel by (cloud)pickle; the workers need pyrobocop and everything the tasks import. A worker that dies is
Dask's business first (it retries the task elsewhere, up to ``distributed.scheduler.allowed-failures``); a task that
keeps killing workers comes back as ``KilledWorker`` and is recorded as crashed.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from ..errors import IncompatibleOptionsError
from .task import CRASHED, ERROR, Outcome, Task, execute


def import_distributed():
    try:
        import distributed
    except ImportError as exc:
        raise IncompatibleOptionsError(
            "scheduler= runs the study on Dask distributed, which is not installed: pip install 'pyrobocop[dask]' "
            "(or pip install 'dask[distributed]')") from exc
    return distributed


def run_dask(tasks: Sequence[Task], indices: Sequence[int], on_done: Callable[[int, Outcome], None],
             scheduler: Any) -> int:
    """Submit the tasks to the cluster, call ``on_done(i, outcome)`` here as each finishes; returns the number of
    workers the cluster had. Unfinished tasks are cancelled on any exception (Ctrl-C included)."""
    distributed = import_distributed()
    own = not isinstance(scheduler, distributed.Client)
    try:
        client = distributed.Client(scheduler, timeout="20s") if own else scheduler
    except OSError as exc:
        raise IncompatibleOptionsError(f"cannot reach the Dask scheduler at {scheduler!r}: {exc}") from exc
    futures = {}
    try:
        n_workers = len(client.scheduler_info().get("workers", {}))
        for i in indices:
            futures[client.submit(execute, tasks[i], key=f"pyrobocop-{tasks[i].key}-{i}", pure=False)] = i
        for future in distributed.as_completed(futures):
            i = futures.pop(future)
            try:
                outcome = future.result()
            except distributed.KilledWorker as exc:
                outcome = Outcome(status=CRASHED, error=f"the task killed every Dask worker it ran on: {exc}")
            except Exception as exc:  # noqa: BLE001 - the task could not be sent or its result not received
                outcome = Outcome(status=ERROR, error=f"{type(exc).__name__}: {exc}")
            on_done(i, outcome)
        return n_workers
    finally:
        if futures:
            client.cancel(list(futures))
        if own:
            client.close()
