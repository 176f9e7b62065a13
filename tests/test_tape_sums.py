"""Sums on a tape (protocol/emit.py ``Chains``): chains of additions emitted by one ``sum1`` or one vector addition
per row build exactly the Scalar trace's graph (instruction list and constants), ``evaluate`` agrees with the
emitted function, and a partial sum that is used again or returned is never folded into a chain."""

import casadi as ca
import numpy as np
import pytest

from pyrobocop.protocol import emit, trace
from pyrobocop.protocol.tape import OP_KINDS, SHORT_TAPE, Recorder, constant_column
from pyrobocop.transcription.grouping import trace_point

SIZES = (4, 4, 0, 2, 0)
RNG = np.random.default_rng(3)
W1, W2, B = RNG.normal(size=(150, 6)), RNG.normal(size=(150, 150)), RNG.normal(size=150)
WIDE = RNG.normal(size=(3, 200))


def _layers(x, u):
    s = np.concatenate([x, u])
    h = np.tanh(W1 @ s + B)  # sums of 6 products and a bias, 150 of them
    return W2 @ h  # 150 sums of 150 products, each starting at a product


def _dot_then_more(x, u):
    partial = x[0] * 2.0 + x[1] + x[2]  # a partial sum used twice below: not inner to a chain
    longer = partial + x[3] + u[0] + u[1] + 0.5
    return [longer, partial * 3.0, sum(x[i] * (i + 1.0) for i in range(4))]  # sum(): 0 + ... first


def _returned_partials(x, u):
    a = x[0] + x[1]
    b = a + x[2]
    c = b + x[3]  # b is returned as well: the chain must stop there
    d = x[0] + x[0] + x[0] + x[0]  # the same node twice in the first addition
    return [b, c + u[0] + u[1], d, np.dot(np.exp(x), np.arange(1.0, 5.0)) + np.sum(np.sin(u) * u)]


def _wide(x, u):
    return list(WIDE @ np.concatenate([x, u, np.cos(x * np.arange(1.0, 5.0))] * 20)[:200])


def _one_sum_used_often(x, u):
    total = np.dot(np.tile(np.concatenate([x, u]), 30), WIDE[0, :180])  # one sum of 180 products: a 1x1 column
    return [total * (k + 1.5) + x[k % 4] for k in range(12)]  # twelve products of it: one gather of it 12 times


class User:
    def __init__(self, body):
        self.body, self.n_rows = body, len(body(np.ones(4), np.ones(2)))

    def constraint(self, c, t, x, xdot, y, u, params):
        for i, v in enumerate(self.body(x, u)):
            c[i] = v - xdot[i % 4]

    def objective(self, t, x, xdot, y, u, params):
        return u[0] ** 2 + u[1] + x[0] + x[1]


def _schedule(tape):
    """The tape's schedule with its sums (``Tape.schedule`` finds them only on tapes longer than SHORT_TAPE)."""
    return emit.Schedule(tape.n_inputs, None, tape.levels, len(tape.constants), tape.outputs,
                         (tape.codes, tape.first, tape.second, OP_KINDS, tape.extra))


def _symbols():
    return [ca.SX.sym(n, k) for n, k in zip(("x", "xdot", "y", "u", "p"), SIZES)]


@pytest.mark.parametrize("body", [_layers, _dot_then_more, _returned_partials, _wide, _one_sum_used_often])
def test_sums_build_the_scalar_traces_graph_and_evaluate_to_it(body):
    user, sym = User(body), _symbols()
    point = Recorder(user, SIZES, user.n_rows)(0.0)
    tape = point.tape
    schedule = _schedule(tape)
    chains = [s for s in schedule.steps if isinstance(s, emit.Chains)]
    assert chains  # the sums were found
    if len(tape.ops) > SHORT_TAPE:  # the tape's own schedule has them too
        assert any(isinstance(s, emit.Chains) for s in tape.schedule.steps)
    out = emit.emit(schedule, ca.vertcat(*sym), constant_column(tape.constants), tape.outputs)  # scheduled
    emitted = ca.Function("f", sym, [out[:-1], out[-1]])
    traced = ca.Function("g", sym, [trace.constraint_rows(user, 0.0, *sym, user.n_rows),
                                    trace.objective_term(user, 0.0, *sym)])
    assert emitted.n_instructions() == traced.n_instructions()
    a, b = trace_point(emitted), trace_point(traced)
    assert a.key == b.key and np.array_equal(a.constants, b.constants)
    args = RNG.uniform(0.5, 1.5, (sum(SIZES), 3))
    bounds = np.cumsum([0, *SIZES])
    for j in range(args.shape[1]):
        got = np.concatenate([np.asarray(v).ravel() for v in emitted(*[args[p:q, j] for p, q in
                                                                         zip(bounds[:-1], bounds[1:])])])
        numbers = schedule.evaluate(args[:, j:j + 1], np.asarray(tape.constants), tape.outputs)[:, 0]
        np.testing.assert_allclose(numbers, got, rtol=1e-13)


