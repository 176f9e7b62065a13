"""Cart-pole with soft walls: parameter estimation of a linear complementarity system (examples.md §5).

The paper's estimation example, written from the model's equations (Aydinoglu, Preciado, Posa, linearised about
upright) and the paper's description of the experiment, not from any code. Three parts:

* ``simulate``: data from the LCS ``ẋ = A x + B u + D λ, 0 ≤ λ ⊥ E x + F λ + c ≥ 0``, integrated with implicit
  Euler; the 2x2 LCP of every step is solved exactly by enumerating its four active sets;
* ``CartPoleSoftWallsEstimation``: the estimation problem in the PyRoboCOP protocol (unknown pole mass and wall
  stiffnesses, the recorded input pinned by bounds, an nRMSE misfit looked up by the collocation time);
* ``estimation_study``: the paper's Monte Carlo (4 parameter sets, 4 noise levels, N noise realisations each).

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
import itertools
import logging
import os
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType

import numpy as np

from ..errors import ProblemDefinitionError
from ..transcription.schemes import Radau
from .registry import Example

log = logging.getLogger(__name__)

G, M_CART, POLE_LENGTH, WALL_OFFSET = 9.81, 1.0, 0.5, 0.1  #: g [m/s²], m_c [kg], l [m], c_i [m]
NOMINAL = (0.1, 10.0, 10.0)  #: (m_p [kg], k1 [N/m], k2 [N/m])
PARAM_NAMES = ("m_p [kg]", "k1 [N/m]", "k2 [N/m]")
STATE_NAMES = ("x_cart [m]", "θ [rad]", "ẋ_cart [m/s]", "θ̇ [rad/s]")
#: the study's sampling ranges (uniform): m_p [kg], k1 [N/m], k2 [N/m]
SAMPLING_RANGES = ((0.05, 0.2), (5.0, 20.0), (5.0, 20.0))
#: the paper's noise levels (std of the Gaussian noise on the observed states)
NOISE_LEVELS = (1e-4, 1e-3, 1e-2, 5e-2)
AMPLITUDES = (2.0, 1.0, 0.5)  #: [N]
FREQUENCIES = (0.5, 1.3, 2.7)  #: [Hz]
#: LQR gains of the nominal contact-free system, Q = diag(10, 1, 1, 1), R = 1; u = u_ff − K x
FEEDBACK_GAINS = (-3.16, 36.8, -4.22, 8.15)
HORIZON = 2.0
#: positive bounds of the estimated parameters (m_p, k1, k2); compliances are bounded by the reciprocals
PARAM_BOUNDS = ((0.01, 0.1, 0.1), (10.0, 1000.0, 1000.0))


# ---- the LCS ---------------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class LCS:
    """``ẋ = A x + B u + D λ``, ``0 ≤ λ ⊥ E x + F λ + c ≥ 0`` for one parameter set (numeric matrices)."""

    A: np.ndarray
    B: np.ndarray
    D: np.ndarray
    E: np.ndarray
    F: np.ndarray
    c: np.ndarray


def lcs_matrices(m_p: float, k1: float, k2: float) -> LCS:
    """The linearised cart-pole with soft walls (module docstring) for pole mass ``m_p`` and stiffnesses ``k1, k2``."""
    if min(m_p, k1, k2) <= 0:
        raise ValueError(f"m_p, k1 and k2 must be > 0; got {(m_p, k1, k2)!r}")
    mc, length = M_CART, POLE_LENGTH
    A = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [0, G * m_p / mc, 0, 0], [0, G * (mc + m_p) / (length * mc), 0, 0]],
                 dtype=float)
    B = np.array([0, 0, 1 / mc, 1 / (length * mc)])
    D = np.zeros((4, 2))
    D[3] = [1 / (length * m_p), -1 / (length * m_p)]
    E = np.array([[-1, length, 0, 0], [1, -length, 0, 0]], dtype=float)
    return LCS(A, B, D, E, np.diag([1 / k1, 1 / k2]), np.array([WALL_OFFSET, WALL_OFFSET]))


def solve_lcp(Q: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The solution (λ, w) of the 2x2 LCP ``0 ≤ λ ⊥ w = Q λ + q ≥ 0``, by enumerating the four active sets.

    Every active set {i: w_i = 0} gives a linear system; the one whose λ and w are both non-negative is returned,
    with λ_i = 0 exactly off the active set and w_i = 0 up to rounding on it. For a P-matrix Q (here Q = F +
    dt E (I − dt A)⁻¹ D, positive definite) exactly one active set qualifies. ``ValueError`` when none does.
    """
    Q, q = np.asarray(Q, dtype=float), np.asarray(q, dtype=float)
    if Q.shape != (2, 2) or q.shape != (2,):
        raise ValueError(f"solve_lcp takes a (2, 2) matrix and a (2,) vector; got {Q.shape} and {q.shape}")
    best, best_violation = None, np.inf
    for active in itertools.product((False, True), repeat=2):
        a = np.array(active)
        lam = np.zeros(2)
        if a.any():
            sub = Q[np.ix_(a, a)]
            if abs(np.linalg.det(sub)) < 1e-300:
                continue
            lam[a] = np.linalg.solve(sub, -q[a])
        w = Q @ lam + q
        violation = max(0.0, -lam.min(), -w[~a].min(initial=0.0))
        if violation < best_violation:
            best, best_violation = (np.maximum(lam, 0.0), a), violation
    scale = 1.0 + np.abs(q).max() + np.abs(Q).max()
    if best is None or best_violation > 1e-10 * scale:
        raise ValueError(f"the LCP with Q = {Q.tolist()} and q = {q.tolist()} has no solution (Q is not a P-matrix)")
    lam, _ = best
    return lam, Q @ lam + q


