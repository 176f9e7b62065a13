"""A fully actuated arm from a URDF as an ordinary protocol class: reach targets, in minimum time or on a fixed
horizon, with torque limits and link boxes kept clear of static boxes.

Per point: x = (q, q̇) with the URDF's joint names and units, u = τ (one torque or force per moving joint), no
algebraic variables of its own. The dynamics are the implicit rows

    −ẋ_q + s·q̇ = 0,      ID(q, q̇, ẋ_q̇ / s) − τ = 0

with ID the recursive Newton-Euler inverse dynamics (``dynamics.py``; no mass-matrix inverse) and s = t_f on the
normalised grid τ ∈ [0, 1] of the minimum-time recipe (docs/reference/protocol.md), s = 1 on a fixed horizon.
Position, velocity and effort limits of the URDF are bounds on q, q̇ and τ. The arm starts at rest at ``q0`` and
ends at rest; end-effector targets are boundary constraints (at t_f) or point constraints (at a time). The
objective is t_f (minimum time) plus ``torque_weight`` ∫ Σ (τ_i / effort_i)² dt, which keeps the otherwise
bang-bang torques unique.

Obstacles: every ``LinkBox`` (a box fixed on a named link, its 8 corners moved by the forward kinematics) is kept
at least the collision margin away from every static ``Obstacle`` box by the package's collision formulations
(``get_objects_info`` / ``get_object_vertices`` / ``get_object_pairs``; link boxes are not kept apart from each
other, neighbouring links touch).

CasADi functions are called here on the symbolic values the protocol passes in (``_evaluate``: the scalars are
gathered into one SX column and the outputs handed back as the protocol's scalars).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from ..errors import ProblemDefinitionError
from ..protocol.extensions import PointConstraint
from ..protocol.scalar import Scalar, wrap_array
from .dynamics import GRAVITY, Dynamics, Payload
from .urdf import Box, Pose, RobotModel, load_urdf, rpy_matrix

DATA = Path(__file__).parent / "data"


def bundled_urdf(name: str = "chain7") -> Path:
    """The path of a URDF shipped with the package (``chain7``: the 7-joint arm of the examples)."""
    path = DATA / f"{name}.urdf"
    if not path.is_file():
        known = ", ".join(p.stem for p in DATA.glob("*.urdf"))
        raise KeyError(f"no bundled URDF {name!r} (bundled: {known})")
    return path


@dataclass(frozen=True)
class LinkBox:
    """A box fixed on ``link``: centre ``center`` and orientation ``rpy`` in the link frame, ``half_extents`` [m]."""

    link: str
    half_extents: tuple[float, float, float]
    center: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def box(self) -> Box:
        return Box(Pose.from_xyz_rpy(self.center, self.rpy), np.asarray(self.half_extents, dtype=float))


@dataclass(frozen=True)
class Obstacle:
    """A static box in the root link's frame: ``center``, ``half_extents`` [m], orientation ``rpy``."""

    name: str
    center: tuple[float, float, float]
    half_extents: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def vertices(self) -> np.ndarray:
        return Box(Pose.from_xyz_rpy(self.center, self.rpy), np.asarray(self.half_extents, dtype=float)).vertices()


@dataclass(frozen=True)
class Target:
    """The point ``offset`` (link frame) of ``link`` at ``position`` (root frame) [m], within ``tolerance`` per
    coordinate, at ``time`` (normalised on a minimum-time grid; None: the final time). ``z_axis`` (a unit vector,
    optional): the link's z axis must point along it too (a tool pointing down: (0, 0, -1)), within ``tolerance``
    per component."""

    link: str
    position: tuple[float, float, float]
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    time: float | None = None
    tolerance: float = 0.0
    z_axis: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        if self.z_axis is not None and abs(float(np.linalg.norm(self.z_axis)) - 1.0) > 1e-9:
            raise ProblemDefinitionError(f"Target({self.link!r}).z_axis = {self.z_axis}: expected a unit vector")

    @property
    def n_rows(self) -> int:
        return 3 if self.z_axis is None else 6


