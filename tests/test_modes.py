"""Mode sequences: analytic switch durations, time scaling, padding, scheme boundaries, and bad input."""

from __future__ import annotations

import numpy as np
import pytest

import pyrobocop
from pyrobocop import Mode, ModeSequence, ProblemDefinitionError, solve_mode_sequence
from pyrobocop.modes.results import split_by_mode


# Two "axis" modes: mode A moves x0 at speed |u| <= 1, mode B moves x1 at speed 2|u| <= 2. From (0, 0) to (1, 1)
# the minimum total time needs both: exactly 1 s in A and 0.5 s in B (constant u, so every scheme is exact).
def along_x0(x, y, u):
    return [u[0], 0.0]


def along_x1(x, y, u):
    return [0.0, 2.0 * u[0]]


def mode_a(**kw):
    return Mode(name="A", n_d=2, n_u=1, dynamics=along_x0, u_bounds=(-1.0, 1.0), **kw)


def mode_b(**kw):
    return Mode(name="B", n_d=2, n_u=1, dynamics=along_x1, u_bounds=(-1.0, 1.0), **kw)


TIGHT = {"ipopt_options": {"tol": 1e-10}}


def axis_sequence(modes, elements=10, **kw):
    return ModeSequence(modes=modes, initial_state=[0.0, 0.0], final_state=[1.0, 1.0], elements=elements, **kw)


@pytest.mark.parametrize("scheme", [pyrobocop.Radau(1), pyrobocop.Radau(3), pyrobocop.Legendre(2),
                                    pyrobocop.ExplicitEuler()], ids=repr)
def test_minimum_time_durations_are_exact_for_every_scheme(scheme):
    msol = solve_mode_sequence(axis_sequence([mode_a(), mode_b()]), scheme, **TIGHT).raise_for_status()
    np.testing.assert_allclose(msol.durations, [1.0, 0.5], atol=1e-6)
    assert msol.objective == pytest.approx(1.5, abs=1e-6)
    np.testing.assert_allclose(msol.switch_times, [0.0, 1.0, 1.5], atol=1e-6)


def test_results_are_per_mode_in_physical_time():
    msol = solve_mode_sequence(axis_sequence([mode_b(), mode_a()], elements=(8, 12)), **TIGHT).raise_for_status()
    b, a = msol.modes
    assert (b.name, a.name) == ("B", "A") and msol.mode_names == ("B", "A")
    assert (len(b.elements), len(a.elements)) == (8, 12)
    np.testing.assert_allclose([b.start, b.end, a.start, a.end], [0.0, 0.5, 0.5, 1.5], atol=1e-6)
    np.testing.assert_allclose(b.times, np.linspace(0.0, 0.5, 9), atol=1e-6)
    np.testing.assert_allclose(a.times, np.linspace(0.5, 1.5, 13), atol=1e-6)
    np.testing.assert_allclose(b.collocation_times[:, 0], np.linspace(0.5 / 8, 0.5, 8), atol=1e-6)
    # states: x1 rises at 2/s in B, then x0 at 1/s in A; physical rates (not d/dτ)
    np.testing.assert_allclose(b.x[:, 1], 2.0 * b.times, atol=1e-5)
    np.testing.assert_allclose(a.x[:, 0], a.times - 0.5, atol=1e-5)
    np.testing.assert_allclose(b.xdot[:, 0, :], np.tile([0.0, 2.0], (8, 1)), atol=1e-5)
    np.testing.assert_allclose(a.xdot[:, 0, :], np.tile([1.0, 0.0], (12, 1)), atol=1e-5)
    # continuity at the switch: the last state of B is the first of A
    np.testing.assert_array_equal(b.x[-1], a.x[0])
    np.testing.assert_allclose(msol.times[[0, 8, 20]], [0.0, 0.5, 1.5], atol=1e-6)
    assert msol.x.shape == (21, 2) and msol.total_time == pytest.approx(1.5, abs=1e-6)
    assert "mode 1 'B'" in msol.summary()


def test_running_cost_is_integrated_in_physical_time():
    # Fixed durations 2 s and 1 s, no time cost: u = 0.5 in A, so ∫ u² dt = 0.25 * 2 s = 0.5.
    a = mode_a(objective=lambda x, y, u: u[0] ** 2, duration=(2.0, 2.0), duration_guess=2.0)
    b = mode_b(duration=(1.0, 1.0), duration_guess=1.0)
    msol = solve_mode_sequence(axis_sequence([a, b], time_weight=0.0), **TIGHT).raise_for_status()
    assert msol.objective == pytest.approx(0.5, abs=1e-6)
    np.testing.assert_allclose(msol.modes[0].u[:, 0, 0], 0.5, atol=1e-6)


def test_modes_with_different_algebraic_and_control_counts():
    # A: two controls (only their sum moves x0) and an algebraic copy of u0; B: one control, no algebraic rows.
    a = Mode(name="A2", n_d=2, n_u=2, n_a=1, dynamics=lambda x, y, u: [u[0] + u[1], 0.0],
             algebraic=lambda x, y, u: [y[0] - u[0]], u_bounds=(-0.5, 0.5))
    msol = solve_mode_sequence(axis_sequence([a, mode_b()]), **TIGHT).raise_for_status()
    np.testing.assert_allclose(msol.durations, [1.0, 0.5], atol=1e-6)
    assert msol.modes[0].u.shape == (10, 1, 2) and msol.modes[1].u.shape == (10, 1, 1)
    assert msol.modes[0].y.shape == (10, 1, 1) and msol.modes[1].y.shape == (10, 1, 0)
    np.testing.assert_allclose(msol.modes[0].y[:, 0, 0], msol.modes[0].u[:, 0, 0], atol=1e-8)


