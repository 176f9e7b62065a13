"""Closed-loop planar pushing: track a reference path (a straight line, then a left curve) with sticking and
slipping contact, against a plant whose friction is 20 % lower than the model's and a lateral push.

The model is the pushing example's (quasi-static slider, ellipsoidal limit surface, Coulomb friction at the pusher
as two complementarity pairs) with a tracking objective instead of a goal: the runtime reference ``ref`` =
(x_r, y_r, θ_r) per collocation point. The reference moves at ``SPEED`` along the +x axis for ``LINE_TIME``
seconds, then turns left on an arc of radius ``RADIUS`` with the heading along the path.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..complementarity import Penalty
from ..mpc import MPCController, MPCOptions, ProtocolPlant, run_closed_loop
from ..mpc.loop import ClosedLoop
from ..parametric.compiled import CompiledProblem
from ..transcription.schemes import Radau
from .pushing import MU, PlanarPushing

SPEED, LINE_TIME, RADIUS = 0.03, 4.0, 0.2  #: reference speed [m/s], time on the line [s], arc radius [m]
DURATION, SAMPLING_TIME, HORIZON = 10.0, 0.1, 30  #: closed loop [s], sampling [s], horizon [elements]
PLANT_FRICTION = 0.8 * MU  #: the true friction coefficient, 20 % below the model's
PUSH_TIME, PUSH = 5.0, 0.01  #: when [s] and how far [m] the slider is pushed sideways (+y in its body frame)
#: weights of the tracking objective: position [1/m²], heading [1/rad²], contact offset, forces [1/N²], slip
WEIGHTS = (300.0, 3.0, 0.1, 0.1, 0.01)


def reference_path(times: np.ndarray) -> np.ndarray:
    """(x_r, y_r, θ_r) at ``times`` (any shape) -> array of shape times.shape + (3,)."""
    t = np.asarray(times, dtype=float)
    line = np.stack([SPEED * t, np.zeros_like(t), np.zeros_like(t)], axis=-1)
    phi = SPEED * np.maximum(t - LINE_TIME, 0.0) / RADIUS
    arc = np.stack([SPEED * LINE_TIME + RADIUS * np.sin(phi), RADIUS * (1 - np.cos(phi)), phi], axis=-1)
    return np.where((t <= LINE_TIME)[..., None], line, arc)


class PushingTracking(PlanarPushing):
    """The pushing model with friction ``mu`` and a tracking objective on the reference ``ref`` (runtime data).

    Integrand: ``w_p |p − p_r|² + w_θ (θ − θ_r)² + w_s s² + w_f (f_n² + f_t²) + w_slip (ṗ⁺ + ṗ⁻)`` (``WEIGHTS``).
    No final-state condition; the horizon is ``T`` elements of ``dt`` seconds.
    """

    def __init__(self, T: int = HORIZON, dt: float = SAMPLING_TIME, mu: float = MU) -> None:
        super().__init__(goal=(0.0, 0.0, 0.0), T=T, dt=dt)
        self.mu = float(mu)
        self.ref = np.zeros(3)

    def bounds_finaltime(self):
        lb, ub = self.bounds(self.T)
        return lb[:4], ub[:4]

    def objective(self, t, x, xdot, y, u, params):
        w_p, w_th, w_s, w_f, w_slip = WEIGHTS
        r = self.ref
        return (w_p * ((x[0] - r[0]) ** 2 + (x[1] - r[1]) ** 2) + w_th * (x[2] - r[2]) ** 2 + w_s * x[3] ** 2
                + w_f * (u[0] ** 2 + u[1] ** 2) + w_slip * (y[2] + y[3]))

    def constraint(self, c, t, x, xdot, y, u, params):
        super().constraint(c, t, x, xdot, y, u, params)
        c[4] = y[0] - u[1] - self.mu * u[0]
        c[5] = y[1] + u[1] - self.mu * u[0]


def lateral_push(t: float, x: np.ndarray) -> np.ndarray:
    """At ``PUSH_TIME`` the slider is displaced by ``PUSH`` along its body y axis."""
    if abs(t - PUSH_TIME) > 1e-9:
        return np.zeros(4)
    return np.array([-np.sin(x[2]) * PUSH, np.cos(x[2]) * PUSH, 0.0, 0.0])


@dataclass(frozen=True)
class PushingMPC:
    """The pushing closed loop's settings (``horizon`` elements of ``sampling_time`` s, complementarity
    reformulation, per-step IPOPT budget, plant friction and sub-steps).

    The penalty (weight 10, warm-started) measured fastest in closed loop (bench/bench_mpc.py): 2 IPOPT iterations
    per step (median) against 4-5 for the fixed relaxations PerPair / PerElement(delta=1e-4), no failed step, the
    same tracking error; products stay below ``complementarity_tol`` = 1e-3 (the plant is exact)."""

    horizon: int = HORIZON
    sampling_time: float = SAMPLING_TIME
    duration: float = DURATION
    complementarity: object = Penalty(weight=10.0)
    complementarity_tol: float = 1e-3
    max_iter: int = 40
    plant_friction: float = PLANT_FRICTION
    substeps: int = 4
    push: bool = True
    solver: object = None  #: None (IPOPT), Fatrop() or RTI(...): see MPCOptions.solver

    def controller(self) -> MPCController:
        compiled = CompiledProblem(PushingTracking(self.horizon, self.sampling_time), Radau(1),
                                   complementarity=self.complementarity, references={"ref": np.zeros(3)},
                                   complementarity_tol=self.complementarity_tol)
        return MPCController(compiled, MPCOptions(max_iter=self.max_iter, solver=self.solver),
                             references={"ref": reference_path})

    def plant(self) -> ProtocolPlant:
        true = PushingTracking(1, self.sampling_time, mu=self.plant_friction)
        return ProtocolPlant(true, self.sampling_time, self.substeps, disturbance=lateral_push if self.push else None)

    def run(self) -> ClosedLoop:
        return run_closed_loop(self.controller(), self.plant(), np.zeros(4), self.duration, progress_every=20)


def tracking_error(loop: ClosedLoop) -> np.ndarray:
    """Distance [m] of the slider's centre from the reference at every sample."""
    ref = reference_path(loop.times)
    return np.hypot(loop.states[:, 0] - ref[:, 0], loop.states[:, 1] - ref[:, 1])


