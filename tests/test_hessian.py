"""Derivatives built from a tape (``protocol/hessian.py``) and composed through the collocation
(``nlp/structured.split_derivatives``): the same values as CasADi's SX ``jacobian`` / ``hessian`` of the same
expressions at random points, for every operation with a rule, sums and differences of every shape, the GP model and
the bundled examples forced through the path; where the path does not apply (an operation without a rule, FESD's
variable element lengths) CasADi's derivatives are used and the assembly still equals the expanded graph's."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from pyrobocop import FESD, Legendre, Radau
from pyrobocop._solve import build
from pyrobocop.examples.elementwise_gp import ElementwiseGPMasses
from pyrobocop.nlp import structured as st
from pyrobocop.protocol import hessian
from pyrobocop.protocol.hessian import Unsupported, derivatives, recorded
from pyrobocop.protocol.tape import Recorder, constant_column

from .test_structured import assert_structured_matches_expanded
from .toys import DoubleIntegratorLQR, MinTimeDoubleIntegrator


class EveryRule:
    """Rows using every operation with a derivative rule, the time, the parameters, sums and differences of
    every shape (chains, shared partial sums, negations, a sum used twice), an input and a constant as rows."""

    def constraint(self, c, t, x, xdot, y, u, params):
        a, b, v = x[0], x[1], u[0]
        c[0] = a * b - xdot[0] + np.sin(a) * np.cos(b) + np.tan(0.3 * a) + a / (2.0 + b * b)
        c[1] = np.exp(a - b) / (2 + b * b) + np.log(2 + a * a) + np.sqrt(3 + np.sin(b)) + 1.0 / (1.5 + a)
        c[2] = np.tanh(a) * np.sinh(0.5 * b) + np.cosh(0.2 * a) + np.arctan(a * b) - y[0] * y[0]
        c[3] = (np.arcsin(0.5 * np.tanh(a)) + np.arccos(0.4 * np.tanh(b)) + np.arcsinh(a)
                + np.arccosh(2 + b * b) + np.arctanh(0.3 * np.tanh(a)))
        c[4] = np.expm1(0.5 * a) + np.log1p(a * a) + np.log10(2 + b * b) + a.erf() + np.square(b) + np.reciprocal(
            2.0 + a)
        c[5] = (2 + a * a) ** v + abs(a - b) + a ** 3 + b ** 2 + t * a + params[0] * b * t + a ** 1.0
        c[6] = x[0]
        c[7] = 1.5
        s = a + b
        c[8] = -(a - (b - v)) + s * s + s - xdot[1]
        c[9] = np.sum(np.array([a, b, v]) ** 2) + np.dot(np.array([a, b]), np.array([b, v])) - (-a)
        c[10] = (a < b) * a + np.floor(a) * b + np.sign(b) * a + (b >= 0.0) * v

    def objective(self, t, x, xdot, y, u, params):
        return u[0] ** 2 * x[0] + np.exp(x[0] * x[1]) + params[0] ** 2


SIZES = (2, 2, 1, 1, 1)  # x, xdot, y, u, p; the time is the last input


def _compare(user, sizes, n_rows, points=4, seed=0, low=-0.9, high=0.9):
    """The tape's derivatives against CasADi's of its emission at random points; returns the largest entry."""
    point = Recorder(user, sizes, n_rows, time=True)(None)
    tape = point.tape
    n_in, n_out = tape.n_inputs, len(tape.outputs)
    w, mu = ca.SX.sym("w", n_in), ca.SX.sym("mu", n_out)
    d = derivatives(tape.schedule, tape.outputs, w, constant_column(point.constants), mu)
    out = tape.emit(w, point.constants)
    reference = [out, ca.jacobian(out, w), ca.triu(ca.hessian(ca.dot(mu, out), w)[0])]
    fn = ca.Function("both", [w, mu], [d.values, d.jacobian, d.hessian, *reference])
    assert d.hessian.sparsity().is_triu()
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(points):
        mine_ref = [np.asarray(ca.densify(v)) for v in fn(rng.uniform(low, high, n_in), rng.standard_normal(n_out))]
        for mine, ref in zip(mine_ref[:3], mine_ref[3:]):
            assert np.all(np.isfinite(ref))
            np.testing.assert_allclose(mine, ref, rtol=1e-12, atol=1e-12)
            worst = max(worst, float(np.max(np.abs(ref))))
    return worst


def test_every_rule_equals_casadis_jacobian_and_hessian(monkeypatch):
    monkeypatch.setattr(hessian, "MIN_BATCH", 0)  # a small tape
    monkeypatch.setattr(hessian, "SHARE", np.inf)
    assert _compare(EveryRule(), SIZES, 11) > 0.1  # derivatives that are not all zero


def test_deep_chains_of_small_steps_are_left_to_casadi():
    class Iterated(EveryRule):
        def constraint(self, c, t, x, xdot, y, u, params):
            z = x[0]
            for _ in range(200):
                z = np.sin(z) * 0.9 + 0.01 * u[0]
            c[0] = z - xdot[0]

    point = Recorder(Iterated(), SIZES, 1, time=True)(None)
    w, mu = ca.SX.sym("w", point.tape.n_inputs), ca.SX.sym("mu", 2)
    with pytest.raises(Unsupported, match="per group"):
        derivatives(point.tape.schedule, point.tape.outputs, w, constant_column(point.constants), mu)


def test_a_tape_whose_sweeps_would_cost_more_than_casadis_is_left_to_casadi(monkeypatch):
    """Wide steps but few inputs and many levels: CasADi's sweep over few directions is cheaper (estimated)."""
    class Wide(EveryRule):
        def constraint(self, c, t, x, xdot, y, u, params):
            z = x[0] * np.linspace(1.0, 2.0, 256)
            for _ in range(20):
                z = np.sin(z) * 0.9 + 0.01 * u[0]
            c[0] = np.sum(z) - xdot[0]

    point = Recorder(Wide(), SIZES, 1, time=True)(None)
    w, mu = ca.SX.sym("w", point.tape.n_inputs), ca.SX.sym("mu", 2)
    with pytest.raises(Unsupported, match="of CasADi's"):
        derivatives(point.tape.schedule, point.tape.outputs, w, constant_column(point.constants), mu)


