"""Build the CasADi SX graph of a recorded tape in bulk: one SX call per group of like operations, not per operation.

Creating one SX node from Python costs tens of microseconds (SWIG overload resolution), the same operation on an SX
column well under one per element. ``Schedule`` sorts a tape's operations by dependency level (an input or a
constant is at level 0, an operation one above its deepest operand) and, within a level, by function: the
operations of one group depend only on nodes of lower levels, so the group is one call of its function on columns of
gathered operands. Sums (chains of additions whose partial sums nothing else uses: ``W @ v``, ``np.dot``, ``np.sum``
of object arrays) are taken out of the level groups and added in their order by one ``sum1`` or one vector addition
per term (``Chains``). Groups of fewer than ``SCALAR_GROUP`` operations are made one node at a time through
``SX.binary`` / ``SX.unary`` with CasADi's operation codes, the cheapest scalar calls.

Every operation is the same function on the same operands as when the tape's functions are applied one by one
(``Tape.replay``), and CasADi simplifies elementwise operations on columns exactly as on scalars (``x * 1`` is ``x``,
``x * 0`` is ``0``, ``x ** 2`` is ``sq(x)``): the result is the same SX graph, so a ``Function`` of it has the same
instruction list. ``evaluate`` runs a schedule on numbers with numpy (the independent check of an emission).
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Sequence
from dataclasses import dataclass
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
    indices into the combined vector ``[inputs, results of operations, constants]``.

    ``steps``: what ``emit`` and ``evaluate`` run, in an order where every operand comes before its use: the groups
    without the operations of sums (below), and for each set of sums of one length ending at one level a
    ``Chains`` step. A sum is a chain of additions ``((a + b1) + b2) + ...`` whose partial sums are used by the next
    addition only (the products of a row of ``W @ v`` with object arrays, ``np.dot``, ``sum``): CasADi's ``sum1``
    of the matrix of their terms builds the very same nodes (the same ``SX.binary`` additions in the same order) in
    one call, where the level groups take one call per addition."""

    __slots__ = ("_groups", "_sorted", "n_constants", "n_inputs", "n_nodes", "n_uses", "steps", "uses")

    def __init__(self, n_inputs: int, ops: Sequence[tuple] | None, levels: Sequence[int], n_constants: int,
                 outputs: Sequence[int] | None = None, columns: tuple | None = None) -> None:
        """``levels``: of every node (inputs 0; an operation one above its deepest operand), as the tape records
        them; ``outputs`` (refs): the returned nodes, which are never inner partial sums of a chain (without them,
        ``steps`` are the ``groups``); ``columns``: the ops by column as the tape records them (``Tape.codes``,
        ``first``, ``second``, the table of codes ``tape.OP_KINDS`` and ``Tape.extra``), read by numpy at C speed,
        instead of ``ops`` (then None). Everything else is sorted and indexed by numpy (C loops over the ops, no
        Python loop per op)."""
        if ops is None and columns is None:
            raise ValueError("Schedule needs the ops or their columns")
        n_ops = len(columns[0]) if columns is not None else len(ops)  # type: ignore[arg-type]
        self.n_inputs, self.n_nodes, self.n_constants = n_inputs, n_inputs + n_ops, n_constants
        self._groups: list[tuple[Callable, np.ndarray, np.ndarray]] | None = []
        self._sorted: tuple | None = None  # what ``groups`` are made of, when they are made on demand
        self.steps: list[tuple[Callable, np.ndarray, np.ndarray] | Chains] = []
        self.uses = np.zeros(self.n_nodes, dtype=bool)  # which nodes are operands of some operation
        self.n_uses = np.zeros(self.n_nodes, dtype=np.int64)  # how many operand slots (and outputs) hold each node
        if not n_ops:
            return
        level = np.asarray(levels, dtype=np.int64)[n_inputs:]
        if columns is not None:
            fns, fn_id, width, refs = _by_columns(*columns)
        else:
            fns, fn_id, width, refs = _by_tuples(ops)  # type: ignore[arg-type]
        arity = refs.shape[1]
        refs = np.where(refs >= 0, refs, self.n_nodes + ~refs)
        slot = np.arange(arity) < width[:, None]
        used = refs[slot]
        used = used[used < self.n_nodes]
        self.n_uses = np.bincount(used, minlength=self.n_nodes)
        self.uses = self.n_uses > 0
        if outputs is not None:
            out = self.index(outputs)
            np.add.at(self.n_uses, out[out < self.n_nodes], 1)
        key = (level * len(fns) + fn_id) * (arity + 1) + width
        order = np.argsort(key, kind="stable")
        sorted_key, nodes, sorted_refs = key[order], n_inputs + order, refs[order]
        link = self._links(n_ops, fns, fn_id, width, refs) if outputs is not None else None
        if link is None or not link.any():
            self._groups = _split_groups(sorted_key, nodes, sorted_refs, order, width, fns, fn_id)
            self.steps = list(self._groups)
            return
        self._groups, self._sorted = None, (sorted_key, nodes, sorted_refs, order, width, fns, fn_id)
        in_chain, chains = self._chains(link, refs, level)
        keep = ~in_chain[order]
        plain = _split_groups(sorted_key[keep], nodes[keep], sorted_refs[keep], order[keep], width, fns, fn_id)
        # merged by level: a chain's step at the level of its last addition (its terms are all below it)
        plain_level = [int(level[int(m[0]) - n_inputs]) for _, m, _ in plain]
        merged = sorted([(lv, 0, i) for i, lv in enumerate(plain_level)]
                        + [(c.level, 1, i) for i, c in enumerate(chains)])
        self.steps = [plain[i] if kind == 0 else chains[i] for _, kind, i in merged]

    @property
    def groups(self) -> list[tuple[Callable, np.ndarray, np.ndarray]]:
        """Every operation by level and function (see the class), made on demand where ``steps`` have sums."""
        if self._groups is None:
            self._groups = _split_groups(*self._sorted)  # type: ignore[misc]
            self._sorted = None
        return self._groups

    def _links(self, n_ops: int, fns: list, fn_id: np.ndarray, width: np.ndarray, refs: np.ndarray) -> np.ndarray:
        """``link[k]``: operation k adds to the result of an addition used by it alone (a partial sum)."""
        if operator.add not in fns:
            return np.zeros(n_ops, dtype=bool)
        is_add = (fn_id == fns.index(operator.add)) & (width == 2)
        first = refs[:, 0] - self.n_inputs  # the operation whose result is the first operand (if any)
        link = is_add & (first >= 0) & (refs[:, 0] < self.n_nodes)
        at = np.flatnonzero(link)
        link[at] = is_add[first[at]] & (self.n_uses[refs[at, 0]] == 1)
        return link

    def _chains(self, link: np.ndarray, refs: np.ndarray, level: np.ndarray) -> tuple[np.ndarray, list[Chains]]:
        """The sums of at least ``CHAIN`` additions (``link[k]``: op k continues the sum of its first operand) as
        ``Chains`` steps, one per length and level of the last addition; and which operations they hold."""
        n_ops = link.size
        # pointer jumping (list ranking): every operation's head (the first addition of its sum, itself when it
        # continues none) and its distance from it; an operation drops out once its pointer is its head, so the
        # work is the links times log2 of their depth, in C loops
        parent = np.arange(n_ops)
        active = np.flatnonzero(link)
        parent[active] = refs[active, 0] - self.n_inputs
        depth = link.astype(np.int64)
        while active.size:
            up = parent[active]
            further = parent[up]
            moving = further != up
            active, up, further = active[moving], up[moving], further[moving]
            depth[active] += depth[up]
            parent[active] = further
        count = np.bincount(parent[link], minlength=n_ops)  # the additions after each head
        long = count + 1 >= CHAIN
        in_chain = long[parent]
        if not in_chain.any():
            return in_chain, []
        members = np.flatnonzero(in_chain)
        head = parent[members]
        last = members[depth[members] == count[head]]  # the last addition of each sum (in the tape's order)
        heads = parent[last]
        size = count[heads] + 1
        # sums grouped by (level of the last addition, number of additions); within a group in that order
        group_key = level[last] * (n_ops + 1) + size
        rank = np.empty(n_ops, dtype=np.int64)
        by_group = np.argsort(group_key, kind="stable")
        rank[heads[by_group]] = np.arange(heads.size)
        members = members[np.lexsort((depth[members], rank[head]))]  # sum by sum, each in its order
        keys = group_key[by_group]
        bounds = np.flatnonzero(np.diff(keys)) + 1
        chains, offset = [], 0
        for first, stop in zip([0, *bounds.tolist()], [*bounds.tolist(), keys.size]):
            n_sums, n_add = stop - first, int(size[by_group[first]])
            block = members[offset:offset + n_sums * n_add].reshape(n_sums, n_add)
            offset += n_sums * n_add
            # column c: the first addition's two operands, then the second operand of each further addition
            terms = np.vstack([refs[block[:, 0], 0][None, :], refs[block, 1].T])
            chains.append(Chains(int(level[block[0, -1]]), self.n_inputs + block[:, -1], terms))
        return in_chain, chains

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
            for step in self.steps:
                if isinstance(step, Chains):  # the additions in their order (accumulate is sequential)
                    values[step.ends] = np.add.accumulate(values[step.terms], axis=0)[-1]
                else:
                    fn, nodes, refs = step
                    values[nodes] = _numeric(fn)(*[values[refs[:, s]] for s in range(refs.shape[1])])
        return values[self.index(outputs)]


