"""The cart-pole with soft walls as a linear complementarity system, and the simulator that makes its data.

``ẋ = A x + B u + D λ,  0 ≤ λ ⊥ E x + F λ + c ≥ 0`` (Aydinoglu, Preciado, Posa, linearised about upright;
docs/examples/estimation.md), integrated with implicit Euler; the 2x2 LCP of every step is solved exactly by
enumerating its four active sets. The matrices, the input (sum of sines plus a known stabilising feedback) and every
project choice are described in ``cartpole_softwalls`` (the estimation example that uses this model).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

G, M_CART, POLE_LENGTH, WALL_OFFSET = 9.81, 1.0, 0.5, 0.1  #: g [m/s²], m_c [kg], l [m], c_i [m]
NOMINAL = (0.1, 10.0, 10.0)  #: (m_p [kg], k1 [N/m], k2 [N/m])
PARAM_NAMES = ("m_p [kg]", "k1 [N/m]", "k2 [N/m]")
STATE_NAMES = ("x_cart [m]", "θ [rad]", "ẋ_cart [m/s]", "θ̇ [rad/s]")
AMPLITUDES = (2.0, 1.0, 0.5)  #: [N]
FREQUENCIES = (0.5, 1.3, 2.7)  #: [Hz]
#: LQR gains of the nominal contact-free system, Q = diag(10, 1, 1, 1), R = 1; u = u_ff − K x
FEEDBACK_GAINS = (-3.16, 36.8, -4.22, 8.15)
HORIZON = 2.0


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


class ImplicitEulerLCS:
    """Implicit Euler steps of ``sys`` with step ``dt``: ``x⁺ = x + dt (A x⁺ + B u + D λ)``,
    ``0 ≤ λ ⊥ E x⁺ + F λ + c ≥ 0``. Eliminating x⁺ = M (x + dt B u + dt D λ), M = (I − dt A)⁻¹, leaves the 2x2
    LCP with Q = F + dt E M D, q = E M (x + dt B u) + c, solved exactly (``solve_lcp``)."""

    def __init__(self, sys: LCS, dt: float) -> None:
        self.sys, self.dt = sys, float(dt)
        self.M = np.linalg.inv(np.eye(4) - dt * sys.A)
        self.Q = sys.F + dt * sys.E @ self.M @ sys.D

    def step(self, x: np.ndarray, u: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(x⁺, λ, gap)`` after one step from ``x`` with the input ``u`` held."""
        sys, dt = self.sys, self.dt
        free = self.M @ (np.asarray(x, dtype=float) + dt * sys.B * float(u))
        lam, _ = solve_lcp(self.Q, sys.E @ free + sys.c)
        x_next = free + dt * self.M @ sys.D @ lam
        return x_next, lam, sys.E @ x_next + sys.F @ lam + sys.c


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
             x0: Sequence[float] = (0.0, 0.0, 0.0, 0.0), excitation: SumOfSines | None = None,
             substeps: int = 1) -> Trajectory:
    """Simulate the LCS with ``params = (m_p, k1, k2)`` for ``T`` steps of ``horizon / T``.

    Step n: ``u_n = u_ff(t_n) − K x_n``, then ``substeps`` ``ImplicitEulerLCS`` steps of ``horizon / (T substeps)``
    with u_n held (each LCP solved exactly). ``substeps = 1`` is the estimator's own discretisation on its grid; many
    substeps approach the continuous-time system (first order in the substep), the data for a scheme other than
    implicit Euler on the same grid. ``lam`` and ``gap`` are those of each step's last substep.
    """
    if len(params) != 3:
        raise ValueError(f"params must be (m_p, k1, k2); got {params!r}")
    T, substeps = int(T), int(substeps)
    if T < 1 or substeps < 1 or not np.isfinite(horizon) or horizon <= 0:
        raise ValueError(f"need T >= 1 steps, substeps >= 1 and a horizon > 0; got T = {T}, substeps = {substeps}, "
                         f"horizon = {horizon!r}")
    excitation = SumOfSines() if excitation is None else excitation
    sys = lcs_matrices(*(float(v) for v in params))
    dt = horizon / T
    times = dt * np.arange(T + 1)
    stepper = ImplicitEulerLCS(sys, dt / substeps)
    K = np.asarray(excitation.feedback, dtype=float)
    u_ff = excitation.feedforward(times[:-1])
    x = np.zeros((T + 1, 4))
    x[0] = np.asarray(x0, dtype=float)
    u, lam, gap = np.zeros(T), np.zeros((T, 2)), np.zeros((T, 2))
    for n in range(T):
        u[n] = u_ff[n] - K @ x[n]
        state = x[n]
        for _ in range(substeps):
            state, lam[n], gap[n] = stepper.step(state, u[n])
        x[n + 1] = state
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