def test_a_kernel_model_equals_casadis_jacobian_and_hessian(monkeypatch):
    monkeypatch.setattr(hessian, "SHARE", np.inf)  # 200 training points: below the estimated break-even
    gp = ElementwiseGPMasses(n_train=200, T=2)
    _compare(gp, (6, 6, 0, 3, 0), 6, points=3)


def test_an_operation_without_a_rule_is_refused(monkeypatch):
    class Maximum(EveryRule):
        def constraint(self, c, t, x, xdot, y, u, params):
            c[0] = np.maximum(x[0], x[1]) * u[0]

    monkeypatch.setattr(hessian, "MIN_BATCH", 0)
    monkeypatch.setattr(hessian, "SHARE", np.inf)
    point = Recorder(Maximum(), SIZES, 1, time=True)(None)
    w, mu = ca.SX.sym("w", point.tape.n_inputs), ca.SX.sym("mu", 2)
    with pytest.raises(Unsupported, match="fmax"):
        derivatives(point.tape.schedule, point.tape.outputs, w, constant_column(point.constants), mu)


def _forced(monkeypatch, problem, scheme, **kwargs):
    """The NLP of ``problem`` with every element map above ``ONE_SWEEP`` and every tape deep enough for the sweeps
    (the tape path wherever it applies)."""
    monkeypatch.setattr(st, "ONE_SWEEP", -1)
    monkeypatch.setattr(hessian, "MIN_BATCH", 0)
    monkeypatch.setattr(hessian, "SHARE", np.inf)
    return build(problem, scheme, **kwargs).nlp


def _split_equals_casadi(em) -> None:
    split = em.split()
    lam, sigma = ca.SX.sym("lam", split.rows.shape[0]), ca.SX.sym("sigma")
    derived = st.split_derivatives(split, lam, sigma)
    assert derived is not None  # the tape path was taken
    v, th = split.v, split.theta
    r0, c0 = em.rows(v, th), em.cost(v, th)
    J0, H0 = st.element_derivatives(r0, c0, v, lam, sigma, one_sweep=False)
    fn = ca.Function("both", [v, th, sigma, lam], [*derived, r0, J0, H0])
    rng = np.random.default_rng(2)
    for k in range(3):
        args = (rng.uniform(-1, 1, v.shape[0]), em.theta[:, k % em.theta.shape[1]], rng.standard_normal(),
                rng.standard_normal(lam.shape[0]))
        values = [np.asarray(ca.densify(x)) for x in fn(*args)]
        for mine, ref in zip(values[:3], values[3:]):
            # at random points a model may overflow (goddard: exp(500 (1 - h))): inf in CasADi's derivative
            # where an equal sum of other terms gives inf - inf; finite in both or in neither
            finite = np.isfinite(ref)
            np.testing.assert_array_equal(np.isfinite(mine), finite)
            np.testing.assert_allclose(mine[finite], ref[finite], rtol=1e-12, atol=1e-12)


