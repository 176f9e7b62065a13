"""Closed loops and controllers that keep their promises: finished steps survive an error or Ctrl-C, solvers are
built with the controller (not in its first step), and the real-time iteration's QP is solved quietly."""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest

import pyrobocop as P
from pyrobocop.mpc import ClosedLoopInterrupted, MPCController, MPCOptions, PlantStep, run_closed_loop
from tests.toys import Cart


class ExactCart:
    """The cart m v' = u − c v with u held over a sample, integrated in closed form; ``fail_at``: the step index
    at which ``step`` raises ``error`` (a ``KeyboardInterrupt`` is sent as a real SIGINT instead)."""

    def __init__(self, dt: float, m: float = 2.4, c: float = 0.3, fail_at: int | None = None, error=None):
        self.dt, self.m, self.c, self.fail_at, self.error, self.calls = dt, m, c, fail_at, error, 0

    def step(self, x, control, t, y_plan=None):
        if self.calls == self.fail_at:
            if self.error is KeyboardInterrupt:
                os.kill(os.getpid(), signal.SIGINT)  # Python raises KeyboardInterrupt at the next bytecode
            else:
                raise self.error
        self.calls += 1
        u, (p, v) = float(control[0]), x
        a, decay = u / self.c, np.exp(-self.c * self.dt / self.m)
        end = np.array([p + a * self.dt + (v - a) * self.m / self.c * (1 - decay), a + (v - a) * decay])
        return PlantStep(x=end, states=np.array([x, end]), y=np.zeros((1, 0)), u=np.array([[u]]),
                         kick=np.zeros(2), residual=0.0)


def sine(times):
    return 0.3 * np.sin(0.5 * times)


@pytest.fixture(scope="module")
def cart_mpc():
    compiled = P.compile(Cart(), references={"ref": 0.0})
    full = run_closed_loop(MPCController(compiled, references={"ref": sine}), ExactCart(0.1), [0.0, 0.0], 0.6)
    return compiled, full


