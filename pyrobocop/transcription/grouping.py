"""Group float-time traces by expression structure: one element function per distinct branch, data as inputs.

When user code needs a float time (a Python branch on ``t``, a look-up by time), every collocation point is traced
with its float time, on the same symbols ``(x, xdot, y, u, p)``. The traces of two points have the same *structure*
when their CasADi instruction lists agree in everything but the values of the constants (``OP_CONST``). Elements
whose points have the same structures form a group; inside a group, the constants that differ between elements
(data looked up by time, a schedule, the time itself) become numeric per-element inputs (the group's *data
columns*), all others stay constants. Each group gets one element function, rebuilt from a representative trace
with those constants replaced by symbols, and is ``map``-ped over its elements.

CasADi simplifies while tracing (``x * 1`` is ``x``, ``x + 0`` is ``x``), so a look-up that hits 0 or 1 gives a
structure of its own: more groups, still exact. User code with function-call nodes (``never_inline`` Functions)
cannot be rebuilt here and stays on the per-point path.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..protocol.tape import RecordedPoint

PointCall = Callable[..., tuple[ca.SX, ca.SX]]  # (x, xdot, y, u, p) -> (residual rows, integrand)


#: the elementwise math operations (unary and binary) that ``rebuild`` re-applies; anything else (function calls,
#: parameters, ...) is not grouped
_MATH_OPS = frozenset(range(ca.OP_ADD, ca.OP_ATAN2 + 1)) | {ca.OP_ERFINV, ca.OP_LOG1P, ca.OP_EXPM1, ca.OP_HYPOT,
                                                              ca.OP_REMAINDER}


class Ungroupable(Exception):
    """A trace that cannot be grouped (the reason is the message)."""


@dataclass(frozen=True, eq=False)
class PointTrace:
    """One collocation point traced with its float time: ``fn(x, xdot, y, u, p) -> (rows, integrand)``, its
    structure ``key`` (hashable) and the values of its constants in instruction order."""

    fn: ca.Function
    key: tuple
    constants: np.ndarray

    def call(self, constants: Sequence) -> PointCall:
        """This trace with ``constants`` (numbers or SX scalars, instruction order) instead of its own."""
        return rebuild(self.fn, constants)


def trace_point(fn: ca.Function) -> PointTrace:
    """The structure of an SX function: instruction codes and operand slots, and its constants."""
    n = fn.n_instructions()
    ops = [fn.instruction_id(k) for k in range(n)]
    constants = []
    for k, op in enumerate(ops):
        if op == ca.OP_CONST:
            constants.append(fn.instruction_constant(k))
        elif op not in (ca.OP_INPUT, ca.OP_OUTPUT) and op not in _MATH_OPS:
            raise Ungroupable(f"CasADi operation {op} is not elementwise math (a function call?)")
    key = (tuple(ops), tuple(tuple(fn.instruction_input(k)) for k in range(n)),
           tuple(tuple(fn.instruction_output(k)) for k in range(n)))
    return PointTrace(fn=fn, key=key, constants=np.asarray(constants, dtype=float))


def rebuild(fn: ca.Function, constants: Sequence) -> PointCall:
    """``fn`` as a point function whose constants are ``constants`` (numbers or SX scalars, instruction order)."""
    n = fn.n_instructions()
    program = [(fn.instruction_id(k), fn.instruction_input(k), fn.instruction_output(k)) for k in range(n)]
    out_shapes = [fn.sparsity_out(i) for i in range(fn.n_out())]

    def call(*args: ca.SX) -> tuple[ca.SX, ...]:
        inputs = [ca.vec(a) for a in args]
        outputs = [[ca.SX(0.0)] * sp.nnz() for sp in out_shapes]
        work: dict[int, ca.SX] = {}
        c = 0
        for op, ins, outs in program:
            if op == ca.OP_CONST:
                work[outs[0]] = ca.SX(constants[c])
                c += 1
            elif op == ca.OP_INPUT:
                work[outs[0]] = inputs[ins[0]][ins[1]]
            elif op == ca.OP_OUTPUT:
                outputs[outs[0]][outs[1]] = work[ins[0]]
            elif len(ins) == 1:
                work[outs[0]] = ca.SX.unary(op, work[ins[0]])
            else:
                work[outs[0]] = ca.SX.binary(op, work[ins[0]], work[ins[1]])
        return tuple(ca.SX(sp, ca.vertcat(*nz)) if nz else ca.SX(sp) for sp, nz in zip(out_shapes, outputs))

    return call


@dataclass(frozen=True, eq=False)
class ElementGroup:
    """Elements whose K points have the same structures.

    ``elements``: their indices (increasing); ``points[k]``: the representative trace of point k (from the first
    element); ``slots[k]``: which constants of point k are data (indices into its constants); ``data``:
    (n_data, len(elements)) their values per element, point 0's slots first.
    """

    elements: np.ndarray
    points: tuple[PointTrace | RecordedPoint, ...]
    slots: tuple[np.ndarray, ...]
    data: np.ndarray

    @property
    def n_data(self) -> int:
        return int(self.data.shape[0])

    def point_calls(self, data: ca.SX) -> list[PointCall]:
        """The K point functions with the data constants replaced by the entries of ``data`` (n_data, 1)."""
        calls, offset = [], 0
        for trace, slots in zip(self.points, self.slots):
            values: list = list(trace.constants)
            for j, slot in enumerate(slots):
                values[slot] = data[offset + j]
            offset += slots.size
            calls.append(trace.call(values))
        return calls


def group(traces: list[list[PointTrace]]) -> tuple[ElementGroup, ...]:
    """Group elements (``traces[t][k]``: point k of element t) by the structures of their points."""
    by_key: dict[tuple, list[int]] = {}
    for t, points in enumerate(traces):
        by_key.setdefault(tuple(p.key for p in points), []).append(t)
    groups = []
    for members in by_key.values():
        first = traces[members[0]]
        slots, rows = [], []
        for k in range(len(first)):
            values = np.stack([traces[t][k].constants for t in members], axis=1)  # (n_const, n_members)
            varying = np.flatnonzero(~np.all(_same(values, values[:, :1]), axis=1))
            slots.append(varying)
            rows.append(values[varying])
        groups.append(ElementGroup(elements=np.asarray(members), points=tuple(first), slots=tuple(slots),
                                   data=np.vstack(rows) if rows else np.zeros((0, len(members)))))
    return tuple(groups)


def _same(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Elementwise equality that treats NaN as equal to NaN (a NaN constant is a constant)."""
    return (a == b) | (np.isnan(a) & np.isnan(b))
