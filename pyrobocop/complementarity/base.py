"""Complementarity pairs on the transcribed grid, and the interface every reformulation implements."""

from __future__ import annotations

import functools
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..nlp.problem import NLP
from ..nlp.solver import Solver, SolverChoice, SolveResult
from ..protocol.spec import ProblemSpec
from ..transcription.assemble import Transcription

#: Name of the relaxation rows (``relaxation.py``) in violation reports.
BLOCK = "complementarity"

#: ``make_solver(overrides=None, defaults=None, **kwargs) -> Solver``: the solver of a reformulation's NLP, with IPOPT
#: options ``overrides`` merged over the caller's (``solve``'s or ``CompiledProblem``'s, which cache the solvers) and
#: those over ``defaults``. A maker may carry ``backend``, the ``SolverChoice`` it builds with (None or absent:
#: IPOPT; ``solver_choice``).
MakeSolver = Callable[..., Solver]


def solver_choice(make_solver: MakeSolver) -> SolverChoice | None:
    """The ``SolverChoice`` whose solvers ``make_solver`` builds (None: IPOPT)."""
    return getattr(make_solver, "backend", None)


#: What ``Reformulation.run`` returns: every solver run in order (the last is the answer) and the iteration history.
Run = tuple[list[SolveResult], Mapping[str, np.ndarray]]


class Reformulation(ABC):
    """A complementarity reformulation: how the pairs ``0 <= g1 ⊥ g2 >= 0`` enter the NLP and how it is solved.

    Contract (``PerPair``, ``PerElement``, ``Penalty`` and ``Homotopy`` fill it in; ``solve(complementarity=...)``
    takes any object with these two methods):

    * ``build(tr) -> NLP``: the NLP of the transcription ``tr`` with the reformulation's rows (``build_nlp(tr,
      blocks=..., objective=..., q=..., q_value=...)``); its own NLP parameters come first in ``q`` (for instance
      delta), so a multi-solve strategy changes them without rebuilding.
    * ``run(nlp, make_solver, z0=None, lam_z0=None, lam_g0=None, tol=1e-6) -> (results, history)``: solve ``nlp``
      (the one ``build`` returned) with solvers from ``make_solver`` (a ``MakeSolver``), starting at ``z0`` and the
      multipliers when given; ``results`` lists every run (the last is the answer, a failed one included),
      ``history`` maps column names to per-iteration arrays (``Solution.stats.history``). ``tol`` is ``solve``'s
      ``complementarity_tol``, which a multi-solve strategy may stop at.

    Instances are frozen option objects: equal options give equal (and hashable) reformulations.
    """

    @abstractmethod
    def build(self, tr: Transcription) -> NLP:
        """The NLP of ``tr`` with this reformulation's rows and objective terms."""

    @abstractmethod
    def run(self, nlp: NLP, make_solver: MakeSolver, z0: np.ndarray | None = None, lam_z0: np.ndarray | None = None,
            lam_g0: np.ndarray | None = None, tol: float = 1e-6) -> Run:
        """Solve ``nlp``; see the class docstring."""


@dataclass(frozen=True, eq=False)
class PairGaps:
    """Gaps ``g1, g2`` (each SX (n_cc, K*T), columns point fastest then element) that must satisfy
    ``g1 >= 0, g2 >= 0, g1 * g2 = 0``. Non-negativity already follows from the variable bounds."""

    g1: ca.SX
    g2: ca.SX
    K: int
    T: int


def _gap_data(spec: ProblemSpec, var: np.ndarray, bnd: np.ndarray, K: int) -> tuple[np.ndarray, np.ndarray]:
    """Sign (+1 lower, -1 upper) and bound value for each pair and point: gap = sign * (y - bound)."""
    return _gap_data_cached(spec, tuple(int(v) for v in var), tuple(int(b) for b in bnd), K)


@functools.lru_cache(maxsize=64)  # a compiled problem's every re-solve computes its residual with the same data
def _gap_data_cached(spec: ProblemSpec, var: tuple[int, ...], bnd: tuple[int, ...], K: int):
    var, bnd = np.asarray(var, dtype=int), np.asarray(bnd, dtype=int)
    cols = 2 * spec.n_d + var
    lower = np.repeat(spec.lb[: spec.T, cols].T, K, axis=1)  # (n_cc, K*T)
    upper = np.repeat(spec.ub[: spec.T, cols].T, K, axis=1)
    sign, bound = np.where(bnd == 0, 1.0, -1.0)[:, None], np.where(bnd[:, None] == 0, lower, upper)
    sign.setflags(write=False)
    bound.setflags(write=False)
    return sign, bound


def pair_gaps(tr: Transcription) -> PairGaps:
    """The symbolic gaps of every pair at every collocation point."""
    spec, K, T = tr.spec, tr.scheme.degree, tr.spec.T
    pairs = spec.pairs
    Y = ca.reshape(tr.variables.Y, spec.n_a, K * T)  # columns: point fastest, then element
    out = []
    for var, bnd in ((pairs.var1, pairs.bnd1), (pairs.var2, pairs.bnd2)):
        sign, bound = _gap_data(spec, var, bnd, K)
        out.append(ca.DM(sign) * (Y[var.tolist(), :] - ca.DM(bound)) if sign.size else ca.SX(0, K * T))
    return PairGaps(g1=out[0], g2=out[1], K=K, T=T)


