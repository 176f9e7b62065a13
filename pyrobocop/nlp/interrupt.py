"""Ctrl-C during IPOPT.

CasADi checks for signals once per IPOPT iteration; a ``KeyboardInterrupt`` raised there stops IPOPT, which returns
normally with ``NonIpopt_Exception_Thrown`` and the last iterate in its outputs, and the interrupt is gone.
``SigintWatch`` wraps the SIGINT handler in force for the duration of one IPOPT call and records that it raised
``KeyboardInterrupt``, so the caller can raise it again once IPOPT has stopped (``SolveInterrupted``).
"""

from __future__ import annotations

import _signal  # signal's C core: signal.signal/getsignal wrap it in enum conversions (~5 µs of a 1 ms re-solve)
import signal
import threading
from types import TracebackType


class SigintWatch:
    """``with SigintWatch() as watch:`` records in ``watch.seen`` whether the current SIGINT handler (Python's
    default or the user's own) raised ``KeyboardInterrupt`` inside the block.

    Outside the main thread, or when SIGINT is ignored or has the OS default action, nothing is installed: Python
    delivers signals to the main thread only, and a handler that does not raise is the user's choice.
    """

    __slots__ = ("seen", "_previous")

    def __init__(self) -> None:
        self.seen = False
        self._previous = None

    def __enter__(self) -> SigintWatch:
        previous = _signal.getsignal(signal.SIGINT)
        if threading.current_thread() is threading.main_thread() and callable(previous):
            self._previous = previous
            _signal.signal(signal.SIGINT, self._handler)
        return self

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None,
                 traceback: TracebackType | None) -> None:
        if self._previous is not None:
            _signal.signal(signal.SIGINT, self._previous)

    def _handler(self, signum, frame) -> None:
        try:
            self._previous(signum, frame)
        except KeyboardInterrupt:
            self.seen = True
            raise
