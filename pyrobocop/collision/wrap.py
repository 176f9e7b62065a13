"""Collision avoidance as a problem → problem pass: a wrapper object in the PyRoboCOP protocol.

``with_collision_avoidance(problem, options)`` returns ``problem`` unchanged when its class has no
``get_objects_info``; otherwise a ``CollisionAvoidance`` object that is itself a PyRoboCOP problem: for every pair of
objects with at least one dynamic member it appends the formulation's variables to y (and, for
``SeparatingHyperplane``, to u), its rows after the user's DAE rows and its complementarity pairs after the user's.
Transcription never knows about obstacles.

Obstacle geometry may depend on declared runtime values (``protocol/declared.py``): the vertex functions then take
one point's data vector ``w`` (``objects.py``), the rows pass them the symbols of the point being traced, and the
guesses and the distance report take the values of a solve (``data``: one ``w`` per guess row or collocation
point; None: the declared defaults).

Per-point layout of the wrapped problem: ``y = (y_user, block of pair 0, block of pair 1, …)``,
``u = (u_user, u-block of pair 0, …)``; ``CollisionAvoidance.layout()`` names every appended column.
"""

from __future__ import annotations

import dataclasses
import logging
import types
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from .._validate import is_real
from ..errors import IncompatibleOptionsError
from ..protocol import trace
from ..protocol.adapter import has_method, read_problem
from ..protocol.declared import Declarations
from ..protocol.extensions import Conventions, PointBounds, PointConstraint
from .objects import ObjectSet
from .polytope import Formulation, MinimumDistance, PairBlock, SeparatingHyperplane

log = logging.getLogger("pyrobocop")

_GUESSES = ("closest", "zero")
_FORWARDED = ("objective_mayer", "physical_time", "bounds_initialcondition", "boundary_constraints",
              "bounds_boundary_constraints", "bounds_path_constraints", "get_control_parameterisation")


@dataclass(frozen=True)
class CollisionOptions:
    """How obstacles are kept apart.

    ``margin``: smallest allowed distance between two objects, in problem units (the original's 0.02).
    ``formulation``: ``SeparatingHyperplane()`` (default: smooth, no complementarity) or ``MinimumDistance()``
    (the original's KKT formulation with complementarity pairs).
    ``guess``: ``"closest"`` starts the appended variables at the exact closest points / separating plane of
    the user's guess; ``"zero"`` starts them at 0 as the original does.
    """

    margin: float = 0.02
    formulation: Formulation = field(default_factory=SeparatingHyperplane)
    guess: str = "closest"

    def __post_init__(self) -> None:
        if not (np.isfinite(self.margin) and self.margin >= 0):
            raise IncompatibleOptionsError(
                f"CollisionOptions(margin={self.margin!r}): the margin must be finite and >= 0")
        if not isinstance(self.formulation, (MinimumDistance, SeparatingHyperplane)):
            raise IncompatibleOptionsError(
                f"CollisionOptions(formulation={self.formulation!r}): expected MinimumDistance() or "
                "SeparatingHyperplane()"
            )
        if self.guess not in _GUESSES:
            raise IncompatibleOptionsError(
                f"CollisionOptions(guess={self.guess!r}): expected one of {_GUESSES}"
            )


@dataclass(frozen=True)
class PairLayout:
    """Where one pair's variables live in the wrapped y and u (per point), and what its rows are."""

    label: str
    objects: tuple[int, int]
    y: slice
    u: slice
    rows: slice
    block: PairBlock


