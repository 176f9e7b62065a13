"""Local worker processes: one long-lived process per worker, each fed one task at a time over a pipe.

Unlike a ``ProcessPoolExecutor`` (which breaks as a whole when one worker dies), a worker that dies here
(segfault, out of memory, ``os._exit``) costs only the task it was running: that task is recorded as crashed with
the exit code or signal, and a fresh worker takes its place. A task past its time limit is recorded as a timeout
and its worker killed (SIGKILL: a task stuck in C code would not see a Python exception) and replaced the same
way. Workers ignore SIGINT (Ctrl-C in a terminal reaches the whole process group): the parent decides, ends the
workers and leaves the store consistent. A worker whose parent is gone without ending it (SIGKILL) exits within a
second: its result has nobody to go to. Workers started with ``fork`` (Linux's default) inherit the task list, so
tasks need not be picklable; with ``spawn`` they must be.
"""

from __future__ import annotations

import multiprocessing
import os
import pickle
import signal
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from multiprocessing.connection import wait

from .task import CRASHED, ERROR, TIMEOUT, Outcome, Task, execute


def run_in_process(tasks: Sequence[Task], indices: Sequence[int], on_done: Callable[[int, Outcome], None]) -> None:
    """Run the tasks one after the other in this process (no isolation: a crashing task ends the study)."""
    for i in indices:
        on_done(i, execute(tasks[i]))


def run_local(tasks: Sequence[Task], indices: Sequence[int], on_done: Callable[[int, Outcome], None],
              workers: int, limits: Sequence[float | None] | None = None) -> None:
    """Run ``tasks[i]`` for ``i`` in ``indices`` on ``workers`` processes; ``on_done(i, outcome)`` in this process
    as each finishes (in completion order). ``limits[i]``: task i's time limit [s] or None. Workers are ended on
    return and on any exception (Ctrl-C included)."""
    context = multiprocessing.get_context()
    if context.get_start_method() != "fork":
        _check_picklable(tasks, indices)
    limits = limits if limits is not None else [None] * len(tasks)
    pending = deque(indices)
    pool: list[_Worker] = []
    try:
        while pending or any(w.busy is not None for w in pool):
            while pending and (len(pool) < workers or any(w.busy is None for w in pool)):
                idle = next((w for w in pool if w.busy is None), None)
                if idle is None:
                    idle = _Worker(context, tasks)
                    pool.append(idle)
                idle.send(pending.popleft(), limits)
            busy = [w for w in pool if w.busy is not None]
            deadlines = [w.deadline for w in busy if w.deadline is not None]
            timeout = max(0.0, min(deadlines) - time.monotonic()) if deadlines else None
            ready = set(wait([w.conn for w in busy] + [w.process.sentinel for w in busy], timeout))
            for w in busy:
                if w.conn in ready or w.conn.poll():
                    try:
                        index, outcome = w.conn.recv()
                    except (EOFError, OSError):  # died while sending
                        index, outcome = w.busy, _crashed(w)
                        pool.remove(w)
                        w.end()
                    else:
                        w.busy = None
                    on_done(index, outcome)
                elif w.process.sentinel in ready:
                    index, outcome = w.busy, _crashed(w)
                    pool.remove(w)
                    w.end()
                    on_done(index, outcome)
                elif w.deadline is not None and time.monotonic() >= w.deadline:
                    index, limit, ran = w.busy, limits[w.busy], time.monotonic() - w.started
                    pool.remove(w)
                    w.kill()
                    on_done(index, Outcome(status=TIMEOUT, wall_s=ran, error=(
                        f"no result within the task's time limit of {limit:g} s; its worker process was killed "
                        "and replaced")))
    finally:
        for w in pool:
            w.end()


class _Worker:
    def __init__(self, context, tasks: Sequence[Task]) -> None:
        self.conn, child = context.Pipe()
        self.process = context.Process(target=_worker_main, args=(child, tasks), daemon=True)
        self.process.start()
        child.close()
        self.busy: int | None = None
        self.started = 0.0
        self.deadline: float | None = None

    def send(self, index: int, limits: Sequence[float | None]) -> None:
        self.busy = index
        self.started = time.monotonic()
        self.deadline = None if limits[index] is None else self.started + limits[index]
        self.conn.send(index)

    def kill(self) -> None:
        """End a worker whose task ran out of time: SIGKILL at once (its task is given up; a stuck C call would
        not see SIGTERM's Python exit), then reap it."""
        if self.process.is_alive():
            self.process.kill()
            self.process.join()
        self.conn.close()

    def end(self) -> None:
        """Stop the worker: ask, then terminate, then kill; never leaves a process behind."""
        if self.process.is_alive():
            try:
                if self.busy is None:
                    self.conn.send(None)
            except OSError:
                pass
            self.process.join(0.5 if self.busy is None else 0.0)
        if self.process.is_alive():
            self.process.terminate()
            self.process.join(2.0)
        if self.process.is_alive():
            self.process.kill()
            self.process.join()
        self.conn.close()


def _worker_main(conn, tasks: Sequence[Task]) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_exit_when_orphaned, args=(os.getppid(),), daemon=True).start()
    while True:
        try:
            index = conn.recv()
        except (EOFError, OSError):  # the parent is gone
            return
        if index is None:
            return
        outcome = execute(tasks[index])
        try:
            try:
                conn.send((index, outcome))
            except (pickle.PicklingError, TypeError, AttributeError) as exc:  # an unpicklable payload or exception
                import dataclasses

                try:
                    conn.send((index, dataclasses.replace(outcome, payload=None, warnings=tuple(
                        map(str, outcome.warnings)) + (f"result not sent whole: {exc}",))))
                except (pickle.PicklingError, TypeError, AttributeError) as again:  # the values or arrays themselves
                    conn.send((index, Outcome(status=ERROR, wall_s=outcome.wall_s, error=(
                        f"the task's result cannot be sent to the parent process: {type(again).__name__}: "
                        f"{again}"))))
        except (BrokenPipeError, OSError):
            return


def _exit_when_orphaned(parent: int, period_s: float = 0.5) -> None:
    # A killed parent leaves no EOF on the pipe: forked workers hold copies of the parent's ends (their own and
    # earlier workers'), so recv() would wait forever. An orphan is re-parented, which changes getppid().
    while os.getppid() == parent:
        time.sleep(period_s)
    os._exit(0)


def _crashed(worker: _Worker) -> Outcome:
    worker.process.join(1.0)
    code = worker.process.exitcode
    if code is not None and code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f"signal {-code}"
        hint = " (out of memory? the kernel's OOM killer sends SIGKILL)" if -code == signal.SIGKILL else ""
        text = f"worker process killed by {name}{hint}"
    else:
        text = f"worker process exited with code {code} while running the task (os._exit or a fatal error)"
    return Outcome(status=CRASHED, error=text)


def _check_picklable(tasks: Sequence[Task], indices: Sequence[int]) -> None:
    """Workers started with spawn or forkserver receive the tasks by pickling: say which one cannot be sent."""
    for i in indices:
        try:
            pickle.dumps(tasks[i])
        except (pickle.PicklingError, AttributeError, TypeError) as exc:
            raise ValueError(
                f"task {tasks[i].label} cannot be sent to worker processes ({exc}); use module-level functions "
                "or instances of module-level classes, or workers=0 (run in this process)") from exc