#: sums of fewer additions stay in the level groups
CHAIN = 3
#: this many sums (or more) of a step are added row by row, one vector addition per term (sum1 of a matrix costs
#: twice as much per addition as a vector addition, which costs one Python call more per row)
WIDE_SUMS = 256
#: sums whose bands hold fewer terms than this on average are added node by node (a band costs a few calls)
_BAND = 8


@dataclass(frozen=True, slots=True, eq=False)
class Chains:
    """Sums ending at ``level``: ``ends`` their results (node indices), ``terms`` (additions + 1, sums) their
    operands as indices into ``[nodes, constants]``, column by column in the order they are added."""

    level: int
    ends: np.ndarray
    terms: np.ndarray



def _by_tuples(ops: Sequence[tuple]) -> tuple[list, np.ndarray, np.ndarray, np.ndarray]:
    """The functions, each op's index into them, its arity and its refs (n_ops, max arity) from the op tuples."""
    n_ops = len(ops)
    width = np.fromiter(map(len, ops), dtype=np.int64, count=n_ops) - 1
    fns = list(dict.fromkeys(map(operator.itemgetter(0), ops)))
    table = {f: i for i, f in enumerate(fns)}
    fn_id = np.fromiter(map(table.__getitem__, map(operator.itemgetter(0), ops)), dtype=np.int64, count=n_ops)
    refs = np.zeros((n_ops, int(width.max())), dtype=np.int64)
    for w in np.unique(width).tolist():
        at = np.flatnonzero(width == w)
        chosen = [ops[k] for k in at.tolist()] if at.size < n_ops else ops
        for s in range(w):
            refs[at, s] = np.fromiter(map(operator.itemgetter(s + 1), chosen), dtype=np.int64, count=at.size)
    return fns, fn_id, width, refs


