"""A compiled problem never re-solves an old problem as a success: after any change its methods can see, a compiled
solve, a lean re-solve, the plant and a compiled estimation either raise ``StaleCompiledProblem`` or return what a
fresh solve of the changed problem returns (the plant compiles its sample again)."""

from __future__ import annotations

import re

import numpy as np
import pytest

import pyrobocop as P
from pyrobocop.estimation import EstimationProblem, Measurements, Parameter, compile_estimation, estimate
from pyrobocop.mpc import ProtocolPlant
from tests import stale_config

SCALE = [1.0]  # a module-level list the objective reads
TIGHT = {"tol": 1e-10}


def make_toy():
    """A fresh class per case (class-level values are changed by some cases): a cart m·k·v' = p·u − c·v with
    |u| ≤ umax (a nested object read by bounds), |x| ≤ box[0] (a list read only by bounds), tracking a target held
    in a tuple, a closure, a module-level list and an attribute of an imported module."""
    offset = [0.0]

    class Limits:
        def __init__(self):
            self.umax = 2.0

    class Toy:
        weights = [1.0, 0.1]

        def __init__(self, n_p=0, T=4):
            self.n_p, self.T, self.m = n_p, T, 2.0
            self.coef = [1.0, 0.3]
            self.table = {"k": 1.0}
            self.limits = Limits()
            self.box = [5.0]
            self.pair = (0.0, [1.0])
            self.x0 = np.array([0.0, 0.0])

        def get_info(self):
            return 2, 0, 1, self.n_p, 0, self.T, np.linspace(0.0, 1.0, self.T + 1), 0, 0

        def bounds(self, t):
            b, u = self.box[0], self.limits.umax
            return np.array([-b, -b, -np.inf, -np.inf, -u]), np.array([b, b, np.inf, np.inf, u])

        def initialpoint(self, t):
            return np.zeros(2), np.zeros(2), [], np.zeros(1)

        def initialcondition(self):
            return self.x0

        def bounds_params(self):
            return np.full(self.n_p, 0.1), np.full(self.n_p, 5.0)

        def initialpoint_params(self):
            return np.ones(self.n_p)

        def target(self, scale=1.0):
            return scale * self.pair[1][0] + offset[0]

        def objective(self, t, x, xdot, y, u, params):
            w = self.weights
            effort = 0.01 * SCALE[0] * stale_config.EFFORT
            return w[0] * (x[0] - self.target()) ** 2 + w[1] * x[1] ** 2 + effort * u[0] ** 2

        def constraint(self, c, t, x, xdot, y, u, params):
            gain = params[0] if self.n_p else 1.0
            c[0] = -xdot[0] + x[1]
            c[1] = -self.m * self.table["k"] * xdot[1] + gain * u[0] - self.coef[1] * x[1]

    return Toy, offset


def _objective_on_class(self, t, x, xdot, y, u, params):
    return (x[0] + 0.5) ** 2 + 0.01 * u[0] ** 2


MUTATIONS = {
    "number attribute": lambda p, cls, off: setattr(p, "m", 20.0),
    "instance list element": lambda p, cls, off: p.coef.__setitem__(1, 0.9),
    "list attribute replaced": lambda p, cls, off: setattr(p, "coef", [1.0, 1.5]),
    "dict entry": lambda p, cls, off: p.table.__setitem__("k", 3.0),
    "nested object read by bounds": lambda p, cls, off: setattr(p.limits, "umax", 0.2),
    "list read only by bounds": lambda p, cls, off: p.box.__setitem__(0, 0.3),
    "list inside a tuple": lambda p, cls, off: p.pair[1].__setitem__(0, 0.2),
    "class-level list": lambda p, cls, off: cls.weights.__setitem__(1, 2.0),
    "instance shadows a class attribute": lambda p, cls, off: setattr(p, "weights", [1.0, 3.0]),
    "method replaced on the class": lambda p, cls, off: setattr(cls, "objective", _objective_on_class),
    "function set on the instance": lambda p, cls, off: setattr(
        p, "objective", lambda t, x, xdot, y, u, params: (x[0] - 0.4) ** 2 + 0.01 * u[0] ** 2),
    "method defaults": lambda p, cls, off: setattr(cls.target, "__defaults__", (0.5,)),
    "closure list": lambda p, cls, off: off.__setitem__(0, 0.5),
    "module-level list": lambda p, cls, off: SCALE.__setitem__(0, 50.0),
    "attribute of an imported module": lambda p, cls, off: setattr(stale_config, "EFFORT", 50.0),
    "array in place": lambda p, cls, off: p.x0.__setitem__(0, 0.4),
}


@pytest.fixture(autouse=True)
def _module_scale():
    yield
    SCALE[0] = 1.0
    stale_config.EFFORT = 1.0


def _changed(n_p=0):
    cls, offset = make_toy()
    return cls(n_p=n_p), cls, offset


