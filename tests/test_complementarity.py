"""Complementarity reformulations: known MPCC solutions for every formulation and scheme, convergence rates as
delta -> 0, the barrier-linked delta tracking mu, scalings, the penalty, statuses and options (the homotopy:
test_homotopy.py; the report: test_complementarity_report.py)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import pyrobocop as P
from pyrobocop.complementarity import from_original, relaxation
from pyrobocop.complementarity.penalty import penalty_term
from pyrobocop.nlp.status import Status
from pyrobocop.protocol.adapter import read_problem
from pyrobocop.transcription.assemble import transcribe

from .mpcc_problems import FORMULATIONS, Biactive, LCPControl, Scholtes3, TwoPairs

SCHEMES = [P.Radau(1), P.Radau(3), P.Legendre(2), P.ExplicitEuler()]


def point_values(solution):
    """(T, K, n_a + n_u): y and u at every collocation point."""
    return np.concatenate([solution.y, solution.u], axis=-1)


@pytest.mark.parametrize("problem", [Scholtes3, LCPControl, TwoPairs])
@pytest.mark.parametrize("name", list(FORMULATIONS))
def test_known_mpcc_solution_every_formulation(problem, name):
    sol = P.solve(problem(T=2), P.Radau(1), complementarity=FORMULATIONS[name])
    assert sol.success, sol.status
    assert sol.objective == pytest.approx(problem.f_star, abs=1e-5)
    np.testing.assert_allclose(point_values(sol), np.broadcast_to(problem.solution, sol.y.shape[:2] + (
        problem.solution.size,)), atol=1e-4)
    assert sol.complementarity_residual <= 1e-6


@pytest.mark.parametrize("scheme", SCHEMES, ids=repr)
@pytest.mark.parametrize("name", ["iii per pair, barrier-linked", "iv per element, barrier-linked",
                                  "homotopy per pair", "default", "v penalty"])
def test_every_scheme_including_high_degree(scheme, name):
    sol = P.solve(TwoPairs(T=2), scheme, complementarity=FORMULATIONS[name])
    assert sol.success, sol.status
    assert sol.y.shape[1] == scheme.degree
    assert sol.objective == pytest.approx(TwoPairs.f_star, abs=1e-5)
    np.testing.assert_allclose(point_values(sol)[..., :4], np.broadcast_to(TwoPairs.solution, sol.y.shape), atol=1e-4)


@pytest.mark.parametrize("name", list(FORMULATIONS))
def test_degenerate_biactive_mpcc(name):
    """a = b = 0 is the only feasible point; relaxations approach it like sqrt(delta)."""
    sol = P.solve(Biactive(), complementarity=FORMULATIONS[name])
    assert sol.success, sol.status
    np.testing.assert_allclose(sol.y[0, 0], Biactive.solution, atol=2e-3)
    assert sol.objective == pytest.approx(Biactive.f_star, abs=3e-3)


def fitted_rate(problem, deltas, error):
    errors = []
    for delta in deltas:
        sol = P.solve(problem(), complementarity=P.PerPair(delta=delta), complementarity_tol=1.0,
                      ipopt_options={"tol": 1e-10})
        assert sol.success, sol.status
        errors.append(error(sol))
    return np.polyfit(np.log(deltas), np.log(errors), 1)[0], errors


def test_relaxed_solution_converges_linearly_when_strictly_complementary():
    """Scholtes3: the relaxed solution is a = 1 - delta + O(delta^2), b = delta + O(delta^2)."""
    deltas = np.logspace(-2, -6, 5)
    rate, errors = fitted_rate(Scholtes3, deltas, lambda s: np.abs(s.y[0, 0] - Scholtes3.solution).max())
    assert rate == pytest.approx(1.0, abs=0.02)
    np.testing.assert_allclose(errors, deltas, rtol=0.05)


def test_relaxed_solution_converges_like_sqrt_delta_when_biactive():
    deltas = np.logspace(-2, -6, 5)  # below ~1e-7 IPOPT's bound relaxation (1e-8 on every row bound) shows
    rate, errors = fitted_rate(Biactive, deltas, lambda s: np.abs(s.y[0, 0] - Biactive.solution).max())
    assert rate == pytest.approx(0.5, abs=0.01)
    np.testing.assert_allclose(errors, np.sqrt(deltas), rtol=1e-2)  # a = b = sqrt(delta)


def test_objective_converges_as_delta_goes_to_zero():
    deltas = np.logspace(-2, -6, 5)
    rate, _ = fitted_rate(Scholtes3, deltas, lambda s: abs(s.objective - Scholtes3.f_star))
    assert rate == pytest.approx(1.0, abs=0.05)


# ---- barrier link -----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("options", [{}, {"mu_strategy": "adaptive"}], ids=["monotone", "adaptive"])
@pytest.mark.parametrize("cls", [P.PerPair, P.PerElement])
def test_barrier_linked_delta_tracks_mu(cls, options):
    from pyrobocop.examples.pushing import PlanarPushing

    rule = P.BarrierLinked(polish=False)
    sol = P.solve(PlanarPushing(T=20), complementarity=cls(delta=rule), ipopt_options=options)
    h = sol.stats.history
    mu, delta = h["mu"], h["delta"]
    assert len(delta) == len(mu) >= sol.iterations + 1  # one entry per IPOPT iteration callback
    # the rule, iteration by iteration
    expected = []
    previous = rule.first
    for m in mu:
        previous = max(rule.floor, min(previous, m))
        expected.append(previous)
    np.testing.assert_array_equal(delta, expected)
    assert np.all(np.diff(delta) <= 0) and delta.min() >= rule.floor
    # it really tracks mu: equal wherever mu did not increase, and it fell by orders of magnitude in one run
    running_min = np.minimum.accumulate(mu)
    np.testing.assert_allclose(delta, np.maximum(np.minimum(running_min, rule.first), rule.floor))
    assert delta[0] >= 1e-2 and delta[-1] <= 1e-6
    assert sol.stats.solves == 1


def test_barrier_linked_delta_enters_the_rows():
    """The live delta is what IPOPT evaluates: the final rows, with the last delta, are satisfied."""
    sol = P.solve(LCPControl(), complementarity=P.PerPair(delta=P.BarrierLinked(polish=False)))
    spec = read_problem(LCPControl())
    nlp = P.PerPair(delta=1.0).build(transcribe(spec, P.Radau(1)))
    assert relaxation.relaxation_excess(nlp, sol.z, [sol.stats.history["delta"][-1]]) <= 1e-7
    # and a delta of 1.0 would have left the products free: the solve used the small live value
    assert sol.complementarity_residual < 1e-6


def test_barrier_linked_floor_and_original_rule():
    rule = P.BarrierLinked(floor=1e-3)
    sol = P.solve(Scholtes3(), complementarity=P.PerPair(delta=rule), complementarity_tol=1e-2)
    assert sol.stats.history["delta"].min() == pytest.approx(1e-3)
    original = P.BarrierLinked(original=True)
    assert (original.floor, original.first, original.polish) == (1e-6, 0.1, False)
    assert original.update(1.0, 0.1) == 0.1 and original.update(0.1, 1e-9) == 1e-6


def test_barrier_linked_polish_restores_the_final_delta():
    sol = P.solve(LCPControl(T=2), P.Radau(3), complementarity=P.PerElement(delta=P.BarrierLinked()))
    assert sol.success
    assert sol.complementarity_residual <= 1e-6
    assert set(np.unique(sol.stats.history["solve"])) <= {0.0, 1.0}


# ---- scalings and the penalty -----------------------------------------------------------------------------------


def evaluate_block(problem, strategy, scheme, y_value):
    spec = read_problem(problem)
    tr = transcribe(spec, scheme)
    nlp = strategy.build(tr)
    z = tr.layout.guess()
    traj = tr.layout.unpack(z)
    y = np.broadcast_to(np.asarray(y_value, float), traj.y.shape).copy()
    z = tr.layout.pack(traj.x, traj.x_points[:, : tr.layout.K_s], y, traj.u, traj.p)
    f, g = nlp.functions()(z, nlp.q_value)
    start = sum(len(b) for b in nlp.blocks[:-1])
    return nlp, float(f), np.asarray(g).ravel()[start:]


def test_per_pair_rows_are_products_minus_delta_named_by_pair():
    nlp, _, rows = evaluate_block(TwoPairs(T=3), P.PerPair(delta=0.25), P.Radau(2), [1.0, 2.0, 3.0, 4.0])
    assert rows.size == 2 * 2 * 3  # n_cc x K x T
    np.testing.assert_allclose(rows, np.tile([2.0 - 0.25, 12.0 - 0.25], 6))
    label = nlp.row_label(sum(len(b) for b in nlp.blocks[:-1]) + 3)
    assert label == "complementarity pair 1 (y2 ⊥ y3) @ element 0, point 2"


@pytest.mark.parametrize("original, scale", [(False, 2 * 2), (True, 2 * 2 * 2)])
def test_per_element_row_sums_pairs_and_points(original, scale):
    """One row per element: sum_k sum_i P - K n_cc delta (the original: K n_cc^2 delta, quirk 5)."""
    nlp, _, rows = evaluate_block(TwoPairs(T=3), P.PerElement(delta=0.25, original=original), P.Radau(2),
                                  [1.0, 2.0, 3.0, 4.0])
    np.testing.assert_allclose(rows, np.full(3, 2 * (2.0 + 12.0) - scale * 0.25))


@pytest.mark.parametrize("scheme", [P.Radau(1), P.Radau(3), P.Legendre(2)], ids=repr)
def test_penalty_is_the_quadrature_of_the_products(scheme):
    """weight * sum_t h_t sum_k w_k sum_i P: the integral of a constant product is (tf - t0) * P."""
    problem = TwoPairs(T=4)
    weight = 7.0
    nlp, f, _ = evaluate_block(problem, P.Penalty(weight=weight), scheme, [1.0, 2.0, 3.0, 4.0])
    base = (1 - 2) ** 2 + (2 - 1) ** 2 + (3 - 1) ** 2 + (4 - 3) ** 2  # the objective integrand, over [0, 1]
    assert f == pytest.approx(base + weight * (2.0 + 12.0))
    if scheme.degree > 1:  # the original's h_t without w_k counts every point with weight 1 (quirk 7)
        spec = read_problem(problem)
        tr = transcribe(spec, scheme)
        w = ca.SX.sym("w")
        fn = ca.Function("p", [tr.z, w], [penalty_term(tr, w, original=True)])
        z = evaluate_nlp_point(tr, [1.0, 2.0, 3.0, 4.0])
        assert float(fn(z, 1.0)) == pytest.approx(scheme.degree * 14.0)


def evaluate_nlp_point(tr, y_value):
    traj = tr.layout.unpack(tr.layout.guess())
    y = np.broadcast_to(np.asarray(y_value, float), traj.y.shape).copy()
    return tr.layout.pack(traj.x, traj.x_points[:, : tr.layout.K_s], y, traj.u, traj.p)


def test_penalty_weight_is_live_not_frozen():
    small = P.solve(Scholtes3(), complementarity=P.Penalty(weight=0.5), complementarity_tol=1.0)
    large = P.solve(Scholtes3(), complementarity=P.Penalty(weight=1e3))
    assert small.complementarity_residual > 1e-3 > large.complementarity_residual
    assert small.stats.history["weight"][0] == 0.5


# ---- statuses, options and compat -------------------------------------------------------------------------------


def test_relaxed_solution_beyond_tolerance_is_reported_as_violated():
    sol = P.solve(Scholtes3(), complementarity=P.PerPair(delta=1e-2))
    assert sol.status is Status.COMPLEMENTARITY_VIOLATED and not sol.success
    assert sol.complementarity_residual == pytest.approx(1e-2, rel=1e-3)
    with pytest.raises(P.SolveFailed, match="Complementarity|COMPLEMENTARITY"):
        sol.raise_for_status()
    loose = P.solve(Scholtes3(), complementarity=P.PerPair(delta=1e-2), complementarity_tol=0.1)
    assert loose.success and loose.status is Status.SOLVE_SUCCEEDED


@pytest.mark.parametrize("make, message", [
    (lambda: P.PerPair(delta=-1.0), r"PerPair\(delta=...\) must be a finite number >= 0 or BarrierLinked\(\)"),
    (lambda: P.PerElement(delta="small"), r"PerElement\(delta=...\) must be a finite number"),
    (lambda: P.PerPair(delta=np.inf), r"must be a finite number >= 0"),
    (lambda: P.BarrierLinked(floor=0.0), r"BarrierLinked\(floor=...\) must be a finite number > 0"),
    (lambda: P.BarrierLinked(scale=-1), r"BarrierLinked\(scale=...\)"),
    (lambda: P.Penalty(weight=0), r"Penalty\(weight=...\) must be a finite number > 0"),
    (lambda: P.Homotopy(deltas=(1e-4, 1e-2)), r"Homotopy\(deltas=...\) must be strictly decreasing"),
    (lambda: P.Homotopy(deltas=()), r"strictly decreasing numbers > 0"),
    (lambda: P.Homotopy(deltas=None), r"must be a sequence of numbers"),
    (lambda: from_original(compl=3), r"compl = 3"),
])
def test_option_errors(make, message):
    with pytest.raises(P.IncompatibleOptionsError, match=message):
        make()


def test_resolve_errors():
    from pyrobocop.examples.pendulum import PendulumSwingUp

    with pytest.raises(P.IncompatibleOptionsError, match="declares no complementarity pairs"):
        P.solve(PendulumSwingUp(T=5), complementarity=P.PerPair())
    with pytest.raises(P.IncompatibleOptionsError, match="is a choice of delta, not a reformulation"):
        P.solve(Scholtes3(), complementarity=P.BarrierLinked())
    with pytest.raises(P.IncompatibleOptionsError, match="is not a reformulation"):
        P.solve(Scholtes3(), complementarity="per-pair")


def test_original_options_map_to_objects():
    assert from_original(0, 0, 1e-3) == P.PerPair(delta=1e-3, original=True)
    assert from_original(1, 0) == P.PerElement(delta=1e-4, original=True)
    assert from_original(0, 1) == P.PerPair(delta=P.BarrierLinked(original=True), original=True)
    assert from_original(1, 1) == P.PerElement(delta=P.BarrierLinked(original=True), original=True)
    assert from_original(2, 0, 1e-4) == P.Penalty(weight=1e4, original=True)
    assert from_original(2, 1) == P.Penalty(weight=10.0, original=True)


def test_original_options_for_a_class_without_pairs_warn_and_go_on():
    from pyrobocop.examples.pendulum import PendulumSwingUp

    with pytest.warns(UserWarning, match=r"the original's options\) ignored: PendulumSwingUp declares no "
                                         r"complementarity pairs"):
        sol = P.solve(PendulumSwingUp(T=20), complementarity=from_original(1, 1))
    assert sol.success


def test_original_autodiff_flag_sets_how_the_penalty_weight_is_computed():
    """autodiff=1: the taped weight is frozen (10 with compladapt); autodiff=0: 1/delta with delta following mu."""
    assert from_original(2, 0, 1e-4, autodiff=0) == P.Penalty(weight=1e4, original=True)
    assert from_original(2, 1, autodiff=1) == P.Penalty(weight=10.0, original=True)
    live = from_original(2, 1, autodiff=0)
    assert live == P.Penalty(original=True, linked=P.BarrierLinked(original=True))
    assert from_original(0, 1, autodiff=0) == from_original(0, 1)  # only the penalty depends on it
    with pytest.raises(P.IncompatibleOptionsError, match=r"autodiff = 2"):
        from_original(2, 1, autodiff=2)
    sol = P.solve(TwoPairs(T=2), complementarity=live)
    assert sol.success, sol.status
    # the original's solver settings: IPOPT's 1e-8 bound relaxation lets a 1e6-weighted penalty dip below f*
    assert sol.objective == pytest.approx(TwoPairs.f_star, abs=1e-3)
    h = sol.stats.history
    np.testing.assert_allclose(h["weight"], 1.0 / h["delta"])
    assert h["weight"][0] == pytest.approx(10.0) and h["weight"][-1] == pytest.approx(1e6)  # 1/max(1e-6, mu)
    assert np.all(np.diff(h["weight"]) >= 0)


def test_default_is_per_element_homotopy():
    from pyrobocop.complementarity import default

    assert default() == P.Homotopy(per_element=True)
    sol = P.solve(Scholtes3())
    assert sol.stats.solves >= 2 and "delta" in sol.stats.history


@pytest.mark.parametrize("name", ["i per pair, fixed", "ii per element, fixed", "v penalty", "default"])
def test_derivatives_of_reformulations(name):
    check = P.check_derivatives(TwoPairs(T=2), P.Radau(2), complementarity=FORMULATIONS[name])
    assert check.ok(1e-5), str(check)
