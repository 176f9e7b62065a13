"""Cart-pole with soft walls: parameter estimation of a linear complementarity system (docs/examples/estimation.md).

The paper's estimation example, written from the model's equations (Aydinoglu, Preciado, Posa, linearised about
upright) and the paper's description of the experiment, not from any code. Three parts, in three modules:

* ``lcs_cartpole.simulate``: data from the LCS ``ẋ = A x + B u + D λ, 0 ≤ λ ⊥ E x + F λ + c ≥ 0``, integrated with
  implicit Euler; the 2x2 LCP of every step is solved exactly by enumerating its four active sets;
* ``CartPoleSoftWallsEstimation`` (this module): a ``pyrobocop.estimation.EstimationProblem`` of the protocol model
  ``CartPoleSoftWallsLCS`` (unknown pole mass and wall stiffnesses in p, the recorded input pinned as known
  input, the nRMSE misfit of the observed states looked up by the collocation time);
* ``cartpole_softwalls_study.estimation_study``: the paper's Monte Carlo (4 parameter sets, 4 noise levels, N noise
  realisations each).

Model (x = [x_cart, θ, ẋ_cart, θ̇], θ from upright, u = force on the cart, λ = wall forces on the pole)::

    A = [[0,0,1,0],[0,0,0,1],[0, g m_p/m_c, 0, 0],[0, g (m_c+m_p)/(l m_c), 0, 0]]    B = [0, 0, 1/m_c, 1/(l m_c)]
    D = [[0,0],[0,0],[0,0],[1/(l m_p), −1/(l m_p)]]    E = [[−1, l, 0, 0],[1, −l, 0, 0]]    F = diag(1/k1, 1/k2)
    c = [0.1, 0.1];   g = 9.81, m_c = 1, l = 0.5; nominal m_p = 0.1, k1 = k2 = 10

i.e. the (linearised) tip position q = x_cart − l θ stays in [−0.1, 0.1] up to the penetration λ_i/k_i.

Project choices (not in the paper), in one place:

* **Input**: ``u(t_n) = Σ_j a_j sin(2π f_j t_n) − K x_n``, a sum of three sinusoids, a = (2, 1, 0.5) N,
  f = (0.5, 1.3, 2.7) Hz, zero phases, plus a known stabilising feedback ``K = FEEDBACK_GAINS``: the LQR gains
  of the nominal contact-free linearisation (Q = diag(10, 1, 1, 1), R = 1), rounded to 3 significant digits. The
  upright is open-loop unstable (with this input alone the pole leans on one wall and the cart drifts 3-13 m in
  2 s); with the feedback the cart stays within ±0.25 m and the tip presses into both walls (one contact episode
  each, each wall pushing on 8-27 % of the steps, 1-8 cm penetration) for the sampled sets and the corners of the
  sampling ranges (the tests check the 5 sets of the study on both grids). The feedback is part of the data
  generation only: the estimator replays the *recorded* input ``u_n`` (zero-order hold on [t_n, t_{n+1}]).
* **Horizon and grid**: 2 s, ``T = 200`` implicit-Euler steps (dt = 0.01 s); coarse T = 100 (dt = 0.02 s). x(0) = 0
  (at rest, upright) is the known start of the experiment and is pinned, as the protocol does.
* **Data**: the simulator and the estimator use the same implicit Euler grid (Radau(1) holds u_n on element n), so
  noise-free data are reproduced exactly by the true parameters (a deliberate "inverse crime": the study measures
  the effect of noise, not of discretisation). Gaussian noise of std σ (absolute, in state units) on all four states
  at t_1..t_T; λ is not observed.
* **Misfit (the objective)**: ``Σ_i nRMSE_i²`` with ``nRMSE_i = RMSE_i / (max − min of the observed state i)``:
  the integrand is ``Σ_i (x_i(t) − x_i^obs(t))² / (range_i² · horizon)`` with the observation linearly
  interpolated at the float collocation time; with Radau(1) on a uniform grid the rectangle rule makes the objective
  exactly the mean over t_1..t_T, i.e. the sum of the squared per-state nRMSEs.
* **Parametrisation**: the NLP's parameters are ``p = [m_p, 1/k1, 1/k2]`` (compliances; ``compliance=False`` uses
  ``[m_p, k1, k2]``). With compliances every gap row is bilinear (``λ_i · s_i``) and the three unknowns have the
  same magnitude (0.1 at the nominal point): 57 instead of 78 IPOPT iterations for the nominal set at T = 200.
  The reports always give ``[m_p, k1, k2]``. The wall force acts only as k_i·penetration/(l m_p), so the data pin
  k_i/m_p down sharply and m_p itself only through the small gravity terms of A: noisy estimates of m_p and k_i err
  together (bench/results_estimation.md).
* **Initial guess**: states at the observed data, λ and gaps from the static LCP of the data with the guessed
  stiffnesses, parameters at the centre of the sampling ranges (m_p = 0.125, k = 12.5: 25 % off the nominal).
* **Sampling ranges** of the study: m_p ~ U[0.05, 0.2] kg, k1, k2 ~ U[5, 20] N/m. **Error metric**: |p̂ − p| / p
  per parameter.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from types import MappingProxyType

import numpy as np

from ..errors import ProblemDefinitionError
from ..estimation import EstimationProblem, Measurements, NormalisedRMSE, Parameter
from ..transcription.schemes import Radau
from .labels import Labelled
from .lcs_cartpole import (
    HORIZON,
    M_CART,
    NOMINAL,
    PARAM_NAMES,
    POLE_LENGTH,
    STATE_NAMES,
    WALL_OFFSET,
    G,
    Trajectory,
    lcs_matrices,
    observe,
    simulate,
)
from .registry import Example

#: positive bounds of the estimated parameters (m_p, k1, k2); compliances are bounded by the reciprocals
PARAM_BOUNDS = ((0.01, 0.1, 0.1), (10.0, 1000.0, 1000.0))

# ---- the model and the estimation problem ----------------------------------------------------------------------
class CartPoleSoftWallsLCS(Labelled):
    """The LCS in the protocol, unknowns in p: n_d = 4 (x_cart, θ, ẋ_cart, θ̇), n_a = 4 (y = λ1, λ2, gap1, gap2),
    n_u = 1, n_p = 3, n_cc = 2 (λ_i ⊥ gap_i), on the grid ``times`` (T+1).

    Rows: ``−ẋ + A(m_p) x + B u + D(m_p) λ`` (4) and ``−gap_i + (E x + c)_i + s_i λ_i`` (2), s_i = 1/k_i.
    p = ``[m_p, 1/k1, 1/k2]`` (``compliance=True``) or ``[m_p, k1, k2]``; ``guess`` = (m_p, k1, k2).
    ``x_guess`` (T+1, 4) are the states of the initial point (row 0 the known initial state, pinned), ``u_guess`` (T,)
    its input; λ and the gaps start at the static LCP of ``x_guess`` with the guessed stiffnesses.
    """

    def __init__(self, times: np.ndarray, x_guess: np.ndarray, u_guess: np.ndarray, *,
                 guess: Sequence[float] = (0.125, 12.5, 12.5), compliance: bool = True) -> None:
        self.times, self.x_guess, self.u_guess = times, x_guess, u_guess
        self.T = times.size - 1
        self.guess, self.compliance = tuple(float(v) for v in guess), bool(compliance)

    def labels(self):
        p = ("m_p [kg]", "1/k1 [m/N]", "1/k2 [m/N]") if self.compliance else ("m_p [kg]", "k1 [N/m]", "k2 [N/m]")
        return {"x": STATE_NAMES, "y": ("λ1 [N]", "λ2 [N]", "gap1 [m]", "gap2 [m]"), "u": ("u [N]",), "p": p}

    def get_info(self):
        return 4, 4, 1, 3, 2, self.T, self.times, 0, 0

    def bounds(self, t):
        lb = np.concatenate([np.full(8, -np.inf), np.zeros(4), [-np.inf]])
        return lb, np.full(13, np.inf)

    def initialpoint(self, t):
        x = self.x_guess[min(t + 1, self.T)]
        xdot = (self.x_guess[min(t + 1, self.T)] - self.x_guess[min(t, self.T - 1)]) / np.diff(self.times)[
            min(t, self.T - 1)]
        # the static LCP of the observed state with the guessed stiffnesses (F diagonal): λ = k·max(0, −(Ex+c))
        sys = lcs_matrices(*self.guess)
        free_gap = sys.E @ x + sys.c
        lam = np.maximum(0.0, -free_gap) / np.diag(sys.F)
        return x, xdot, np.concatenate([lam, np.maximum(0.0, free_gap)]), np.array([self.u_guess[min(t, self.T - 1)]])

    def initialcondition(self):
        return self.x_guess[0].copy()

    def bounds_params(self):
        lo, hi = (np.asarray(b, dtype=float) for b in PARAM_BOUNDS)
        if self.compliance:
            return np.array([lo[0], 1 / hi[1], 1 / hi[2]]), np.array([hi[0], 1 / lo[1], 1 / lo[2]])
        return lo, hi

    def initialpoint_params(self):
        m_p, k1, k2 = self.guess
        return np.array([m_p, 1 / k1, 1 / k2]) if self.compliance else np.array([m_p, k1, k2])

    def get_complementarity_info(self):
        return np.array([0, 1]), np.array([0, 0]), np.array([2, 3]), np.array([0, 0])

    def objective(self, t, x, xdot, y, u, params):
        return 0.0  # the estimation problem supplies the misfit

    def constraint(self, c, t, x, xdot, y, u, params):
        m_p = params[0, 0]
        if self.compliance:
            s1, s2 = params[1, 0], params[2, 0]
        else:
            s1, s2 = 1 / params[1, 0], 1 / params[2, 0]
        mc, length = M_CART, POLE_LENGTH
        push = (1 / (length * m_p)) * (y[0] - y[1])  # D(m_p) λ, the θ̇ row
        c[0] = -xdot[0] + x[2]
        c[1] = -xdot[1] + x[3]
        c[2] = -xdot[2] + (G / mc) * m_p * x[1] + u[0] / mc
        c[3] = -xdot[3] + (G / (length * mc)) * (mc + m_p) * x[1] + u[0] / (length * mc) + push
        c[4] = -y[2] - x[0] + length * x[1] + WALL_OFFSET + s1 * y[0]
        c[5] = -y[3] + x[0] - length * x[1] + WALL_OFFSET + s2 * y[1]

    def complementarity_names(self):
        return ["wall 1 (tip at +0.1 m): force ⊥ gap", "wall 2 (tip at −0.1 m): force ⊥ gap"]


class CartPoleSoftWallsEstimation(EstimationProblem):
    """Estimate p = (m_p, k1, k2) of the cart-pole with soft walls from observed states and the recorded input: an
    ``EstimationProblem`` of the model ``CartPoleSoftWallsLCS``.

    ``times`` (T+1, strictly increasing), ``observed`` (T+1, 4) states at the times (row 0 is the known initial
    state, pinned), ``u`` (T,) the input held on element t (pinned). ``physical(p)`` converts the NLP's parameters
    to (m_p, k1, k2), ``internal`` back. Misfit: ``NormalisedRMSE`` of all four states, i.e. the integrand
    ``Σ_i (x_i(t) − x_i^obs(t))² / (range_i² · (t_T − t_0))``, x^obs linear between samples (exact grid values with
    Radau(1)): Σ_i nRMSE_i².
    """

    def __init__(self, times: Sequence[float], observed: np.ndarray, u: Sequence[float], *,
                 guess: Sequence[float] = (0.125, 12.5, 12.5), compliance: bool = True,
                 truth: Sequence[float] | None = None, noise_std: float | None = None,
                 trajectory: Trajectory | None = None) -> None:
        times = np.asarray(times, dtype=float)
        observed = np.asarray(observed, dtype=float)
        u = np.asarray(u, dtype=float)
        if times.ndim != 1 or times.size < 2:
            raise ProblemDefinitionError(f"times must be a 1-D array of T+1 >= 2 entries; got shape {times.shape}")
        T = times.size - 1
        if observed.shape != (T + 1, 4):
            raise ProblemDefinitionError(
                f"observed must hold the 4 states at each of the {T + 1} times, shape ({T + 1}, 4); "
                f"got {observed.shape}")
        if u.shape != (T,):
            raise ProblemDefinitionError(
                f"u must hold the recorded input of each of the {T} elements, shape ({T},); got {u.shape} "
                "(one value per step n = 0..T-1, held on [t_n, t_n+1])")
        if not (np.all(np.isfinite(times)) and np.all(np.isfinite(observed)) and np.all(np.isfinite(u))):
            raise ProblemDefinitionError("times, observed and u must be finite (no NaN or inf)")
        if np.any(np.diff(times) <= 0):
            raise ProblemDefinitionError("times must be strictly increasing")
        if len(guess) != 3 or min(guess) <= 0:
            raise ProblemDefinitionError(f"guess must be (m_p, k1, k2), all > 0; got {guess!r}")
        model = CartPoleSoftWallsLCS(times, observed, u, guess=guess, compliance=compliance)
        lo, hi = model.bounds_params()
        start = model.initialpoint_params()
        names = ("m_p", "1/k1", "1/k2") if compliance else ("m_p", "k1", "k2")
        super().__init__(model, Measurements(times, observed, names=STATE_NAMES),
                         [Parameter(n, lo[i], hi[i], start[i]) for i, n in enumerate(names)], inputs=u,
                         misfit=NormalisedRMSE())
        self.times, self.observed, self.u = times, observed, u
        self.compliance, self.guess = model.compliance, model.guess
        self.truth = None if truth is None else tuple(float(v) for v in truth)
        self.noise_std = None if noise_std is None else float(noise_std)
        self.trajectory = trajectory  # the simulated experiment, when the data are simulated

    # -- conversions between the NLP's parameters and (m_p, k1, k2)
    def physical(self, p: Sequence[float]) -> np.ndarray:
        """(m_p, k1, k2) from the NLP's parameter vector."""
        p = np.asarray(p, dtype=float).ravel()
        return np.array([p[0], 1 / p[1], 1 / p[2]]) if self.compliance else p.copy()

    def internal(self, physical: Sequence[float]) -> np.ndarray:
        """The NLP's parameter vector from (m_p, k1, k2)."""
        m_p, k1, k2 = (float(v) for v in physical)
        return np.array([m_p, 1 / k1, 1 / k2]) if self.compliance else np.array([m_p, k1, k2])

    def nrmse(self, solution) -> np.ndarray:
        """Per-state nRMSE (RMSE over t_1..t_T / range of the observed state) of a solution's states at the sample
        times (with FESD every m-th boundary, the ends of the sample intervals, whose times are fixed)."""
        x = np.asarray(solution.x)
        m = (x.shape[0] - 1) // (self.times.size - 1)
        err = x[::m, :4][1:] - self.observed[1:]
        return np.sqrt((err**2).mean(axis=0)) / (self.observed.max(axis=0) - self.observed.min(axis=0))