def urdf_link_boxes(model: RobotModel, links: Sequence[str] | None = None) -> tuple[LinkBox, ...]:
    """The URDF's own collision boxes (cylinders and spheres as their bounding boxes) of ``links`` (default: every
    link moved by a joint)."""
    fixed_to_root = {model.root}
    for j in model.joints:
        if j.type == "fixed" and j.parent in fixed_to_root:
            fixed_to_root.add(j.child)
    chosen = [name for name in model.links if name not in fixed_to_root] if links is None else list(links)
    out = []
    for name in chosen:
        model.check_link(name, "urdf_link_boxes")
        for box in model.links[name].boxes:
            rpy = _matrix_rpy(box.pose.rotation)
            out.append(LinkBox(name, tuple(box.half_extents), tuple(box.pose.translation), rpy))
    return tuple(out)


def _matrix_rpy(r: np.ndarray) -> tuple[float, float, float]:
    """Roll, pitch, yaw of a rotation matrix (the inverse of ``rpy_matrix``)."""
    pitch = float(np.arcsin(-np.clip(r[2, 0], -1.0, 1.0)))
    return float(np.arctan2(r[2, 1], r[2, 2])), pitch, float(np.arctan2(r[1, 0], r[0, 0]))


def _column(values) -> ca.SX | np.ndarray:
    """The protocol's values as one column: floats when all are numbers, else an SX of their scalars."""
    items = list(np.asarray(values, dtype=object).reshape(-1))
    if all(isinstance(v, (int, float, np.floating, np.integer)) for v in items):
        return np.array(items, dtype=float)
    return ca.vertcat(*[v.sx if isinstance(v, Scalar) else ca.SX(v) for v in items])


def _evaluate(fn: ca.Function, *args) -> list[np.ndarray]:
    """``fn`` on protocol values; each output flattened column-major into numbers or the protocol's scalars."""
    cols = [_column(a) for a in args]
    out = fn(*cols)
    out = out if isinstance(out, (list, tuple)) else [out]
    if all(isinstance(c, np.ndarray) for c in cols):
        return [np.array(o, dtype=float).reshape(-1, order="F") for o in out]
    return [wrap_array(ca.vec(ca.SX(o))) for o in out]


def solve_ik(dynamics: Dynamics, link: str, position, q_guess, offset=(0.0, 0.0, 0.0),
             z_axis: tuple[float, float, float] | None = None) -> np.ndarray:
    """Joint values within the limits that put ``offset`` on ``link`` at ``position`` and, when given, the link's
    z axis along the unit vector ``z_axis`` (least squares from ``q_guess``, with a small pull towards it); raises
    ``ValueError`` when the point is missed by more than 1 mm (or the axis by more than 1e-3)."""
    from scipy.optimize import least_squares

    q = ca.SX.sym("q", dynamics.n)
    p = dynamics.points(link, np.asarray(offset, dtype=float).reshape(3, 1))(q)
    guess = np.asarray(q_guess, dtype=float)
    axis = [] if z_axis is None else [dynamics.link_pose(link)(q)[1][:, 2] - ca.DM(np.asarray(z_axis, float))]
    res = ca.vertcat(p - ca.DM(np.asarray(position, dtype=float)), *axis, 1e-3 * (q - guess))
    f = ca.Function("ik", [q], [res, ca.jacobian(res, q)])
    lim = dynamics.model.limits()
    lo, hi = np.maximum(lim["lower"], -1e3), np.minimum(lim["upper"], 1e3)
    sol = least_squares(lambda v: np.array(f(v)[0]).ravel(), np.clip(guess, lo, hi),
                        jac=lambda v: np.array(f(v)[1]), bounds=(lo, hi), xtol=1e-14, ftol=1e-14, gtol=1e-14)
    miss = float(np.linalg.norm(np.array(f(sol.x)[0]).ravel()[:3 + len(axis) * 3]))
    if miss > 1e-3:
        raise ValueError(f"solve_ik: {link} cannot reach {tuple(position)} from the given guess (misses by "
                         f"{miss:.3g} m)")
    return sol.x


