"""The objects a problem declares with ``get_objects_info`` / ``get_object_vertices``, read and traced once.

``get_objects_info() -> (n_objects, object_dynamic, n_vertices)``; ``get_object_vertices(verts, ind, x, xdot, y, u)``
fills the (3, n_vertices[ind]) array ``verts`` in place (column j = vertex j; z = 0 for planar objects). The vertex
code is traced once on CasADi symbols into one ``Function`` per object, used both in the NLP rows and for numeric
evaluation (guesses, diagnostics). Pairs are all ``i < j`` with at least one dynamic member, or those an optional
``get_object_pairs()`` lists (an arm's links touch their neighbours: only link–obstacle pairs are kept apart).

Declared runtime values (``protocol/declared.py``) hold CasADi symbols of one point's data vector ``w`` while the
vertices are traced, so vertices may depend on them (an obstacle centre declared as a runtime parameter): each
vertex function then takes ``w`` as a fifth input, the collision rows pass it the symbols of the point being traced
and numeric evaluations pass the values of a solve (default: the declared defaults).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ..errors import ProblemDefinitionError
from ..protocol import trace
from ..protocol.adapter import has_method
from ..protocol.declared import Declarations, declarations
from .distance import ClosestPoints, polytope_distance


@dataclass(frozen=True, eq=False)
class ObjectPair:
    """Objects ``i < j``; ``label`` names it in reports, e.g. ``slider–obstacle 0``."""

    i: int
    j: int
    label: str


class ObjectSet:
    """Objects of a problem: flags, vertex counts, traced vertex functions and the pairs to keep apart.

    ``declared``: the runtime names the vertices may read (default: none, every attribute is a number)."""

    def __init__(self, user: Any, n_d: int, n_a: int, n_u: int, declared: Declarations | None = None) -> None:
        missing = [m for m in ("get_objects_info", "get_object_vertices") if not has_method(user, m)]
        if missing:
            raise ProblemDefinitionError(
                f"{type(user).__name__} lacks {', '.join(missing)}(): collision avoidance needs both "
                "get_objects_info() and get_object_vertices(verts, ind, x, xdot, y, u)"
            )
        self.n_d, self.n_a, self.n_u = n_d, n_a, n_u
        self.declared = declarations(user, None, None) if declared is None else declared
        #: the data vector ``w`` numeric evaluations use unless given one
        self.default_data = self.declared.defaults()
        self.n_objects, self.dynamic, self.n_vertices = _read_objects_info(user)
        names = getattr(user, "object_names", None)
        if names is None:
            names = [f"object {i}" for i in range(self.n_objects)]
        elif len(names) != self.n_objects:
            raise ProblemDefinitionError(
                f"object_names has {len(names)} entries but get_objects_info() declares {self.n_objects} objects"
            )
        self.names = tuple(str(n) for n in names)
        self.symbols = (ca.SX.sym("x", n_d), ca.SX.sym("xdot", n_d), ca.SX.sym("y", n_a), ca.SX.sym("u", n_u),
                        ca.SX.sym("w", self.declared.n_point))
        self.functions = tuple(self._trace(user, i) for i in range(self.n_objects))
        self.dim = 2 if self._planar() else 3
        #: some vertices depend on the runtime values (then numeric evaluations need a solve's ``w``)
        self.reads_data = bool(ca.depends_on(ca.vertcat(*[ca.vec(f(*self.symbols)) for f in self.functions]),
                                             self.symbols[4])) if self.functions else False
        self.pairs = tuple(ObjectPair(i, j, f"{self.names[i]}–{self.names[j]}") for i, j in _read_pairs(user, self))

    def _trace(self, user: Any, ind: int) -> ca.Function:
        nv = self.n_vertices[ind]
        method = f"get_object_vertices(verts, {ind}, x, xdot, y, u)"
        verts = np.empty((3, nv), dtype=object)
        verts[:] = 0.0
        x, xdot, y, u, w = self.symbols
        args = [trace.object_array(v) for v in self.symbols[:4]]
        with trace.bound_attributes(user, self.declared.bind(w)):
            returned = trace.call_user(method, user.get_object_vertices, verts, ind, *args, hint=_VERTEX_HINT)
        if returned is not None and returned is not verts:
            out = np.asarray(returned, dtype=object)
            if out.shape != (3, nv):
                raise ProblemDefinitionError(
                    f"{method} returned an array of shape {out.shape}; expected (3, {nv}) (3-D vertex columns; "
                    "write them into verts in place)"
                )
            verts = out
        if verts.shape != (3, nv):
            raise ProblemDefinitionError(f"{method}: verts has shape {verts.shape}; expected (3, {nv})")
        if returned is None and all(type(v) is float and v == 0.0 for v in verts.ravel()):
            raise ProblemDefinitionError(
                f"{method} left verts untouched (every vertex still 0.0): write the vertices into verts in place, "
                "e.g. verts[:, :] = ... or verts[0, j] = ...; assigning verts = np.array(...) rebinds a local name "
                "and the solver never sees it"
            )
        V = ca.SX(3, nv)
        for r in range(3):
            for c in range(nv):
                V[r, c] = trace.to_sx(verts[r, c], method, f"vertex {c}, coordinate {'xyz'[r]}")
        fn = ca.Function(f"vertices_{ind}", [x, xdot, y, u, w], [V], ["x", "xdot", "y", "u", "w"], ["V"])
        if not self.dynamic[ind] and ca.depends_on(V, ca.vertcat(x, xdot, y, u)):  # w may move a static object
            raise ProblemDefinitionError(
                f"get_objects_info() declares object {ind} static, but {method} makes its vertices depend on the "
                "state, derivatives, algebraic variables or controls; declare it dynamic (True)"
            )
        return fn

    def _planar(self) -> bool:
        """True when every vertex of every object has the same constant z (then 2-D geometry suffices)."""
        z_values = []
        for fn in self.functions:
            Vz = fn(*self.symbols)[2, :]
            if ca.depends_on(Vz, ca.vertcat(*self.symbols)):
                return False
            z_values.append(np.asarray(ca.evalf(Vz), dtype=float).ravel())
        z = np.concatenate(z_values) if z_values else np.zeros(1)
        return bool(np.all(z == z[0]))

    def state_only(self, pair: ObjectPair) -> np.ndarray | None:
        """Which states the vertices of ``pair`` depend on (bool, n_d); None if they also depend on xdot, y or u."""
        x, xdot, y, u, _ = self.symbols
        used = np.zeros(self.n_d, dtype=bool)
        for ind in (pair.i, pair.j):
            V = ca.vec(self.functions[ind](*self.symbols))
            if ca.depends_on(V, ca.vertcat(xdot, y, u)):
                return None
            cols = np.unique(np.asarray(ca.jacobian(V, x).sparsity().get_col(), dtype=int))
            used[cols] = True
        return used

    def symbolic(self, ind: int, x: ca.SX, xdot: ca.SX, y: ca.SX, u: ca.SX, w: ca.SX) -> ca.SX:
        """Vertices (3, nv) of object ``ind`` as SX in the given (user-sized) variables and data vector ``w``."""
        return self.functions[ind](x, xdot, y, u, w)

    def numeric(self, ind: int, x, xdot, y, u, w=None) -> np.ndarray:
        """Vertices (3, nv) of object ``ind`` at numeric values (``w`` None: ``default_data``)."""
        w = self.default_data if w is None else w
        out = np.asarray(self.functions[ind](x, xdot, y, u, w), dtype=float)
        if not np.all(np.isfinite(out)):
            at = f" with runtime values {np.asarray(w).tolist()}" if self.declared.names else ""
            raise ProblemDefinitionError(
                f"get_object_vertices(verts, {ind}, ...) gives NaN or inf vertices at x = {np.asarray(x).tolist()}"
                + at)
        return out

    def closest(self, pair: ObjectPair, x, xdot, y, u, w=None) -> tuple[np.ndarray, np.ndarray, ClosestPoints]:
        """Numeric vertices of both objects and their closest points (``w``: as for ``numeric``)."""
        V1, V2 = self.numeric(pair.i, x, xdot, y, u, w), self.numeric(pair.j, x, xdot, y, u, w)
        return V1, V2, polytope_distance(V1[: self.dim], V2[: self.dim])


_VERTEX_HINT = ("vertices must be built with numpy/CasADi operations on x, xdot, y, u (no Python `if`, `max`, `min` "
                "on them; use casadi.if_else, np.where, np.fmax)")


def _read_objects_info(user: Any) -> tuple[int, tuple[bool, ...], tuple[int, ...]]:
    info = user.get_objects_info()
    try:
        n_objects, dynamic, n_vertices = info
    except (TypeError, ValueError):
        raise ProblemDefinitionError(
            f"get_objects_info() returned {info!r}; expected (n_objects, object_dynamic, n_vertices)"
        ) from None
    n = np.asarray(n_objects).reshape(-1)
    if n.size != 1 or not float(n[0]).is_integer() or int(n[0]) < 0:
        raise ProblemDefinitionError(f"get_objects_info() returned n_objects = {n_objects!r}; expected an integer >= 0")
    n_objects = int(n[0])
    dyn = np.asarray(dynamic).reshape(-1)
    nv = np.asarray(n_vertices).reshape(-1)
    for name, arr in (("object_dynamic", dyn), ("n_vertices", nv)):
        if arr.size != n_objects:
            raise ProblemDefinitionError(
                f"get_objects_info() returned {name} with {arr.size} entries; expected one per object ({n_objects})"
            )
    if nv.size and (not np.all(nv == np.round(nv)) or np.any(nv < 1)):
        raise ProblemDefinitionError(f"get_objects_info() returned n_vertices = {nv.tolist()}; expected integers >= 1")
    return n_objects, tuple(bool(d) for d in dyn), tuple(int(v) for v in nv)


def _read_pairs(user: Any, objects: ObjectSet) -> list[tuple[int, int]]:
    """The pairs ``(i, j)``, i < j, to keep apart: ``get_object_pairs()`` when the class has it, else every pair with
    a dynamic member."""
    n, dynamic = objects.n_objects, objects.dynamic
    if not has_method(user, "get_object_pairs"):
        return [(i, j) for i in range(n) for j in range(i + 1, n) if dynamic[i] or dynamic[j]]
    out = []
    for k, pair in enumerate(user.get_object_pairs()):
        try:
            i, j = sorted(int(v) for v in pair)
        except (TypeError, ValueError):
            raise ProblemDefinitionError(f"get_object_pairs(): entry {k} is {pair!r}; expected two object indices"
                                         ) from None
        if not (0 <= i < j < n):
            raise ProblemDefinitionError(f"get_object_pairs(): entry {k} is {pair!r}; expected two different "
                                         f"indices in 0..{n - 1}")
        if not (dynamic[i] or dynamic[j]):
            raise ProblemDefinitionError(f"get_object_pairs(): entry {k} pairs two static objects "
                                         f"({objects.names[i]}, {objects.names[j]}); one must be dynamic")
        if (i, j) in out:
            raise ProblemDefinitionError(f"get_object_pairs(): the pair {pair!r} is listed twice")
        out.append((i, j))
    return out
