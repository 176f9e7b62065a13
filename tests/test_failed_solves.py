"""A failed solve describes the iterate it returns: objective and violations are evaluated there, and Ctrl-C
raises KeyboardInterrupt in the caller once IPOPT has stopped (sent for real, as SIGINT, during a long solve)."""

from __future__ import annotations

import os
import signal
import sys
import threading

import numpy as np
import pytest

import pyrobocop
from pyrobocop import SolveInterrupted, Status
from pyrobocop.nlp.ipopt import IpoptSolver

from .toys import DoubleIntegratorLQR


class KinkAtTheGuess:
    """x' = u, x(0) = 3, T = 4 on [0, 1]; integrand 12 + arctan(1/u) − π/2, which is 12 at the guess u = 0 while its
    derivative there is NaN (1/0 = inf): IPOPT stops at iteration 0 with INVALID_NUMBER_DETECTED.

    At the guess (x = 0 after t0): the objective is 12 and element 0's residual −(0 − 3)/h + 0 = 12 (h = 1/4)."""

    def get_info(self):
        return 1, 0, 1, 0, 0, 4, np.linspace(0, 1, 5), 0, 0

    def bounds(self, t):
        return np.array([-10, -np.inf, -5.0]), np.array([10, np.inf, 5.0])

    def initialpoint(self, t):
        return np.zeros(1), np.zeros(1), [], np.zeros(1)

    def initialcondition(self):
        return np.array([3.0])

    def objective(self, t, x, xdot, y, u, params):
        return 12.0 + np.arctan(1.0 / u[0]) - np.pi / 2

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = -xdot[0] + u[0]


def test_invalid_number_reports_objective_and_violation_at_the_returned_iterate():
    # the class's own guess (the default start would pick the consistent x = 3, where no row is violated)
    sol = pyrobocop.solve(KinkAtTheGuess(), initial_point=pyrobocop.InitialPoint(states="user"))
    assert sol.status is Status.INVALID_NUMBER_DETECTED
    assert sol.iterations == 0
    np.testing.assert_allclose(sol.x[1:, 0], 0.0)  # the guess
    assert sol.objective == pytest.approx(12.0, rel=1e-12)
    assert sol.max_violation == pytest.approx(12.0, rel=1e-12)
    assert sol.violations[0].label == "constraint row 0 @ element 0, point 1"
    assert sol.violations[0].amount == pytest.approx(12.0, rel=1e-12)


#: L-BFGS with an unreachable tolerance never converges: IPOPT runs until it is stopped.
ENDLESS = {"hessian_approximation": "limited-memory", "tol": 1e-300, "acceptable_iter": 0, "max_iter": 10**8}


class _interrupt_after(threading.Thread):
    """Send SIGINT to this process ``seconds`` after IPOPT has started (``IpoptSolver.solve`` is on the main thread's
    stack); a fixed delay from the start would hit the build on a loaded machine."""

    def __init__(self, seconds: float) -> None:
        super().__init__(daemon=True)
        self.seconds, self.cancelled = seconds, threading.Event()
        self.main = threading.main_thread().ident
        self.start()

    def _in_ipopt(self) -> bool:
        # anywhere on the main thread's stack: IPOPT's callbacks (the iteration callback, Python-evaluated
        # functions) run Python frames above ``IpoptSolver.solve``, and those are when this thread gets the GIL
        frame = sys._current_frames().get(self.main)
        while frame is not None:
            if frame.f_code is IpoptSolver.solve.__code__:
                return True
            frame = frame.f_back
        return False

    def run(self) -> None:
        while not self._in_ipopt():
            if self.cancelled.wait(0.005):
                return
        if not self.cancelled.wait(self.seconds):
            os.kill(os.getpid(), signal.SIGINT)

    def cancel(self) -> None:
        self.cancelled.set()

    def __enter__(self) -> _interrupt_after:
        return self

    def __exit__(self, *exc) -> None:
        self.cancel()


def _objective(sol) -> float:
    """The LQR objective at sol's iterate, from the trajectory (Radau-1 quadrature, h = tf / T) and the Mayer term."""
    h = np.diff(sol.times)
    x, u = sol.x_points[:, 0, :], sol.u[:, 0, :]
    lagrange = np.sum(h * (x[:, 0] ** 2 + x[:, 1] ** 2 + DoubleIntegratorLQR.r * u[:, 0] ** 2))
    return lagrange + 2.0 * sol.x[-1, 0] ** 2 + sol.x[-1, 1] ** 2