def relative_error(estimate: Sequence[float], truth: Sequence[float]) -> np.ndarray:
    """|p̂ − p| / p per parameter."""
    estimate, truth = np.asarray(estimate, dtype=float), np.asarray(truth, dtype=float)
    return np.abs(estimate - truth) / np.abs(truth)


def make_problem(T: int = 200, *, horizon: float = HORIZON, params: Sequence[float] = NOMINAL,
                 noise_std: float = 0.0, seed: int = 0, compliance: bool = True,
                 guess: Sequence[float] = (0.125, 12.5, 12.5), substeps: int = 1) -> CartPoleSoftWallsEstimation:
    """Simulate the experiment with the true ``params`` and return the estimation problem for its data
    (``substeps``: implicit Euler steps per sample interval of the simulation, ``lcs_cartpole.simulate``)."""
    traj = simulate(params, T=T, horizon=horizon, substeps=substeps)
    observed = observe(traj, noise_std, seed)
    return CartPoleSoftWallsEstimation(traj.times, observed, traj.u, guess=guess, compliance=compliance,
                                       truth=params, noise_std=noise_std, trajectory=traj)


#: tol 1e-8 (the project default is 1e-6): the noise-free estimate is then exact to ~1e-5 relative
IPOPT_OPTIONS = MappingProxyType({"tol": 1e-8})