def test_linear_state_guess_and_final_bounds():
    seq = ModeSequence(modes=[mode_a(), mode_b()], initial_state=[0.0, 0.0], final_bounds=([1.0, 1.0], [1.0, 2.0]),
                       elements=5, state_guess="linear")
    problem = seq.problem()
    np.testing.assert_allclose(problem.initialpoint(5)[0], [0.5, 0.75])
    msol = solve_mode_sequence(seq).raise_for_status()
    assert msol.total_time == pytest.approx(1.5, abs=1e-6)


def test_problem_is_a_protocol_class_that_solve_accepts():
    problem = axis_sequence([mode_a(), mode_b()]).problem()
    n_d, n_a, n_u, n_p, n_cc, T, times = problem.get_info()[:7]
    assert (n_d, n_a, n_u, n_p, n_cc, T) == (2, 0, 1, 2, 0, 20)
    np.testing.assert_allclose(times, np.concatenate([np.arange(10) / 10, 1 + np.arange(11) / 10]))
    sol = pyrobocop.solve(problem, **TIGHT)
    assert not sol.stats.symbolic_time  # the mode is chosen per point from the float time
    np.testing.assert_allclose(sol.p, [1.0, 0.5], atol=1e-6)
    np.testing.assert_allclose(split_by_mode(sol).durations, [1.0, 0.5], atol=1e-6)


# ---- bad input ------------------------------------------------------------------------------------------------------
def test_mode_with_another_number_of_states_is_named():
    other = Mode(name="wide", n_d=3, n_u=1, dynamics=lambda x, y, u: [u[0], 0.0, 0.0])
    with pytest.raises(ProblemDefinitionError, match=r"mode 'wide' \(position 1\) has n_d = 3 .* mode 'A' "
                                                     r"\(position 0\) has 2"):
        axis_sequence([mode_a(), other])


@pytest.mark.parametrize("bounds", [(0.0, 1.0), (-1.0, 2.0), (2.0, 1.0), (float("nan"), 1.0)])
def test_duration_bounds_must_be_positive(bounds):
    with pytest.raises(ValueError, match=r"mode 'A': duration bounds must be positive with 0 < lower <= upper"):
        mode_a(duration=bounds)


def test_duration_guess_outside_bounds():
    with pytest.raises(ValueError, match=r"mode 'A': duration_guess = 5.0 lies outside"):
        mode_a(duration=(0.1, 2.0), duration_guess=5.0)


def test_empty_sequence():
    with pytest.raises(ValueError, match="a mode sequence needs at least one mode; got an empty sequence"):
        ModeSequence(modes=[], initial_state=[0.0, 0.0])
    with pytest.raises(ValueError, match="enumerate_mode_sequences needs at least one mode"):
        pyrobocop.enumerate_mode_sequences([], 2, initial_state=[0.0, 0.0])


def test_dynamics_of_the_wrong_length_is_named():
    bad = Mode(name="short", n_d=2, n_u=1, dynamics=lambda x, y, u: [u[0]])
    with pytest.raises(ProblemDefinitionError, match=r"mode 'short': dynamics\(x, y, u\) returned 1 values; "
                                                     r"expected n_d = 2"):
        solve_mode_sequence(axis_sequence([mode_a(), bad]))


def test_other_bad_mode_definitions():
    with pytest.raises(ProblemDefinitionError, match="mode 'C' declares n_a = 1 algebraic variables but no"):
        Mode(name="C", n_d=2, n_u=1, n_a=1, dynamics=along_x0)
    with pytest.raises(ProblemDefinitionError, match="mode 'C': u_bounds lb has length 2; expected 1"):
        Mode(name="C", n_d=2, n_u=1, dynamics=along_x0, u_bounds=([0.0, 0.0], 1.0))
    with pytest.raises(ProblemDefinitionError, match=r"mode 'C': n_d must be an integer >= 1; got 0"):
        Mode(name="C", n_d=0, n_u=1, dynamics=along_x0)
    with pytest.raises(ValueError, match="a Mode needs a non-empty name"):
        Mode(name="", n_d=2, n_u=1, dynamics=along_x0)
    with pytest.raises(TypeError, match=r"modes\[1\] is str"):
        ModeSequence(modes=[mode_a(), "B"], initial_state=[0.0, 0.0])
    with pytest.raises(ValueError, match="mode 'B': elements must be an integer >= 1; got 0"):
        axis_sequence([mode_a(), mode_b()], elements=(3, 0))
    with pytest.raises(ProblemDefinitionError, match="give final_state or final_bounds, not both"):
        ModeSequence(modes=[mode_a()], initial_state=[0, 0], final_state=[1, 1], final_bounds=([0, 0], [1, 1]))


def test_split_by_mode_needs_a_normalised_grid():
    sol = pyrobocop.solve(axis_sequence([mode_a(), mode_b()]).problem())
    with pytest.raises(ValueError, match="3 mode names for a solution of 2 modes"):
        split_by_mode(sol, ["a", "b", "c"])
