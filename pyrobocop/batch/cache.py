"""Objects a worker keeps between tasks: ``worker_cache(key, build)``.

The tasks of a study often share an expensive object that does not depend on the task: a compiled NLP, a simulated
experiment, a reference solve. ``worker_cache`` builds it the first time a task asks for its key and hands the same
object to every later task with that key in the same worker, wherever the task runs (this process, a local worker
process, a Dask worker). The key must describe everything the object depends on (the structure: sizes, grid,
scheme, options), never the task's own data, so that a task's result does not depend on which tasks its worker ran
before, and a study resumed in fresh processes gives the same numbers.

The cache is per process and per thread: a Dask worker with several threads runs tasks at once, and a CasADi or
IPOPT object must not be used by two threads at the same time. A process started by ``fork`` begins with an empty
cache (a copy of the parent's objects would be shared state nobody asked for). At most ``capacity`` objects are
kept per thread; the least recently used is dropped first.

A key made from a problem object (``structure_key``: a hash of its pickle, or its identity when it does not
pickle) does not see every change of that object: a class attribute or a method changed on the class leaves the
pickle as it was, and an identity stays while the object changes. ``worker_cache(..., source=problem)`` therefore
keeps a snapshot of ``source`` with the object (``parametric.stale.Fingerprint``, the check compiled problems make
before every re-solve) and builds the object again when ``source`` no longer matches it.
"""

from __future__ import annotations

import os
import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Any, TypeVar

from ..errors import StaleCompiledProblem
from ..parametric.stale import Fingerprint

T = TypeVar("T")

#: objects kept per worker thread (a study with more parameter sets than this rebuilds the oldest when it returns)
CAPACITY = 8

_local = threading.local()


def _entries() -> OrderedDict:
    entries = getattr(_local, "entries", None)
    if entries is None:
        entries = _local.entries = OrderedDict()
    return entries


def worker_cache(key: Hashable, build: Callable[[], T], capacity: int = CAPACITY, *, source: Any = None) -> T:
    """The object cached under ``key`` in this worker, ``build()`` (and kept) when there is none. ``key`` is hashable
    and identifies what ``build`` makes; ``build`` raising caches nothing. ``source``: the object ``build`` reads
    (a problem); the cached object is built again when ``source`` has changed since (see the module docstring)."""
    entries = _entries()
    if key in entries:
        value, snapshot = entries[key]
        if snapshot is None or _unchanged(snapshot, source):
            entries.move_to_end(key)
            return value
        del entries[key]
    snapshot = Fingerprint.of(source, ()) if source is not None else None
    value = build()
    entries[key] = (value, snapshot)
    while len(entries) > capacity:
        entries.popitem(last=False)
    return value


def _unchanged(snapshot: Fingerprint, source: Any) -> bool:
    try:
        snapshot.check(source)
    except StaleCompiledProblem:
        return False
    return True


def clear_worker_cache() -> None:
    """Drop this thread's cached objects."""
    _entries().clear()


def _forget_after_fork() -> None:
    global _local
    _local = threading.local()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_after_fork)


def cached_keys() -> list[Any]:
    """The keys cached in this thread, least recently used first."""
    return list(_entries())


def structure_key(**parts: Any) -> str:
    """A key for ``worker_cache`` naming what ``parts`` (a problem object, its scheme, options...) build: a hash of
    their canonical JSON (``task.canonical``; objects by the hash of their pickle), or the first part's identity
    when it does not pickle (then only this process can use the key)."""
    import hashlib
    import json

    from .task import canonical

    try:
        text = json.dumps(canonical(parts), sort_keys=True)
    except TypeError:
        return f"id:{id(next(iter(parts.values()), None))}"
    return hashlib.sha256(text.encode()).hexdigest()[:24]


_shared: OrderedDict = OrderedDict()


def share(key: str, value: Any) -> None:
    """Make ``value`` (a problem object and its options, which need not pickle) available under ``key`` to the tasks
    run in this process and on local workers started after this call (they are forked: they inherit it). A Dask
    worker does not: tasks for a cluster carry their inputs. The last ``CAPACITY`` values are kept."""
    _shared[key] = value
    _shared.move_to_end(key)
    while len(_shared) > CAPACITY:
        _shared.popitem(last=False)


def shared(key: str, given: Any = None) -> Any:
    """``given`` when a task carried its inputs, else what ``share(key, ...)`` left for this process."""
    if given is not None:
        return given
    try:
        return _shared[key]
    except KeyError:
        raise LookupError(f"nothing shared under {key!r} in this process: a task sent to another machine must carry "
                          "its inputs") from None