def test_a_returned_or_reused_partial_sum_is_not_inside_a_chain():
    tape = Recorder(User(_returned_partials), SIZES, 4)(0.0).tape
    schedule = _schedule(tape)
    inner = set()
    for step in schedule.steps:
        if isinstance(step, emit.Chains):
            inner.update(step.terms.ravel().tolist())
    outputs = schedule.index(tape.outputs)
    # every node a chain folds away is used exactly once; returned and reused nodes are built
    built = np.zeros(schedule.n_nodes, dtype=bool)
    built[:schedule.n_inputs] = True
    for step in schedule.steps:
        built[step.ends if isinstance(step, emit.Chains) else step[1]] = True
    assert built[outputs[outputs < schedule.n_nodes]].all()
    assert all(built[i] for i in inner if i < schedule.n_nodes)


def test_schedules_from_the_tuples_and_from_the_columns_are_the_same():
    tape = Recorder(User(_layers), SIZES, 150)(0.0).tape
    args = (tape.levels, len(tape.constants), tape.outputs)
    by_columns = emit.Schedule(tape.n_inputs, None, *args, (tape.codes, tape.first, tape.second, OP_KINDS, tape.extra))
    by_tuples = emit.Schedule(tape.n_inputs, tape.ops, *args)
    assert len(by_columns.groups) == len(by_tuples.groups) == len(tape.schedule.groups)
    key = {id(f): i for i, f in enumerate({g[0] for g in by_tuples.groups})}
    for (f, n, r), (g, m, q) in zip(sorted(by_columns.groups, key=lambda g: (int(g[1][0]), key[id(g[0])])),
                                    sorted(by_tuples.groups, key=lambda g: (int(g[1][0]), key[id(g[0])]))):
        assert f is g and np.array_equal(n, m) and np.array_equal(r, q)
    assert np.array_equal(by_columns.n_uses, by_tuples.n_uses) and np.array_equal(by_columns.uses, tape.schedule.uses)
    # every operation is in exactly one group, and in exactly one step (a group or a chain)
    in_groups = np.sort(np.concatenate([g[1] for g in by_columns.groups]))
    assert np.array_equal(in_groups, np.arange(tape.n_inputs, by_columns.n_nodes))


def test_a_pickled_tape_names_its_operations_not_this_processs_codes():
    import pickle

    from pyrobocop.protocol import tape as tape_module

    tape = Recorder(User(_layers), SIZES, 150)(0.0).tape
    state = tape.__getstate__()
    assert all(isinstance(kind, tuple) and kind in tape_module.OP_KINDS for kind in state["codes"])
    # another process numbers the kinds in another order: the unpickled tape takes that process's codes
    saved = list(tape_module.OP_KINDS), dict(tape_module._KIND_CODES)
    pickled = pickle.dumps(tape)
    try:
        tape_module.OP_KINDS.reverse()
        tape_module._KIND_CODES.clear()
        tape_module._KIND_CODES.update({kind: i for i, kind in enumerate(tape_module.OP_KINDS)})
        copy = pickle.loads(pickled)
        assert [tape_module.OP_KINDS[c] for c in copy.codes] == state["codes"] and copy.codes != tape.codes
        assert copy.ops == [(fn, *refs) for (fn, *refs) in copy.ops] and len(copy.ops) == len(tape.codes)
        assert [op[0] for op in copy.ops] == [kind[0] for kind in state["codes"]]
    finally:
        tape_module.OP_KINDS[:] = saved[0]
        tape_module._KIND_CODES.clear()
        tape_module._KIND_CODES.update(saved[1])
