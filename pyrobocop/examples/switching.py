"""A switching OCP in the style of nosnoc's examples: piecewise dynamics with a switching surface, solved as a mode
sequence with a fixed total horizon and a guard (the switch is located exactly, as by switch detection).

ẋ = f(x) + u with f = 2 for x < 0 and f = 1/2 for x > 0 (a Filippov system whose switching surface is x = 0),
from x(0) = −1 to x(2) = 1 in a fixed 2 s, minimising ∫ u² dt. The state crosses the surface once, so the sequence
is "left" then "right"; the guard x = 0 ends the first mode and the total horizon Σ d_m = 2 s fixes the second's.

Analytic optimum: u is constant in each mode (the adjoint is constant where ∂f/∂x = 0), so with t_s the switch
time, u₁ = 1/t_s − 2, u₂ = 1/(2 − t_s) − 1/2 and J(t_s) = (1 − 2 t_s)²/t_s + (t_s/2)²/(2 − t_s), minimised over
t_s: t_s = 0.488660..., J = 0.0405521... (``analytic_optimum``). Uses: ``ModeSequence(total_duration=...)``,
``Mode(guard=...)`` (a point constraint at the switch), names and units, physical time.
"""

from __future__ import annotations

from types import MappingProxyType

import numpy as np

from ..modes.solve import solve_mode_sequence
from ..modes.spec import Mode, ModeSequence
from ..transcription.schemes import Radau
from .registry import Example

DRIFT = {"left": 2.0, "right": 0.5}
HORIZON = 2.0


class Drift:
    """ẋ = drift + u (a module-level callable: picklable for enumeration workers)."""

    def __init__(self, drift: float) -> None:
        self.drift = drift

    def __call__(self, x, y, u):
        return [self.drift + u[0]]


def effort(x, y, u):
    return u[0] ** 2


def surface(x):
    return x[0]


def sequence(elements: int = 20) -> ModeSequence:
    modes = [Mode(name, n_d=1, n_u=1, dynamics=Drift(DRIFT[name]), objective=effort, x_bounds=(-5, 5),
                  u_bounds=(-10, 10), duration=(0.05, HORIZON), duration_guess=HORIZON / 2,
                  guard=surface if name == "left" else None)
             for name in ("left", "right")]
    return ModeSequence(modes, initial_state=[-1.0], final_state=[1.0], elements=elements, time_weight=0.0,
                        total_duration=HORIZON, state_guess="linear", name="switching",
                        names={"x": ["x"], "u": ["u"]}, units={"x": ["m"], "u": ["m/s"]})


def analytic_optimum() -> tuple[float, float]:
    """(t_s, J) of the continuous problem, by golden-section search on J(t_s) (convex on (0, 2))."""
    def cost(ts):
        return (1 - DRIFT["left"] * ts) ** 2 / ts + (1 - DRIFT["right"] * (HORIZON - ts)) ** 2 / (HORIZON - ts)

    a, b = 1e-6, HORIZON - 1e-6
    r = (np.sqrt(5) - 1) / 2
    for _ in range(200):
        c, d = b - r * (b - a), a + r * (b - a)
        a, b = (a, d) if cost(c) < cost(d) else (c, b)
    ts = 0.5 * (a + b)
    return ts, cost(ts)


def run(elements: int = 20, verbose: bool = False, scheme=None):
    """Solve the sequence; returns the underlying ``Solution`` (physical times from the mode durations)."""
    msol = solve_mode_sequence(sequence(elements), scheme or Radau(3), verbose=verbose,
                               ipopt_options={"tol": 1e-10})
    return msol.solution


EXAMPLES = [
    Example(
        name="switching",
        description="nosnoc-style switching OCP: ẋ = f(x) + u, f jumps at x = 0; fixed 2 s, min ∫u²; J = 0.040552.",
        factory=lambda elements=20: sequence(elements).problem(Radau(3)),
        scheme=Radau(3),
        coarse=MappingProxyType({"elements": 5}),
        run=run,
    ),
]
