"""Measured data of an estimation problem: sample times, measured outputs, and which outputs they are.

``Measurements(times, values, outputs=None, names=None)``: ``values[k, i]`` is output i measured at ``times[k]``;
``outputs`` says what output i is: ``None`` (all the states, in order), a sequence of state indices (a subset), or
a function ``h(x) -> sequence`` of the states (written with numpy functions: it receives CasADi symbols in the
NLP and floats when the fit is evaluated). Between samples the data are linear in time (``at``); before the first
and after the last sample there are no data: the misfit counts only the span the samples cover (``covers``).
"""

from __future__ import annotations

import weakref
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._validate import real_array
from ..errors import ProblemDefinitionError


def _state_indices(outputs: Any) -> list[int]:
    """``Measurements(outputs=...)`` as state indices: whole numbers (``int(0.7)`` would be state 0)."""
    try:
        entries = list(outputs)
    except TypeError:
        raise ProblemDefinitionError(f"Measurements(outputs={outputs!r}): expected None, a sequence of state indices "
                                     "or a function h(x)") from None
    for i, entry in enumerate(entries):
        whole = isinstance(entry, (int, np.integer)) or (isinstance(entry, (float, np.floating))
                                                           and float(entry).is_integer())
        if isinstance(entry, bool) or not whole:
            raise ProblemDefinitionError(
                f"Measurements(outputs=...): outputs[{i}] is {type(entry).__name__} {entry!r}; expected a state "
                "index (a whole number) or, for outputs other than states, a function h(x) as outputs")
    return [int(e) for e in entries]

#: each Measurements' CasADi interpolants, built when first traced
_TABLES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


