"""The order in which a recorded tape's operations are built: ``Schedule``.

``Schedule`` sorts a tape's operations by dependency level (an input or a constant is at level 0, an operation one
above its deepest operand) and, within a level, by function: the operations of one group depend only on nodes of
lower levels, so ``emit.py`` makes each group one call of its function on columns of gathered operands. Sums (chains
of additions whose partial sums nothing else uses: ``W @ v``, ``np.dot``, ``np.sum`` of object arrays) are taken
out of the level groups as ``Chains``, added in their order. ``Schedule.evaluate`` runs the schedule on numbers with
numpy (the independent check of an emission).
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np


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
