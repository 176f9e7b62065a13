"""How the misfit between modelled and measured outputs is measured (the estimation problem's objective).

Both are integrals of a weighted sum of squared output residuals r_i(t) = h_i(x(t)) − y_i(t), with y linear between
samples, over the span the samples cover (first to last sample time; the "horizon" below): where there are no data
the integrand is 0, never a held value. The transcription's quadrature evaluates them at the collocation points.
With Radau(1) on a grid whose element ends are the sample times, the integral is exactly h · Σ_k Σ_i w_i r_ik².
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import ProblemDefinitionError


@dataclass(frozen=True)
class NormalisedRMSE:
    """The paper's misfit: Σ_i nRMSE_i², nRMSE_i = RMSE_i / (max − min of measured output i); the integrand is
    Σ_i r_i² / (range_i² · horizon)."""

    def output_weights(self, values: np.ndarray, horizon: float, names: Sequence[str]) -> np.ndarray:
        """The weight of each output in the integrand."""
        spread = values.max(axis=0) - values.min(axis=0)
        if np.any(spread <= 0):
            flat = [names[i] for i in np.flatnonzero(spread <= 0)]
            raise ProblemDefinitionError(
                f"NormalisedRMSE: measured outputs {flat} are constant: the normalisation (range per output) needs "
                "a varying signal; use WeightedLeastSquares")
        return 1.0 / (spread**2 * horizon)


@dataclass(frozen=True)
class WeightedLeastSquares:
    """Σ_i w_i ∫ r_i² dt with the given positive weights (one per output; typically 1/σ_i² for noise std σ_i);
    ``weights=None`` weighs every output 1."""

    weights: Sequence[float] | None = None

    def output_weights(self, values: np.ndarray, horizon: float, names: Sequence[str]) -> np.ndarray:
        """The weight of each output in the integrand."""
        n = values.shape[1]
        if self.weights is None:
            return np.ones(n)
        w = np.asarray(self.weights, dtype=float).ravel()
        if w.size != n or not np.all(np.isfinite(w)) or np.any(w <= 0):
            raise ProblemDefinitionError(f"WeightedLeastSquares: expected {n} finite positive weights (one per "
                                         f"output); got {list(w)}")
        return w
