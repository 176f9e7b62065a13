"""A smooth estimation example: the length and the friction of a damped pendulum from its measured angle.

Model ``θ'' = −(g/L) sin θ − b θ'``, x = (θ, ω), unknowns p = (L [m], b [1/s]); only θ is measured. The data are
simulated here with an adaptive Runge-Kutta integrator (``scipy.integrate.solve_ivp``, rtol 1e-11), not with the
estimator's scheme, so the estimate also carries the transcription's own error: with Radau(3) on 100 elements it
is far below the noise's. The experiment: released from θ = 1 rad at rest, 5 s, sampled every 10 ms (501 samples),
Gaussian noise of std ``noise_std`` [rad] on θ. The estimation problem is a ``pyrobocop.estimation``
``EstimationProblem`` of the protocol model ``DampedPendulum`` with the ``NormalisedRMSE`` misfit of θ.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from types import MappingProxyType

import numpy as np

from ..estimation import EstimationProblem, Measurements, Parameter, estimate
from ..transcription.schemes import Radau
from .labels import Labelled
from .registry import Example

G = 9.81
TRUTH = (0.8, 0.3)  #: (L [m], b [1/s])
GUESS = (1.2, 0.1)
HORIZON, SAMPLE_DT, THETA0 = 5.0, 0.01, 1.0
PARAMETERS = ("L [m]", "b [1/s]")


class DampedPendulum(Labelled):
    """θ' = ω, ω' = −(g/L) sin θ − b ω with p = (L, b); from (θ0, 0) at rest on ``T`` equal elements of
    ``horizon``. ``x_guess`` (T+1, 2), optional, are the states of the initial point (default: at rest at θ0)."""

    LABELS = MappingProxyType({"x": ("θ [rad]", "ω [rad/s]"), "p": PARAMETERS})

    def __init__(self, T: int = 100, *, horizon: float = HORIZON, theta0: float = THETA0,
                 x_guess: np.ndarray | None = None) -> None:
        self.T, self.horizon, self.theta0 = int(T), float(horizon), float(theta0)
        self.times = np.linspace(0.0, self.horizon, self.T + 1)
        self.x_guess = np.tile([self.theta0, 0.0], (self.T + 1, 1)) if x_guess is None else np.asarray(x_guess)

    def get_info(self):
        return 2, 0, 0, 2, 0, self.T, self.times, 0, 0

    def bounds(self, t):
        return np.full(4, -np.inf), np.full(4, np.inf)

    def initialpoint(self, t):
        x = self.x_guess[min(t + 1, self.T)]
        return x, np.zeros(2), [], []

    def initialcondition(self):
        return np.array([self.theta0, 0.0])

    def objective(self, t, x, xdot, y, u, params):
        return 0.0

    def constraint(self, c, t, x, xdot, y, u, params):
        length, friction = params[0, 0], params[1, 0]
        c[0] = -xdot[0] + x[1]
        c[1] = -xdot[1] - (G / length) * np.sin(x[0]) - friction * x[1]


def simulate(params: Sequence[float] = TRUTH, *, horizon: float = HORIZON, dt: float = SAMPLE_DT,
             theta0: float = THETA0) -> tuple[np.ndarray, np.ndarray]:
    """Sample times and the states (N, 2) of the pendulum with (L, b) = ``params``, from (θ0, 0)."""
    from scipy.integrate import solve_ivp

    length, friction = (float(v) for v in params)
    times = np.linspace(0.0, horizon, int(round(horizon / dt)) + 1)
    sol = solve_ivp(lambda t, x: [x[1], -(G / length) * np.sin(x[0]) - friction * x[1]], (0.0, horizon),
                    [theta0, 0.0], t_eval=times, rtol=1e-11, atol=1e-12, method="DOP853")
    return times, sol.y.T


def make_problem(T: int = 100, *, noise_std: float = 0.0, seed: int = 0, truth: Sequence[float] = TRUTH,
                 guess: Sequence[float] = GUESS) -> EstimationProblem:
    """Simulate the experiment with ``truth``, add noise to θ, and state the estimation of (L, b) from θ."""
    times, states = simulate(truth)
    theta = states[:, 0] + float(noise_std) * np.random.default_rng(seed).normal(size=times.size)
    model = DampedPendulum(T)
    # initial point: θ from the data, ω from its differences on the model's grid
    theta_grid = np.interp(model.times, times, theta)
    model.x_guess = np.column_stack([theta_grid, np.gradient(theta_grid, model.times)])
    measurements = Measurements(times, theta[:, None], outputs=[0], names=("θ [rad]",))
    parameters = [Parameter(PARAMETERS[0], 0.1, 5.0, guess[0]), Parameter(PARAMETERS[1], 0.0, 5.0, guess[1])]
    problem = EstimationProblem(model, measurements, parameters)
    problem.truth = tuple(float(v) for v in truth)
    return problem


def run_estimation(T: int = 100, *, noise_std: float = 0.0, seed: int = 0, scheme=None, verbose: bool = False):
    """The registry's ``run``: estimate (L, b) and report against the truth."""
    problem = make_problem(T, noise_std=noise_std, seed=seed)
    result = estimate(problem, scheme if scheme is not None else Radau(3), verbose=verbose,
                      ipopt_options={"tol": 1e-10})
    report = dict(result.solution.report)
    report["true"] = dict(zip(PARAMETERS, problem.truth, strict=True))
    report["relative error |p̂ − p|/p"] = (np.abs(result.estimate - problem.truth) / problem.truth).tolist()
    report["noise std [rad]"] = float(noise_std)
    return replace(result.solution, report=report)


def plots(solution, problem, out_dir, gif: bool = False) -> list[Path]:
    """The measured angle against the estimated model's; with ``gif`` the estimated pendulum (its estimated
    length) swinging."""
    from ..viz.estimation import plot_outputs
    from ..viz.figure import save_figure

    m = problem.measurements
    est = ", ".join(f"{k} = {v:.4g}" for k, v in solution.report.get("estimate", {}).items())
    fig = plot_outputs(solution.times, solution.x[:, :1], m.times, m.values, m.names, title=f"estimate: {est}")
    written = [save_figure(fig, Path(out_dir) / "estimation_fit.png")]
    if gif:
        from ..viz.mechanism import Mechanism, animate, pendulum

        written.append(animate(solution, Mechanism(links=pendulum(float(solution.p[0]))),
                               Path(out_dir) / "pendulum.gif", title="estimated model"))
    return written


EXAMPLES = [
    Example(
        name="pendulum_estimation",
        description="Damped pendulum: estimate length and friction from the measured angle (noise std 0.01 rad, "
                    "5 s at 100 Hz; data from an adaptive Runge-Kutta simulation).",
        factory=functools.partial(make_problem, noise_std=0.01), scheme=Radau(3),
        coarse=MappingProxyType({"T": 50}), ipopt_options=MappingProxyType({"tol": 1e-10}),
        run=functools.partial(run_estimation, noise_std=0.01), plots=plots,
    ),
]