def gap_values(spec: ProblemSpec, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Numeric gaps g1, g2 (T, K, n_cc) of a trajectory ``y`` (T, K, n_a)."""
    T, K = y.shape[:2]
    Y = y.reshape(T * K, spec.n_a).T
    out = []
    for var, bnd in ((spec.pairs.var1, spec.pairs.bnd1), (spec.pairs.var2, spec.pairs.bnd2)):
        sign, bound = _gap_data(spec, var, bnd, K)
        out.append((sign * (Y[var] - bound)).T.reshape(T, K, -1))
    return out[0], out[1]


def products(spec: ProblemSpec, y: np.ndarray) -> np.ndarray:
    """Numeric products g1*g2 (T, K, n_cc) of a trajectory ``y`` (T, K, n_a)."""
    if spec.pairs is None:
        return np.zeros(y.shape[:2] + (0,))
    T, K = y.shape[:2]
    Y = y.reshape(T * K, spec.n_a).T
    gaps = []
    for var, bnd in ((spec.pairs.var1, spec.pairs.bnd1), (spec.pairs.var2, spec.pairs.bnd2)):
        sign, bound = _gap_data(spec, var, bnd, K)
        gaps.append(sign * (Y[var] - bound))
    return (gaps[0] * gaps[1]).T.reshape(T, K, -1)


class OneRunHistory(Mapping):
    """The iteration history of a reformulation that solves once: the run's own columns and ``name`` held at
    ``value``, built when first read (a controller's re-solve seldom reads it)."""

    def __init__(self, result: SolveResult, name: str, value: float) -> None:
        self._result, self._name, self._value = result, name, float(value)

    @functools.cached_property
    def _columns(self) -> dict[str, np.ndarray]:
        history = dict(self._result.history)
        n = len(next(iter(history.values()))) if history else self._result.iterations + 1
        history[self._name] = np.full(n, self._value)
        return history

    def __getitem__(self, key: str) -> np.ndarray:
        return self._columns[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._columns)

    def __len__(self) -> int:
        return len(self._columns)


class GapIndex:
    """The pairs' gaps read straight from the NLP's decision vector: ``residual(z)`` equals
    ``residual(spec, layout.unpack(z).y)`` (the same operations on the same numbers) without unpacking z.

    ``y_index`` (T, K, n_a): the position in z of every algebraic variable at every point; ``n_z``: the length of z.
    Not for concurrent use from several threads (as the compiled problem that holds it)."""

    def __init__(self, spec: ProblemSpec, y_index: np.ndarray, n_z: int) -> None:
        T, K = y_index.shape[:2]
        Y = y_index.reshape(T * K, spec.n_a).T
        pairs = spec.pairs
        gaps = [(Y[var], *_gap_data(spec, var, bnd, K))
                for var, bnd in ((pairs.var1, pairs.bnd1), (pairs.var2, pairs.bnd2))]
        z = ca.SX.sym("z", n_z)
        first, second = (sign * (z[index.tolist()] - bound) for index, sign, bound in
                         ((np.broadcast_to(a, g[0].shape).ravel() for a in g) for g in gaps))
        product = first * second
        # the sum is NaN when a product is: fmax ignores NaN, so ``residual`` reads it to propagate NaN as numpy does
        outputs = [ca.fmax(ca.mmax(product), 0.0), ca.sum1(product)]
        # one CasADi call on buffers: after an IPOPT run a handful of numpy operations costs ~50 µs (cold caches)
        self._buffer, self._run = ca.Function("residual", [z], outputs).buffer()
        self._out = np.zeros(2)
        for i in range(2):
            self._buffer.set_res(i, memoryview(self._out[i:i + 1]))
        self._empty, self._n_z = product.numel() == 0, n_z

    def residual(self, z: np.ndarray) -> float:
        """Largest product of the two gaps over pairs and points (0.0 without any; NaN when a gap is NaN)."""
        if self._empty:
            return 0.0
        z = np.ascontiguousarray(z, dtype=float)  # CasADi reads the raw memory: float64, contiguous, n_z long
        if z.shape != (self._n_z,):
            raise ValueError(f"GapIndex.residual: z has shape {z.shape}; expected ({self._n_z},)")
        self._buffer.set_arg(0, memoryview(z))
        self._run()
        largest, total = self._out.tolist()
        return total if total != total else largest



def residual(spec: ProblemSpec, y: np.ndarray) -> float:
    """Largest product of the two gaps over pairs and points; 0.0 without pairs."""
    prod = products(spec, y)
    return float(max(prod.max(), 0.0)) if prod.size else 0.0


def relaxation_excess(nlp: NLP, z: np.ndarray, q: np.ndarray) -> float:
    """Largest violation of the relaxation rows (block ``BLOCK``) of ``nlp`` at ``z`` with the NLP parameters ``q``
    (delta first, then the runtime values); 0.0 when satisfied. The barrier link's polish test reads it."""
    g = np.asarray(nlp.functions()(z, q)[1], dtype=float).ravel()
    start = 0
    worst = 0.0
    for block in nlp.blocks:
        if block.name == BLOCK:
            worst = max(worst, float(np.max(g[start: start + len(block)] - block.ub, initial=0.0)))
        start += len(block)
    return worst
