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
