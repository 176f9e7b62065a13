"""Plants that close the loop: the true system simulated between samples, with mismatch and disturbances.

``ProtocolPlant`` simulates any protocol class (an instance with the *true* numbers, e.g. another friction
coefficient) over one sample on a finer implicit-Euler grid of its own: one compiled NLP of ``substeps`` elements
whose unknowns are the states, algebraic variables and controls of the sub-steps. The applied control is held;
the objective ``Σ w_u (u − u_cmd)² + (y − y_cmd)²`` makes the control the applied one whenever the true system can
take it (a commanded force outside the true friction cone is projected onto it), and breaks ties between equally
valid algebraic values (a slip rate on the edge of the cone) towards the controller's plan. Complementarity is
solved with the homotopy down to 1e-10, so the products end well inside ``complementarity_tol`` (1e-6). Systems with a
closed-form step (the LCS cart-pole) provide their own plant with the same ``step`` method.

A ``disturbance(t, x) -> dx`` adds an impulsive change of state at the start of a sample (a push).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from .._logging import details_at
from ..complementarity import Homotopy
from ..errors import ProblemDefinitionError, StaleCompiledProblem
from ..parametric.compiled import CompiledProblem
from ..protocol.adapter import read_info
from ..transcription.schemes import Radau

log = logging.getLogger("pyrobocop")

Disturbance = Callable[[float, np.ndarray], np.ndarray]

#: weight of the applied-control term against the algebraic tie-break
CONTROL_WEIGHT = 1e4


def _empty() -> np.ndarray:
    return np.zeros((0, 0))


@dataclass(frozen=True, eq=False)
class PlantStep:
    """One sample of the true system: the state at its end ``x`` (what the controller measures next), the sub-step
    states ``states`` (substeps+1, n_d), the algebraic variables ``y`` (substeps, n_a), the control actually
    applied ``u`` (substeps, n_u), the disturbance added at the start ``kick`` (n_d,) and the complementarity
    residual of the sub-steps. Only ``x`` is required: a plant without sub-steps, algebraic variables, contact
    pairs or disturbances leaves the rest at their empty defaults (``kick`` None means none)."""

    x: np.ndarray
    states: np.ndarray = field(default_factory=_empty)
    y: np.ndarray = field(default_factory=_empty)
    u: np.ndarray = field(default_factory=_empty)
    kick: np.ndarray | None = None
    residual: float = 0.0


@runtime_checkable
class Plant(Protocol):
    """What ``run_closed_loop`` drives: ``step(x, control, t, y_plan=None) -> PlantStep`` advances the true system
    one sampling time from the measured state ``x`` with ``control`` held (``y_plan``: the plan's algebraic
    variables at the first point, for plants that use them). ``isinstance(obj, Plant)`` checks the method exists.
    ``ProtocolPlant`` (a protocol class as the true system) and ``pyrobocop.mpc.mujoco.MuJoCoPlant`` are two."""

    def step(self, x: np.ndarray, control: np.ndarray, t: float, y_plan: np.ndarray | None = None) -> PlantStep:
        ...


class _Sample:
    """One sample of ``user`` on ``substeps`` elements, with the applied control and planned algebraic variables
    as runtime parameters (``u_cmd``, ``y_cmd``)."""

    def __init__(self, user: Any, duration: float, substeps: int) -> None:
        self.user = user
        n_d, n_a, n_u, n_p, n_cc = read_info(user)[:5]
        if n_p:
            raise ProblemDefinitionError(f"ProtocolPlant: {type(user).__name__} has n_p = {n_p} parameters; a plant "
                                         "simulates a system with known numbers (n_p = 0)")
        self.sizes = (n_d, n_a, n_u, n_cc)
        self.times = np.linspace(0.0, duration, substeps + 1)
        self.u_cmd, self.y_cmd = np.zeros(n_u), np.zeros(n_a)

    def get_info(self):
        n_d, n_a, n_u, n_cc = self.sizes
        return n_d, n_a, n_u, 0, n_cc, len(self.times) - 1, self.times, 0, 0

    def bounds(self, t):
        return self.user.bounds(0)

    def initialpoint(self, t):
        return self.user.initialpoint(0)

    def initialcondition(self):
        return self.user.initialcondition()

    def objective(self, t, x, xdot, y, u, params):
        n_d, n_a, n_u, _ = self.sizes
        return (CONTROL_WEIGHT * sum((u[i] - self.u_cmd[i]) ** 2 for i in range(n_u))
                + sum((y[i] - self.y_cmd[i]) ** 2 for i in range(n_a)))

    def constraint(self, c, t, x, xdot, y, u, params):
        return self.user.constraint(c, t, x, xdot, y, u, params)

    def get_complementarity_info(self):
        return self.user.get_complementarity_info()


class ProtocolPlant:
    """The true system ``problem`` (a protocol instance with the true numbers) over samples of ``sampling_time``
    seconds, each on ``substeps`` implicit-Euler elements (see the module docstring).

    The plant follows its problem object: when it changed since the sample was compiled (``problem.m = 20``, a
    list changed in place, a method replaced: anything the compiled problem's staleness check sees), the next
    ``step`` compiles the sample again and simulates the changed system; ``compiles`` counts the compilations. A
    closed loop whose true system is changed between steps (a payload picked up) thus simulates what it says."""

    _compared_by_identity = True  # by a compiled problem's staleness check (parametric/stale.py)

    def __init__(self, problem: Any, sampling_time: float, substeps: int = 4, *,
                 disturbance: Disturbance | None = None, complementarity_tol: float = 1e-6) -> None:
        self.problem, self.disturbance = problem, disturbance
        self.sampling_time, self.substeps, self.complementarity_tol = sampling_time, substeps, complementarity_tol
        self.compiles = 0
        self.compiled = self._compile()

    def _compile(self) -> CompiledProblem:
        sample = _Sample(self.problem, self.sampling_time, self.substeps)
        n_cc = sample.sizes[3]
        strategy = Homotopy(deltas=(1e-4, 1e-7, 1e-10), per_element=False) if n_cc else None
        self.compiles += 1
        return CompiledProblem(sample, Radau(1), complementarity=strategy,
                               parameters={"u_cmd": sample.u_cmd, "y_cmd": sample.y_cmd},
                               ipopt_options={"tol": 1e-10, "constr_viol_tol": 1e-10},
                               complementarity_tol=self.complementarity_tol)

    def step(self, x: np.ndarray, control: np.ndarray, t: float, y_plan: np.ndarray | None = None) -> PlantStep:
        """Advance one sample from ``x`` with ``control`` held (``y_plan``: the plan's algebraic variables, the
        tie-break); raises ``RuntimeError`` when the true system has no solution from there."""
        x = np.asarray(x, dtype=float)
        kick = np.zeros_like(x) if self.disturbance is None else np.asarray(self.disturbance(t, x), dtype=float)
        n_a = self.compiled.spec.n_a
        params = {"u_cmd": np.asarray(control, dtype=float).reshape(-1),
                  "y_cmd": np.zeros(n_a) if y_plan is None else np.asarray(y_plan, dtype=float).reshape(-1)}
        with details_at(logging.DEBUG):  # the loop logs one line per step; the plant's homotopy stages are details
            try:
                sol = self.compiled.resolve(x0=x + kick, parameters=params)
            except StaleCompiledProblem as changed:  # the true system changed: simulate the system as it is now
                log.info("ProtocolPlant: %s; compiling the sample again", changed)
                self.compiled = self._compile()
                sol = self.compiled.resolve(x0=x + kick, parameters=params)
        if not sol.success:
            raise RuntimeError(f"the plant could not simulate the sample at t = {t:.4g} s: {sol.status}")
        return PlantStep(x=sol.x[-1].copy(), states=sol.x.copy(), y=sol.y[:, -1].copy(), u=sol.u[:, -1].copy(),
                         kick=kick, residual=sol.complementarity_residual)
