"""Importable task functions for the batch runner's tests (workers import them by name)."""

import ctypes
import faulthandler
import os
import time
import warnings

import numpy as np

from tests.toys import DoubleIntegratorLQR


def lqr(x0: float = 1.0, T: int = 20, seed: int | None = None) -> DoubleIntegratorLQR:
    """A problem factory: the LQR from (x0, v0), v0 drawn from the seed."""
    v0 = 0.0 if seed is None else float(np.random.default_rng(seed).normal())
    return DoubleIntegratorLQR(T=T, x0=(x0, v0))


def raises(message: str = "boom") -> None:
    raise RuntimeError(message)


def exits(code: int = 3) -> None:
    os._exit(code)


def segfaults() -> None:
    faulthandler.disable()  # pytest's crash report would flood the test log; the parent records the signal
    ctypes.string_at(0)


def warns(text: str = "careful") -> DoubleIntegratorLQR:
    warnings.warn(text, RuntimeWarning, stacklevel=1)
    return DoubleIntegratorLQR(T=5)


def slow_lqr(x0: float = 1.0, pause: float = 0.3) -> DoubleIntegratorLQR:
    time.sleep(pause)
    return DoubleIntegratorLQR(T=20, x0=(x0, 0.0))


def unstorable(kind: str) -> object:
    """An outcome the store cannot hold as it is (``kind`` says how)."""
    from pyrobocop.batch import Outcome

    if kind == "json":
        return Outcome(status="solved", objective=1.0, values={"model": object()})
    if kind == "status":
        return Outcome(status="mostly solved", objective=1.0)
    if kind == "object array":
        return Outcome(status="solved", objective=1.0, arrays={"x": np.array([1.0, "a", None], dtype=object)})
    if kind == "number":
        return Outcome(status="solved", objective="low")
    if kind == "big":
        return Outcome(status="solved", objective=1.0, arrays={"x": np.arange(50_000.0)})
    raise ValueError(kind)


def hangs(seconds: float = 60.0) -> None:
    time.sleep(seconds)