def estimate(problem: CartPoleSoftWallsEstimation, scheme=None, *, verbose: bool = False,
             ipopt_options: dict | None = None, initial_guess=None, complementarity=None, fesd=None):
    """Solve ``problem`` and put the estimate, the truth (when known), the relative errors and the fit into
    ``Solution.report``; ``fesd``: as for ``pyrobocop.estimation.estimate`` (the solution then has m elements per
    sample interval and the clock as a fifth state)."""
    from ..estimation import estimate as estimate_parameters

    options = {**IPOPT_OPTIONS, **(ipopt_options or {})}
    sol = estimate_parameters(problem, scheme, verbose=verbose, ipopt_options=options, initial_guess=initial_guess,
                              complementarity=complementarity, fesd=fesd).solution
    p_hat = problem.physical(sol.p)
    report = {"parameters": list(PARAM_NAMES), "estimate": p_hat.tolist(), "initial guess": list(problem.guess),
              "NLP parameters": "[m_p, 1/k1, 1/k2]" if problem.compliance else "[m_p, k1, k2]"}
    if problem.truth is not None:
        report["true"] = list(problem.truth)
        report["relative error |p̂ − p|/p"] = relative_error(p_hat, problem.truth).tolist()
    report["nRMSE per state"] = problem.nrmse(sol).tolist()
    if problem.noise_std is not None:
        report["noise std"] = problem.noise_std
    if problem.trajectory is not None:
        report["contact fraction (wall 1, wall 2)"] = problem.trajectory.contact_fraction.tolist()
    for key, value in sol.report.items():  # the solve's report; the example's own entries above come first
        report.setdefault(key, value)
    return replace(sol, report=report)


