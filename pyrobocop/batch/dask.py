"""Dask distributed: the same tasks on a cluster's workers (``scheduler=`` an address such as
``tcp://scheduler-host:8786``, or a ``distributed.Client``). Optional: ``pip install 'pyrobocop[dask]'``; imported
only here.

Tasks travel by (cloud)pickle; the workers need pyrobocop and everything the tasks import (a factory given as
``"module:name"`` is imported on the worker, in the worker's own directory and ``sys.path``: install the module
there or ``client.upload_file("module.py")``). A worker that dies is Dask's business first (it retries the task
elsewhere, up to ``distributed.scheduler.allowed-failures``); a task that keeps killing workers comes back as
``KilledWorker`` and is recorded as crashed.

Time limits: a Dask worker runs tasks in threads, which cannot be stopped. A task with a limit announces its start
(a worker event); once it has run longer than its limit, it is recorded as a timeout, its future is cancelled
and its worker restarted (``Client.restart_workers``: the nanny starts a fresh process; other tasks that were
running on that worker are rescheduled by Dask). A worker without a nanny cannot be restarted: the task's thread
then runs on until it returns, and a warning says so.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Sequence
from typing import Any

from ..errors import IncompatibleOptionsError
from .task import CRASHED, ERROR, TIMEOUT, Outcome, Task, execute

log = logging.getLogger("pyrobocop.batch")
#: the worker event a time-limited task logs when it starts
START_TOPIC = "pyrobocop-task-start"
#: how often [s] the client looks for tasks past their limit
POLL_S = 0.05


def import_distributed():
    try:
        import distributed
    except ImportError as exc:
        raise IncompatibleOptionsError(
            "scheduler= runs the study on Dask distributed, which is not installed: pip install 'pyrobocop[dask]' "
            "(or pip install 'dask[distributed]')") from exc
    return distributed


def execute_announced(task: Task, key: str) -> Outcome:
    """``execute`` on a Dask worker, after telling the client (a ``START_TOPIC`` event) when and where it starts."""
    from distributed import get_worker

    worker = get_worker()
    worker.log_event(START_TOPIC, {"key": key, "worker": worker.address})
    return execute(task)


def run_dask(tasks: Sequence[Task], indices: Sequence[int], on_done: Callable[[int, Outcome], None],
             scheduler: Any, limits: Sequence[float | None] | None = None) -> int:
    """Submit the tasks to the cluster, call ``on_done(i, outcome)`` here as each finishes; returns the number of
    workers the cluster had. ``limits[i]``: task i's time limit [s] or None (module doc). Unfinished tasks are
    cancelled on any exception (Ctrl-C included)."""
    distributed = import_distributed()
    own = not isinstance(scheduler, distributed.Client)
    try:
        client = distributed.Client(scheduler, timeout="20s") if own else scheduler
    except OSError as exc:
        raise IncompatibleOptionsError(f"cannot reach the Dask scheduler at {scheduler!r}: {exc}") from exc
    limits = limits if limits is not None else [None] * len(tasks)
    futures = {}
    started: dict[str, tuple[float, str]] = {}  # key -> (when the client heard of the start, worker address)
    timed = any(limits[i] is not None for i in indices)
    try:
        n_workers = len(client.scheduler_info().get("workers", {}))
        if timed:
            client.subscribe_topic(START_TOPIC, lambda event: started.setdefault(
                event[1]["key"], (time.monotonic(), event[1]["worker"])))
        for i in indices:
            key = f"pyrobocop-{tasks[i].key}-{i}"
            if limits[i] is None:
                futures[client.submit(execute, tasks[i], key=key, pure=False)] = i
            else:
                futures[client.submit(execute_announced, tasks[i], key, key=key, pure=False)] = i
        if not timed:
            for future in distributed.as_completed(futures):
                on_done(futures.pop(future), _result(future, distributed))
            return n_workers
        while futures:
            for future in [f for f in futures if f.done()]:
                on_done(futures.pop(future), _result(future, distributed))
            now = time.monotonic()
            for future in list(futures):
                i = futures[future]
                start = started.get(future.key)
                if limits[i] is None or start is None or now - start[0] < limits[i]:
                    continue
                del futures[future]
                future.cancel()
                _restart(client, start[1])
                on_done(i, Outcome(status=TIMEOUT, wall_s=now - start[0], error=(
                    f"no result within the task's time limit of {limits[i]:g} s; the task was cancelled and its "
                    f"Dask worker {start[1]} restarted")))
            time.sleep(POLL_S)
        return n_workers
    finally:
        if futures:
            client.cancel(list(futures))
        if timed:
            client.unsubscribe_topic(START_TOPIC)
        if own:
            client.close()


def _result(future: Any, distributed: Any) -> Outcome:
    try:
        return future.result()
    except distributed.KilledWorker as exc:
        return Outcome(status=CRASHED, error=f"the task killed every Dask worker it ran on: {exc}")
    except Exception as exc:  # noqa: BLE001 - the task could not be sent or its result not received
        return Outcome(status=ERROR, error=f"{type(exc).__name__}: {exc}")


def _restart(client: Any, worker: str) -> None:
    """Restart the worker running a task past its limit (its nanny starts a fresh process)."""
    try:
        client.restart_workers([worker], timeout=60)
    except Exception as exc:  # noqa: BLE001 - no nanny, or the cluster refused: the thread runs on, say so
        log.warning("could not restart the Dask worker %s running a task past its time limit (%s: %s); the task "
                    "keeps its thread there until it returns", worker, type(exc).__name__, exc)
