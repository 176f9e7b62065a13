"""Rows of the boundary conditions ``lb <= g(x(t0), x(tf), p) <= ub`` and of the point constraints and bounds."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import ProblemDefinitionError
from ..protocol import trace
from ..protocol.extensions import PointBounds, bound_pair
from ..protocol.spec import ProblemSpec
from .blocks import RowBlock
from .layout import ElementVariables
from .points import PointValues


@dataclass(frozen=True, eq=False)
class GlobalRows(RowBlock):
    """Rows that belong to no element (boundary conditions) or to one chosen point; labelled by ``where``."""

    where: tuple[str, ...] = ()

    def label(self, i: int) -> str:
        return f"{self.name} {self.row_name(int(self.index[i]))}" + (f" @ {self.where[i]}" if self.where[i] else "")


def global_rows(name: str, expr: ca.SX, lb: np.ndarray, ub: np.ndarray, where: list[str],
                row_name: Callable[[int], str], element: int = 0, point: int = 0) -> GlobalRows:
    n = expr.shape[0]
    return GlobalRows(name, expr, np.asarray(lb, float), np.asarray(ub, float), np.full(n, element),
                      np.full(n, point), np.arange(n), row_name, tuple(where))


def matched_bounds(values: ca.SX, lb: np.ndarray, ub: np.ndarray, method: str, bounds_method: str
             ) -> tuple[np.ndarray, np.ndarray]:
    n = values.shape[0]
    if lb.size == 1 and n != 1:
        lb, ub = np.full(n, lb[0]), np.full(n, ub[0])
    if lb.size != n:
        raise ProblemDefinitionError(
            f"{method} returned {n} values but {bounds_method} gives {lb.size} bounds; expected one bound per value")
    return lb, ub


def boundary_rows(spec: ProblemSpec, v: ElementVariables) -> list[RowBlock]:
    ext = spec.extensions
    if ext.boundary is None:
        return []
    method = "boundary_constraints(x0, xf, params)"
    g = trace.values(ext.boundary, method, trace.object_array(v.B[:, 0]), trace.object_array(v.B[:, spec.T]),
                     trace.object_array(v.p))
    lb, ub = matched_bounds(g, *ext.boundary_bounds, method, "bounds_boundary_constraints()")
    return [global_rows("boundary_constraints", g, lb, ub, [""] * len(lb), lambda i: f"row {i}")]


def point_constraint_rows(spec: ProblemSpec, pts: PointValues) -> list[RowBlock]:
    blocks: list[RowBlock] = []
    K = pts.times.shape[1]
    for i, item in enumerate(spec.extensions.points):
        label = item.name or f"entry {i}"
        method = f"get_point_constraints()[{i}] ({label})"
        if item.time is not None:
            t, k = pts.nearest(float(item.time))
        else:
            t, k = int(item.element), int(item.point) - 1
            if not (0 <= t < spec.T and 0 <= k < K):
                raise ProblemDefinitionError(
                    f"{method}: element {item.element}, point {item.point} does not exist; expected element "
                    f"0..{spec.T - 1} and point 1..{K}")
        x, xdot, y, u = pts.at(t, k)
        where = f"element {t}, point {k + 1} (t = {pts.times[t, k]:.6g})"
        if isinstance(item, PointBounds):
            lb, ub = bound_pair((item.lb, item.ub), method, spec.n_w)
            w = ca.vertcat(x, xdot, y, u)
            keep = np.flatnonzero(np.isfinite(lb) | np.isfinite(ub))
            names = [spec.label(key, j) for key in ("x", "xdot", "y", "u") for j in range(spec.part(key).stop
                                                                                       - spec.part(key).start)]
            block = global_rows(f"point bounds {label}", w[keep.tolist()] if keep.size else ca.SX(0, 1),
                                lb[keep], ub[keep], [where] * keep.size, lambda j, n=[names[j] for j in keep]: n[j],
                                element=t, point=k + 1)
        else:
            args = [trace.object_array(a) for a in (x, xdot, y, u, pts.p)]
            h = trace.values(item.function, method, *args)
            lb, ub = matched_bounds(h, *bound_pair((item.lb, item.ub), method, None), method, "its lb/ub")
            block = global_rows(f"point constraint {label}", h, lb, ub, [where] * len(lb), lambda j: f"row {j}",
                                element=t, point=k + 1)
        blocks.append(block)
    return blocks
