"""Identification of a payload's mass from joint data: an arm under a known tracking controller whose payload mass is
the parameter p (``PayloadArm``, for ``pyrobocop.estimation``), and a simulated experiment to test it on.

Output-error identification with the torques as open-loop inputs is ill-posed for an arm under gravity (a small error
of the start or of the mass grows along the horizon until the fit leaves the joints' range): the experiment is
therefore modelled in closed loop. The controller is known (``Tracking``: gravity compensation for the arm *without*
payload plus PD tracking of cosines), so the model is the stable closed loop ``ID(q, q̇, q̈; m) = τ(t, q, q̇)``, and
the inverse dynamics are affine in m, so the misfit is smooth in it.

``simulate_experiment`` integrates the true closed loop (payload mass ``mass``) with an adaptive Runge-Kutta method
(``scipy.integrate.solve_ivp``, DOP853, rtol 1e-10) on the forward dynamics, and adds Gaussian noise to the sampled
joint angles. The estimator sees the noisy angles only.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .arm import ArmProblem, ArmTask, _evaluate
from .dynamics import Dynamics, Payload
from .urdf import RobotModel


@dataclass(frozen=True)
class Tracking:
    """The known controller of the experiment: τ = g₀(q) + S (kp (q_ref − q) + kd (q̇_ref − q̇)) with g₀ the gravity
    torques of the arm *without* payload, S the diagonal of its mass matrix at ``centre`` (so the gains are in
    1/s² and 1/s for every joint), and q_ref,i(t) = centre_i + amplitude (1 − cos 2π f_i t), f_i = 0.5 + 0.15 i Hz
    (from rest at the centre)."""

    centre: tuple[float, ...]
    amplitude: float = 0.3
    kp: float = 100.0
    kd: float = 20.0

    def frequencies(self, n: int) -> np.ndarray:
        return 0.5 + 0.15 * np.arange(n)

    def reference(self, t):
        """(q_ref, q̇_ref) at ``t`` (a number or the protocol's symbolic time)."""
        c = np.asarray(self.centre, dtype=float)
        w = 2 * np.pi * self.frequencies(len(c))
        return ([c[i] + self.amplitude * (1 - np.cos(w[i] * t)) for i in range(len(c))],
                [self.amplitude * w[i] * np.sin(w[i] * t) for i in range(len(c))])


class PayloadArm(ArmProblem):
    """The arm under the known controller ``tracking`` with the payload mass as the parameter p = (m,) [kg]:
    x = (q, q̇), no controls, rows ``−ẋ_q + q̇`` and ``ID(q, q̇, ẋ_q̇; m) − τ(t, q, q̇)``. ``x_guess`` (T+1, 2n),
    optional, is the state guess (e.g. from the measurements)."""

    def __init__(self, model: RobotModel, task: ArmTask, payload: Payload, tracking: Tracking, *,
                 mass_guess: float = 0.0, x_guess: np.ndarray | None = None) -> None:
        if task.horizon is None:
            raise ValueError("PayloadArm: the experiment has a fixed horizon (ArmTask.horizon)")
        super().__init__(model, task, payload=payload, payload_mass=mass_guess)
        self.tracking = tracking
        nominal = Dynamics(self.model, task.gravity)
        self._gravity = nominal.bias
        self._gain_scale = np.diag(np.array(nominal.mass_matrix(np.asarray(tracking.centre, dtype=float))))
        self.x_guess = None if x_guess is None else np.asarray(x_guess, dtype=float)

    def get_info(self):
        return 2 * self.n, 0, 0, 1, 0, self.T, self.times, 0, 0

    def bounds(self, t):
        lb, ub = super().bounds(t)
        return lb[:4 * self.n], ub[:4 * self.n]

    def _mass(self, params=None):
        return self.payload_mass if params is None else params[0][0]

    def bounds_params(self):
        return np.array([0.0]), np.array([100.0])

    def initialpoint_params(self):
        return np.array([self.payload_mass])

    def objective(self, t, x, xdot, y, u, params):
        return 0.0

    def objective_mayer(self, x0, xf, params):
        return 0.0

    def initialpoint(self, t):
        x, xdot, y, _ = super().initialpoint(t)
        if self.x_guess is not None:
            x = self.x_guess[min(t + 1, self.T)]
        return x, xdot, y, []

    def get_variable_names(self):
        return {"x": super().get_variable_names()["x"], "p": ["payload mass"]}

    def get_variable_units(self):
        return {"x": super().get_variable_units()["x"], "p": ["kg"]}

    def torque(self, t, q, qd):
        """τ of the controller (``Tracking``) at time ``t`` and state (q, q̇)."""
        q_ref, qd_ref = self.tracking.reference(t)
        g0 = _evaluate(self._gravity, q, [0.0] * self.n)[0]
        k = self.tracking
        return [g0[i] + self._gain_scale[i] * (k.kp * (q_ref[i] - q[i]) + k.kd * (qd_ref[i] - qd[i]))
                for i in range(self.n)]

    def constraint(self, c, t, x, xdot, y, u, params):
        n = self.n
        tau_id = self.inverse_dynamics(x[:n], x[n:], xdot[n:], params)
        tau = self.torque(t, x[:n], x[n:])
        for i in range(n):
            c[i] = -xdot[i] + x[n + i]
            c[n + i] = (tau_id[i] - tau[i]) / self.effort_scale[i]


@dataclass(frozen=True)
class Experiment:
    """Sample ``times`` (N+1,) [s], the measured joint angles ``q`` (N+1, n) (with noise), the controller's torques
    ``tau`` (N+1, n) and the true states ``states`` (N+1, 2n) (for checking only)."""

    times: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    states: np.ndarray


def forward_function(dyn: Dynamics) -> ca.Function:
    """``(q, qd, tau, m) -> qdd`` as one CasADi function (a linear solve with the mass matrix)."""
    q, qd, tau = (ca.SX.sym(s, dyn.n) for s in ("q", "qd", "tau"))
    m = [ca.SX.sym("m")] if dyn.payload is not None else []
    return ca.Function("forward", [q, qd, tau, *m],
                       [ca.solve(dyn.mass_matrix(q, *m), tau - dyn.bias(q, qd, *m))])


def simulate_experiment(arm: PayloadArm, mass: float, *, dt: float = 0.02, noise_std: float = 1e-3,
                        seed: int = 0) -> Experiment:
    """The experiment of the module docstring on ``arm``'s horizon: the true payload ``mass``, samples every
    ``dt`` s, Gaussian noise of std ``noise_std`` [rad] on the angles. Raises ``ValueError`` when the controller's
    torque leaves the URDF's effort limits (the model has no saturation)."""
    from scipy.integrate import solve_ivp

    fd = forward_function(Dynamics(arm.model, arm.task.gravity, arm.dynamics.payload))
    n, horizon = arm.n, float(arm.times[-1])
    times = np.linspace(0.0, horizon, int(round(horizon / dt)) + 1)

    def rhs(t, s):
        tau = np.array(arm.torque(t, s[:n], s[n:]), dtype=float)
        return np.concatenate([s[n:], np.array(fd(s[:n], s[n:], tau, mass)).ravel()])

    x0 = np.concatenate([np.asarray(arm.tracking.centre, dtype=float), np.zeros(n)])
    sol = solve_ivp(rhs, (0.0, horizon), x0, t_eval=times, method="DOP853", rtol=1e-10, atol=1e-12)
    states = sol.y.T
    tau = np.array([arm.torque(t, s[:n], s[n:]) for t, s in zip(times, states, strict=True)], dtype=float)
    over = np.abs(tau) > arm.limits["effort"]
    if over.any():
        k, i = np.argwhere(over)[0]
        raise ValueError(f"simulate_experiment: the controller asks {tau[k, i]:.4g} of {arm.model.moving[i]} at "
                         f"t = {times[k]:.3g} s, beyond its effort limit {arm.limits['effort'][i]:.4g}")
    noise = noise_std * np.random.default_rng(seed).normal(size=(len(times), n))
    return Experiment(times, states[:, :n] + noise, tau, states)