# ---- data ------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SumOfSines:
    """``u_ff(t) = Σ_j a_j sin(2π f_j t + φ_j)`` plus the known feedback ``−K x`` (see the module docstring)."""

    amplitudes: tuple[float, ...] = AMPLITUDES
    frequencies: tuple[float, ...] = FREQUENCIES
    phases: tuple[float, ...] = (0.0, 0.0, 0.0)
    feedback: tuple[float, ...] = FEEDBACK_GAINS

    def __post_init__(self) -> None:
        if not (len(self.amplitudes) == len(self.frequencies) == len(self.phases)):
            raise ValueError("SumOfSines needs as many amplitudes as frequencies and phases; got "
                             f"{len(self.amplitudes)}, {len(self.frequencies)}, {len(self.phases)}")
        if len(self.feedback) != 4:
            raise ValueError(f"feedback must hold 4 gains (one per state); got {self.feedback!r}")

    def feedforward(self, t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        return sum(a * np.sin(2 * np.pi * f * t + ph)
                   for a, f, ph in zip(self.amplitudes, self.frequencies, self.phases, strict=True))


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A simulated experiment: ``times`` (T+1), states ``x`` (T+1, 4) at the times, and per step n = 0..T−1 the
    applied input ``u[n]`` (held on [t_n, t_{n+1}]), the wall forces ``lam[n]`` and the gaps ``gap[n]`` (2,) at
    t_{n+1} (implicit Euler), with ``params`` = (m_p, k1, k2)."""

    times: np.ndarray
    x: np.ndarray
    u: np.ndarray
    lam: np.ndarray
    gap: np.ndarray
    params: tuple[float, float, float]

    @property
    def contact_fraction(self) -> np.ndarray:
        """Fraction of the steps with each wall pushing (λ_i > 0)."""
        return (self.lam > 0).mean(axis=0)


def simulate(params: Sequence[float] = NOMINAL, *, T: int = 200, horizon: float = HORIZON,
             x0: Sequence[float] = (0.0, 0.0, 0.0, 0.0), excitation: SumOfSines | None = None) -> Trajectory:
    """Simulate the LCS with ``params = (m_p, k1, k2)`` for ``T`` implicit Euler steps of ``horizon / T``.

    Step n: ``u_n = u_ff(t_n) − K x_n``, then ``x_{n+1} = x_n + dt (A x_{n+1} + B u_n + D λ_{n+1})`` with
    ``0 ≤ λ_{n+1} ⊥ E x_{n+1} + F λ_{n+1} + c ≥ 0``: eliminating x_{n+1} = M (x_n + dt B u_n + dt D λ),
    M = (I − dt A)⁻¹, leaves the 2x2 LCP with Q = F + dt E M D, q = E M (x_n + dt B u_n) + c, solved exactly.
    """
    if len(params) != 3:
        raise ValueError(f"params must be (m_p, k1, k2); got {params!r}")
    T = int(T)
    if T < 1 or not np.isfinite(horizon) or horizon <= 0:
        raise ValueError(f"need T >= 1 steps and a horizon > 0; got T = {T}, horizon = {horizon!r}")
    excitation = SumOfSines() if excitation is None else excitation
    sys = lcs_matrices(*(float(v) for v in params))
    dt = horizon / T
    times = dt * np.arange(T + 1)
    M = np.linalg.inv(np.eye(4) - dt * sys.A)
    Q = sys.F + dt * sys.E @ M @ sys.D
    K = np.asarray(excitation.feedback, dtype=float)
    u_ff = excitation.feedforward(times[:-1])
    x = np.zeros((T + 1, 4))
    x[0] = np.asarray(x0, dtype=float)
    u, lam, gap = np.zeros(T), np.zeros((T, 2)), np.zeros((T, 2))
    for n in range(T):
        u[n] = u_ff[n] - K @ x[n]
        free = M @ (x[n] + dt * sys.B * u[n])
        lam[n], _ = solve_lcp(Q, sys.E @ free + sys.c)
        x[n + 1] = free + dt * M @ sys.D @ lam[n]
        gap[n] = sys.E @ x[n + 1] + sys.F @ lam[n] + sys.c
    return Trajectory(times, x, u, lam, gap, tuple(float(v) for v in params))


def observe(trajectory: Trajectory, noise_std: float, rng: np.random.Generator | int | None = 0) -> np.ndarray:
    """The observed states (T+1, 4): the simulated ones plus N(0, noise_std²) noise at t_1..t_T (x(0) is known)."""
    if not np.isfinite(noise_std) or noise_std < 0:
        raise ValueError(f"noise_std must be a finite number >= 0; got {noise_std!r}")
    rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    observed = trajectory.x.copy()
    if noise_std > 0:
        observed[1:] += rng.normal(0.0, noise_std, size=observed[1:].shape)
    return observed


# ---- the estimation problem ------------------------------------------------------------------------------------
class CartPoleSoftWallsEstimation:
    """Estimate p = (m_p, k1, k2) of the cart-pole with soft walls from observed states and the recorded input.

    ``times`` (T+1, strictly increasing), ``observed`` (T+1, 4) states at the times (row 0 is the known initial
    state, pinned), ``u`` (T,) the input held on element t. n_d = 4 (x_cart, θ, ẋ_cart, θ̇), n_a = 4
    (y = λ1, λ2, gap1, gap2), n_u = 1 (pinned to ``u[t]`` by ``bounds(t)``), n_p = 3, n_cc = 2 (λ_i ⊥ gap_i).

    Rows: ``−ẋ + A(m_p) x + B u + D(m_p) λ`` (4) and ``−gap_i + (E x + c)_i + s_i λ_i`` (2), s_i = 1/k_i.
    Parameters in the NLP: ``[m_p, 1/k1, 1/k2]`` (``compliance=True``, default) or ``[m_p, k1, k2]``;
    ``physical(p)`` converts to (m_p, k1, k2). ``guess`` = (m_p, k1, k2) starting values.
    Objective: ``Σ_i (x_i(t) − x_i^obs(t))² / (range_i² · (t_T − t_0))``, range_i = max − min of observed state i,
    x^obs linearly interpolated at the collocation time (exact grid values with Radau(1)): Σ_i nRMSE_i².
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
        spread = observed.max(axis=0) - observed.min(axis=0)
        if np.any(spread <= 0):
            raise ProblemDefinitionError(
                f"observed states {np.flatnonzero(spread <= 0).tolist()} are constant: the nRMSE normalisation "
                "(range per state) needs a varying trajectory")
        self.times, self.observed, self.u, self.T = times, observed, u, T
        self.compliance = bool(compliance)
        self.guess = tuple(float(v) for v in guess)
        self.truth = None if truth is None else tuple(float(v) for v in truth)
        self.noise_std = None if noise_std is None else float(noise_std)
        self.trajectory = trajectory  # the simulated experiment, when the data are simulated
        self.weights = 1.0 / (spread**2 * (times[-1] - times[0]))

    # -- conversions between the NLP's parameters and (m_p, k1, k2)
    def physical(self, p: Sequence[float]) -> np.ndarray:
        """(m_p, k1, k2) from the NLP's parameter vector."""
        p = np.asarray(p, dtype=float).ravel()
        return np.array([p[0], 1 / p[1], 1 / p[2]]) if self.compliance else p.copy()

    def internal(self, physical: Sequence[float]) -> np.ndarray:
        """The NLP's parameter vector from (m_p, k1, k2)."""
        m_p, k1, k2 = (float(v) for v in physical)
        return np.array([m_p, 1 / k1, 1 / k2]) if self.compliance else np.array([m_p, k1, k2])

    # -- the protocol
    def get_info(self):
        return 4, 4, 1, 3, 2, self.T, self.times, 0, 0

    def bounds(self, t):
        u = self.u[min(t, self.T - 1)]
        lb = np.concatenate([np.full(8, -np.inf), np.zeros(4), [u]])
        ub = np.concatenate([np.full(8, np.inf), np.full(4, np.inf), [u]])
        return lb, ub

    def initialpoint(self, t):
        x = self.observed[min(t + 1, self.T)]
        xdot = (self.observed[min(t + 1, self.T)] - self.observed[min(t, self.T - 1)]) / np.diff(self.times)[
            min(t, self.T - 1)]
        # the static LCP of the observed state with the guessed stiffnesses (F diagonal): λ = k·max(0, −(Ex+c))
        sys = lcs_matrices(*self.guess)
        free_gap = sys.E @ x + sys.c
        lam = np.maximum(0.0, -free_gap) / np.diag(sys.F)
        return x, xdot, np.concatenate([lam, np.maximum(0.0, free_gap)]), np.array([self.u[min(t, self.T - 1)]])

    def initialcondition(self):
        return self.observed[0].copy()

    def bounds_params(self):
        lo, hi = (np.asarray(b, dtype=float) for b in PARAM_BOUNDS)
        if self.compliance:
            return np.array([lo[0], 1 / hi[1], 1 / hi[2]]), np.array([hi[0], 1 / lo[1], 1 / lo[2]])
        return lo, hi

    def initialpoint_params(self):
        return self.internal(self.guess)

    def get_complementarity_info(self):
        return np.array([0, 1]), np.array([0, 0]), np.array([2, 3]), np.array([0, 0])

    def observation(self, t: float) -> np.ndarray:
        """The observed states at the float time ``t`` (linear interpolation between samples; exact at the times).

        A look-up by time needs a number: with a symbolic ``t`` ``float`` raises, and pyrobocop then traces every
        collocation point with its float time."""
        t = float(t)
        return np.array([np.interp(t, self.times, self.observed[:, i]) for i in range(4)])

    def objective(self, t, x, xdot, y, u, params):
        obs = self.observation(t)
        return sum(self.weights[i] * (x[i] - obs[i]) ** 2 for i in range(4))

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

    # -- results
    def nrmse(self, solution) -> np.ndarray:
        """Per-state nRMSE (RMSE over t_1..t_T / range of the observed state) of a solution's boundary states."""
        err = np.asarray(solution.x)[1:] - self.observed[1:]
        return np.sqrt((err**2).mean(axis=0)) / (self.observed.max(axis=0) - self.observed.min(axis=0))

    def complementarity_names(self):
        return ["wall 1 (tip at +0.1 m): force ⊥ gap", "wall 2 (tip at −0.1 m): force ⊥ gap"]


def relative_error(estimate: Sequence[float], truth: Sequence[float]) -> np.ndarray:
    """|p̂ − p| / p per parameter."""
    estimate, truth = np.asarray(estimate, dtype=float), np.asarray(truth, dtype=float)
    return np.abs(estimate - truth) / np.abs(truth)


def make_problem(T: int = 200, *, horizon: float = HORIZON, params: Sequence[float] = NOMINAL,
                 noise_std: float = 0.0, seed: int = 0, compliance: bool = True,
                 guess: Sequence[float] = (0.125, 12.5, 12.5)) -> CartPoleSoftWallsEstimation:
    """Simulate the experiment with the true ``params`` and return the estimation problem for its data."""
    traj = simulate(params, T=T, horizon=horizon)
    observed = observe(traj, noise_std, seed)
    return CartPoleSoftWallsEstimation(traj.times, observed, traj.u, guess=guess, compliance=compliance,
                                       truth=params, noise_std=noise_std, trajectory=traj)


#: tol 1e-8 (the project default is 1e-6): the noise-free estimate is then exact to ~1e-5 relative
IPOPT_OPTIONS = MappingProxyType({"tol": 1e-8})


def estimate(problem: CartPoleSoftWallsEstimation, scheme=None, *, verbose: bool = False,
             ipopt_options: dict | None = None, initial_guess=None, complementarity=None):
    """Solve ``problem`` and put the estimate, the truth (when known), the relative errors and the fit into
    ``Solution.report``."""
    from .._solve import solve

    sol = solve(problem, scheme, verbose=verbose, ipopt_options={**IPOPT_OPTIONS, **(ipopt_options or {})},
                initial_guess=initial_guess, complementarity=complementarity)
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
    report.update({k: v for k, v in sol.report.items()})
    return replace(sol, report=report)


def run_estimation(T: int = 200, *, horizon: float = HORIZON, noise_std: float = 0.0, seed: int = 0,
                   compliance: bool = True, scheme=None, verbose: bool = False):
    """The registry's ``run``: simulate the nominal experiment, estimate (m_p, k1, k2), report against the truth."""
    problem = make_problem(T, horizon=horizon, noise_std=noise_std, seed=seed, compliance=compliance)
    return estimate(problem, scheme, verbose=verbose)


# ---- the Monte Carlo study ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class EstimationRecord:
    """One estimate: parameter set index, noise std, realisation index (−1 = the noise-free solve), the truth and the
    estimate (m_p, k1, k2), |p̂ − p|/p, solver outcome, IPOPT iterations and wall time of ``solve`` [s]."""

    set_index: int
    noise_std: float
    realisation: int
    truth: tuple[float, float, float]
    estimate: tuple[float, float, float]
    rel_error: tuple[float, float, float]
    success: bool
    status: str
    iterations: int
    wall_s: float
    objective: float


@dataclass(frozen=True, eq=False)
class EstimationStudy:
    """The outcome of ``estimation_study``: the true parameter sets (n_sets, 3), the noise levels, and one record
    per (set, noise level, realisation) in ``records`` (plus each set's noise-free solve in ``noise_free``)."""

    params: np.ndarray
    noise_levels: tuple[float, ...]
    n_realisations: int
    records: tuple[EstimationRecord, ...]
    noise_free: tuple[EstimationRecord, ...]
    wall_s: float
    workers: int
    settings: dict = field(default_factory=dict)

    def errors(self, set_index: int, noise_std: float) -> np.ndarray:
        """(N, 3) relative errors of the successful estimates of one set at one noise level."""
        rows = [r.rel_error for r in self.records
                if r.set_index == set_index and r.noise_std == noise_std and r.success]
        return np.array(rows, dtype=float).reshape(-1, 3)

    def solved(self, set_index: int, noise_std: float) -> tuple[int, int]:
        rows = [r for r in self.records if r.set_index == set_index and r.noise_std == noise_std]
        return sum(r.success for r in rows), len(rows)

    def figure(self, title: str | None = None):
        """Box plots of the relative errors per parameter, set and noise level (``viz.estimation.plot_study``)."""
        from ..viz.estimation import plot_study

        errors = {(i, s): self.errors(i, s) for i in range(len(self.params)) for s in self.noise_levels}
        labels = [f"set {i + 1}\n({p[0]:.3g}, {p[1]:.3g}, {p[2]:.3g})" for i, p in enumerate(self.params)]
        return plot_study(errors, self.noise_levels, len(self.params), ("m_p", "k1", "k2"), title=title,
                          set_labels=labels)

    def signed_errors(self, noise_std: float) -> np.ndarray:
        """(n, 3) signed relative errors (p̂ − p)/p of the successful estimates at one noise level, all sets."""
        rows = [(np.array(r.estimate) - np.array(r.truth)) / np.array(r.truth) for r in self.records
                if r.noise_std == noise_std and r.success]
        return np.array(rows, dtype=float).reshape(-1, 3)

    def table(self) -> str:
        """Markdown: per set and noise level the median and max relative error of each parameter [%], solved count,
        median iterations and wall time."""
        head = ("| set | m_p, k1, k2 (true) | noise std | solved | median rel. error m_p / k1 / k2 [%] "
                "| max rel. error m_p / k1 / k2 [%] | median iter | median wall [s] |")
        lines = [head, "|" + "---|" * 8]
        for i, p in enumerate(self.params):
            for s in self.noise_levels:
                e = 100 * self.errors(i, s)
                rows = [r for r in self.records if r.set_index == i and r.noise_std == s]
                ok, n = self.solved(i, s)
                med = " / ".join(f"{v:.3g}" for v in np.median(e, axis=0)) if e.size else "-"
                mx = " / ".join(f"{v:.3g}" for v in e.max(axis=0)) if e.size else "-"
                it = np.median([r.iterations for r in rows])
                wall = np.median([r.wall_s for r in rows])
                lines.append(f"| {i + 1} | {p[0]:.4f}, {p[1]:.3f}, {p[2]:.3f} | {s:g} | {ok}/{n} | {med} | {mx} "
                             f"| {it:.0f} | {wall:.2f} |")
        return "\n".join(lines)


def sample_parameter_sets(n_sets: int = 4, seed: int = 0,
                          ranges: Sequence[tuple[float, float]] = SAMPLING_RANGES) -> np.ndarray:
    """(n_sets, 3) parameter sets (m_p, k1, k2), each entry uniform in its range, independently."""
    rng = np.random.default_rng(seed)
    lo, hi = np.array(ranges, dtype=float).T
    return lo + (hi - lo) * rng.random((int(n_sets), 3))


def _record(set_index, noise_std, realisation, truth, problem, sol, wall) -> EstimationRecord:
    p_hat = problem.physical(sol.p)
    return EstimationRecord(set_index, float(noise_std), realisation, tuple(map(float, truth)),
                            tuple(map(float, p_hat)), tuple(map(float, relative_error(p_hat, truth))),
                            bool(sol.success), sol.status.name, int(sol.iterations), wall, float(sol.objective))


def _study_set(job: dict) -> tuple[EstimationRecord, list[EstimationRecord]]:
    """One parameter set: the noise-free estimate, then every (noise level, realisation), warm-started from it."""
    from .._solve import solve

    i, truth, settings = job["set_index"], job["truth"], job["settings"]
    traj = simulate(truth, T=settings["T"], horizon=settings["horizon"])
    options = {**IPOPT_OPTIONS, **(settings["ipopt_options"] or {})}

    def run(noise_std, realisation, warm):
        # one stream per (seed, set, noise level, realisation): results do not depend on the process layout
        level = settings["noise_levels"].index(noise_std) + 1 if noise_std > 0 else 0
        rng = np.random.default_rng([settings["seed"], i, level, realisation + 1])
        problem = CartPoleSoftWallsEstimation(traj.times, observe(traj, noise_std, rng), traj.u,
                                              guess=settings["guess"], truth=truth)
        start = time.perf_counter()
        sol = solve(problem, settings["scheme"], ipopt_options=options, initial_guess=warm)
        return problem, sol, time.perf_counter() - start

    problem, base, wall = run(0.0, -1, None)
    clean = _record(i, 0.0, -1, truth, problem, base, wall)
    warm = base if (settings["warm_start"] and base.success) else None
    out = []
    for s in settings["noise_levels"]:
        for r in range(settings["n_realisations"]):
            problem, sol, wall = run(s, r, warm)
            out.append(_record(i, s, r, truth, problem, sol, wall))
            log.debug("set %d, noise std %g, realisation %d: %s, %d iterations, errors %s", i, s, r,
                      sol.status.name, sol.iterations, out[-1].rel_error)
    return clean, out


def estimation_study(n_realisations: int = 10, noise_levels: Sequence[float] = NOISE_LEVELS, *,
                     n_sets: int = 4, params: np.ndarray | None = None, seed: int = 0, T: int = 200,
                     horizon: float = HORIZON, guess: Sequence[float] = (0.125, 12.5, 12.5), warm_start: bool = True,
                     workers: int | None = 2, scheme=None, ipopt_options: dict | None = None) -> EstimationStudy:
    """The paper's Monte Carlo: ``n_sets`` parameter sets (m_p, k1, k2) sampled uniformly from ``SAMPLING_RANGES``
    (or the given ``params``, (n_sets, 3)), each simulated once; for every noise std in ``noise_levels``,
    ``n_realisations`` independent Gaussian noise draws on the observed states, each estimated from ``guess``.
    The paper used N = 50; the default is 10.

    ``warm_start``: start every noisy solve from the set's noise-free solution (primal and dual); otherwise from
    the noisy data and ``guess``. ``workers``: processes, one parameter set per task (``1`` = this process).
    Noise draws are seeded by (seed, set, noise level, realisation), so results do not depend on ``workers``.
    """
    start = time.perf_counter()
    if params is None:
        params = sample_parameter_sets(n_sets, seed)
    params = np.asarray(params, dtype=float)
    if params.ndim != 2 or params.shape[1] != 3 or np.any(params <= 0):
        raise ValueError(f"params must be an (n_sets, 3) array of positive (m_p, k1, k2); got shape {params.shape}")
    if int(n_realisations) < 1:
        raise ValueError(f"n_realisations must be >= 1; got {n_realisations!r}")
    noise_levels = tuple(float(s) for s in noise_levels)
    if any(not np.isfinite(s) or s <= 0 for s in noise_levels):
        raise ValueError(f"noise levels must be finite and > 0; got {noise_levels!r}")
    settings = {"T": int(T), "horizon": float(horizon), "guess": tuple(guess), "warm_start": bool(warm_start),
                "scheme": scheme if scheme is not None else Radau(1), "ipopt_options": ipopt_options,
                "noise_levels": noise_levels, "n_realisations": int(n_realisations), "seed": int(seed)}
    jobs = [{"set_index": i, "truth": tuple(map(float, p)), "settings": settings} for i, p in enumerate(params)]
    workers = min(int(workers or os.cpu_count() or 1), len(jobs))
    if workers > 1:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            results = list(pool.map(_study_set, jobs))
    else:
        results = [_study_set(job) for job in jobs]
    clean = tuple(r[0] for r in results)
    records = tuple(rec for r in results for rec in r[1])
    public = {k: v for k, v in settings.items() if k != "scheme"} | {"scheme": repr(settings["scheme"])}
    return EstimationStudy(params, noise_levels, int(n_realisations), records, clean,
                           time.perf_counter() - start, workers, public)


# ---- plots -----------------------------------------------------------------------------------------------------
def plots(solution, problem, out_dir) -> list[Path]:
    """Observed against estimated states, and the wall forces and gaps of the estimate."""
    from ..viz.estimation import plot_fit, save

    return [save(plot_fit(solution, problem.times, problem.observed, STATE_NAMES,
                          title=_fit_title(solution)), Path(out_dir) / "estimation_fit.png")]


def _fit_title(solution) -> str:
    r = solution.report
    est = ", ".join(f"{v:.4g}" for v in r.get("estimate", []))
    true = ", ".join(f"{v:.4g}" for v in r.get("true", []))
    return f"estimate (m_p, k1, k2) = ({est})" + (f"   true ({true})" if true else "")


EXAMPLES = [
    Example(
        name="cartpole_softwalls_estimation",
        description="Cart-pole with soft walls (LCS): estimate pole mass and both wall stiffnesses from noise-free "
                    "simulated data (2 s, implicit Euler).",
        factory=make_problem, scheme=Radau(1), coarse=MappingProxyType({"T": 100}),
        ipopt_options=IPOPT_OPTIONS, run=run_estimation, plots=plots,
        labels=MappingProxyType({"x": STATE_NAMES, "y": ("λ1 [N]", "λ2 [N]", "gap1 [m]", "gap2 [m]"),
                                 "u": ("u [N]",)}),
    ),
    Example(
        name="cartpole_softwalls_estimation_noisy",
        description="Cart-pole with soft walls (LCS): estimate pole mass and wall stiffnesses from data with "
                    "Gaussian noise of std 0.01 on every state.",
        factory=functools.partial(make_problem, noise_std=0.01), scheme=Radau(1),
        coarse=MappingProxyType({"T": 100}), ipopt_options=IPOPT_OPTIONS,
        run=functools.partial(run_estimation, noise_std=0.01), plots=plots,
        labels=MappingProxyType({"x": STATE_NAMES, "y": ("λ1 [N]", "λ2 [N]", "gap1 [m]", "gap2 [m]"),
                                 "u": ("u [N]",)}),
    ),
]
