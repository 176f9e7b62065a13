"""Build the CasADi SX graph of a recorded tape in bulk: one SX call per group of like operations, not per operation.

Creating one SX node from Python costs tens of microseconds (SWIG overload resolution), the same operation on an SX
column well under one per element. ``Schedule`` sorts a tape's operations by dependency level (an input or a
constant is at level 0, an operation one above its deepest operand) and, within a level, by function: the
operations of one group depend only on nodes of lower levels, so the group is one call of its function on columns of
gathered operands. Groups of fewer than ``SCALAR_GROUP`` operations (the links of a sequential sum, ``np.dot`` of
object arrays) are made one node at a time through ``SX.binary`` / ``SX.unary`` with CasADi's operation codes, the
cheapest scalar calls.

Every operation is the same function on the same operands as when the tape's functions are applied one by one
(``Tape.replay``), and CasADi simplifies elementwise operations on columns exactly as on scalars (``x * 1`` is ``x``,
``x * 0`` is ``0``, ``x ** 2`` is ``sq(x)``): the result is the same SX graph, so a ``Function`` of it has the same
instruction list. ``evaluate`` runs a schedule on numbers with numpy (the independent check of an emission).
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Sequence
from typing import Any

import casadi as ca
import numpy as np

#: groups smaller than this are built one node at a time (a column call costs more than a few scalar ones), and
#: so are groups up to ``MIXED_GROUP`` whose operands would have to be concatenated from several columns (one
#: ``vertcat`` costs as much as dozens of scalar ``SX.binary`` calls; BENCHMARKS.md, "Numbers behind the code's
#: choices")
SCALAR_GROUP = 4
MIXED_GROUP = 48
#: a column longer than this is split into scalars only after this many entries were taken from it one by one
_SPLIT = 32

#: the tape's binary functions as CasADi operation codes; True: the operands are swapped (CasADi writes a > b as b < a)
_BINARY_CODES: dict[Callable, tuple[int, bool]] = {
    operator.add: (ca.OP_ADD, False), operator.sub: (ca.OP_SUB, False), operator.mul: (ca.OP_MUL, False),
    operator.truediv: (ca.OP_DIV, False), ca.power: (ca.OP_POW, False), ca.fmod: (ca.OP_FMOD, False),
    ca.lt: (ca.OP_LT, False), ca.le: (ca.OP_LE, False), ca.gt: (ca.OP_LT, True), ca.ge: (ca.OP_LE, True),
    ca.eq: (ca.OP_EQ, False), ca.ne: (ca.OP_NE, False), ca.atan2: (ca.OP_ATAN2, False),
    ca.hypot: (ca.OP_HYPOT, False), ca.fmax: (ca.OP_FMAX, False), ca.fmin: (ca.OP_FMIN, False),
    ca.logic_and: (ca.OP_AND, False), ca.logic_or: (ca.OP_OR, False), ca.copysign: (ca.OP_COPYSIGN, False),
}
_UNARY_CODES: dict[Callable, int] = {
    operator.neg: ca.OP_NEG, ca.fabs: ca.OP_FABS, ca.sin: ca.OP_SIN, ca.cos: ca.OP_COS, ca.tan: ca.OP_TAN,
    ca.asin: ca.OP_ASIN, ca.acos: ca.OP_ACOS, ca.atan: ca.OP_ATAN, ca.sinh: ca.OP_SINH, ca.cosh: ca.OP_COSH,
    ca.tanh: ca.OP_TANH, ca.asinh: ca.OP_ASINH, ca.acosh: ca.OP_ACOSH, ca.atanh: ca.OP_ATANH, ca.exp: ca.OP_EXP,
    ca.expm1: ca.OP_EXPM1, ca.log: ca.OP_LOG, ca.log1p: ca.OP_LOG1P, ca.sqrt: ca.OP_SQRT, ca.sign: ca.OP_SIGN,
    ca.floor: ca.OP_FLOOR, ca.ceil: ca.OP_CEIL, ca.logic_not: ca.OP_NOT, ca.erf: ca.OP_ERF,
}


def _numeric(fn: Callable) -> Callable:
    """``fn`` on float arrays (numpy's functions for CasADi's; anything else element by element)."""
    known = _NUMPY.get(fn)
    return known if known is not None else _elementwise(fn)


def _elementwise(fn: Callable) -> Callable:
    def call(*args: np.ndarray) -> np.ndarray:
        out = [float(fn(*a)) for a in zip(*[np.broadcast_to(a, args[0].shape).ravel() for a in args])]
        return np.asarray(out, dtype=float).reshape(args[0].shape)

    return call


def _erf(a: np.ndarray) -> np.ndarray:
    from scipy.special import erf

    return erf(a)


def _logical(fn: Callable) -> Callable:
    return lambda *a: fn(*a).astype(float)


_NUMPY: dict[Callable, Callable] = {
    operator.add: np.add, operator.sub: np.subtract, operator.mul: np.multiply, operator.truediv: np.divide,
    ca.power: np.power, ca.fmod: np.fmod, ca.lt: _logical(np.less), ca.le: _logical(np.less_equal),
    ca.gt: _logical(np.greater), ca.ge: _logical(np.greater_equal), ca.eq: _logical(np.equal),
    ca.ne: _logical(np.not_equal), ca.atan2: np.arctan2, ca.hypot: np.hypot, ca.fmax: np.fmax, ca.fmin: np.fmin,
    ca.logic_and: _logical(np.logical_and), ca.logic_or: _logical(np.logical_or), ca.copysign: np.copysign,
    operator.neg: np.negative, operator.pos: np.positive, ca.fabs: np.abs, ca.sin: np.sin, ca.cos: np.cos,
    ca.tan: np.tan, ca.asin: np.arcsin, ca.acos: np.arccos, ca.atan: np.arctan, ca.sinh: np.sinh, ca.cosh: np.cosh,
    ca.tanh: np.tanh, ca.asinh: np.arcsinh, ca.acosh: np.arccosh, ca.atanh: np.arctanh, ca.exp: np.exp,
    ca.expm1: np.expm1, ca.log: np.log, ca.log1p: np.log1p, ca.log10: np.log10, ca.sqrt: np.sqrt, ca.sign: np.sign,
    ca.floor: np.floor, ca.ceil: np.ceil, ca.logic_not: _logical(np.logical_not), ca.erf: _erf,
    ca.if_else: lambda c, a, b: np.where(c != 0, a, b),
}


class Schedule:
    """The operations of a tape (``n_inputs``, ``ops`` as in ``tape.Tape``) by level and function.

    ``groups``: ``(fn, nodes, refs)`` in an order where every operand comes before its use; ``nodes`` the node
    indices of the group's results (inputs first, then operations), ``refs`` (len(nodes), arity) their operands as
    indices into the combined vector ``[inputs, results of operations, constants]``."""

    __slots__ = ("groups", "n_constants", "n_inputs", "n_nodes", "uses")

    def __init__(self, n_inputs: int, ops: Sequence[tuple], levels: Sequence[int], n_constants: int) -> None:
        """``levels``: of every node (inputs 0; an operation one above its deepest operand), as the tape records
        them. Everything else is sorted and indexed by numpy (C loops over the ops, no Python loop per op)."""
        n_ops = len(ops)
        self.n_inputs, self.n_nodes, self.n_constants = n_inputs, n_inputs + n_ops, n_constants
        self.groups: list[tuple[Callable, np.ndarray, np.ndarray]] = []
        self.uses = np.zeros(self.n_nodes, dtype=bool)  # which nodes are operands of some operation
        if not n_ops:
            return
        level = np.asarray(levels[n_inputs:], dtype=np.int64)
        fns = list(set(map(operator.itemgetter(0), ops)))
        fn_id = np.fromiter(map({f: i for i, f in enumerate(fns)}.__getitem__, map(operator.itemgetter(0), ops)),
                            dtype=np.int64, count=n_ops)
        width = np.fromiter(map(len, ops), dtype=np.int64, count=n_ops) - 1
        refs = np.zeros((n_ops, int(width.max())), dtype=np.int64)
        for w in np.unique(width).tolist():
            at = np.flatnonzero(width == w)
            chosen = [ops[k] for k in at.tolist()] if at.size < n_ops else ops
            for s in range(w):
                refs[at, s] = np.fromiter(map(operator.itemgetter(s + 1), chosen), dtype=np.int64, count=at.size)
        refs = np.where(refs >= 0, refs, self.n_nodes + ~refs)
        for w in np.unique(width).tolist():
            used = refs[width == w, :w]
            self.uses[used[used < self.n_nodes]] = True
        key = (level * len(fns) + fn_id) * (refs.shape[1] + 1) + width
        order = np.argsort(key, kind="stable")
        bounds = np.flatnonzero(np.diff(key[order])) + 1
        for members in np.split(order, bounds):
            k = int(members[0])
            self.groups.append((ops[k][0], n_inputs + members, refs[members, :int(width[k])]))

    def index(self, refs: Sequence[int]) -> np.ndarray:
        """Tape refs (``r >= 0`` a node, ``r < 0`` a constant) as indices into ``[nodes, constants]``."""
        at = np.asarray(refs, dtype=np.int64)
        return np.where(at >= 0, at, self.n_nodes + ~at)

    def evaluate(self, inputs: np.ndarray, constants: np.ndarray, outputs: Sequence[int]) -> np.ndarray:
        """The outputs (refs) at numeric ``inputs`` (n_inputs, S) and ``constants`` (n_constants,), with numpy:
        (len(outputs), S)."""
        S = inputs.shape[1]
        values = np.full((self.n_nodes + self.n_constants, S), np.nan)
        values[:self.n_inputs] = inputs
        values[self.n_nodes:] = np.asarray(constants, dtype=float)[:, None]
        with np.errstate(all="ignore"):
            for fn, nodes, refs in self.groups:
                values[nodes] = _numeric(fn)(*[values[refs[:, s]] for s in range(refs.shape[1])])
        return values[self.index(outputs)]


class _Nodes:
    """The SX nodes made so far: columns (the inputs, the constants, each vector group's results) and scalars."""

    def __init__(self, schedule: Schedule, inputs: ca.SX, constants: ca.SX) -> None:
        n = schedule.n_nodes + schedule.n_constants
        self.columns: list[ca.SX] = [inputs, constants]
        self.column = np.full(n, -1, dtype=np.int64)  # which column holds a node (-1: a scalar only)
        self.position = np.zeros(n, dtype=np.int64)
        self.column[:schedule.n_inputs] = 0
        self.position[:schedule.n_inputs] = np.arange(schedule.n_inputs)
        self.column[schedule.n_nodes:] = 1
        self.position[schedule.n_nodes:] = np.arange(schedule.n_constants)
        self.scalars: list[Any] = [None] * n
        self.members = [np.arange(schedule.n_inputs), np.arange(schedule.n_nodes, n)]
        self.misses: dict[int, int] = {}

    def add_column(self, nodes: np.ndarray, values: ca.SX) -> None:
        self.column[nodes] = len(self.columns)
        self.position[nodes] = np.arange(nodes.size)
        self.columns.append(values)
        self.members.append(nodes)

    def scalar(self, i: int) -> Any:
        value = self.scalars[i]
        if value is None:
            c = int(self.column[i])
            column = self.columns[c]
            self.misses[c] = misses = self.misses.get(c, 0) + 1
            if column.shape[0] > _SPLIT and misses <= _SPLIT:  # a few entries of a long column: one by one
                value = self.scalars[i] = column[int(self.position[i])]
                return value
            # split the whole column once: one call for all its nodes
            for m, part in zip(self.members[c].tolist(), ca.vertsplit(column)):
                self.scalars[m] = part
            value = self.scalars[i]
        return value

    def single_sourced(self, refs: np.ndarray) -> bool:
        """True when each operand column of a group comes from one column made so far (no concatenation)."""
        for s in range(refs.shape[1]):
            column = self.column[refs[:, s]]
            if column[0] < 0 or np.any(column != column[0]):
                return False
        return True

    def gather(self, index: np.ndarray) -> ca.SX:
        """The column of the nodes ``index`` (indices into [nodes, constants])."""
        column, position = self.column[index], self.position[index]
        first = int(column[0])
        if first >= 0 and np.all(column == first):
            values = self.columns[first]
            if position.size == values.shape[0] and np.array_equal(position, np.arange(position.size)):
                return values
            return _take(values, position)
        pieces, order = [], []
        for c in np.unique(column).tolist():
            at = np.flatnonzero(column == c)
            if c < 0:
                pieces.append(ca.vertcat(*[self.scalars[i] for i in index[at].tolist()]))
            else:
                pieces.append(_take(self.columns[c], position[at]))
            order.append(at)
        inverse = np.empty(index.size, dtype=np.int64)
        inverse[np.concatenate(order)] = np.arange(index.size)
        return _take(ca.vertcat(*pieces), inverse)


def _take(values: ca.SX, position: np.ndarray) -> ca.SX:
    """``values[position]`` as a column; a slice where the positions are evenly spaced (much cheaper for CasADi than
    a list of indices)."""
    n = position.size
    if n == values.shape[0] and np.array_equal(position, np.arange(n)):
        return values
    start = int(position[0])
    if n == 1:
        return values[start:start + 1]
    step = int(position[1]) - start
    if step > 0 and np.array_equal(position, start + step * np.arange(n)):
        return values[start:start + step * (n - 1) + 1:step]
    return values[position.tolist(), 0]


def _apply(fn: Callable, args: list) -> Any:
    """``fn`` on SX operands (columns of equal length, or scalars), through CasADi's operation codes when known."""
    if len(args) == 2:
        binary = _BINARY_CODES.get(fn)
        if binary is not None:
            a, b = args[::-1] if binary[1] else args
            return ca.SX.binary(binary[0], a, b)
    elif len(args) == 1:
        unary = _UNARY_CODES.get(fn)
        if unary is not None:
            return ca.SX.unary(unary, args[0])
    return fn(*args)


def _sx(value: Any) -> ca.SX:
    return value if type(value) is ca.SX else ca.SX(value)


def emit_in_order(n_inputs: int, ops: Sequence[tuple], inputs: ca.SX, constants: ca.SX,
                  outputs: Sequence[int]) -> ca.SX:
    """What ``emit`` builds, node by node in the tape's order, without a ``Schedule``: for short tapes (a float-time
    call of a few dozen operations), where sorting and gathering with numpy costs more than the nodes."""
    nodes = ca.vertsplit(inputs) if n_inputs else []
    values = ca.vertsplit(constants) if constants.shape[0] else []
    for fn, *refs in ops:
        nodes.append(_sx(_apply(fn, [nodes[r] if r >= 0 else values[~r] for r in refs])))
    if not len(outputs):
        return ca.SX(0, 1)
    return ca.vertcat(*[nodes[r] if r >= 0 else values[~r] for r in outputs])


def emit(schedule: Schedule, inputs: ca.SX, constants: ca.SX, outputs: Sequence[int]) -> ca.SX:
    """The SX column of the ``outputs`` (tape refs), with the inputs the entries of the SX column ``inputs`` and the
    constants those of ``constants`` (an SX column: numbers, or symbols for a group's data)."""
    nodes = _Nodes(schedule, inputs, constants)
    for fn, members, refs in schedule.groups:
        if members.size < SCALAR_GROUP or (members.size <= MIXED_GROUP and not nodes.single_sourced(refs)):
            for node, row in zip(members.tolist(), refs.tolist()):
                nodes.scalars[node] = _sx(_apply(fn, [nodes.scalar(r) for r in row]))
        else:
            nodes.add_column(members, _sx(_apply(fn, [nodes.gather(refs[:, s]) for s in range(refs.shape[1])])))
    if not len(outputs):
        return ca.SX(0, 1)
    return nodes.gather(schedule.index(outputs))