def _same_prefix(partial, full, k):
    assert len(partial.steps) == len(partial.plant_steps) == k
    assert partial.states.shape == (k + 1, 2) and partial.controls.shape == (k, 1)
    np.testing.assert_array_equal(partial.times, full.times[: k + 1])
    np.testing.assert_allclose(partial.states, full.states[: k + 1], rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(partial.controls, full.controls[:k], rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("k", [0, 3])
def test_a_plant_that_raises_keeps_the_finished_steps(cart_mpc, k):
    compiled, full = cart_mpc
    assert len(full.steps) == 6
    controller = MPCController(compiled, references={"ref": sine})
    plant = ExactCart(0.1, fail_at=k, error=FloatingPointError("plant diverged"))
    with pytest.raises(FloatingPointError, match="plant diverged") as caught:
        run_closed_loop(controller, plant, [0.0, 0.0], 0.6)
    assert any(f"step {k} (t = {0.1 * k:g} s) raised" in note for note in caught.value.__notes__)
    _same_prefix(caught.value.closed_loop, full, k)


def test_a_controller_that_raises_keeps_the_finished_steps(cart_mpc):
    """A reference that fails beyond 0.45 s (Radau(1) points are element ends: step 4 asks for 0.5 s on): steps
    0..3 are done, step 4's controller raises."""
    compiled, full = cart_mpc

    def failing(times):
        if times.min() > 0.45:
            raise RuntimeError("no reference data after 0.45 s")
        return sine(times)

    controller = MPCController(compiled, references={"ref": failing})
    with pytest.raises(RuntimeError, match="no reference data") as caught:
        run_closed_loop(controller, ExactCart(0.1), [0.0, 0.0], 0.6)
    _same_prefix(caught.value.closed_loop, full, 4)


def test_ctrl_c_in_the_plant_raises_closed_loop_interrupted_with_the_finished_steps(cart_mpc):
    compiled, full = cart_mpc
    controller = MPCController(compiled, references={"ref": sine})
    with pytest.raises(KeyboardInterrupt) as caught:
        run_closed_loop(controller, ExactCart(0.1, fail_at=2, error=KeyboardInterrupt), [0.0, 0.0], 0.6)
    stop = caught.value
    assert isinstance(stop, ClosedLoopInterrupted) and stop.step == 2
    assert isinstance(stop.interrupted, KeyboardInterrupt) and stop.__cause__ is stop.interrupted
    _same_prefix(stop.loop, full, 2)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_ctrl_c_during_a_controller_solve_keeps_the_finished_steps():
    """SIGINT while IPOPT runs a controller's solve (once the plant has lifted the per-step budget after step 1,
    with tol 1e-300 every solve runs until IPOPT gives up, 35-40 L-BFGS iterations on 200 elements):
    ``ClosedLoopInterrupted`` carries the finished steps, and its cause is the ``SolveInterrupted`` with the
    interrupted solve's last iterate."""
    import dataclasses

    from .test_failed_solves import ENDLESS, _interrupt_after

    compiled = P.compile(Cart(T=200), references={"ref": 0.0},
                         ipopt_options={k: v for k, v in ENDLESS.items() if k != "max_iter"})
    controller = MPCController(compiled, MPCOptions(max_iter=15, retry_cold=False, prepare_solvers=False),
                               references={"ref": sine})
    timers = []

    class LiftingCart(ExactCart):
        def step(self, x, control, t, y_plan=None):
            out = super().step(x, control, t, y_plan)
            if self.calls == 2:  # steps 0 and 1 are done: interrupt the next solve as soon as IPOPT runs
                controller.options = dataclasses.replace(controller.options, max_iter=10**8)
                # 20 ms into IPOPT, not at once: the timer thread gets the GIL where the main thread runs Python,
                # and with no delay that was sometimes IpoptSolver.solve's own lines before IPOPT started (a bare
                # KeyboardInterrupt, not the solve's SolveInterrupted)
                timers.append(_interrupt_after(0.02))
            return out

    try:
        with pytest.raises(ClosedLoopInterrupted) as caught:
            run_closed_loop(controller, LiftingCart(0.01), [0.1, 0.0], 0.1)
    finally:
        for timer in timers:
            timer.cancel()
    stop = caught.value
    k = len(stop.loop.steps)
    assert stop.step == k and k >= 2 and stop.loop.states.shape == (k + 1, 2)
    assert [s.iterations for s in stop.loop.steps[:2]] == [15, 15]  # the budgeted steps, as they ran
    assert isinstance(stop.interrupted, P.SolveInterrupted) and stop.__cause__ is stop.interrupted
    last = stop.interrupted.solution
    assert last.status is P.Status.INTERRUPTED and not last.success
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


class Balance:
    """The cart-pole without walls (point-mass pole, m_c = m_p = 1 kg, l = 0.75 m; θ from upright) balanced by
    ``∫ 10 x² + 10 θ² + ẋ² + θ̇² + 0.1 u² dt`` over 20 elements of 0.05 s, |u| ≤ 20 N: 104 variables,
    80 rows."""

    def get_info(self):
        return 4, 0, 1, 0, 0, 20, 0.05 * np.arange(21), 0, 0

    def bounds(self, t):
        return np.r_[np.full(8, -np.inf), -20.0], np.r_[np.full(8, np.inf), 20.0]

    def initialpoint(self, t):
        return np.zeros(4), np.zeros(4), np.zeros(0), np.zeros(1)

    def initialcondition(self):
        return np.zeros(4)

    def objective(self, t, x, xdot, y, u, params):
        return 10 * x[0] ** 2 + 10 * x[1] ** 2 + x[2] ** 2 + x[3] ** 2 + 0.1 * u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        s, co = np.sin(x[1] + np.pi), np.cos(x[1] + np.pi)
        den = 1.0 + s ** 2
        c[0] = -xdot[0] + x[2]
        c[1] = -xdot[1] + x[3]
        c[2] = -xdot[2] + (u[0] + s * (0.75 * x[3] ** 2 + 9.8 * co)) / den
        c[3] = -xdot[3] + (-u[0] * co - 0.75 * x[3] ** 2 * co * s - 2 * 9.8 * s) / (0.75 * den)


@pytest.fixture(scope="module")
def balance():
    return P.compile(Balance())


def test_rti_with_qpoases_takes_its_warm_steps_quietly(balance, capfd):
    """Every warm step is a real-time iteration (one SQP step: 1 iteration, no cold IPOPT retry), and nothing the
    QP solver prints (qpOASES's banner, CasADi's dump of a failed QP) reaches the terminal."""
    capfd.readouterr()
    controller = MPCController(balance, MPCOptions(solver=P.RTI(qpsol="qpoases")))
    x = np.array([0.0, 0.1, 0.0, 0.0])
    steps = [controller.step(x, 0.0)]
    for k in range(1, 4):
        x = steps[-1].solution.x[1]  # the plan's own next state: the shifted plan is a good linearisation point
        steps.append(controller.step(x, 0.05 * k))
    assert steps[0].status is P.Status.SOLVE_SUCCEEDED
    assert [s.status for s in steps[1:]] == [P.Status.REAL_TIME_ITERATION] * 3
    assert all(s.iterations == 1 and not s.fallback for s in steps[1:])
    out, err = capfd.readouterr()
    assert out == "" and "qpOASES" not in err and "Input 0" not in err


def test_repeated_real_time_iterations_reach_the_ipopt_optimum(balance):
    """SQP steps from the same measurement, each linearised at the last (``warm_start="previous"``), measured away
    from the plan they start at: their control converges to IPOPT's optimum there."""
    x = np.array([0.05, 0.15, -0.1, 0.2])
    optimum = balance.solve(x0=x, ipopt_options={"tol": 1e-10})
    controller = MPCController(balance, MPCOptions(solver=P.RTI(qpsol="qpoases"), warm_start="previous"))
    controller.step(np.zeros(4), 0.0)  # a converged plan at rest to linearise at
    errors = [abs(float(controller.step(x, 0.0).control[0] - optimum.u[0, 0, 0])) for _ in range(5)]
    assert errors[-1] < 1e-6 * max(1.0, abs(optimum.u[0, 0, 0])) and errors[0] > errors[-1]


def test_captured_solver_output_is_logged_and_other_threads_still_print(capsys, caplog):
    import logging
    import sys
    import threading

    from pyrobocop.nlp.quiet import solver_output

    other = threading.Thread(target=lambda: sys.stdout.write("from another thread\n"))
    with caplog.at_level(logging.DEBUG, logger="pyrobocop"), solver_output(True, "qpoases"):
        sys.stdout.write("banner line\n")
        sys.stderr.write("dump line\n")
        other.start()
        other.join()
    assert capsys.readouterr() == ("from another thread\n", "")
    assert [r.getMessage() for r in caplog.records] == ["qpoases: banner line", "qpoases: dump line"]
    assert type(sys.stdout).__name__ != "_Router"  # restored


@pytest.mark.parametrize("solver", [None, P.Fatrop(), P.RTI(qpsol="qpoases"), P.RTI(qpsol="hpipm")],
                         ids=["ipopt", "fatrop", "rti-qpoases", "rti-hpipm"])
def test_the_controller_builds_its_solvers_when_it_is_made(solver):
    """No solver is built by the steps (cold first step, warm steps, a real-time iteration's IPOPT start): every
    build happens in the constructor."""
    compiled = P.compile(Cart(), references={"ref": 0.0})
    controller = MPCController(compiled, MPCOptions(solver=solver), references={"ref": sine})
    built = compiled.solver_builds
    assert built >= 2  # cold and warm (IPOPT, or IPOPT's first step and the other solver)
    loop = run_closed_loop(controller, ExactCart(0.1), [0.0, 0.0], 0.3)
    assert compiled.solver_builds == built and loop.fallbacks == 0
    assert loop.steps[0].solution.build_s == 0.0  # nothing built in the first step either