def _stale_or_equal(run, fresh):
    """``run()`` raises StaleCompiledProblem, or equals ``fresh()``; returns which."""
    try:
        got = run()
    except P.StaleCompiledProblem:
        return "stale"
    want = fresh()
    np.testing.assert_allclose(got[0], want[0], rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(got[1], want[1], rtol=1e-5, atol=1e-6)
    return "equal"


@pytest.mark.parametrize("kind", list(MUTATIONS))
@pytest.mark.parametrize("surface", ["solve", "resolve"])
def test_a_compiled_problem_follows_or_refuses_every_change(kind, surface):
    problem, cls, offset = _changed()
    compiled = P.compile(problem, ipopt_options=TIGHT)
    before = compiled.solve()
    assert before.success
    MUTATIONS[kind](problem, cls, offset)
    solve = compiled.solve if surface == "solve" else compiled.resolve

    def run():
        sol = solve()
        assert sol.success
        return sol.objective, sol.z

    def fresh():
        sol = P.solve(problem, ipopt_options=TIGHT)
        assert sol.success
        return sol.objective, sol.z

    fresh_objective = fresh()[0]
    assert abs(fresh_objective - before.objective) > 1e-6, "the change must change the problem"
    assert _stale_or_equal(run, fresh) == "stale"


@pytest.mark.parametrize("kind", list(MUTATIONS))
def test_the_plant_simulates_the_changed_system(kind):
    """The plant compiles its sample again when the true system changed: its step equals a new plant's."""
    problem, cls, offset = _changed()
    plant = ProtocolPlant(problem, sampling_time=0.25, substeps=2)
    x, u = np.array([0.1, 0.2]), np.array([1.5])
    first = plant.step(x, u, 0.0)
    MUTATIONS[kind](problem, cls, offset)
    step = plant.step(x, u, 0.0)
    new = ProtocolPlant(problem, sampling_time=0.25, substeps=2).step(x, u, 0.0)
    np.testing.assert_allclose(step.states, new.states, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(step.u, new.u, rtol=1e-7, atol=1e-9)
    assert plant.compiles == 2  # the change was seen (also those the sample's dynamics do not read)
    if kind in ("number attribute", "dict entry", "instance list element", "list attribute replaced",
                "nested object read by bounds"):
        assert np.max(np.abs(step.states - first.states)) > 1e-3  # and simulated


def _data():
    times = np.linspace(0.0, 1.0, 5)
    return Measurements(times, np.column_stack([0.4 * times ** 2, 0.8 * times]))


@pytest.mark.parametrize("kind", list(MUTATIONS))
def test_a_compiled_estimation_follows_or_refuses_every_change_of_the_model(kind):
    model, cls, offset = _changed(n_p=1)
    data, unknowns = _data(), [Parameter("gain", 0.1, 5.0, 1.0)]
    compiled = compile_estimation(EstimationProblem(model, data, unknowns), ipopt_options=TIGHT)
    assert compiled.estimate().success
    MUTATIONS[kind](model, cls, offset)

    def run():
        result = compiled.estimate()
        assert result.success
        return result.estimate, result.solution.z

    def fresh():
        result = estimate(EstimationProblem(model, data, unknowns), ipopt_options=TIGHT)
        return result.estimate, result.solution.z

    _stale_or_equal(run, fresh)


def test_the_plant_follows_a_new_mass():
    """``true_problem.m = 20`` between steps: the plant simulates the heavy cart (the issue's case)."""
    problem, _, _ = _changed()
    plant = ProtocolPlant(problem, sampling_time=0.25, substeps=2)
    x, u = np.array([0.0, 0.0]), np.array([1.0])
    light = plant.step(x, u, 0.0)
    problem.m = 20.0
    heavy = plant.step(x, u, 0.0)
    # v(0.25) for m v' = u − c v on two implicit-Euler sub-steps of 0.125 s: v_{k+1} = (m v_k + h u) / (m + h c)
    for step, m in ((light, 2.0), (heavy, 20.0)):
        v = 0.0
        for _ in range(2):
            v = (m * v + 0.125 * 1.0) / (m + 0.125 * 0.3)
        assert step.x[1] == pytest.approx(v, rel=1e-8)


def test_a_compiled_estimation_sees_a_new_initial_state():
    model, _, _ = _changed(n_p=1)
    compiled = compile_estimation(EstimationProblem(model, _data(), [Parameter("gain", 0.1, 5.0, 1.0)]))
    model.x0[:] = [0.3, 0.0]
    with pytest.raises(P.StaleCompiledProblem, match=r"x0 changed after compile"):
        compiled.estimate()


def test_the_messages_name_what_changed():
    problem, cls, offset = _changed()
    compiled = P.compile(problem)
    problem.pair[1][0] = 0.2
    with pytest.raises(P.StaleCompiledProblem,
                       match=r"^Toy.pair\[1\]\[0\] changed after compile \(was 1.0, now 0.2\)"):
        compiled.resolve()
    problem.pair[1][0] = 1.0  # put back: nothing changed
    assert compiled.resolve().success
    cls.weights[1] = 2.0
    with pytest.raises(P.StaleCompiledProblem, match=r"^Toy.weights \(a class attribute, on Toy\)\[1\] changed"):
        compiled.resolve()
    cls.weights[1] = 0.1
    offset[0] = 0.5
    with pytest.raises(P.StaleCompiledProblem, match=r"Toy.target \(a class attribute, on Toy\) \(closure offset\)"
                                                     r"\[0\] changed after compile \(was 0.0, now 0.5\)"):
        compiled.resolve()
    offset[0] = 0.0
    stale_config.EFFORT = 2.0
    with pytest.raises(P.StaleCompiledProblem, match=r"Toy.objective \(a class attribute, on Toy\) \(global "
                                                     r"stale_config.EFFORT\) changed after compile "
                                                     r"\(was 1.0, now 2.0\)"):
        compiled.resolve()
    stale_config.EFFORT = 1.0
    problem.objective = _objective_on_class.__get__(problem)
    with pytest.raises(P.StaleCompiledProblem, match=r"^Toy.objective changed after compile \(was <function "):
        compiled.resolve()


def test_equal_values_put_back_and_new_caches_elsewhere_are_not_changes():
    """A new list equal to the old one, a number recomputed to the same value: the check compares values, takes
    the snapshot again, and later in-place changes of the new list are seen."""
    problem, _, _ = _changed()
    compiled = P.compile(problem)
    problem.coef = [1.0, 0.3]
    problem.m = float(np.float64(2.0))
    assert compiled.resolve().success
    problem.coef[1] = 0.9
    with pytest.raises(P.StaleCompiledProblem, match=r"Toy.coef\[1\] changed after compile \(was 0.3, now 0.9\)"):
        compiled.resolve()


def test_a_huge_graph_is_capped_with_a_warning(caplog, monkeypatch):
    """Beyond the cap the walk stops (named in a warning); objects before it are still checked."""
    from pyrobocop.parametric import stale

    monkeypatch.setattr(stale, "MAX_OBJECTS", 40)
    problem, _, _ = _changed()
    problem.zz_many = [[i] for i in range(100)]
    with caplog.at_level("WARNING", logger="pyrobocop"):
        compiled = P.compile(problem)
    assert "stops at 40 objects" in caplog.text
    problem.coef[1] = 0.9
    with pytest.raises(P.StaleCompiledProblem, match=r"Toy.coef\[1\]"):
        compiled.resolve()


def test_the_snapshot_sees_inside_every_kind_of_object():
    """The walk behind the check (no solve): objects with slots, sets, a deque (a ``collections.abc`` sequence),
    ``functools.partial``, properties and static methods, object arrays, bytearrays, cycles and NaN; each change is
    named, each put back is accepted."""
    import collections
    import functools

    from pyrobocop.parametric.stale import Fingerprint

    class Slotted:
        __slots__ = ("gain",)

        def __init__(self):
            self.gain = [1.0]

    def scaled(k, x):
        return k[0] * x

    class Holder:
        @property
        def twice(self):
            return 2 * self.base[0]

        @staticmethod
        def helper(x):
            return x

        def get_info(self):
            return 1, 0, 0, 0, 0, 2, np.array([0.0, 0.5, 1.0]), 0, 0

    h = Holder()
    h.base, h.slotted, h.tags, h.queue = [1.0], Slotted(), {"a"}, collections.deque([1.0, 2.0])
    h.fn = functools.partial(scaled, [3.0])
    h.table = np.array([[1.0], [2.0]], dtype=object)
    h.raw, h.nan = bytearray(b"ab"), np.array([np.nan, 1.0])
    h.me = h  # a cycle
    cases = [("slotted.gain[0]", lambda: h.slotted.gain.__setitem__(0, 2.0),
              lambda: h.slotted.gain.__setitem__(0, 1.0)),
             ("tags", lambda: h.tags.add("b"), lambda: h.tags.discard("b")),
             ("queue[1]", lambda: h.queue.__setitem__(1, 5.0), lambda: h.queue.__setitem__(1, 2.0)),
             ("fn (args)[0][0]", lambda: h.fn.args[0].__setitem__(0, 4.0), lambda: h.fn.args[0].__setitem__(0, 3.0)),
             ("table[1]", lambda: h.table.__setitem__((1, 0), 7.0), lambda: h.table.__setitem__((1, 0), 2.0)),
             ("raw", lambda: h.raw.__setitem__(0, 99), lambda: h.raw.__setitem__(0, 97)),
             ("nan", lambda: h.nan.__setitem__(1, 3.0), lambda: h.nan.__setitem__(1, 1.0)),
             ("twice (a class attribute, on Holder) (fget)", lambda: setattr(Holder, "twice", property(lambda s: 0.0)),
              None),
             ("helper (a class attribute, on Holder) (__func__)",
              lambda: setattr(Holder, "helper", staticmethod(abs)), None)]
    fingerprint = Fingerprint.of(h, ())
    for path, change, back in cases:
        change()
        with pytest.raises(P.StaleCompiledProblem, match="^" + re.escape(f"Holder.{path} changed")):
            fingerprint.check(h)
        if back is not None:
            back()
            fingerprint.check(h)  # equal again: accepted
        else:
            fingerprint = Fingerprint.of(h, ())
    h.nan = np.array([np.nan, 1.0])  # a new array, NaN where NaN was: not a change
    fingerprint.check(h)
