"""Complementarity pairs on the transcribed grid, and the interface every reformulation implements."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np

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


def residual(spec: ProblemSpec, y: np.ndarray) -> float:
    """Largest product of the two gaps over pairs and points; 0.0 without pairs."""
    prod = products(spec, y)
    return float(max(prod.max(), 0.0)) if prod.size else 0.0
