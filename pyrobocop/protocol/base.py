"""An optional base class with documented defaults for the protocol's optional methods.

Subclassing is never required: any object with the protocol's methods works. The base class deliberately does not
define ``get_objects_info`` (that would switch on collision avoidance for every subclass), ``bounds_finaltime`` or
``objective_mayer`` (their absence is meaningful).
"""

from __future__ import annotations

import numpy as np


class Problem:
    """Defaults: no parameters, no complementarity pairs, zero guess, zero Lagrange term.

    Subclasses must implement ``get_info``, ``bounds``, ``initialcondition`` and ``constraint``.
    Methods receive, as in the original PyRoboCOP: ``t`` an element index in ``bounds``/``initialpoint`` and the
    float collocation time in ``objective``/``constraint``; ``x, xdot, y, u`` 1-D object arrays of symbolic scalars;
    ``params`` ``[]`` or an (n_p, 1) object array; ``c`` an (n_d + n_a - n_cc, 1) array to fill in place.
    """

    def get_info(self):
        raise NotImplementedError("get_info() must return (n_d, n_a, n_u, n_p, n_cc, T, times, 0, 0)")

    def bounds(self, t):
        raise NotImplementedError("bounds(t) must return (lb, ub) of length 2*n_d + n_a + n_u")

    def initialcondition(self):
        raise NotImplementedError("initialcondition() must return x(t0) of length n_d")

    def constraint(self, c, t, x, xdot, y, u, params):
        raise NotImplementedError("constraint(c, t, x, xdot, y, u, params) must fill c with the DAE residuals")

    def _sizes(self):
        n_d, n_a, n_u, n_p = self.get_info()[:4]
        return int(n_d), int(n_a), int(n_u), int(n_p)

    def initialpoint(self, t):
        """Zero guess for every element."""
        n_d, n_a, n_u, _ = self._sizes()
        return np.zeros(n_d), np.zeros(n_d), np.zeros(n_a), np.zeros(n_u)

    def objective(self, t, x, xdot, y, u, params):
        """No Lagrange term."""
        return 0.0

    def bounds_params(self):
        """Free parameters."""
        n_p = self._sizes()[3]
        return np.full(n_p, -np.inf), np.full(n_p, np.inf)

    def initialpoint_params(self):
        """Zero parameter guess."""
        return np.zeros(self._sizes()[3])

    def get_complementarity_info(self):
        """No pairs."""
        empty = np.zeros(0, dtype=int)
        return empty, empty, empty, empty