def run_estimation(T: int = 200, *, horizon: float = HORIZON, noise_std: float = 0.0, seed: int = 0,
                   compliance: bool = True, scheme=None, verbose: bool = False):
    """The registry's ``run``: simulate the nominal experiment, estimate (m_p, k1, k2), report against the truth."""
    problem = make_problem(T, horizon=horizon, noise_std=noise_std, seed=seed, compliance=compliance)
    return estimate(problem, scheme, verbose=verbose)


# ---- plots -----------------------------------------------------------------------------------------------------
def plots(solution, problem, out_dir, gif: bool = False) -> list[Path]:
    """Observed against estimated states, and the wall forces and gaps of the estimate; with ``gif`` the estimated
    motion animated: the cart, the pole (θ from upright) and each wall's force on the tip while it acts."""
    from ..viz.estimation import plot_fit
    from ..viz.figure import save_figure

    written = [save_figure(plot_fit(solution, problem.times, problem.observed, STATE_NAMES,
                                    title=_fit_title(solution)), Path(out_dir) / "estimation_fit.png")]
    if gif:
        written.append(_animate(solution, Path(out_dir) / "cartpole_softwalls.gif"))
    return written


def _animate(solution, path: Path) -> Path:
    from ..viz.mechanism import animate, cart_pole

    lam = np.asarray(solution.y[:, -1, :2], dtype=float)  # wall 1 (at +c) pushes the tip to −x, wall 2 to +x
    length, wall = POLE_LENGTH, WALL_OFFSET
    walls = tuple((np.array([[side * wall, 0.8 * length], [side * wall, 1.1 * length]]), label)
                  for side, label in ((1, "walls"), (-1, "")))

    def forces(i):
        e = min(i, len(lam) - 1)
        x, q = float(solution.x[i, 0]), float(solution.x[i, 1])
        tip = np.array([x - length * np.sin(q), length * np.cos(q)])
        return [(tip, np.array([sign * f, 0.0])) for sign, f in ((-1.0, lam[e, 0]), (1.0, lam[e, 1])) if f > 1e-6]

    mech = cart_pole(solution.x[:, 0], length, position=0, angle=1, hanging_zero=False, scenery=walls,
                     forces=forces, force_scale=max(float(lam.max()), 1e-9) / (0.3 * length),
                     force_label=f"wall force on the tip (largest {lam.max():.2g} N)")
    return animate(solution, mech, path)


