"""The frozen, fully declared description of a user problem. Nothing downstream touches the user object's
optional methods again; only ``constraint``, ``objective`` and ``objective_mayer`` are traced later."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .extensions import Extensions
from .naming import Naming


@dataclass(frozen=True, eq=False)
class PairSpec:
    """Complementarity pairs ``g1_i ⊥ g2_i`` with ``g = y[var] - lb`` (bound flag 0) or ``ub - y[var]`` (flag 1).

    Indices are into the algebraic vector y; every array has shape (n_cc,).
    """

    var1: np.ndarray
    bnd1: np.ndarray
    var2: np.ndarray
    bnd2: np.ndarray
    names: tuple[str, ...] = ()  # the names of y (get_variable_names), when the class gives them

    def __len__(self) -> int:
        return len(self.var1)

    def name(self, v: int) -> str:
        """The name of y[v] in reports: the class's name for it, else ``y<v>``."""
        named = self.names and self.names[v] != f"y[{v}]"
        return self.names[v] if named else f"y{v}"

    def label(self, i: int) -> str:
        """``pair i (y1 ⊥ y2)`` (or with the variables' names, ``pair 0 (λ_L ⊥ gap_L)``), the name in reports."""
        return f"pair {i} ({self.name(self.var1[i])} ⊥ {self.name(self.var2[i])})"


@dataclass(frozen=True, eq=False)
class ProblemSpec:
    """Sizes, grid, bounds and guesses of a problem, read once from the user object.

    Per-element arrays have T+1 rows (``bounds(t)`` and ``initialpoint(t)`` for t = 0..T) and columns in the
    protocol order [x (n_d), xdot (n_d), y (n_a), u (n_u)]. Free bounds are ``±inf``.
    """

    user: Any
    name: str
    n_d: int
    n_a: int
    n_u: int
    n_p: int
    n_cc: int
    T: int
    times: np.ndarray
    lb: np.ndarray
    ub: np.ndarray
    guess: np.ndarray
    x_init: np.ndarray
    lb_final: np.ndarray
    ub_final: np.ndarray
    lb_params: np.ndarray
    ub_params: np.ndarray
    guess_params: np.ndarray
    pairs: PairSpec | None
    has_mayer: bool
    naming: Naming  # names, units, physical time (protocol/naming.py)
    extensions: Extensions  # the optional methods beyond the paper's (protocol/extensions.py)

    @property
    def n_w(self) -> int:
        """Length of one point's [x, xdot, y, u] vector."""
        return 2 * self.n_d + self.n_a + self.n_u

    @property
    def n_rows(self) -> int:
        """Rows of ``constraint`` per point: n_d + n_a - n_cc."""
        return self.n_d + self.n_a - self.n_cc

    def label(self, key: str, i: int) -> str:
        """The name of variable i of ``key`` (``x``, ``xdot``, ``y``, ``u``, ``p``), e.g. ``θ`` or ``x[0]``."""
        if key == "xdot":
            return self.naming.rate_name(i)
        return self.naming.names[key][i]

    def part(self, name: str) -> slice:
        """Columns of the per-point vector holding ``x``, ``xdot``, ``y`` or ``u``."""
        n_d, n_a = self.n_d, self.n_a
        return {
            "x": slice(0, n_d),
            "xdot": slice(n_d, 2 * n_d),
            "y": slice(2 * n_d, 2 * n_d + n_a),
            "u": slice(2 * n_d + n_a, self.n_w),
        }[name]
