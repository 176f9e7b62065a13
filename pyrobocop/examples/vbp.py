"""Quadratic optimal control of linear complementarity systems: the examples of Vieira, Brogliato and Prieur,
"Quadratic Optimal Control of Linear Complementarity Systems: first order necessary conditions and numerical
analysis" (hal-01690400), as bundled by the original PyRoboCOP (docs/examples/lcs.md; example 5 is not shipped there and
is not defined here).

Every example: ``ẋ = A x + B u + D v``, ``w = C x + E v + F u``, ``0 ≤ v ⊥ w ≥ 0``; x and u free, y = (v, w);
minimise ``∫ ‖x‖² + ‖u‖² dt`` (example 3: ``x1² + x2² + 25 u1² + 25 u2²``; example 7: ``‖x‖² + α v² + u²``,
α = 0) on t ∈ [0, t_f], t_f = 1 and T = 1000 elements (example 7: t_f = 10, T = 10,000). Radau-1, guess zeros.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from ..transcription.schemes import Radau
from .labels import Labelled
from .registry import Example


@dataclass(frozen=True)
class LCSData:
    """Matrices of ``ẋ = A x + B u + D v``, ``w = C x + E v + F u``, the start state, horizon and cost weights."""

    A: tuple
    B: tuple
    D: tuple
    C: tuple
    E: tuple
    F: tuple
    x0: tuple
    tf: float = 1.0
    T: int = 1000
    wx: tuple | None = None  # state weights (default ones)
    wu: tuple | None = None  # control weights (default ones)
    wv: float = 0.0  # weight of v (example 7's α)


DATA = {
    1: LCSData(A=((3.0,),), B=((3.0,),), D=((-0.5,),), C=((0.0,),), E=((1.0,),), F=((-2.0,),), x0=(1.0,)),
    2: LCSData(A=((0.0, 1.0), (0.0, 0.0)), B=((0.0,), (1.0,)), D=((-1.0,), (1.0,)), C=((-1.0, 1.0),),
               E=((0.0,),), F=((1.0,),), x0=(-0.5, 1.0)),
    3: LCSData(A=((1.0, 2.0), (2.0, 1.0)), B=((1.0, 3.0), (2.0, 1.0)), D=((-1.0, 1.0), (-1.0, 1.0)),
               C=((3.0, -1.0), (-2.0, 0.0)), E=((1.0, 0.0), (0.0, 1.0)), F=((1.0, -1.0), (-1.0, 2.0)),
               x0=(-0.5, 1.0), wu=(25.0, 25.0)),
    4: LCSData(A=((5.0, -6.0), (3.0, 9.0)), B=((0.0,), (-4.0,)), D=((4.0,), (5.0,)), C=((1.0, 5.0),),
               E=((1.0,),), F=((6.0,),), x0=(-0.5, -1.0)),
    6: LCSData(A=((1.0, -3.0), (-8.0, 10.0)), B=((4.0,), (8.0,)), D=((-3.0,), (-1.0,)), C=((1.0, -3.0),),
               E=((5.0,),), F=((3.0,),), x0=(-0.5, -1.0)),
    7: LCSData(A=((0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (0.0, 0.0, 0.0)), B=((0.0,), (0.0,), (1.0,)),
               D=((0.0,), (0.0,), (1.0,)), C=((1.0, 0.0, 0.0),), E=((0.0,),), F=((1.0,),), x0=(-2.0, 1.0, -1.0),
               tf=10.0, T=10000, wv=0.0),
}


class VBPExample(Labelled):
    """Vieira-Brogliato-Prieur LCS example ``number`` (1, 2, 3, 4, 6 or 7; 5 does not exist in the original).

    Model: ``ẋ = A x + B u + D v``, ``w = C x + E v + F u``, ``0 ≤ v ⊥ w ≥ 0`` (matrices in ``DATA``).
    State x (n_d = 1, 2 or 3), algebraic y = (v, w) (n_a = 2 n_cc), controls u; x, u free, v, w ≥ 0;
    pairs v_i ⊥ w_i against lower bounds; n_p = 0. x(0) from ``DATA``, no final constraint; guess zeros.

    Objectives: minimise ``∫ Σ wx_i x_i² + Σ wu_j u_j² + α Σ v_i² dt`` (unit weights, α = 0, except example 3's
    control weight 25).

    Grid: ``T`` elements of width ``tf/T`` (defaults from ``DATA``: T = 1000, tf = 1; example 7 T = 10,000,
    tf = 10). Radau-1. No model quirks; the original's user-derivative methods are broken (only AD is meaningful).
    """

    def __init__(self, number: int = 2, T: int | None = None) -> None:
        if number not in DATA:
            raise ValueError(f"VBP example {number!r} does not exist; choose one of {sorted(DATA)} "
                             "(example 5 is not defined by the original)")
        self.number = number
        self.data = d = DATA[number]
        self.A, self.B, self.D = (np.array(m, dtype=float) for m in (d.A, d.B, d.D))
        self.C, self.E, self.F = (np.array(m, dtype=float) for m in (d.C, d.E, d.F))
        self.T = d.T if T is None else int(T)
        self.n_d, self.n_u, self.n_cc = self.A.shape[0], self.B.shape[1], self.D.shape[1]
        self.n_a, self.n_p = 2 * self.n_cc, 0
        self.wx = np.ones(self.n_d) if d.wx is None else np.array(d.wx)
        self.wu = np.ones(self.n_u) if d.wu is None else np.array(d.wu)
        self.times = np.linspace(0.0, d.tf, self.T + 1)

    def labels(self):
        """Dimensionless LCS variables: states x_i, multipliers v_i and their complements w_i, controls u_j."""
        return {"x": [f"x{i + 1}" for i in range(self.n_d)],
                "y": [f"v{i + 1}" for i in range(self.n_cc)] + [f"w{i + 1}" for i in range(self.n_cc)],
                "u": [f"u{j + 1}" for j in range(self.n_u)]}

    def get_info(self):
        return self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc, self.T, self.times, 0, 0

    def bounds(self, t):
        n_d, n_a, n_u = self.n_d, self.n_a, self.n_u
        lb = np.concatenate([np.full(2 * n_d, -np.inf), np.zeros(n_a), np.full(n_u, -np.inf)])
        ub = np.full(2 * n_d + n_a + n_u, np.inf)
        return lb, ub

    def initialpoint(self, t):
        return np.zeros(self.n_d), np.zeros(self.n_d), np.zeros(self.n_a), np.zeros(self.n_u)

    def initialcondition(self):
        return np.array(self.data.x0, dtype=float)

    def get_complementarity_info(self):
        m = self.n_cc
        return np.arange(m), np.zeros(m, int), np.arange(m, 2 * m), np.zeros(m, int)

    def objective(self, t, x, xdot, y, u, params):
        v = y[: self.n_cc]
        return np.dot(self.wx, x * x) + np.dot(self.wu, u * u) + self.data.wv * np.dot(v, v)

    def constraint(self, c, t, x, xdot, y, u, params):
        m = self.n_cc
        v, w = y[:m], y[m:]
        dx = self.A @ x + self.B @ u + self.D @ v
        gap = self.C @ x + self.E @ v + self.F @ u
        for i in range(self.n_d):
            c[i] = -xdot[i] + dx[i]
        for i in range(m):
            c[self.n_d + i] = -w[i] + gap[i]

    def complementarity_names(self):
        return [f"v{i + 1} ⊥ w{i + 1}" for i in range(self.n_cc)]


def _factory(number):
    return functools.partial(VBPExample, number)  # a partial keeps the signature (the CLI reads it)



#: No IPOPT options of their own: the rows are linear, so the package's start rule for linear complementarity systems
#: (``pyrobocop/nlp/start.py``) starts IPOPT from its least-squares fit of them (example 6: 44 iterations instead of
#: 74; BENCHMARKS.md §12).
EXAMPLES = [
    Example(
        name=f"vbp{n}",
        description=f"Vieira-Brogliato-Prieur LCS example {n}: quadratic optimal control with v ⊥ w "
                    f"({'T = 10,000, tf = 10' if n == 7 else 'T = 1000, tf = 1'}, Radau-1).",
        factory=_factory(n), scheme=Radau(1), coarse=MappingProxyType({"T": 1000 if n == 7 else 100}),
    )
    for n in sorted(DATA)
]