def _by_columns(codes: Sequence[int], first: Sequence[int], second: Sequence[int],
                kinds: Sequence[tuple[Callable, int]], extra: dict[int, tuple[int, ...]]
                ) -> tuple[list, np.ndarray, np.ndarray, np.ndarray]:
    """As ``_by_tuples``, from the tape's columns (``extra``: the refs of operations of other arities)."""
    n_ops = len(codes)
    code = np.fromiter(codes, dtype=np.int64, count=n_ops)
    present = np.flatnonzero(np.bincount(code, minlength=len(kinds)))
    fns = list(dict.fromkeys(kinds[c][0] for c in present.tolist()))
    fn_of_code = np.zeros(len(kinds), dtype=np.int64)
    arity_of_code = np.zeros(len(kinds), dtype=np.int64)
    for c in present.tolist():
        fn_of_code[c], arity_of_code[c] = fns.index(kinds[c][0]), kinds[c][1]
    fn_id, width = fn_of_code[code], arity_of_code[code]
    refs = np.zeros((n_ops, max(int(width.max()), 1)), dtype=np.int64)
    refs[:, 0] = np.fromiter(first, dtype=np.int64, count=n_ops)
    if refs.shape[1] > 1:
        refs[:, 1] = np.fromiter(second, dtype=np.int64, count=n_ops)
        refs[width < 2, 1] = 0
        for k in np.flatnonzero(width > 2).tolist():
            refs[k, 2:width[k]] = extra[k][2:]
    refs[width < 1, 0] = 0
    return fns, fn_id, width, refs


def _split_groups(key: np.ndarray, nodes: np.ndarray, refs: np.ndarray, order: np.ndarray, width: np.ndarray,
                  fns: list, fn_id: np.ndarray) -> list[tuple[Callable, np.ndarray, np.ndarray]]:
    """The runs of equal ``key`` (sorted) as groups ``(fn, nodes, refs)``: slices of the sorted arrays."""
    if not key.size:
        return []
    bounds = np.flatnonzero(np.diff(key)) + 1
    firsts = [0, *bounds.tolist()]
    lasts = [*bounds.tolist(), key.size]
    first_ops = order[firsts]
    return [(fns[f], nodes[a:b], refs[a:b, :w])
            for a, b, f, w in zip(firsts, lasts, fn_id[first_ops].tolist(), width[first_ops].tolist())]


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
