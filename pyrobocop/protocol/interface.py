"""The PyRoboCOP class protocol in code: the methods every problem object has (docs/reference/protocol.md).

``ProblemProtocol`` is a ``typing.Protocol`` of the required methods, for annotations and type checkers; it is not
how a problem is read at run time. ``read_problem`` (adapter.py) checks the required methods by name and the
optional ones (``OPTIONAL``) by looking them up, as the original did, so no class needs to name this one.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np

#: A bounds or guess vector as the protocol allows it: an array, a list of numbers, a bare number (length 1).
Vector = np.ndarray | Sequence[float] | float


class ProblemProtocol(Protocol):
    """The required methods. Arguments as pyrobocop passes them: ``t`` an element index (0..T) in ``bounds`` and
    ``initialpoint`` and the float collocation time in ``objective`` and ``constraint``; ``x, xdot, y, u`` 1-D
    object arrays of symbolic scalars; ``params`` ``[]`` or an (n_p, 1) object array; ``c`` the
    (n_d + n_a - n_cc, 1) array ``constraint`` fills in place (a variant that returns the rows is accepted too)."""

    def get_info(self) -> Sequence[Any]:
        """``(n_d, n_a, n_u, n_p, n_cc, T, times, nnz_jac, nnz_hess)``; ``times`` has T + 1 increasing entries."""
        ...

    def bounds(self, t: int) -> tuple[Vector, Vector]:
        """``(lb, ub)`` of length 2 n_d + n_a + n_u in the order [x, xdot, y, u] for element ``t``."""
        ...

    def initialpoint(self, t: int) -> tuple[Vector, Vector, Vector, Vector]:
        """``(x0, xdot0, y0, u0)``: the guess for element ``t``."""
        ...

    def initialcondition(self) -> Vector:
        """x(t0), length n_d."""
        ...

    def objective(self, t: float, x: np.ndarray, xdot: np.ndarray, y: np.ndarray, u: np.ndarray,
                  params: Any) -> Any:
        """The Lagrange integrand at one collocation point: a scalar."""
        ...

    def constraint(self, c: np.ndarray, t: float, x: np.ndarray, xdot: np.ndarray, y: np.ndarray, u: np.ndarray,
                   params: Any) -> Any:
        """Fill ``c`` with the DAE residuals: the n_d differential rows, then the n_a - n_cc algebraic rows."""
        ...
