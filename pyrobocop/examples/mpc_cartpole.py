"""Closed-loop cart-pole with soft walls (the linear complementarity system of the estimation example): balance
the pole upright against impulsive pushes that drive it into the walls, so the controller has to plan with contact.

Model and plant are the LCS ``ẋ = A x + B u + D λ, 0 ≤ λ ⊥ E x + F λ + c ≥ 0`` (``lcs_cartpole``); the controller
sees it as a protocol class with the wall forces λ and the gaps w = E x + F λ + c as algebraic variables and the
pairs λ_i ⊥ w_i. The plant steps the same LCS on a grid ``SUBSTEPS`` times finer, each step's LCP solved exactly by
enumeration; its parameters may differ from the model's (``plant_params``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..complementarity import Penalty
from ..mpc import MPCController, MPCOptions, run_closed_loop
from ..mpc.loop import ClosedLoop
from ..mpc.plant import Disturbance, PlantStep
from ..parametric.compiled import CompiledProblem
from ..transcription.schemes import Radau
from .lcs_cartpole import LCS, NOMINAL, ImplicitEulerLCS, lcs_matrices

HORIZON, SAMPLING_TIME, DURATION, SUBSTEPS = 20, 0.05, 4.0, 5  #: elements, s, s, plant steps per sample
U_MAX = 20.0  #: force bound on the cart [N]
STATE_WEIGHTS, CONTROL_WEIGHT = (10.0, 10.0, 1.0, 1.0), 0.1  #: x' diag(Q) x + R u²
#: (time [s], change of θ̇ [rad/s]): pushes that tip the pole into the right wall, then the left one
KICKS = ((0.5, 1.5), (2.0, -1.5))


class CartPoleWallsMPC:
    """Balance the LCS cart-pole at the upright: ``∫ x' Q x + R u² dt`` over ``T`` elements of ``dt`` s.

    x = [x_cart, θ, ẋ_cart, θ̇] (θ from upright), y = [λ1, λ2, w1, w2], u = [force]; rows ``−ẋ + A x + B u + D λ``
    and ``−w + E x + F λ + c``; pairs λ_i ⊥ w_i (both from their lower bound 0); |u| ≤ ``U_MAX``.
    """

    def __init__(self, T: int = HORIZON, dt: float = SAMPLING_TIME, params=NOMINAL) -> None:
        self.T, self.dt = int(T), float(dt)
        self.lcs: LCS = lcs_matrices(*params)
        self.times = self.dt * np.arange(self.T + 1)

    def get_info(self):
        return 4, 4, 1, 0, 2, self.T, self.times, 0, 0

    def bounds(self, t):
        lb = np.concatenate([np.full(8, -np.inf), np.zeros(4), [-U_MAX]])
        ub = np.concatenate([np.full(8, np.inf), np.full(4, np.inf), [U_MAX]])
        return lb, ub

    def initialpoint(self, t):
        return np.zeros(4), np.zeros(4), np.array([0.0, 0.0, 0.1, 0.1]), np.zeros(1)

    def initialcondition(self):
        return np.zeros(4)

    def get_complementarity_info(self):
        return np.array([0, 1]), np.array([0, 0]), np.array([2, 3]), np.array([0, 0])

    def objective(self, t, x, xdot, y, u, params):
        return sum(w * x[i] ** 2 for i, w in enumerate(STATE_WEIGHTS)) + CONTROL_WEIGHT * u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        s = self.lcs
        lam = y[:2]
        for i in range(4):
            c[i] = -xdot[i] + s.A[i] @ x + s.B[i] * u[0] + s.D[i] @ lam
        for i in range(2):
            c[4 + i] = -y[2 + i] + s.E[i] @ x + s.F[i] @ lam + s.c[i]

    def complementarity_names(self):
        return ["wall 1 (tip at +0.1 m): force ⊥ gap", "wall 2 (tip at −0.1 m): force ⊥ gap"]


def kicks(t: float, x: np.ndarray) -> np.ndarray:
    """The impulsive pushes of ``KICKS`` (a jump of θ̇ at the start of the sample at that time)."""
    dx = np.zeros(4)
    for when, dtheta in KICKS:
        if abs(t - when) < 1e-9:
            dx[3] += dtheta
    return dx


class LCSPlant:
    """The LCS cart-pole with ``params`` stepped ``substeps`` times per sample of ``sampling_time`` s (implicit
    Euler, exact LCP per step), the control held; ``disturbance(t, x)`` adds a jump of state at a sample's start."""

    def __init__(self, sampling_time: float, params=NOMINAL, substeps: int = SUBSTEPS, *,
                 disturbance: Disturbance | None = kicks) -> None:
        self.stepper = ImplicitEulerLCS(lcs_matrices(*params), sampling_time / substeps)
        self.substeps, self.disturbance = int(substeps), disturbance

    def step(self, x: np.ndarray, control: np.ndarray, t: float, y_plan: np.ndarray | None = None) -> PlantStep:
        x = np.asarray(x, dtype=float)
        kick = np.zeros(4) if self.disturbance is None else np.asarray(self.disturbance(t, x), dtype=float)
        u = float(np.asarray(control).reshape(-1)[0])
        states, ys = [x + kick], []
        for _ in range(self.substeps):
            x_next, lam, gap = self.stepper.step(states[-1], u)
            states.append(x_next)
            ys.append(np.concatenate([lam, gap]))
        y = np.array(ys)
        return PlantStep(x=states[-1], states=np.array(states), y=y, u=np.full((self.substeps, 1), u), kick=kick,
                         residual=float(np.max(y[:, :2] * y[:, 2:])))


