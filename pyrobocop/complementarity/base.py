"""Complementarity pairs on the transcribed grid, and the interface every reformulation implements."""

from __future__ import annotations

import functools
from collections.abc import Iterator, Mapping
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..nlp.ipopt import IpoptResult
from ..protocol.spec import ProblemSpec
from ..transcription.assemble import Transcription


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

    def __init__(self, result: IpoptResult, name: str, value: float) -> None:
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

    ``y_index`` (T, K, n_a): the position in z of every algebraic variable at every point."""

    def __init__(self, spec: ProblemSpec, y_index: np.ndarray) -> None:
        T, K = y_index.shape[:2]
        Y = y_index.reshape(T * K, spec.n_a).T
        pairs = spec.pairs
        gaps = [(Y[var], *_gap_data(spec, var, bnd, K))
                for var, bnd in ((pairs.var1, pairs.bnd1), (pairs.var2, pairs.bnd2))]
        # both gaps of every pair and point in one array: index, sign and bound of the first, then of the second
        self._index, sign, bound = (np.concatenate([np.broadcast_to(g[i], g[0].shape) for g in gaps]) for i in range(3))
        self._sign, self._bound, self._n = sign, bound, gaps[0][0].shape[0]

    def residual(self, z: np.ndarray) -> float:
        """Largest product of the two gaps over pairs and points."""
        gap = self._sign * (z[self._index] - self._bound)
        n = self._n
        return max(float((gap[:n] * gap[n:]).max()), 0.0) if gap.size else 0.0


def residual(spec: ProblemSpec, y: np.ndarray) -> float:
    """Largest product of the two gaps over pairs and points; 0.0 without pairs."""
    prod = products(spec, y)
    return float(max(prod.max(), 0.0)) if prod.size else 0.0