def _fit_title(solution) -> str:
    r = solution.report
    def named(values) -> str:
        return ", ".join(f"{name} = {v:.4g} {unit}" for (name, unit), v in zip(PARAMETER_UNITS, values, strict=False))

    true = r.get("true", [])
    return f"estimate: {named(r.get('estimate', []))}" + (f"   (true: {named(true)})" if len(true) else "")


#: The estimated parameters with their units, for the figure's title.
PARAMETER_UNITS = (("m_p", "kg"), ("k1", "N/m"), ("k2", "N/m"))


#: The data are simulated with implicit Euler on the estimation grid: another scheme fits a different discretisation
#: of the same model to them (measured: 38-81 % parameter errors with Radau(3) on noise-free data).
FIXED_SCHEME = "its data are simulated with implicit Euler on the same grid"

EXAMPLES = [
    Example(
        name="cartpole_softwalls_estimation",
        description="Cart-pole with soft walls (LCS): estimate pole mass and both wall stiffnesses from noise-free "
                    "simulated data (2 s, implicit Euler).",
        factory=make_problem, scheme=Radau(1), coarse=MappingProxyType({"T": 100}),
        ipopt_options=IPOPT_OPTIONS, run=run_estimation, plots=plots, fixed_scheme=FIXED_SCHEME,
    ),
    Example(
        name="cartpole_softwalls_estimation_noisy",
        description="Cart-pole with soft walls (LCS): estimate pole mass and wall stiffnesses from data with "
                    "Gaussian noise of std 0.01 on every state.",
        factory=functools.partial(make_problem, noise_std=0.01), scheme=Radau(1),
        coarse=MappingProxyType({"T": 100}), ipopt_options=IPOPT_OPTIONS,
        run=functools.partial(run_estimation, noise_std=0.01), plots=plots, fixed_scheme=FIXED_SCHEME,
    ),
]
