"""Ctrl-C during IPOPT.

CasADi checks for signals once per IPOPT iteration; a ``KeyboardInterrupt`` raised there stops IPOPT, which returns
normally with ``NonIpopt_Exception_Thrown`` and the last iterate in its outputs, and the interrupt is gone.
``sigint_watch`` wraps the SIGINT handler in force for the duration of one IPOPT call and records that it raised
``KeyboardInterrupt``, so the caller can raise it again once IPOPT has stopped (``SolveInterrupted``).
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager


class SigintFlag:
    """Whether the SIGINT handler raised ``KeyboardInterrupt`` while the watch was on."""

    def __init__(self) -> None:
        self.seen = False


@contextmanager
def sigint_watch() -> Iterator[SigintFlag]:
    """Record interrupts raised by the current SIGINT handler (Python's default or the user's own).

    Outside the main thread, or when SIGINT is ignored or has the OS default action, nothing is installed: Python
    delivers signals to the main thread only, and a handler that does not raise is the user's choice.
    """
    flag = SigintFlag()
    previous = signal.getsignal(signal.SIGINT)
    if threading.current_thread() is not threading.main_thread() or not callable(previous):
        yield flag
        return

    def handler(signum, frame):
        try:
            previous(signum, frame)
        except KeyboardInterrupt:
            flag.seen = True
            raise

    signal.signal(signal.SIGINT, handler)
    try:
        yield flag
    finally:
        signal.signal(signal.SIGINT, previous)
