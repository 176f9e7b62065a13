"""Exact first and second derivatives of a recorded tape, built in bulk like its emission (``emit.py``).

CasADi's SX Jacobian and Hessian sweep the whole instruction list once per derivative direction, whether or not a
node depends on that direction: for a large point function of a few inputs (a kernel model of thousands of
training points) that sweep, not the nodes it makes, is the cost of the build (BENCHMARKS.md §17). Here the
derivatives of a tape's outputs ``F(w)`` are propagated only where they are nonzero, one vectorised SX call per
dependency level and function:

* **forward tangents**: every node's gradient in the inputs w as sparse entries ``(direction, value)``; the
  Jacobian ``dF/dw`` is that of the outputs;
* **adjoints**: a reverse sweep of the weighted outputs ``mu . F`` (one adjoint per node);
* **the Hessian** of ``mu . F`` as the sum over the nonlinear operations ``v = phi(u_1, .., u_m)`` of
  ``adjoint(v) * sum_{s,t} d2phi/du_s du_t * grad(u_s) grad(u_t)^T`` (the exact second-order chain rule of a
  computational graph), accumulated into its upper triangle.

Sums and differences whose partial results are used only by the next link (``np.sum`` and ``np.dot`` of object
arrays: chains of thousands of additions) are linear and are taken as one linear combination of their leaves, so
the sweeps take as many steps as the graph has nonlinear levels, not one per link. The node values are those of
the tape's own emission (the same SX expressions); derivative values equal CasADi's ``jacobian``/``hessian`` to
rounding (other summation orders and formulas of the same derivatives; ``tests/test_hessian.py``).

The sweeps pay a few numpy and SX calls per step and one SX node per derivative entry, CasADi's one visit per
instruction and direction: a tape whose estimated cost is not well below CasADi's (many levels of small steps,
few inputs: ``_worth_it``) raises ``Unsupported``, and so does an operation without a rule here (``fmin``,
``atan2``, ``if_else``, ...): the caller uses CasADi's AD instead.
"""

from __future__ import annotations

import operator
import weakref
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from .emit import MIXED_GROUP, SCALAR_GROUP, _apply, _Nodes, _sx, _take
from .partials import FLAT, RULED, SIGNS, Unsupported, rule, square
from .schedule import Schedule

#: point functions emitted from a tape (``transcription/plan.py``) -> (the tape, its constants)
_RECORDED: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def remember(fn: ca.Function, tape: Any, constants: Sequence) -> None:
    """``fn``, an SX point function ``(t, x, xdot, y, u, p, w) -> (rows, integrand)``, is ``tape`` (a
    ``tape.Tape`` of inputs ``(x, xdot, y, u, p, t)``) emitted with ``constants``: its derivatives can be built
    from the tape (``recorded``)."""
    _RECORDED[fn] = (tape, constants)


def recorded(fn: Any) -> tuple[Any, Sequence] | None:
    """The tape and constants behind a point function (``remember``), or None."""
    try:
        return _RECORDED.get(fn)
    except TypeError:  # not weakly referable: not one of ours
        return None