def test_the_gp_element_takes_the_tape_path_and_equals_casadis_derivatives():
    nlp = build(ElementwiseGPMasses(n_train=500, T=3), Radau(1)).nlp  # above ONE_SWEEP unforced
    em = nlp.transcription.element_maps[0]
    assert em.rows.n_instructions() + em.cost.n_instructions() > st.ONE_SWEEP
    assert recorded(em.split().points[0]) is not None
    _split_equals_casadi(em)
    assert_structured_matches_expanded(nlp)


@pytest.mark.parametrize("name", ["pendulum", "cartpole", "acrobot", "quadrotor", "brachistochrone", "cartpole_dymos",
                                  "bdu_stretch"])
def test_bundled_examples_forced_through_the_tape_path_equal_the_expanded_derivatives(monkeypatch, name):
    from pyrobocop.examples.registry import all_examples

    example = all_examples()[name]
    nlp = _forced(monkeypatch, example.factory(), example.scheme)
    for em in nlp.transcription.element_maps:
        _split_equals_casadi(em)
    assert_structured_matches_expanded(nlp)


@pytest.mark.parametrize("problem, scheme", [(MinTimeDoubleIntegrator(T=5), Legendre(2)),
                                             (DoubleIntegratorLQR(T=4), Radau(3))],
                         ids=["legendre-2", "radau-3"])
def test_several_points_and_continuity_rows_through_the_tape_path(monkeypatch, problem, scheme):
    nlp = _forced(monkeypatch, problem, scheme)
    for em in nlp.transcription.element_maps:
        _split_equals_casadi(em)
    assert_structured_matches_expanded(nlp)


def _declines_and_matches(nlp) -> None:
    """The tape path declines the first element map (CasADi's derivatives are used), and the structured
    derivatives equal the expanded ones."""
    split = nlp.transcription.element_maps[0].split()
    assert split is not None
    lam, sigma = ca.SX.sym("lam", split.rows.shape[0]), ca.SX.sym("sigma")
    assert st.split_derivatives(split, lam, sigma) is None
    assert_structured_matches_expanded(nlp)


def test_fesd_element_lengths_keep_casadis_derivatives(monkeypatch):
    """With FESD h is a variable: the points' inputs are not affine in v, so the tape path declines."""
    import pyrobocop as P

    from .test_fesd import NoSwitch

    nlp = _forced(monkeypatch, NoSwitch(T=4), P.Radau(1), fesd=FESD())
    _declines_and_matches(nlp)


def test_an_operation_without_a_rule_keeps_casadis_derivatives(monkeypatch):
    class Clipped(DoubleIntegratorLQR):
        def constraint(self, c, t, x, xdot, y, u, params):
            super().constraint(c, t, x, xdot, y, u, params)
            c[1] = c[1] + 0.1 * np.maximum(x[0], 0.2) * u[0]

    nlp = _forced(monkeypatch, Clipped(T=4), Radau(1))
    _declines_and_matches(nlp)


def test_a_compiled_problem_on_the_tape_path_re_solves_as_a_fresh_solve(monkeypatch):
    """Compiled once with the tape's derivatives, re-solved cold and warm with another x0: equal to a fresh solve
    of the changed problem on CasADi's derivatives (a derivative built for the old problem would differ)."""
    import pyrobocop as P

    taken = []
    split = st.split_derivatives

    def counted(*args, **kwargs):
        out = split(*args, **kwargs)
        taken.append(out is not None)
        return out

    monkeypatch.setattr(st, "split_derivatives", counted)
    _forced(monkeypatch, DoubleIntegratorLQR(T=6), Radau(3))
    taken.clear()
    compiled = P.compile(DoubleIntegratorLQR(T=6), Radau(3), ipopt_options={"tol": 1e-10})
    assert taken and all(taken)  # the compiled NLP's element derivatives come from the tape
    first = compiled.solve()
    cold = compiled.solve(x0=(0.3, 0.2))
    warm = compiled.solve(x0=(0.3, 0.2), initial_guess=first)
    monkeypatch.undo()
    fresh = P.solve(DoubleIntegratorLQR(T=6, x0=(0.3, 0.2)), Radau(3), ipopt_options={"tol": 1e-10})
    assert fresh.success and cold.success and warm.success
    for sol in (cold, warm):
        np.testing.assert_allclose(sol.objective, fresh.objective, rtol=1e-9)
        np.testing.assert_allclose(sol.x, fresh.x, atol=1e-8)
        np.testing.assert_allclose(sol.u, fresh.u, atol=1e-8)
    assert abs(first.objective - fresh.objective) > 1e-3  # x0 matters: the test can tell the two problems apart
