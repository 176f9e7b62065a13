"""Swing-up of a pendulum with unknown friction, on a Gaussian-process model learned from simulated data.

The true plant is a pendulum with viscous and smoothed Coulomb friction, ``I ω̇ = u − m g l sin θ − b ω −
f_c tanh(ω / ω_c)``. The learned model knows nothing of it: a Gaussian process maps (sin θ, cos θ, ω, u) to ω̇,
fitted to ``n_train`` samples of 1-s simulations of the true plant (RK4 at 10 ms) from random states under random
piecewise-constant torques, with measurement noise. Its hyperparameters maximise the marginal likelihood on a
subset. The same swing-up problem is stated on both models (``PendulumFrictionSwingUp`` on the true one,
``LearnedPendulumSwingUp`` on the GP), so the two optima can be compared (tests/test_learned_pendulum.py).

Each collocation point evaluates the GP mean, a kernel sum over every training point: with 5,000 points one
element is ~70,000 CasADi operations, so the mapped element function stays a function call instead of being
expanded once per element (the ``element kept as a call`` build path, DEVELOPERS.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import numpy as np

from ..transcription.schemes import Radau
from . import gaussian_process as gp
from .labels import Labelled
from .registry import Example


@dataclass(frozen=True)
class FrictionPendulum:
    """The true plant: point mass m on a massless rod l, viscous b and Coulomb f_c friction (smoothed by ω_c)."""

    m: float = 1.0
    l: float = 1.0
    g: float = 9.81
    b: float = 0.1
    f_c: float = 0.4
    omega_c: float = 0.3

    def acceleration(self, theta, omega, u, tanh=np.tanh, sin=np.sin):
        inertia = self.m * self.l**2
        friction = self.b * omega + self.f_c * tanh(omega / self.omega_c)
        return (u - self.m * self.g * self.l * sin(theta) - friction) / inertia

    def simulate(self, x0: np.ndarray, torques: np.ndarray, dt: float, substeps: int = 5) -> np.ndarray:
        """RK4 states (steps + 1, runs, 2) from x0 (runs, 2) under torques (steps, runs) held over each step dt."""
        xs = [np.asarray(x0, dtype=float)]
        h = dt / substeps

        def f(x, u):
            return np.stack([x[:, 1], self.acceleration(x[:, 0], x[:, 1], u)], axis=1)

        for u in torques:
            x = xs[-1]
            for _ in range(substeps):
                k1 = f(x, u)
                k2 = f(x + 0.5 * h * k1, u)
                k3 = f(x + 0.5 * h * k2, u)
                k4 = f(x + h * k3, u)
                x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            xs.append(x)
        return np.array(xs)


PLANT = FrictionPendulum()
U_MAX = 6.0  #: torque bound [N m]: below m g l, so the swing-up must pump energy
OMEGA_MAX = 8.0  #: rate bound [rad/s]


def features(theta, omega, u) -> list:
    """GP inputs: the angle through sin and cos (periodic), the rate and the torque."""
    return [np.sin(theta), np.cos(theta), omega, u]


def training_data(n_train: int = 5000, noise: float = 0.02, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``n_train`` samples (features (N, 4), measured ω̇ (N,), noise std ``noise``) from 1-s simulations of the
    true plant: random start (θ ∈ [−π, π], ω ∈ [−6, 6]), torques held for 0.1 s, drawn from [−U_MAX, U_MAX];
    20 samples per run."""
    rng = np.random.default_rng(seed)
    per_run, dt = 20, 0.05
    runs = -(-n_train // per_run)
    x0 = np.stack([rng.uniform(-np.pi, np.pi, runs), rng.uniform(-6.0, 6.0, runs)], axis=1)
    torques = np.repeat(rng.uniform(-U_MAX, U_MAX, (per_run // 2, runs)), 2, axis=0)  # (steps, runs)
    xs = PLANT.simulate(x0, torques, dt)[:-1]  # the state at the start of each step
    theta, omega, u = (a.T.reshape(-1)[:n_train] for a in (xs[..., 0], xs[..., 1], torques))
    Z = np.stack(features(theta, omega, u), axis=1)
    return Z, PLANT.acceleration(theta, omega, u) + noise * rng.standard_normal(n_train)


#: GP hyperparameters: ``gaussian_process.fit_hyperparameters`` on the default 5,000 samples (600-point subset),
#: rounded; long length scales for sin θ, cos θ and u (the true model is affine in them), 1.27 rad/s for ω (the
#: friction's tanh), the noise std close to the simulated 0.02
HYPERPARAMETERS = gp.Hyperparameters(lengthscales=np.array([25.0, 36.0, 1.27, 250.0]), signal=68.0, noise=0.021)


class PendulumFrictionSwingUp(Labelled):
    """Swing the friction pendulum from hanging down (θ = 0) to upright at rest (θ = π, ω = 0) in 5 s with least
    effort, |u| <= 6 N m (below m g l: the optimum swings back once before going up).

    State x = (θ [rad], ω [rad/s]); control u = torque [N m]; n_d = 2, n_u = 1, n_a = n_p = n_cc = 0.
    Rows: ``c[0] = −θ̇ + ω``, ``c[1] = −ω̇ + a(θ, ω, u)`` with ``a`` the model's acceleration (here the true plant).
    Bounds: θ ∈ [−2π, 2π], ω ∈ [−8, 8], u ∈ [−6, 6]. x(0) = (0, 0), x(tf) = (π, 0). Objective ``∫ u² dt``.
    Guess: all zeros.
    """

    LABELS = {"x": ("θ [rad]", "ω [rad/s]"), "u": ("torque [N m]",)}

    HORIZON = 5.0

    def __init__(self, T: int = 100) -> None:
        self.T = int(T)
        self.times = np.linspace(0.0, self.HORIZON, self.T + 1)

    def acceleration(self, theta, omega, u):
        return PLANT.acceleration(theta, omega, u)

    def get_info(self):
        return 2, 0, 1, 0, 0, self.T, self.times, 0, 0

    def bounds(self, t):
        return (np.array([-2 * np.pi, -OMEGA_MAX, -np.inf, -np.inf, -U_MAX]),
                np.array([2 * np.pi, OMEGA_MAX, np.inf, np.inf, U_MAX]))

    def bounds_finaltime(self):
        return np.array([np.pi, 0.0]), np.array([np.pi, 0.0])

    def initialpoint(self, t):
        return np.zeros(2), np.zeros(2), np.zeros(0), np.zeros(1)

    def initialcondition(self):
        return np.zeros(2)

    def objective(self, t, x, xdot, y, u, params):
        return u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = -xdot[0] + x[1]
        c[1] = -xdot[1] + self.acceleration(x[0], x[1], u[0])


class LearnedPendulumSwingUp(PendulumFrictionSwingUp):
    """The same swing-up on a GP model of the acceleration (``model``; default: fitted to ``n_train`` samples of
    ``training_data`` with ``HYPERPARAMETERS``)."""

    def __init__(self, T: int = 100, n_train: int = 5000, model: gp.GaussianProcess | None = None) -> None:
        super().__init__(T)
        self.model = gp.fit(*training_data(n_train), HYPERPARAMETERS) if model is None else model

    def acceleration(self, theta, omega, u):
        return self.model.mean(features(theta, omega, u))



def _plots(solution, problem, out_dir, gif=False):
    """The swing-up animated (``gif``) on the true pendulum's geometry."""
    from ..viz.mechanism import Mechanism, animate, pendulum

    mech = Mechanism(links=pendulum(FrictionPendulum().l))
    return [animate(solution, mech, Path(out_dir) / "pendulum.gif")] if gif else []


EXAMPLES = [
    Example(
        name="learned_swingup",
        description="Swing-up on a Gaussian-process model (5,000 simulated samples) of a pendulum with unknown "
                    "friction (minimum-effort swing-up in 5 s, T = 100, Radau-1).",
        factory=LearnedPendulumSwingUp,
        scheme=Radau(1),
        coarse=MappingProxyType({"T": 40, "n_train": 400}),  # T = 20 cannot swing up: implicit Euler damps
        plots=_plots,
    ),
]