@dataclass(frozen=True)
class ArmTask:
    """What the arm must do (see the module docstring). ``horizon`` None: minimum time with t_f ∈ ``tf_bounds``
    (guess ``tf_guess``) [s]; a number: that fixed horizon [s]. ``q_final`` (optional): the final joint values'
    guess (default: ``q0``); ``via``: joint values the guess passes through (the guess is piecewise linear in joint
    space from ``q0`` through ``via`` to ``q_final``, evenly spaced in time). ``q_weight``: a running cost
    Σ w_i (q_i − q_final,i)² (tracking, e.g. in MPC), ``rate_weight`` one on Σ q̇². ``rest_at_end``: q̇(t_f) = 0.
    ``velocity_bounds``: the URDF's speed limits as bounds on q̇ (MPC turns them off: a measured state above them
    would make every plan infeasible); ``position_bounds`` likewise for q (identification turns them off)."""

    q0: tuple[float, ...]
    targets: tuple[Target, ...] = ()
    horizon: float | None = None
    T: int = 50
    link_boxes: tuple[LinkBox, ...] = ()
    obstacles: tuple[Obstacle, ...] = ()
    torque_weight: float = 1e-3
    tf_bounds: tuple[float, float] = (0.05, 20.0)
    tf_guess: float = 1.5
    q_final: tuple[float, ...] | None = None
    gravity: tuple[float, float, float] = GRAVITY
    rest_at_end: bool = True
    q_weight: tuple[float, ...] = field(default=())  # quadratic pull to ``q_final`` per joint (tracking tasks)
    via: tuple[tuple[float, ...], ...] = ()  # joint values the initial guess passes through, evenly in time
    rate_weight: float = 0.0  # running cost on Σ q̇² (smooth tracking motions)
    velocity_bounds: bool = True  # False in MPC: a measured speed above the URDF's limit must not be infeasible
    position_bounds: bool = True  # False in identification: the model's motion under other parameters may leave them


