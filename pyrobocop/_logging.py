"""How loud the package's progress lines are, per context.

A solve logs one line per homotopy stage at INFO. Inside a loop that solves at every step (a plant simulating one
sample, a study's task), those lines are details: the loop runs its solves under ``details_at(logging.DEBUG)`` and
logs one line per step itself. A ``ContextVar``, so threads and tasks that solve at the same time do not change
each other's level.
"""

from __future__ import annotations

import contextlib
import contextvars
import logging
from collections.abc import Iterator

_DETAIL_LEVEL: contextvars.ContextVar[int] = contextvars.ContextVar("pyrobocop_detail_level", default=logging.INFO)


def detail_level() -> int:
    """The level at which per-stage progress lines are logged in the current context (INFO unless lowered)."""
    return _DETAIL_LEVEL.get()


@contextlib.contextmanager
def details_at(level: int) -> Iterator[None]:
    """Log per-stage progress lines at ``level`` (e.g. ``logging.DEBUG``) inside the block."""
    token = _DETAIL_LEVEL.set(level)
    try:
        yield
    finally:
        _DETAIL_LEVEL.reset(token)