@dataclass(frozen=True, eq=False)
class Measurements:
    """Samples ``values`` (N, n_y) of n_y outputs at ``times`` (N,), strictly increasing; see the module doc."""

    times: np.ndarray
    values: np.ndarray
    outputs: Sequence[int] | Callable[[Any], Sequence[Any]] | None = None
    names: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        times = real_array(self.times, "Measurements: times")
        values = real_array(self.values, "Measurements: values")
        if values.ndim == 1:
            values = values[:, None]
        if times.ndim != 1 or times.size < 2:
            raise ProblemDefinitionError(f"Measurements: times must be a 1-D array of at least 2 sample times; got "
                                         f"shape {times.shape}")
        if values.ndim != 2 or values.shape[0] != times.size:
            raise ProblemDefinitionError(
                f"Measurements: values must have one row per sample time, shape ({times.size}, n_outputs); got "
                f"{values.shape} for {times.size} times")
        for name, a in (("times", times), ("values", values)):
            bad = np.argwhere(~np.isfinite(a))
            if bad.size:
                raise ProblemDefinitionError(f"Measurements: {name} must be finite; got {a[tuple(bad[0])]} at index "
                                             f"{tuple(int(i) for i in bad[0])} ({len(bad)} entries NaN or inf)")
        if np.any(np.diff(times) <= 0):
            k = int(np.flatnonzero(np.diff(times) <= 0)[0])
            raise ProblemDefinitionError(f"Measurements: times must be strictly increasing; times[{k}] = {times[k]} "
                                         f"and times[{k + 1}] = {times[k + 1]}")
        if self.outputs is not None and not callable(self.outputs):
            idx = _state_indices(self.outputs)
            if len(idx) != values.shape[1]:
                raise ProblemDefinitionError(f"Measurements: {len(idx)} output state indices for {values.shape[1]} "
                                             "measured columns")
            object.__setattr__(self, "outputs", tuple(idx))
        names = tuple(self.names) or tuple(f"y[{i}]" for i in range(values.shape[1]))
        if len(names) != values.shape[1]:
            raise ProblemDefinitionError(f"Measurements: {len(names)} names for {values.shape[1]} outputs")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "names", names)

    @property
    def n_outputs(self) -> int:
        return self.values.shape[1]

    def at(self, t: Any) -> np.ndarray:
        """The measured outputs at the time ``t`` (linear between samples, exact at the sample times).

        A number gives numbers (``np.interp``); the symbolic time of the traced element gives a CasADi linear
        interpolant of ``t``, so the element is traced once and mapped over the horizon with the data as a table
        (no trace per collocation point)."""
        if isinstance(t, (int, float, np.number)):
            return self.sampled(np.array(float(t)))
        from ..protocol.scalar import Scalar

        sx = t.__SX__() if hasattr(t, "__SX__") else t
        return np.array([Scalar(f(sx)) for f in self._interpolants()], dtype=object)

    @property
    def span(self) -> tuple[float, float]:
        """The first and the last sample time: the data say nothing outside."""
        return float(self.times[0]), float(self.times[-1])

    def covers(self, t: Any) -> Any:
        """1 where the samples cover the time ``t`` (first sample <= t <= last, up to rounding of the collocation
        times), else 0: the misfit's integrand is multiplied by it, so no held value beyond the last sample (or
        before the first) is compared with the model. A number (or a probed time) gives 0.0 or 1.0; the symbolic
        time of the traced element gives the CasADi expression of the same test."""
        first, last = self.span
        slack = 1e-9 * max(1.0, abs(first), abs(last))
        if hasattr(t, "__SX__"):
            import casadi as ca

            from ..protocol.scalar import Scalar

            sx = t.__SX__()
            return Scalar(ca.if_else(ca.logic_and(sx >= first - slack, sx <= last + slack), 1.0, 0.0))
        return 1.0 if first - slack <= t <= last + slack else 0.0

    def sampled(self, times: np.ndarray) -> np.ndarray:
        """The measured outputs at every entry of the numeric array ``times``, shape ``times.shape + (n_outputs,)``
        (linear between samples, exact at the sample times: the values ``at`` gives one by one)."""
        times = np.asarray(times, dtype=float)
        return np.stack([np.interp(times, self.times, self.values[:, i]) for i in range(self.n_outputs)], axis=-1)

    def _interpolants(self) -> list:
        # kept beside the object, not in it: a compiled problem's staleness check sees an attribute added later as
        # a change of the problem
        tables = _TABLES.get(self)
        if tables is None:
            import casadi as ca

            grid = [self.times.tolist()]
            tables = _TABLES[self] = [ca.interpolant(f"measured_{i}", "linear", grid, self.values[:, i].tolist())
                                      for i in range(self.n_outputs)]
        return tables

    def output(self, x: Any) -> list[Any]:
        """The modelled outputs of the state vector ``x`` (symbols or floats)."""
        if self.outputs is None:
            return [x[i] for i in range(self.n_outputs)]
        if callable(self.outputs):
            return list(self.outputs(x))
        return [x[i] for i in self.outputs]

    def check_against(self, n_d: int, grid: np.ndarray, x_example: np.ndarray) -> None:
        """The data fit a model with ``n_d`` states on the time ``grid``: sample times inside the horizon, output
        indices in range, ``h(x)`` of the right length."""
        t0, tf = float(grid[0]), float(grid[-1])
        slack = 1e-12 * max(1.0, abs(t0), abs(tf))
        outside = np.flatnonzero((self.times < t0 - slack) | (self.times > tf + slack))
        if outside.size:
            k = int(outside[0])
            raise ProblemDefinitionError(
                f"Measurements: sample time times[{k}] = {self.times[k]} lies outside the model's horizon "
                f"[{t0}, {tf}] (get_info's times); {outside.size} samples outside")
        if self.outputs is None and self.n_outputs != n_d:
            raise ProblemDefinitionError(
                f"Measurements: without outputs=, the {self.n_outputs} measured columns must be the model's "
                f"{n_d} states; pass outputs=[state indices] or a function h(x)")
        if isinstance(self.outputs, tuple) and any(not 0 <= i < n_d for i in self.outputs):
            raise ProblemDefinitionError(f"Measurements: output state indices {list(self.outputs)} must lie in "
                                         f"0..{n_d - 1} (the model has n_d = {n_d})")
        if callable(self.outputs):
            got = self.output(np.asarray(x_example, dtype=float))
            if len(got) != self.n_outputs:
                raise ProblemDefinitionError(f"Measurements: outputs(x) returned {len(got)} values for "
                                             f"{self.n_outputs} measured columns")