class ArmProblem:
    """The protocol class of ``task`` for the robot ``model`` (a ``RobotModel`` or a URDF path or text).

    ``payload``: a point mass on a link (``Payload``) whose mass is ``payload_mass`` [kg] (numbers the problem
    holds; ``estimation`` makes it a parameter instead, see ``payload_model``)."""

    def __init__(self, model: RobotModel | str | Path, task: ArmTask, *, payload: Payload | None = None,
                 payload_mass: float = 0.0) -> None:
        self.model = model if isinstance(model, RobotModel) else load_urdf(model)
        self.task = task
        self.dynamics = Dynamics(self.model, task.gravity, payload)
        self.payload_mass = float(payload_mass)
        n = self.n = self.model.n
        self.q0 = self._vector(task.q0, "q0")
        self.q_final = self.q0 if task.q_final is None else self._vector(task.q_final, "q_final")
        self._guess_path = [self.q0, *(self._vector(v, f"via[{k}]") for k, v in enumerate(task.via)), self.q_final]
        if task.q_weight and len(task.q_weight) != n:
            raise ProblemDefinitionError(f"ArmTask.q_weight has {len(task.q_weight)} entries; expected one per "
                                         f"moving joint ({n})")
        if int(task.T) < 1:
            raise ProblemDefinitionError(f"ArmTask.T = {task.T}; expected an integer >= 1")
        self.minimum_time = task.horizon is None
        if task.horizon is not None and not task.horizon > 0:
            raise ProblemDefinitionError(f"ArmTask.horizon = {task.horizon}; expected a positive number or None")
        self.T = int(task.T)
        span = 1.0 if task.horizon is None else float(task.horizon)
        self.times = np.linspace(0.0, span, self.T + 1)
        self.limits = self.model.limits()
        lim = self.limits
        if np.any(self.q0 < lim["lower"]) or np.any(self.q0 > lim["upper"]):
            bad = [name for name, v, lo, hi in zip(self.model.moving, self.q0, lim["lower"], lim["upper"],
                                                   strict=True) if not lo <= v <= hi]
            raise ProblemDefinitionError(f"ArmTask.q0 is outside the joint limits of {', '.join(bad)}")
        self.effort_scale = np.where(np.isfinite(lim["effort"]), lim["effort"], 1.0)
        for tgt in task.targets:
            self.model.check_link(tgt.link, "Target")
        self._target_points = tuple(self._target_function(tgt) for tgt in task.targets)
        self._boxes = tuple(self.dynamics.points(b.link, b.box().vertices())
                            for b in task.link_boxes if self.model.check_link(b.link, "LinkBox"))
        self.object_names = ([f"{b.link} box {k}" for k, b in enumerate(task.link_boxes)]
                             + [o.name for o in task.obstacles])

    def _target_function(self, tgt: Target) -> ca.Function:
        """``q -> r``: the target's rows (position error, then the z axis' error when it has one)."""
        q = ca.SX.sym("q", self.n)
        p = self.dynamics.points(tgt.link, np.asarray(tgt.offset, dtype=float).reshape(3, 1))(q)
        rows = [p - ca.DM(np.asarray(tgt.position, dtype=float))]
        if tgt.z_axis is not None:
            rows.append(self.dynamics.link_pose(tgt.link)(q)[1][:, 2] - ca.DM(np.asarray(tgt.z_axis, dtype=float)))
        return ca.Function(f"target_{tgt.link}", [q], [ca.vertcat(*rows)])

    def _vector(self, values, what: str) -> np.ndarray:
        v = np.asarray(values, dtype=float).reshape(-1)
        if v.shape != (self.n,):
            raise ProblemDefinitionError(f"ArmTask.{what} has {v.size} entries; expected one per moving joint "
                                         f"({self.n}: {', '.join(self.model.moving)})")
        return v

    # -- the protocol -----------------------------------------------------------------------------------------
    def get_info(self):
        return 2 * self.n, 0, self.n, int(self.minimum_time), 0, self.T, self.times, 0, 0

    def bounds(self, t):
        lim = self.limits
        speed = lim["velocity"] if self.task.velocity_bounds else np.full(self.n, np.inf)
        lower, upper = (lim["lower"], lim["upper"]) if self.task.position_bounds else (-np.inf, np.inf)
        x_lb = np.concatenate([np.broadcast_to(lower, self.n), -speed])
        x_ub = np.concatenate([np.broadcast_to(upper, self.n), speed])
        free = np.full(2 * self.n, np.inf)
        return (np.concatenate([x_lb, -free, -lim["effort"]]), np.concatenate([x_ub, free, lim["effort"]]))

    def bounds_finaltime(self):
        lb, ub = (b[:2 * self.n] for b in self.bounds(self.T))
        if self.task.rest_at_end:
            lb[self.n:], ub[self.n:] = 0.0, 0.0
        return lb, ub

    def initialpoint(self, t):
        path = self._guess_path
        s = min(t, self.T) / self.T * (len(path) - 1)
        k = min(int(s), len(path) - 2)
        q = path[k] + (s - k) * (path[k + 1] - path[k])
        qd = (path[k + 1] - path[k]) * (len(path) - 1) / (self.task.tf_guess if self.minimum_time
                                                          else self.times[-1])
        tau = np.array(self.dynamics.inverse(q, np.zeros(self.n), np.zeros(self.n),
                                             *self.dynamics.inputs(self._mass()))).ravel()
        return np.concatenate([q, qd]), np.zeros(2 * self.n), [], np.clip(tau, -self.limits["effort"],
                                                                           self.limits["effort"])

    def initialcondition(self):
        return np.concatenate([self.q0, np.zeros(self.n)])

    def bounds_params(self):
        return np.array([self.task.tf_bounds[0]]), np.array([self.task.tf_bounds[1]])

    def initialpoint_params(self):
        return np.array([self.task.tf_guess])

    def _mass(self, params=None):
        return self.payload_mass if self.dynamics.payload is not None else None

    def _scale(self, params):
        return params[0][0] if self.minimum_time else 1.0

    def objective(self, t, x, xdot, y, u, params):
        n = self.n
        cost = self.task.torque_weight * sum((u[i] / self.effort_scale[i]) ** 2 for i in range(n))
        if self.task.rate_weight:
            cost = cost + self.task.rate_weight * sum(x[n + i] ** 2 for i in range(n))
        if self.task.q_weight:
            cost = cost + sum(w * (x[i] - self.q_final[i]) ** 2 for i, w in enumerate(self.task.q_weight) if w)
        return cost * self._scale(params) if self.minimum_time else cost

    def objective_mayer(self, x0, xf, params):
        return params[0][0] if self.minimum_time else 0.0

    def physical_time(self, t, params):
        return t * params[0] if self.minimum_time else t

    def inverse_dynamics(self, q, qd, qdd, params):
        """The protocol values of ID(q, q̇, q̈) (n,)."""
        return _evaluate(self.dynamics.inverse, q, qd, qdd, *self.dynamics.inputs(self._mass(params)))[0]

    def constraint(self, c, t, x, xdot, y, u, params):
        n, s = self.n, self._scale(params)
        qdd = [xdot[n + i] / s for i in range(n)] if self.minimum_time else xdot[n:]
        tau = self.inverse_dynamics(x[:n], x[n:], qdd, params)
        for i in range(n):
            c[i] = -xdot[i] + s * x[n + i]
            c[n + i] = (tau[i] - u[i]) / self.effort_scale[i]

    def _boundary_constraints(self, x0, xf, params):
        rows = []
        for tgt, fn in zip(self.task.targets, self._target_points, strict=True):
            if tgt.time is None:
                rows += list(_evaluate(fn, xf[:self.n])[0])
        return rows

    def _bounds_boundary_constraints(self):
        tol = [tgt.tolerance for tgt in self.task.targets if tgt.time is None for _ in range(tgt.n_rows)]
        return -np.array(tol), np.array(tol)

    def _get_point_constraints(self):
        out = []
        for k, (tgt, fn) in enumerate(zip(self.task.targets, self._target_points, strict=True)):
            if tgt.time is not None:
                def position(x, xdot, y, u, params, fn=fn):
                    return list(_evaluate(fn, x[:self.n])[0])
                out.append(PointConstraint(tgt.time, position, -tgt.tolerance, tgt.tolerance, f"target {k}"))
        return out

    def get_variable_names(self):
        names = self.model.moving
        return {"x": [*names, *(f"{j} rate" for j in names)], "u": [f"{j} effort" for j in names],
                **({"p": ["t_f"]} if self.minimum_time else {})}

    def get_variable_units(self):
        units = self.model.units()
        return {"x": [u[0] for u in units] + [u[1] for u in units], "u": [u[2] for u in units],
                **({"p": ["s"]} if self.minimum_time else {})}

    # -- methods that exist only when the task needs them --------------------------------------------------
    def __getattr__(self, name: str):
        # their mere presence changes the problem (``has_method`` probes them): the collision methods switch the
        # collision wrapper on, the boundary methods add rows
        task = self.__dict__.get("task")
        if task is not None and name in _OPTIONAL and _OPTIONAL[name](task):
            return getattr(self, f"_{name}")
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def _get_objects_info(self):
        n_boxes, n_obs = len(self.task.link_boxes), len(self.task.obstacles)
        return n_boxes + n_obs, [True] * n_boxes + [False] * n_obs, [8] * (n_boxes + n_obs)

    def _get_object_vertices(self, verts, ind, x, xdot, y, u):
        n_boxes = len(self.task.link_boxes)
        if ind < n_boxes:
            corners = _evaluate(self._boxes[ind], x[:self.n])[0].reshape(8, 3).T
            verts[:, :] = corners
        else:
            verts[:, :] = self.task.obstacles[ind - n_boxes].vertices()

    def _get_object_pairs(self):
        n_boxes = len(self.task.link_boxes)
        return [(i, n_boxes + k) for i in range(n_boxes) for k in range(len(self.task.obstacles))]

    # -- numbers for reports and drawings --------------------------------------------------------------------
    def link_box_vertices(self, q: np.ndarray) -> list[np.ndarray]:
        """The corners (3, 8) of every link box at joint values ``q`` (n,)."""
        return [np.array(fn(np.asarray(q, dtype=float))) for fn in self._boxes]

    def target_errors(self, q: np.ndarray) -> list[np.ndarray]:
        """Every target's rows (position error, z axis error) at joint values ``q``."""
        return [np.array(fn(np.asarray(q, dtype=float))).ravel() for fn in self._target_points]


def _avoids(task: ArmTask) -> bool:
    return bool(task.link_boxes and task.obstacles)


def _final_targets(task: ArmTask) -> bool:
    return any(t.time is None for t in task.targets)


def _timed_targets(task: ArmTask) -> bool:
    return any(t.time is not None for t in task.targets)


_OPTIONAL = {"get_objects_info": _avoids, "get_object_vertices": _avoids, "get_object_pairs": _avoids,
             "boundary_constraints": _final_targets, "bounds_boundary_constraints": _final_targets,
             "get_point_constraints": _timed_targets}

__all__ = ["ArmProblem", "ArmTask", "LinkBox", "Obstacle", "Target", "bundled_urdf", "rpy_matrix", "solve_ik",
           "urdf_link_boxes"]