@dataclass(frozen=True)
class CartPoleMPC:
    """The cart-pole closed loop's settings.

    The penalty (weight 100, warm-started) measured fastest in closed loop (bench/bench_mpc.py): 1 IPOPT iteration
    per step (median) against 3-5 for PerPair(1e-4) / PerElement(1e-3), with the same tracking; its plans keep
    products up to a few 1e-2 (soft walls, k = 10 N/m), hence ``complementarity_tol`` = 5e-2; the plant is exact."""

    horizon: int = HORIZON
    sampling_time: float = SAMPLING_TIME
    duration: float = DURATION
    complementarity: object = Penalty(weight=100.0)
    complementarity_tol: float = 5e-2
    max_iter: int = 60
    plant_params: tuple[float, float, float] = NOMINAL
    disturbance: bool = True
    solver: object = None  #: None (IPOPT), Fatrop() or RTI(...): see MPCOptions.solver

    def controller(self) -> MPCController:
        compiled = CompiledProblem(CartPoleWallsMPC(self.horizon, self.sampling_time), Radau(1),
                                   complementarity=self.complementarity,
                                   complementarity_tol=self.complementarity_tol)
        return MPCController(compiled, MPCOptions(max_iter=self.max_iter, solver=self.solver))

    def plant(self) -> LCSPlant:
        return LCSPlant(self.sampling_time, self.plant_params, disturbance=kicks if self.disturbance else None)

    def run(self) -> ClosedLoop:
        return run_closed_loop(self.controller(), self.plant(), np.zeros(4), self.duration, progress_every=20)


def contact_steps(loop: ClosedLoop) -> np.ndarray:
    """Per sample, whether each wall pushed (λ_i > 0 on any plant sub-step): (N, 2) booleans."""
    return np.array([(p.y[:, :2] > 1e-9).any(axis=0) for p in loop.plant_steps])


def summary(loop: ClosedLoop) -> dict:
    """RMS of each state about the upright, the largest |θ|, final state, wall contact, timing, fallbacks."""
    contact = contact_steps(loop)
    return {"state_rms": np.sqrt((loop.states**2).mean(axis=0)).tolist(),
            "max_abs_theta_rad": float(np.abs(loop.states[:, 1]).max()),
            "final_state": loop.states[-1].tolist(), "contact_steps_per_wall": contact.sum(axis=0).tolist(),
            **loop.timing(), "fallbacks": loop.fallbacks, "steps": len(loop.steps)}


def figures(loop: ClosedLoop) -> dict:
    from ..viz.mpc import plot_closed_loop

    contact = contact_steps(loop)
    modes = np.where(contact[:, 0] & contact[:, 1], "both walls",
                     np.where(contact[:, 0], "wall 1 (+0.1 m)", np.where(contact[:, 1], "wall 2 (−0.1 m)", "free")))
    reference = np.zeros_like(loop.states)
    return {"closed_loop": plot_closed_loop(loop, state_names=("x_cart [m]", "θ [rad]", "ẋ_cart [m/s]", "θ̇ [rad/s]"),
                                            control_names=("u [N]",), modes=list(modes), reference=reference,
                                            title="cart-pole with soft walls: MPC against pushes")}
