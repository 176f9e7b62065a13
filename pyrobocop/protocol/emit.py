"""Build the CasADi SX graph of a recorded tape in bulk: one SX call per group of like operations, not per operation.

Creating one SX node from Python costs tens of microseconds (SWIG overload resolution), the same operation on an SX
column well under one per element. A tape's ``Schedule`` (``schedule.py``) groups its operations by dependency
level and function: each group is one call of its function on columns of gathered operands, and each step of sums
(``Chains``) is added in its order by one ``sum1`` or one vector addition per term. Groups of fewer than
``SCALAR_GROUP`` operations are made one node at a time through ``SX.binary`` / ``SX.unary`` with CasADi's
operation codes, the cheapest scalar calls.

Every operation is the same function on the same operands as when the tape's functions are applied one by one
(``Tape.replay``), and CasADi simplifies elementwise operations on columns exactly as on scalars (``x * 1`` is ``x``,
``x * 0`` is ``0``, ``x ** 2`` is ``sq(x)``): the result is the same SX graph, so a ``Function`` of it has the same
instruction list.
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Sequence
from typing import Any

import casadi as ca
import numpy as np

from .schedule import Chains, Schedule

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

#: this many sums (or more) of a step are added row by row, one vector addition per term (sum1 of a matrix costs
#: twice as much per addition as a vector addition, which costs one Python call more per row)
WIDE_SUMS = 256
#: sums whose bands hold fewer terms than this on average are added node by node (a band costs a few calls)
_BAND = 8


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
            if c < 0:  # an inner partial sum of a chain is never an operand (Schedule._links)
                raise RuntimeError(f"node {i} was not built")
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
    if values.shape[0] == 1:  # one entry, taken n times (``x[list]`` of a 1x1 is a row)
        return ca.repmat(values, n, 1)
    return values[position.tolist()]  # a column (``x[list, 0]`` costs 2-3 times as much)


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


def _sums(nodes: _Nodes, step: Chains) -> None:
    """The sums of ``step.terms`` (terms, sums): CasADi's ``sum1`` (``((t0 + t1) + t2) + ...``, the same
    ``SX.binary`` additions as the tape's, in its order) of bands of consecutive rows taken from one column each
    (the products of ``W @ v``: a slice), continued row by row where a row's terms come from several columns (a bias
    ``+ b`` after the products): no concatenation of the whole matrix. Sums whose terms come from short bands
    (a few sums of scattered scalars) are added node by node, as the level groups would."""
    terms = step.terms
    n_rows, n_sums = terms.shape
    source = nodes.column[terms]
    single = np.all(source == source[:, :1], axis=1) & (source[:, 0] >= 0)
    band = np.where(single, source[:, 0], -1 - np.arange(n_rows))  # rows of several columns: each its own band
    bounds = (np.flatnonzero(np.diff(band)) + 1).tolist()
    if n_rows * n_sums < _BAND * (len(bounds) + 1):
        for end, column in zip(step.ends.tolist(), terms.T.tolist()):
            value = nodes.scalar(column[0])
            for r in column[1:]:
                value = ca.SX.binary(ca.OP_ADD, value, nodes.scalar(r))
            nodes.scalars[end] = value
        return
    total: ca.SX | None = None  # the sums so far (a column)
    for a, b in zip([0, *bounds], [*bounds, n_rows]):
        if b - a == 1 or n_sums >= WIDE_SUMS:  # row by row: one vector addition per row
            for row in terms[a:b]:
                values = _take(nodes.columns[int(band[a])], nodes.position[row]) if band[a] >= 0 else \
                    nodes.gather(row)
                total = values if total is None else ca.SX.binary(ca.OP_ADD, total, values)
        else:
            index = terms[a:b].T.ravel()
            values = _take(nodes.columns[int(band[a])], nodes.position[index]) if band[a] >= 0 else \
                nodes.gather(index)
            block = ca.reshape(values, b - a, n_sums)
            total = ca.sum1(block if total is None else ca.vertcat(total.T, block)).T
    assert total is not None
    nodes.add_column(step.ends, total)


def emit(schedule: Schedule, inputs: ca.SX, constants: ca.SX, outputs: Sequence[int]) -> ca.SX:
    """The SX column of the ``outputs`` (tape refs), with the inputs the entries of the SX column ``inputs`` and the
    constants those of ``constants`` (an SX column: numbers, or symbols for a group's data)."""
    nodes = _Nodes(schedule, inputs, constants)
    for step in schedule.steps:
        if isinstance(step, Chains):
            _sums(nodes, step)
            continue
        fn, members, refs = step
        if members.size < SCALAR_GROUP or (members.size <= MIXED_GROUP and not nodes.single_sourced(refs)):
            for node, row in zip(members.tolist(), refs.tolist()):
                nodes.scalars[node] = _sx(_apply(fn, [nodes.scalar(r) for r in row]))
        else:
            nodes.add_column(members, _sx(_apply(fn, [nodes.gather(refs[:, s]) for s in range(refs.shape[1])])))
    if not len(outputs):
        return ca.SX(0, 1)
    return nodes.gather(schedule.index(outputs))