def test_ctrl_c_during_ipopt_raises_keyboard_interrupt_with_the_last_iterate():
    handler = signal.getsignal(signal.SIGINT)
    with _interrupt_after(1.0):
        with pytest.raises(KeyboardInterrupt) as caught:
            pyrobocop.solve(DoubleIntegratorLQR(T=50), ipopt_options=ENDLESS)
    assert signal.getsignal(signal.SIGINT) is handler  # restored
    stop = caught.value
    assert isinstance(stop, SolveInterrupted)
    sol = stop.solution
    assert sol.status is Status.INTERRUPTED and not sol.success
    assert sol.iterations > 10
    assert sol.objective == pytest.approx(_objective(sol), rel=1e-9)
    assert sol.objective > 0.5  # CasADi's unfilled output would be 0.0
    # the last iterate, not the guess: IPOPT had been iterating for a second
    assert np.abs(sol.x[1:]).max() > 1e-3


def test_ctrl_c_stops_a_loop_of_solves_and_the_default_handler_is_back():
    solved = []
    with _interrupt_after(1.0):
        with pytest.raises(KeyboardInterrupt):
            for _ in range(5):
                solved.append(pyrobocop.solve(DoubleIntegratorLQR(T=50), ipopt_options=ENDLESS))
    assert solved == []
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_a_handler_that_does_not_raise_is_respected():
    """A program that handles SIGINT itself (and does not raise) keeps its handler's meaning: IPOPT is not stopped."""
    seen = []

    def own(*args):
        seen.append(True)

    previous = signal.signal(signal.SIGINT, own)
    try:
        with _interrupt_after(0.3):
            sol = pyrobocop.solve(DoubleIntegratorLQR(T=50), ipopt_options={**ENDLESS, "max_iter": 1500})
    finally:
        signal.signal(signal.SIGINT, previous)
    assert seen == [True]
    assert sol.status is Status.MAXIMUM_ITERATIONS_EXCEEDED
    assert sol.objective == pytest.approx(_objective(sol), rel=1e-9)


def test_solve_interrupted_survives_pickling():
    """Enumerations send results and exceptions between processes."""
    import pickle

    with _interrupt_after(0.3):
        with pytest.raises(SolveInterrupted) as caught:
            pyrobocop.solve(DoubleIntegratorLQR(T=10), ipopt_options=ENDLESS)
    again = pickle.loads(pickle.dumps(caught.value))
    assert isinstance(again, KeyboardInterrupt)
    assert again.solution.status is Status.INTERRUPTED
    assert again.solution.objective == caught.value.solution.objective


def test_solve_interrupted_of_a_lean_resolve_survives_pickling():
    """``CompiledProblem.resolve`` attaches a LeanSolution (it holds the compiled NLP and its solvers, which do not
    pickle); a batch worker sends the exception back with the full Solution of that iterate."""
    import pickle

    compiled = pyrobocop.compile(DoubleIntegratorLQR(T=10), ipopt_options=ENDLESS)
    with _interrupt_after(0.3):
        with pytest.raises(SolveInterrupted) as caught:
            compiled.resolve(x0=[0.5, 0.0])
    lean = caught.value.solution
    assert isinstance(lean, pyrobocop.LeanSolution) and lean.status is Status.INTERRUPTED
    again = pickle.loads(pickle.dumps(caught.value))
    assert isinstance(again, SolveInterrupted) and isinstance(again.solution, pyrobocop.Solution)
    assert again.solution.status is Status.INTERRUPTED and not again.solution.success
    assert again.solution.objective == lean.objective == pytest.approx(_objective(again.solution), rel=1e-9)
    np.testing.assert_array_equal(again.solution.z, lean.z)
    np.testing.assert_array_equal(again.solution.x[0], [0.5, 0.0])
    assert again.result.iterations == lean.iterations


def test_ctrl_c_stops_a_mode_enumeration():
    """The first sequence's IPOPT never converges; Ctrl-C during it ends the whole enumeration (workers=1)."""
    from pyrobocop import Mode, enumerate_mode_sequences

    modes = (Mode(name="A", n_d=2, n_u=1, dynamics=_along_x0, u_bounds=(-1.0, 1.0)),)
    with _interrupt_after(0.02):
        with pytest.raises(KeyboardInterrupt):
            enumerate_mode_sequences(modes, 3, workers=1, initial_state=[0.0, 0.0], final_state=[1.0, 0.0],
                                     elements=200, ipopt_options=ENDLESS)


def _along_x0(x, y, u):
    return [u[0], 0.0]
