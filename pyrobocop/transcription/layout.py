"""The decision vector: one owner for packing, unpacking, bounds, guesses and names.

``z = (B_0, e_0, ..., e_{T-1}, p)`` where ``B_t`` is the state at the start of element t and the element block
``e_t = (S_t, Y_t, U_t, B_{t+1})`` holds the stored collocation states ``S_t`` (n_d x K_s, Fortran order), the
algebraic variables ``Y_t`` (n_a x K) and controls ``U_t`` (n_u x K) at the K collocation points, and the state at
the element's end. ``xdot`` is not a variable: it is ``X D / h`` from the collocation polynomial. For Radau and
explicit Euler the last collocation state *is* ``B_{t+1}`` (K_s = K - 1); for Legendre K_s = K and continuity is a
constraint. This removes the original's xdot variables, derivative rows and duplicated start states without
changing the optimum.

With finite elements with switch detection (``fesd.py``) the element block ends with the element's length:
``e_t = (S_t, Y_t, U_t, B_{t+1}, h_t)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import casadi as ca
import numpy as np

from ..errors import ProblemDefinitionError
from ..protocol.spec import ProblemSpec
from .fesd import FESD
from .schemes import Scheme


@dataclass(frozen=True, eq=False)
class ElementVariables:
    """Symbolic or numeric variables of all elements; SX matrices have one column per element."""

    B: object  # (n_d, T+1) states at element boundaries
    S: object  # (n_d*K_s, T)
    Y: object  # (n_a*K, T)
    U: object  # (n_u*K, T)
    p: object  # (n_p,)
    H: Any = None  # (1, T) element lengths (FESD), else None: the nominal grid


@dataclass(frozen=True, eq=False)
class Trajectories:
    """Numeric values of a decision vector with named axes."""

    x: np.ndarray  # (T+1, n_d) at element boundaries
    x_points: np.ndarray  # (T, K, n_d) at collocation points
    y: np.ndarray  # (T, K, n_a)
    u: np.ndarray  # (T, K, n_u)
    p: np.ndarray  # (n_p,)
    h: np.ndarray | None = None  # (T,) element lengths (FESD), else None: the nominal grid


@dataclass(frozen=True, eq=False)
class Layout:
    spec: ProblemSpec
    scheme: Scheme
    fesd: FESD | None = None

    @property
    def K(self) -> int:
        return self.scheme.degree

    @property
    def K_s(self) -> int:
        return self.scheme.n_interior_states

    @cached_property
    def parts(self) -> dict[str, slice]:
        """Rows of an element block holding S, Y, U and the end state B."""
        s = self.spec
        sizes = {"S": s.n_d * self.K_s, "Y": s.n_a * self.K, "U": s.n_u * self.K, "B": s.n_d}
        if self.fesd is not None:
            sizes["H"] = 1
        out, start = {}, 0
        for name, size in sizes.items():
            out[name] = slice(start, start + size)
            start += size
        return out

    @property
    def n_e(self) -> int:
        return next(reversed(self.parts.values())).stop

    @cached_property
    def nominal_h(self) -> np.ndarray:
        """The nominal element lengths (T,) of the problem's grid."""
        return np.diff(np.asarray(self.spec.times, dtype=float))

    @property
    def n(self) -> int:
        s = self.spec
        return s.n_d + s.T * self.n_e + s.n_p

    # ---- symbolic ------------------------------------------------------------------------------------------
    def split(self, z: ca.SX) -> ElementVariables:
        s = self.spec
        E = ca.reshape(z[s.n_d: s.n_d + s.T * self.n_e], self.n_e, s.T)
        B = ca.horzcat(z[: s.n_d], E[self.parts["B"], :])
        return ElementVariables(B=B, S=E[self.parts["S"], :], Y=E[self.parts["Y"], :], U=E[self.parts["U"], :],
                                p=z[self.n - s.n_p:], H=E[self.parts["H"], :] if self.fesd is not None else None)

    # ---- numeric -------------------------------------------------------------------------------------------
    def unpack(self, z: np.ndarray) -> Trajectories:
        s, K = self.spec, self.K
        z = np.asarray(z, dtype=float).reshape(-1)
        E = z[s.n_d: s.n_d + s.T * self.n_e].reshape(s.T, self.n_e)
        x = np.vstack([z[: s.n_d], E[:, self.parts["B"]]])
        S = E[:, self.parts["S"]].reshape(s.T, self.K_s, s.n_d)
        if self.scheme.explicit:  # the DAE sits at the element's start state
            x_points = x[:-1, None, :]
        elif self.scheme.shares_end_state:
            x_points = np.concatenate([S, x[1:, None, :]], axis=1)
        else:
            x_points = S
        return Trajectories(
            x=x, x_points=x_points, y=E[:, self.parts["Y"]].reshape(s.T, K, s.n_a),
            u=E[:, self.parts["U"]].reshape(s.T, K, s.n_u), p=z[self.n - s.n_p:].copy(),
            h=E[:, self.parts["H"].start].copy() if self.fesd is not None else None,
        )

    def pack(self, x: np.ndarray, S: np.ndarray, y: np.ndarray, u: np.ndarray, p: np.ndarray,
             h: np.ndarray | None = None) -> np.ndarray:
        """Inverse of ``unpack``: x (T+1, n_d), S (T, K_s, n_d), y (T, K, n_a), u (T, K, n_u), p (n_p,) and, with
        FESD, the element lengths h (T,) (default: the nominal ones)."""
        s = self.spec
        parts = [S.reshape(s.T, -1), y.reshape(s.T, -1), u.reshape(s.T, -1), x[1:]]
        if self.fesd is not None:
            parts.append(np.reshape(self.nominal_h if h is None else h, (s.T, 1)))
        E = np.hstack(parts)
        return np.concatenate([x[0], E.reshape(-1), np.asarray(p, dtype=float).reshape(-1)])

    def _per_point(self, values: np.ndarray, part: str) -> np.ndarray:
        """Per-element rows ``values`` (T+1, n_w) -> (T, K, n) of one part, repeated over the K points."""
        cols = values[: self.spec.T, self.spec.part(part)]
        return np.repeat(cols[:, None, :], self.K, axis=1)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Variable bounds; the shared Radau end state gets the intersection of the bounds of both copies."""
        s = self.spec
        n_d, T = s.n_d, s.T
        lo, hi = [], []
        for values, final in ((s.lb, s.lb_final), (s.ub, s.ub_final)):
            xb = np.empty((T + 1, n_d))
            ext = s.extensions
            xb[0] = s.x_init if ext.lb_init is None else (ext.lb_init if values is s.lb else ext.ub_init)
            # Radau / explicit: x_{t,0} (t >= 1) is free in the original, tied to x_{t-1,K} by continuity.
            free = -np.inf if values is s.lb else np.inf
            xb[1:T] = free if self.scheme.shares_end_state else values[1:T, :n_d]
            xb[T] = final
            pts = self._per_point(values, "x")
            out = [xb, pts[:, : self.K_s], self._per_point(values, "y"), self._per_point(values, "u")]
            (lo if values is s.lb else hi).append(out)
        (xl, sl, yl, ul), (xu, su, yu, uu) = lo[0], hi[0]
        if self.scheme.shares_end_state:
            # B_{t+1} is also x_{t,K}, which carries bounds(t); without a separate copy the bounds intersect.
            xl[1:] = np.maximum(xl[1:], s.lb[:T, :n_d])
            xu[1:] = np.minimum(xu[1:], s.ub[:T, :n_d])
            bad = np.argwhere(xl > xu)
            if bad.size:
                t, d = bad[0]
                raise ProblemDefinitionError(
                    f"the state x[{d}] at the end of element {t - 1} must lie in bounds({t - 1}) "
                    f"[{s.lb[t - 1, d]}, {s.ub[t - 1, d]}] and in bounds_finaltime() "
                    f"[{s.lb_final[d]}, {s.ub_final[d]}]: no value does"
                )
        lo_h, hi_h = self.fesd.step_bounds if self.fesd is not None else (1.0, 1.0)
        lbz = self.pack(xl, sl, yl, ul, s.lb_params, lo_h * self.nominal_h)
        ubz = self.pack(xu, su, yu, uu, s.ub_params, hi_h * self.nominal_h)
        return lbz, ubz

    def guess(self, rows: np.ndarray | None = None) -> np.ndarray:
        """The starting z from guess rows (T+1, n_w; default the problem's ``initialpoint`` rows)."""
        s = self.spec
        rows = s.guess if rows is None else rows
        xb = np.vstack([s.x_init, rows[: s.T, : s.n_d] if self.scheme.shares_end_state else rows[1:, : s.n_d]])
        pts = self._per_point(rows, "x")[:, : self.K_s]
        return self.pack(xb, pts, self._per_point(rows, "y"), self._per_point(rows, "u"), s.guess_params)

    def label(self, i: int) -> str:
        """Name of entry ``i`` of z in the problem's own terms."""
        s = self.spec
        if i < s.n_d:
            return f"{s.label('x', i)} @ t0 (initialcondition)"
        if i >= self.n - s.n_p:
            return s.label("p", i - (self.n - s.n_p))
        t, r = divmod(i - s.n_d, self.n_e)
        for part, sl in self.parts.items():
            if sl.start <= r < sl.stop:
                j = r - sl.start
                if part == "B":
                    return f"{s.label('x', j)} @ end of element {t}"
                if part == "H":
                    return f"length of element {t} (FESD)"
                n = {"S": s.n_d, "Y": s.n_a, "U": s.n_u}[part]
                k, d = divmod(j, n)
                name = {"S": "x", "Y": "y", "U": "u"}[part]
                return f"{s.label(name, d)} @ element {t}, point {k + 1}"
        raise IndexError(i)