def summary(loop: ClosedLoop) -> dict:
    """Tracking error [m] (RMS, max; before the push and after it), per-step timing, fallbacks."""
    error = tracking_error(loop)
    before = loop.times < PUSH_TIME
    return {"tracking_error_rms_m": float(np.sqrt(np.mean(error**2))), "tracking_error_max_m": float(error.max()),
            "tracking_error_max_before_push_m": float(error[before].max()),
            "final_error_m": float(error[-1]), **loop.timing(), "fallbacks": loop.fallbacks, "steps": len(loop.steps)}


def figures(loop: ClosedLoop) -> dict:
    from ..viz.mpc import plot_closed_loop, plot_path

    ref = reference_path(loop.times)
    reference = np.column_stack([ref, np.full(len(loop.times), np.nan)])
    y = np.array([p.y[-1] for p in loop.plant_steps])
    u = np.array([p.u[-1] for p in loop.plant_steps])
    modes = PushingTracking().complementarity_modes(y[:, None, :], u[:, None, :])[:, 0]
    dense = reference_path(np.linspace(0.0, loop.times[-1], 400))
    return {"closed_loop": plot_closed_loop(loop, state_names=("x [m]", "y [m]", "θ [rad]", "s = p_y/a"),
                                            control_names=("f_n [N]", "f_t [N]"), modes=list(modes),
                                            reference=reference, title="planar pushing MPC (plant μ 20 % low)"),
            "path": plot_path(loop, dense[:, :2], title="slider path: line, then curve; lateral push")}