def _expand(starts: np.ndarray, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For ranges ``starts[i] .. starts[i] + counts[i]``: the owner i of every element and the element."""
    owner = np.repeat(np.arange(counts.size), counts)
    first = np.repeat(np.cumsum(counts) - counts, counts)
    return owner, np.repeat(starts, counts) + (np.arange(owner.size) - first)


def _segment_sum(keys: np.ndarray, values: ca.SX) -> tuple[np.ndarray, ca.SX]:
    """The distinct keys (sorted) and the sums of the values of each (in the order given)."""
    if keys.size < 2 or np.all(np.diff(keys) > 0):
        return keys, values
    unique, group = np.unique(keys, return_inverse=True)
    if unique.size == keys.size:
        order = np.argsort(keys, kind="stable")
        return unique, _take(values, order)
    n = keys.size
    S = ca.DM(ca.Sparsity(unique.size, n, np.arange(n + 1).tolist(), group.reshape(-1).tolist()), 1.0)
    return unique, ca.mtimes(S, values)


#: the sweeps take one step per level and function (a few numpy and SX calls each): below this many operations
#: per group of the tape (other than sums) on average, a tape is left to CasADi's AD without further estimates
MIN_BATCH = 32
#: the cost of one step in derivative entries, and the share of CasADi's estimated cost below which the tape's
#: sweeps are used (``_worth_it``; BENCHMARKS.md, "Numbers behind the code's choices")
STEP = 2000.0
SHARE = 0.5
#: operations of like operands from this many on have their Hessian terms summed by matrix products
_BLOCK = 16


class _Entries:
    """SX values stored as columns; an entry is (column, position)."""

    def __init__(self) -> None:
        self.columns: list[ca.SX] = []

    def add(self, values: ca.SX) -> tuple[np.ndarray, np.ndarray]:
        self.columns.append(values)
        n = int(values.shape[0])
        return np.full(n, len(self.columns) - 1, dtype=np.int64), np.arange(n, dtype=np.int64)

    def gather(self, cid: np.ndarray, pos: np.ndarray) -> ca.SX:
        if cid.size == 0:
            return ca.SX(0, 1)
        first = int(cid[0])
        if np.all(cid == first):
            return _take(self.columns[first], pos)
        pieces, order = [], []
        for c in np.unique(cid).tolist():
            at = np.flatnonzero(cid == c)
            pieces.append(_take(self.columns[c], pos[at]))
            order.append(at)
        inverse = np.empty(cid.size, dtype=np.int64)
        inverse[np.concatenate(order)] = np.arange(cid.size)
        return _take(ca.vertcat(*pieces), inverse)


class _Grow:
    """Append-only int64 arrays (tangent entries: column, position, direction)."""

    def __init__(self, k: int) -> None:
        self.data = np.zeros((k, 1024), dtype=np.int64)
        self.n = 0

    def extend(self, *rows: np.ndarray) -> int:
        m = rows[0].size
        while self.n + m > self.data.shape[1]:
            self.data = np.concatenate([self.data, np.zeros_like(self.data)], axis=1)
        for i, r in enumerate(rows):
            self.data[i, self.n:self.n + m] = r
        start, self.n = self.n, self.n + m
        return start


@dataclass(frozen=True)
class TapeDerivatives:
    """``values`` (n_out,) the outputs; ``jacobian`` (n_out, n_in) dF/dw; ``hessian`` (n_in, n_in) the upper
    triangle of the Hessian of ``weights . F`` in w (SX, sparse)."""

    values: ca.SX
    jacobian: ca.SX
    hessian: ca.SX


def _matrix(n_rows: int, n_cols: int, rows: np.ndarray, cols: np.ndarray, values: ca.SX) -> ca.SX:
    """The sparse SX matrix with ``values[k]`` at (rows[k], cols[k]) (distinct positions)."""
    order = np.lexsort((rows, cols))
    colind = np.searchsorted(cols[order], np.arange(n_cols + 1))
    sp = ca.Sparsity(n_rows, n_cols, colind.tolist(), rows[order].tolist())
    return ca.SX(sp, _take(values, order) if order.size else ca.SX(0, 1))


def _levels(schedule: Schedule, internal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Levels of the graph with the links of sums taken out (an input or constant 0, an operation one above its
    deepest operand, a link the level of its deepest operand, so a sum is one above its deepest leaf), and how many
    inputs each node depends on."""
    n = schedule.n_nodes + schedule.n_constants
    n_in = schedule.n_inputs
    level = np.zeros(n, dtype=np.int64)
    mask = np.zeros((n, (n_in + 63) // 64), dtype=np.uint64)  # the inputs a node depends on, as bits
    inputs = np.arange(n_in)
    mask[inputs, inputs // 64] = np.left_shift(np.uint64(1), (inputs % 64).astype(np.uint64))
    for _fn, members, group_refs in schedule.groups:
        level[members] = level[group_refs].max(axis=1) + np.where(internal[members], 0, 1)
        bits = mask[group_refs[:, 0]]
        for s in range(1, group_refs.shape[1]):
            bits = bits | mask[group_refs[:, s]]
        mask[members] = bits
    return level, np.bitwise_count(mask).sum(axis=1)


def _worth_it(schedule: Schedule, kept: np.ndarray, steps: int, depends: np.ndarray, out_index: np.ndarray,
              curved: np.ndarray) -> tuple[float, float]:
    """Estimated costs of the tape's sweeps and of CasADi's (in units of one derivative entry): the tangent entries
    (one per node and input it depends on), the Hessian terms (the pairs of inputs of every operation with second
    derivatives, ``curved``) and ``STEP`` per step; CasADi's forward sweep over its gradient visits every
    instruction once per direction (the inputs the outputs depend on)."""
    entries = float(depends[kept].sum())
    pairs = float((depends[curved] * (depends[curved] + 1) / 2).sum())
    directions = float(depends[out_index].max()) if out_index.size else 0.0
    return entries + pairs + STEP * steps, float(schedule.n_nodes - schedule.n_inputs) * directions


def derivatives(schedule: Schedule, outputs: Sequence[int], inputs: ca.SX, constants: ca.SX,
                weights: ca.SX) -> TapeDerivatives:
    """The outputs (tape refs) of a tape's ``schedule``, their Jacobian in the inputs and the Hessian of
    ``weights . outputs``, with the inputs the entries of the SX column ``inputs`` and the constants those of
    ``constants`` (as ``emit.emit``; the constants are not differentiated). Raises ``Unsupported``."""
    n_in, n_nodes = schedule.n_inputs, schedule.n_nodes
    n_all = n_nodes + schedule.n_constants
    out_index = schedule.index(outputs)
    for fn, _, refs in schedule.groups:
        if fn not in SIGNS and fn not in FLAT and fn not in RULED:
            raise Unsupported(f"no derivative rule for {getattr(fn, '__name__', fn)!r}")
        if refs.shape[1] > 2:
            raise Unsupported(f"an operation of {refs.shape[1]} operands")
    nonlinear = [members.size for fn, members, _ in schedule.groups if fn not in SIGNS]
    if len(nonlinear) * MIN_BATCH > sum(nonlinear):  # the sweeps' steps are at least these groups
        raise Unsupported(f"{sum(nonlinear)} operations other than sums in {len(nonlinear)} groups (fewer than "
                          f"{MIN_BATCH} per group)")
    # the operations as arrays: function (an index into fns; -1 an input or constant), operands (-1: none)
    fns: list[Callable] = list(dict.fromkeys(fn for fn, _, _ in schedule.groups)) + [square]
    fn_id = np.full(n_all, -1, dtype=np.int64)
    width = np.zeros(n_all, dtype=np.int64)
    op_refs = np.full((n_all, 2), -1, dtype=np.int64)
    index_of = {f: i for i, f in enumerate(fns)}
    for fn, members, refs in schedule.groups:
        fn_id[members] = index_of[fn]
        width[members] = refs.shape[1]
        op_refs[members, :refs.shape[1]] = refs
    if operator.mul in index_of:  # x * x: a square of one operand
        sq = (fn_id == index_of[operator.mul]) & (op_refs[:, 0] == op_refs[:, 1])
        fn_id[sq], width[sq], op_refs[sq, 1] = index_of[square], 1, -1
    sign_of = np.zeros((len(fns) + 1, 2))  # the slot signs of sums and differences (row -1: not one)
    for f, signs in SIGNS.items():
        if f in index_of:
            sign_of[index_of[f], :len(signs)] = signs
    is_sum = np.zeros(len(fns) + 1, dtype=bool)
    is_sum[[index_of[f] for f in SIGNS if f in index_of]] = True
    node_sum = is_sum[fn_id]
    # links of sums: a sum or difference used once, by another sum or difference, and not an output
    flat_user = np.repeat(np.arange(n_all), 2)
    flat_ref = op_refs.reshape(-1)
    valid = flat_ref >= 0
    uses = np.bincount(flat_ref[valid], minlength=n_all)
    uses[out_index] += 1
    user = np.full(n_all, -1, dtype=np.int64)
    once = valid & (uses[np.maximum(flat_ref, 0)] == 1)
    user[flat_ref[once]] = flat_user[once]
    internal = node_sum & (uses == 1) & (user >= 0)
    internal[internal] = node_sum[user[internal]]
    # each link's root (the sum it belongs to) and its sign there, by pointer jumping
    root = np.arange(n_all)
    sign = np.ones(n_all)
    linked = np.flatnonzero(internal)
    if linked.size:
        u = user[linked]
        slot = (op_refs[u, 0] != linked).astype(np.int64)
        sign[linked] = sign_of[fn_id[u], slot]
        root[linked] = u
        while True:
            nxt = root[root]
            if np.array_equal(nxt, root):
                break
            sign = sign * sign[root]
            root = nxt
    level, depends = _levels(schedule, internal)
    kept = np.flatnonzero(~internal[:n_nodes])
    kept = kept[kept >= n_in]
    # the leaves of every sum: operands of its links and of itself that are nodes and not links
    sums = np.flatnonzero(node_sum)
    leaf_root, leaf_node, leaf_sgn = [], [], []
    for s in range(2):
        has = sums[width[sums] > s]
        refs_s = op_refs[has, s]
        keep = refs_s < n_nodes
        keep[keep] = ~internal[refs_s[keep]]
        has, refs_s = has[keep], refs_s[keep]
        leaf_root.append(root[has])
        leaf_node.append(refs_s)
        leaf_sgn.append(sign[has] * sign_of[fn_id[has], s])
    order = np.argsort(np.concatenate(leaf_root), kind="stable")
    leaves = _Leaves(np.concatenate(leaf_root)[order], np.concatenate(leaf_node)[order],
                     np.concatenate(leaf_sgn)[order])

    # batches: the kept operations by level, then function
    key = level[kept] * (len(fns) + 1) + fn_id[kept]
    order = np.argsort(key, kind="stable")
    bounds = np.flatnonzero(np.diff(key[order])) + 1
    batches = np.split(kept[order], bounds) if kept.size else []
    # operations with second derivatives: not sums, not piecewise constant, not a product or quotient by a constant
    linear_ids = [index_of[f] for f in (*SIGNS, *FLAT) if f in index_of]
    curved = kept[~np.isin(fn_id[kept], linear_ids)]
    by_constant = np.zeros(curved.size, dtype=bool)
    for f, slot in ((operator.mul, (0, 1)), (operator.truediv, (1,))):
        if f in index_of:
            mine = fn_id[curved] == index_of[f]
            by_constant |= mine & np.any(op_refs[curved][:, list(slot)] >= n_nodes, axis=1)
    tape_cost, casadi_cost = _worth_it(schedule, kept, len(batches), depends, out_index, curved[~by_constant])
    if tape_cost > SHARE * casadi_cost:
        raise Unsupported(f"the sweeps would cost about {tape_cost / max(casadi_cost, 1.0):.2f} of CasADi's "
                          f"(more than {SHARE}): {len(batches)} steps, {int(depends[kept].sum())} tangent entries")

    # the node values: the tape's own emission (``emit.emit``), every node kept
    nodes = _Nodes(schedule, inputs, constants)
    for fn, members, refs in schedule.groups:
        if members.size < SCALAR_GROUP or (members.size <= MIXED_GROUP and not nodes.single_sourced(refs)):
            for node, row in zip(members.tolist(), refs.tolist()):
                nodes.scalars[node] = _sx(_apply(fn, [nodes.scalar(r) for r in row]))
        else:
            nodes.add_column(members, _sx(_apply(fn, [nodes.gather(refs[:, s]) for s in range(refs.shape[1])])))

    sweep = _Sweep(n_in, n_all)
    saved: list[tuple] = []
    for batch in batches:
        b = int(batch[0])
        if node_sum[b]:
            sweep.forward_sum(batch, leaves)
            saved.append((batch, None, None, None))
            continue
        w = int(width[b])
        operands = op_refs[batch, :w]
        need = [bool(np.any(sweep.count[operands[:, s]])) for s in range(w)]
        if not any(need):
            continue
        fn = fns[int(fn_id[b])]
        args = [nodes.gather(operands[:, s]) for s in range(w)]
        if fn is square:
            first, second = [2 * args[0]], {(0, 0): 2.0}
        else:
            first, second = rule(fn, args, nodes.gather(batch), need)
        sweep.forward(batch, operands, first)
        saved.append((batch, operands, first, second))

    # reverse: adjoints of the weighted outputs, and the Hessian's terms
    seeded = (out_index >= n_in) & (out_index < n_nodes)
    for i in np.flatnonzero(seeded).tolist():
        node = int(out_index[i])
        sweep.push(level, np.array([node]), weights[i])
    for batch, operands, first, second in reversed(saved):
        got = sweep.adjoints(int(level[int(batch[0])]), batch)
        if got is None:
            continue
        where, adj = got
        if operands is None:
            sweep.reverse_sum(level, batch[where], adj, leaves)
            continue
        ops_here = operands[where]
        for s in range(operands.shape[1]):
            p = first[s]
            if p is None:
                continue
            refs_s = ops_here[:, s]
            keep = np.flatnonzero((refs_s >= n_in) & (refs_s < n_nodes))
            if keep.size:
                sweep.push(level, refs_s[keep], _scaled(p, where[keep], _take(adj, keep)))
        for (s, t), q in second.items():
            sweep.hessian_terms(ops_here[:, s], ops_here[:, t], s == t, q, where, adj)

    values = nodes.gather(out_index) if out_index.size else ca.SX(0, 1)
    return TapeDerivatives(values=values, jacobian=sweep.jacobian(out_index), hessian=sweep.hessian())


def _scaled(p, at: np.ndarray, values: ca.SX) -> ca.SX:
    """``p[at] * values`` for a partial ``p`` (an SX column, or a float)."""
    if isinstance(p, float):
        return values if p == 1.0 else p * values
    return _take(_sx(p), at) * values


@dataclass(frozen=True)
class _Leaves:
    """The leaves of the sums: ``root`` (sorted), ``node`` and ``sign`` per leaf."""

    root: np.ndarray
    node: np.ndarray
    sign: np.ndarray

    def of(self, roots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For each leaf of ``roots``: the position of its root in ``roots`` and the leaf's index."""
        lo, hi = np.searchsorted(self.root, roots), np.searchsorted(self.root, roots, side="right")
        return _expand(lo, hi - lo)


def _signed(values: ca.SX, sign: np.ndarray) -> ca.SX:
    if np.all(sign > 0):
        return values
    if np.all(sign < 0):
        return -values
    return values * ca.DM(sign)


class _Sweep:
    """Tangent entries (sorted by node, then direction), pending adjoint contributions and Hessian terms."""

    def __init__(self, n_in: int, n_all: int) -> None:
        self.n_in = n_in
        self.store = _Entries()
        self.entries = _Grow(3)
        self.start = np.zeros(n_all, dtype=np.int64)
        self.count = np.zeros(n_all, dtype=np.int64)
        cid, pos = self.store.add(ca.SX(ca.DM.ones(n_in, 1)))
        self.start[:n_in] = self.entries.extend(cid, pos, np.arange(n_in)) + np.arange(n_in)
        self.count[:n_in] = 1
        self.pending: dict[int, list[tuple[np.ndarray, ca.SX]]] = {}
        self.h_keys: list[np.ndarray] = []
        self.h_values: list[ca.SX] = []

    def tangent(self, i: np.ndarray) -> ca.SX:
        d = self.entries.data
        return self.store.gather(d[0, i], d[1, i])

    def direction(self, i: np.ndarray) -> np.ndarray:
        return self.entries.data[2, i]

    def _set(self, batch: np.ndarray, keys: list[np.ndarray], values: list[ca.SX]) -> None:
        if not keys:
            return
        unique, sums = _segment_sum(np.concatenate(keys), values[0] if len(values) == 1 else ca.vertcat(*values))
        owner, dirs = np.divmod(unique, self.n_in)
        cid, pos = self.store.add(sums)
        start = self.entries.extend(cid, pos, dirs)
        counts = np.bincount(owner, minlength=batch.size)
        self.start[batch] = start + np.cumsum(counts) - counts
        self.count[batch] = counts

    def forward(self, batch: np.ndarray, operands: np.ndarray, first: list) -> None:
        keys, values = [], []
        for s, p in enumerate(first):
            if p is None:
                continue
            owner, ent = _expand(self.start[operands[:, s]], self.count[operands[:, s]])
            if not ent.size:
                continue
            keys.append(owner * self.n_in + self.direction(ent))
            if self._seeds(ent):  # tangents of inputs, ones: the partials themselves
                values.append(ca.SX(ca.DM(np.full(ent.size, p))) if isinstance(p, float) else _take(_sx(p), owner))
            else:
                values.append(_scaled(p, owner, self.tangent(ent)))
        self._set(batch, keys, values)

    def _seeds(self, ent: np.ndarray) -> bool:
        return bool(np.all(self.entries.data[0, ent] == 0))

    def forward_sum(self, batch: np.ndarray, leaves: _Leaves) -> None:
        owner, leaf = leaves.of(batch)
        refs = leaves.node[leaf]
        o2, ent = _expand(self.start[refs], self.count[refs])
        if not ent.size:
            return
        keys = owner[o2] * self.n_in + self.direction(ent)
        sign = leaves.sign[leaf[o2]]
        if np.all(sign > 0) and (keys.size < 2 or np.all(np.diff(keys) > 0)):
            # nothing summed or negated: the sums' entries are their leaves' (no new values)
            data = self.entries.data
            start = self.entries.extend(data[0, ent], data[1, ent], data[2, ent])
            counts = np.bincount(owner[o2], minlength=batch.size)
            self.start[batch] = start + np.cumsum(counts) - counts
            self.count[batch] = counts
            return
        self._set(batch, [keys], [_signed(self.tangent(ent), sign)])

    def push(self, level: np.ndarray, targets: np.ndarray, values: ca.SX) -> None:
        """Adjoint contributions to ``targets``, kept until their level is swept."""
        lv = level[targets]
        first = int(lv[0])
        if np.all(lv == first):
            self.pending.setdefault(first, []).append((targets, values))
            return
        for v in np.unique(lv).tolist():
            at = np.flatnonzero(lv == v)
            self.pending.setdefault(v, []).append((targets[at], _take(values, at)))

    def adjoints(self, lv: int, batch: np.ndarray) -> tuple[np.ndarray, ca.SX] | None:
        """The positions in ``batch`` (sorted) of its nodes with an adjoint, and their adjoints."""
        got = self.pending.get(lv)
        if not got:
            return None
        targets = np.concatenate([t for t, _ in got])
        mine = np.flatnonzero(np.isin(targets, batch))
        if not mine.size:
            return None
        values = got[0][1] if len(got) == 1 else ca.vertcat(*[v for _, v in got])
        unique, adj = _segment_sum(targets[mine], values if mine.size == targets.size else _take(values, mine))
        return np.searchsorted(batch, unique), adj

    def reverse_sum(self, level: np.ndarray, roots: np.ndarray, adj: ca.SX, leaves: _Leaves) -> None:
        owner, leaf = leaves.of(roots)
        refs = leaves.node[leaf]
        keep = np.flatnonzero(refs >= self.n_in)
        if keep.size:
            self.push(level, refs[keep], _signed(_take(adj, owner[keep]), leaves.sign[leaf[keep]]))

    def hessian_terms(self, left: np.ndarray, right: np.ndarray, same: bool, q, where: np.ndarray,
                      adj: ca.SX) -> None:
        """The terms ``c_i * grad(left_i) grad(right_i)^T`` (plus the transpose unless ``same``) of the upper
        triangle, summed by position; ``c = q[where] * adj`` (q a second partial: an SX column or a float)."""
        lc, rc = self.count[left], self.count[right]
        idx = np.flatnonzero((lc > 0) & (rc > 0))
        if not idx.size:
            return
        lc, rc = lc[idx], rc[idx]
        n = self.n_in
        single = (lc == 1) & (rc == 1)
        if np.any(single):  # one direction each: c_i * (t_i t'_i), where the product of tangents is often a number
            at = idx[single]
            t1, t2 = self.start[left[at]], self.start[right[at]]
            d1, d2 = self.direction(t1), self.direction(t2)
            tt = self.tangent(t1) * self.tangent(t2)
            if not same:
                tt = tt * ca.DM(np.where(d1 == d2, 2.0, 1.0))
            if isinstance(q, float):
                v = _take(adj, at) * (q * tt)
            else:
                v = _take(_sx(q), where[at]) * _take(adj, at) * tt
            unique, sums = _segment_sum(np.minimum(d1, d2) * n + np.maximum(d1, d2), v)
            self.h_keys.append(unique)
            self.h_values.append(sums)
            if np.all(single):
                return
            idx, lc, rc = idx[~single], lc[~single], rc[~single]
        c = _scaled(q, where[idx], _take(adj, idx))
        owner, ent = _expand(self.start[left[idx]], lc)
        ct = _take(c, owner) * self.tangent(ent)  # c_i * grad(left_i): one product per entry
        ct_start = np.cumsum(lc) - lc
        for m in np.unique(lc).tolist():
            for k in np.unique(rc[lc == m]).tolist():
                sel = np.flatnonzero((lc == m) & (rc == k))
                t1 = self.start[left[idx[sel]]][:, None] + np.arange(m)[None, :]
                t2 = self.start[right[idx[sel]]][:, None] + np.arange(k)[None, :]
                d1, d2 = self.direction(t1), self.direction(t2)
                if sel.size >= _BLOCK and np.all(d1 == d1[:1]) and np.all(d2 == d2[:1]):
                    self._block(_take(ct, (ct_start[sel][:, None] + np.arange(m)[None, :]).reshape(-1)),
                                self.tangent(t2.reshape(-1)), d1[0], d2[0], same)
                    continue
                if same:
                    a, b = np.triu_indices(m)
                else:
                    a, b = (g.reshape(-1) for g in np.meshgrid(np.arange(m), np.arange(k), indexing="ij"))
                e1 = (ct_start[sel][:, None] + a[None, :]).reshape(-1)
                t2 = (self.start[right[idx[sel]]][:, None] + b[None, :]).reshape(-1)
                d1, d2 = d1[:, a].reshape(-1), self.direction(t2)
                v = _take(ct, e1) * self.tangent(t2)
                if not same and np.any(d1 == d2):
                    v = v * ca.DM(np.where(d1 == d2, 2.0, 1.0))
                unique, sums = _segment_sum(np.minimum(d1, d2) * n + np.maximum(d1, d2), v)
                self.h_keys.append(unique)
                self.h_values.append(sums)

    def _block(self, ct: ca.SX, t: ca.SX, d1: np.ndarray, d2: np.ndarray, same: bool) -> None:
        """The terms of N operations whose operands have the same directions ``d1``, ``d2`` (sorted): ``ct``
        (m N) their c_i grad(left_i), ``t`` (k N) grad(right_i), operation-major. Summed over the operations by
        matrix products (one multiply-add per term, made in one call): the upper triangle only when ``same``."""
        m, k = d1.size, d2.size
        CT = ca.reshape(ct, m, ct.shape[0] // m)
        Tm = ca.reshape(t, k, t.shape[0] // k)
        n = self.n_in
        if same:
            for a in range(m):
                self.h_keys.append(d1[a] * n + d2[a:])
                self.h_values.append(ca.vec(ca.mtimes(CT[a, :], Tm[a:, :].T)))
            return
        M = ca.mtimes(CT, Tm.T)  # (m, k)
        r, c = (g.reshape(-1, order="F") for g in np.meshgrid(d1, d2, indexing="ij"))
        v = ca.vec(M)
        if np.any(r == c):
            v = v * ca.DM(np.where(r == c, 2.0, 1.0))
        self.h_keys.append(np.minimum(r, c) * n + np.maximum(r, c))
        self.h_values.append(v)

    def jacobian(self, out_index: np.ndarray) -> ca.SX:
        owner, ent = _expand(self.start[out_index], self.count[out_index])
        if not ent.size:
            return ca.SX(out_index.size, self.n_in)
        return _matrix(out_index.size, self.n_in, owner, self.direction(ent), self.tangent(ent))

    def hessian(self) -> ca.SX:
        if not self.h_keys:
            return ca.SX(self.n_in, self.n_in)
        unique, h = _segment_sum(np.concatenate(self.h_keys), ca.vertcat(*self.h_values))
        rows, cols = np.divmod(unique, self.n_in)
        return _matrix(self.n_in, self.n_in, rows, cols, h)