class CollisionAvoidance:
    """``user`` with collision-avoidance rows, variables and pairs added (see the module docstring).

    Implements the PyRoboCOP protocol. The user's ``constraint`` and ``objective`` see only their own y and u;
    ``objective_mayer`` is forwarded unchanged when the user defines it.
    """

    def __init__(self, user: Any, options: CollisionOptions | None = None,
                 declared: Declarations | None = None) -> None:
        self.user = user
        self.options = CollisionOptions() if options is None else options
        self.spec = spec = read_problem(user)
        self.objects = ObjectSet(user, spec.n_d, spec.n_a, spec.n_u, declared)
        form, dim = self.options.formulation, self.objects.dim
        pairs, y0, u0, r0 = [], spec.n_a, spec.n_u, spec.n_rows
        for pair in self.objects.pairs:
            block = form.block(self.objects.n_vertices[pair.i], self.objects.n_vertices[pair.j], dim)
            pairs.append(PairLayout(pair.label, (pair.i, pair.j), slice(y0, y0 + block.n_y),
                                    slice(u0, u0 + block.n_u), slice(r0, r0 + block.n_rows), block))
            y0, u0, r0 = y0 + block.n_y, u0 + block.n_u, r0 + block.n_rows
        self.pairs = tuple(pairs)
        self.n_a, self.n_u, self.n_rows = y0, u0, r0
        cc_pairs = [(p.y.start + a, p.y.start + b) for p in self.pairs for a, b in p.block.pairs]
        self.n_cc = spec.n_cc + len(cc_pairs)
        user_pairs = spec.pairs
        if user_pairs is not None:
            var1, bnd1, var2, bnd2 = user_pairs.var1, user_pairs.bnd1, user_pairs.var2, user_pairs.bnd2
        else:
            var1 = bnd1 = var2 = bnd2 = np.zeros(0, dtype=int)
        self._cc = (np.concatenate([var1, [a for a, _ in cc_pairs]]).astype(int),
                    np.concatenate([bnd1, np.zeros(len(cc_pairs))]).astype(int),
                    np.concatenate([var2, [b for _, b in cc_pairs]]).astype(int),
                    np.concatenate([bnd2, np.zeros(len(cc_pairs))]).astype(int))
        if spec.n_d + self.n_a - self.n_cc != self.n_rows:  # pragma: no cover - a formulation's bookkeeping bug
            raise AssertionError("collision block sizes are inconsistent")
        self._guess: np.ndarray | None = None
        self._closest_key: tuple | None = None  # the guess rows ``_closest_rows`` last computed, and per row
        self._closest_memo: dict[int, list] = {}
        if not self.pairs:
            log.warning("%s: no pair of objects has a dynamic member; no collision constraints are added", spec.name)
        self._check_end_poses()

    def _check_end_poses(self) -> None:
        """Warn when x(t0), or an x(tf) pinned by its bounds, puts two objects closer than the margin: a pinned final
        pose closer than the margin makes the problem infeasible whatever the solver does."""
        s, margin = self.spec, self.options.margin
        zeros = (np.zeros(s.n_d), np.zeros(s.n_a), np.zeros(s.n_u))
        for pair in self.objects.pairs:
            used = self.objects.state_only(pair)
            if used is None:
                continue
            d0 = self.objects.closest(pair, s.x_init, *zeros)[2].distance
            if d0 < margin:
                log.warning("%s: x(t0) puts %s at distance %.6g < margin %g; the first collocation point must "
                            "move them apart within one element", s.name, pair.label, d0, margin)
            if np.all(s.lb_final[used] == s.ub_final[used]):
                d1 = self.objects.closest(pair, s.lb_final, *zeros)[2].distance
                if d1 < margin:
                    log.warning("%s: the final state pinned by its bounds puts %s at distance %.6g < margin %g: "
                                "the problem is infeasible (reduce the margin below %.6g or move the goal)",
                                s.name, pair.label, d1, margin, d1)

    def __repr__(self) -> str:
        return (f"CollisionAvoidance({self.spec.name}, margin={self.options.margin}, "
                f"formulation={self.options.formulation!r}, pairs={[p.label for p in self.pairs]})")

    # ---- protocol: sizes, bounds, guesses ----------------------------------------------------------------------
    def get_info(self):
        s = self.spec
        return s.n_d, self.n_a, self.n_u, s.n_p, self.n_cc, s.T, s.times.copy(), 0, 0

    def _split_point(self, values: np.ndarray) -> tuple[np.ndarray, ...]:
        s = self.spec
        return (values[s.part("x")], values[s.part("xdot")], values[s.part("y")], values[s.part("u")])

    def bounds(self, t):
        s = self.spec
        out = []
        for values, side in ((s.lb[t], "lb"), (s.ub[t], "ub")):
            x, xdot, y, u = self._split_point(values)
            y_ext = [getattr(p.block, f"y_{side}") for p in self.pairs]
            u_ext = [getattr(p.block, f"u_{side}") for p in self.pairs]
            out.append(np.concatenate([x, xdot, y, *y_ext, u, *u_ext]))
        return out[0], out[1]

    def bounds_finaltime(self):
        return self.spec.lb_final.copy(), self.spec.ub_final.copy()

    def bounds_params(self):
        return self.spec.lb_params.copy(), self.spec.ub_params.copy()

    def initialpoint_params(self):
        return self.spec.guess_params.copy()

    def initialcondition(self):
        return self.spec.x_init.copy()

    def initialpoint(self, t):
        s = self.spec
        x, xdot, y, u = self._split_point(s.guess[t])
        ext_y, ext_u = self._guesses()
        return x, xdot, np.concatenate([y, ext_y[t]]), np.concatenate([u, ext_u[t]])

    def _guesses(self) -> tuple[np.ndarray, np.ndarray]:
        """Appended y and u guesses for every element (T+1 rows) at the user's guess, computed once."""
        if self._guess is None:
            self._guess = self._appended_guesses(self.spec.guess)
        return self._guess

    def _appended_guesses(self, rows: np.ndarray, data: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Appended y and u guesses (T+1 rows each) for the user's guess rows ``rows`` (T+1, user n_w) and the
        geometry ``data`` (T+1, n_point) (None: the declared defaults)."""
        s, form, margin = self.spec, self.options.formulation, self.options.margin
        ny, nu = self.n_a - s.n_a, self.n_u - s.n_u
        gy, gu = np.zeros((s.T + 1, ny)), np.zeros((s.T + 1, nu))
        if self.options.guess == "closest":
            for t, found in enumerate(self._closest_rows(rows, data)):
                for p, (V1, V2, closest) in zip(self.pairs, found, strict=True):
                    yb, ub = form.guess(V1, V2, closest, margin, self.objects.dim)
                    gy[t, p.y.start - s.n_a: p.y.stop - s.n_a] = yb
                    gu[t, p.u.start - s.n_u: p.u.stop - s.n_u] = ub
        return gy, gu

    def _closest_rows(self, rows: np.ndarray, data: np.ndarray | None = None):
        """For each guess row t of ``rows`` (T+1, user n_w), in turn: ``objects.closest`` of every pair at that row
        (``data``: as for ``_appended_guesses``).

        The rows last asked for keep their results: the user's guess is asked for by its appended guesses, by
        ``keeps_clear`` and by the initial point's "user" candidate (a numeric distance QP per row and pair)."""
        key = (rows.shape, rows.tobytes(), None if data is None else data.tobytes())
        if key != self._closest_key:
            self._closest_key, self._closest_memo = key, {}
        memo = self._closest_memo
        for t in range(self.spec.T + 1):
            if t not in memo:
                point = self._split_point(rows[t])
                w = None if data is None else data[t]
                memo[t] = [self.objects.closest(pair, *point, w) for pair in self.objects.pairs]
            yield memo[t]

    def keeps_clear(self, rows: np.ndarray) -> bool:
        """True when the user's guess rows (T+1, user n_w) keep every pair at least the margin apart at every row."""
        margin = self.options.margin
        return all(closest.distance >= margin for found in self._closest_rows(rows) for _, _, closest in found)

    def extend_guess(self, rows: np.ndarray, data: np.ndarray | None = None) -> np.ndarray:
        """Guess rows of the wrapped problem (T+1, wrapped n_w) for guess rows of the user's problem: the collision
        variables computed from the states of ``rows`` and the geometry ``data`` (as for ``_appended_guesses``) as
        ``CollisionOptions.guess`` says."""
        s = self.spec
        gy, gu = self._appended_guesses(rows, data)
        x, xdot, y, u = (rows[:, s.part(k)] for k in ("x", "xdot", "y", "u"))
        return np.hstack([x, xdot, y, gy, u, gu])

    def user_rows(self, rows: np.ndarray) -> np.ndarray:
        """The user's guess rows (T+1, user n_w) inside guess rows of the wrapped problem (``extend_guess``'s
        inverse)."""
        s, n_d = self.spec, self.spec.n_d
        return np.hstack([rows[:, : 2 * n_d + s.n_a], rows[:, 2 * n_d + self.n_a: 2 * n_d + self.n_a + s.n_u]])

    def get_complementarity_info(self):
        return tuple(a.copy() for a in self._cc)

    # ---- protocol: traced methods -------------------------------------------------------------------------------
    def objective(self, t, x, xdot, y, u, params):
        s = self.spec
        return self.user.objective(t, x, xdot, y[: s.n_a], u[: s.n_u], params)

    def constraint(self, c, t, x, xdot, y, u, params):
        s = self.spec
        X, XD, Y, U = (ca.vertcat(*v) if len(v) else ca.SX(0, 1) for v in (x, xdot, y, u))
        P = ca.vertcat(*np.asarray(params, dtype=object).ravel()) if len(params) else ca.SX(0, 1)
        Yu, Uu = Y[: s.n_a], U[: s.n_u]
        user_rows = trace.constraint_rows(self.user, t, X, XD, Yu, Uu, P, s.n_rows)
        rows = [user_rows]
        form, margin = self.options.formulation, self.options.margin
        # the runtime values as the trace of this point bound them (the symbols of its data vector)
        W = self.objects.declared.read("collision rows (get_object_vertices)")
        for p in self.pairs:
            V1 = self.objects.symbolic(p.objects[0], X, XD, Yu, Uu, W)
            V2 = self.objects.symbolic(p.objects[1], X, XD, Yu, Uu, W)
            rows.append(form.rows(V1, V2, Y[p.y.start:p.y.stop], U[p.u.start:p.u.stop], margin))
        allrows = ca.vertcat(*rows)
        for r in range(self.n_rows):
            c[r, 0] = allrows[r]

    # ---- protocol: names ---------------------------------------------------------------------------------------------
    def get_variable_names(self):
        """The user's names, then ``collision <pair>: <variable>`` for every appended column."""
        names = {k: list(v) for k, v in self.spec.naming.names.items()}
        for p in self.pairs:
            names["y"] += [f"collision {p.label}: {n}" for n in p.block.y_names]
            names["u"] += [f"collision {p.label}: {n}" for n in p.block.u_names]
        return names

    def get_variable_units(self):
        units = {k: list(v) for k, v in self.spec.naming.units.items()}
        units["y"] += [""] * (self.n_a - self.spec.n_a)
        units["u"] += [""] * (self.n_u - self.spec.n_u)
        return units

    def get_added_rows(self):
        """Names of the rows this wrapper appends after the user's: ``collision <pair>: <row>``."""
        return [f"collision {p.label}: {n}" for p in self.pairs for n in p.block.row_names]

    def get_added_variables(self):
        """The trailing columns of y and u this wrapper appended (not the user's variables)."""
        return {"y": self.n_a - self.spec.n_a, "u": self.n_u - self.spec.n_u}

    # ---- optional methods that see the user's own y and u ------------------------------------------------------------
    def get_conventions(self):
        # the wrapper's bounds and guesses always have the full layout; only the Mayer term's shapes are the user's
        return Conventions(flat_mayer=self.spec.extensions.conventions.flat_mayer)

    def _user_view(self, fn):
        s = self.spec
        return lambda *a: fn(*a[:-3], a[-3][: s.n_a], a[-2][: s.n_u], a[-1])

    def _full_bounds(self, values: np.ndarray, side: float) -> np.ndarray:
        s = self.spec
        x, xdot, y, u = self._split_point(np.asarray(values, dtype=float))
        return np.concatenate([x, xdot, y, np.full(self.n_a - s.n_a, side), u, np.full(self.n_u - s.n_u, side)])

    # ---- forwarding ------------------------------------------------------------------------------------------------
    def __getattr__(self, name: str):
        # Only the Mayer term and the physical-time map are forwarded: their mere existence changes the problem
        # (``has_method`` probes them).
        user = self.__dict__.get("user")
        if name in _FORWARDED and user is not None and has_method(user, name):
            return getattr(user, name)
        if name == "path_constraints" and user is not None and has_method(user, name):
            return _bound(self, self._user_view(user.path_constraints))
        if name == "get_point_constraints" and user is not None and has_method(user, name):
            return _bound(self, self._point_constraints)
        raise AttributeError(name)

    def _point_constraints(self):
        out = []
        for item in self.user.get_point_constraints():
            if isinstance(item, PointConstraint):
                item = dataclasses.replace(item, function=self._user_view(item.function))
            elif isinstance(item, PointBounds) and np.size(item.lb) == self.spec.n_w:
                item = dataclasses.replace(item, lb=self._full_bounds(item.lb, -np.inf),
                                           ub=self._full_bounds(item.ub, np.inf))
            out.append(item)
        return out

    # ---- reporting -------------------------------------------------------------------------------------------------
    def layout(self) -> dict[str, dict[str, list[str] | list[int]]]:
        """For every pair: the wrapped-y and wrapped-u column indices and names of its variables, and its rows."""
        return {p.label: {"y": list(range(p.y.start, p.y.stop)), "y_names": list(p.block.y_names),
                          "u": list(range(p.u.start, p.u.stop)), "u_names": list(p.block.u_names),
                          "rows": list(range(p.rows.start, p.rows.stop)), "row_names": list(p.block.row_names)}
                for p in self.pairs}


def _bound(owner: Any, fn: Any) -> Any:
    """``fn`` as a bound method of ``owner`` (``has_method`` accepts only bound methods)."""
    return types.MethodType(lambda self, *a: fn(*a), owner)


def with_collision_avoidance(problem: Any, options: CollisionOptions | None = None,
                             declared: Declarations | None = None) -> Any:
    """``problem`` wrapped with collision avoidance when its class has ``get_objects_info``; else unchanged.

    Passing ``options`` for a problem without objects is an error (it would silently do nothing). ``declared``: the
    runtime names the object geometry may read.
    """
    if isinstance(problem, CollisionAvoidance):
        if (options is None or options == problem.options) and (declared is None or not declared.names):
            return problem
        return with_collision_avoidance(problem.user, options or problem.options, declared)
    if not has_method(problem, "get_objects_info"):
        if options is not None:
            raise IncompatibleOptionsError(
                f"collision={options!r} was given but {type(problem).__name__} declares no objects "
                "(it has no get_objects_info())"
            )
        return problem
    # The wrapper reports under the user's class name (``ProblemSpec.name`` is the class name).
    cls = type(type(problem).__name__, (CollisionAvoidance,), {"__module__": CollisionAvoidance.__module__,
                                                             "__doc__": CollisionAvoidance.__doc__})
    return cls(problem, options, declared)


def resolve_options(collision: Any) -> CollisionOptions | None:
    """``solve``'s ``collision`` keyword: None (defaults), a ``CollisionOptions``, or a bare margin (float)."""
    if collision is None or isinstance(collision, CollisionOptions):
        return collision
    if is_real(collision):
        return CollisionOptions(margin=float(collision))
    raise IncompatibleOptionsError(
        f"collision={collision!r}: expected CollisionOptions(margin=..., formulation=...) or a margin (float)"
    )

