"""Solver output kept off the terminal: what CasADi's solver plugins print (qpOASES's banner at every memory it
creates, CasADi's dump of a failed QP's inputs) goes to the ``pyrobocop`` log at DEBUG instead, unless asked for.

CasADi prints through Python's ``sys.stdout`` and ``sys.stderr``, from the thread that calls the solver. While a
capture is active both are replaced by a router that sends the writes of the capturing threads to their buffers
and every other thread's writes to the original stream, so a capture never swallows another thread's output.
"""

from __future__ import annotations

import contextlib
import io
import logging
import sys
import threading
from collections.abc import Iterator
from typing import Any, TextIO

log = logging.getLogger("pyrobocop")

_lock = threading.Lock()


class _Router(io.TextIOBase):
    """A text stream that writes to the buffer of the calling thread when it has one, else to ``original``."""

    def __init__(self, original: TextIO) -> None:
        super().__init__()
        self.original = original
        self.buffers: dict[int, io.StringIO] = {}

    def write(self, text: str) -> int:
        buffer = self.buffers.get(threading.get_ident())
        return (self.original if buffer is None else buffer).write(text)

    def flush(self) -> None:
        if threading.get_ident() not in self.buffers:
            self.original.flush()

    def writable(self) -> bool:
        return True

    def __getattr__(self, name: str) -> Any:  # encoding, fileno, isatty ... of the original stream
        return getattr(self.original, name)


@contextlib.contextmanager
def solver_output(quiet: bool, what: str) -> Iterator[None]:
    """While the block runs, this thread's writes to ``sys.stdout`` and ``sys.stderr`` are captured and logged at
    DEBUG (one record per line, prefixed with ``what``), when ``quiet``; otherwise nothing changes."""
    if not quiet:
        yield
        return
    me, buffer = threading.get_ident(), io.StringIO()
    with _lock:
        routers = []
        for name in ("stdout", "stderr"):
            stream = getattr(sys, name)
            if not isinstance(stream, _Router):
                stream = _Router(stream)
                setattr(sys, name, stream)
            stream.buffers[me] = buffer
            routers.append((name, stream))
    try:
        yield
    finally:
        with _lock:
            for name, router in routers:
                router.buffers.pop(me, None)
                if not router.buffers and getattr(sys, name) is router:
                    setattr(sys, name, router.original)
        for line in buffer.getvalue().splitlines():
            if line.strip():
                log.debug("%s: %s", what, line)
