"""A kinematic car that drives around square obstacles (docs/examples/car.md): one obstacle, and a gap between two.

Written from the original PyRoboCOP's problem definition. The car and the obstacles are polytopes given by their
vertices (``get_objects_info`` / ``get_object_vertices``); ``pyrobocop.solve`` adds the collision constraints.
"""

from __future__ import annotations

from types import MappingProxyType

import numpy as np

from ..collision.shapes import square
from ..transcription.schemes import Radau
from .labels import Labelled
from .registry import Example


class CarObstacles(Labelled):
    """Drive a kinematic car from a start pose to a goal pose without touching square obstacles.

    Model: ``ẋ = v cos θ``, ``ẏ = v sin θ``, ``θ̇ = u0 v``, ``v̇ = u1`` (θ the heading from the x axis, u0 the path
    curvature, u1 the acceleration). State x = (x [m], y [m], θ [rad], v [m/s]); control u = (u0 [1/m], u1 [m/s²]);
    no algebraic variables before collision wrapping (n_d = 4, n_a = 0, n_u = 2, n_p = 0, n_cc = 0).

    Bounds: states and ẋ free; u0 ∈ [−π/3, π/3], u1 ∈ [−10, 10]. x(0) = ``start``; x(tf) = ``goal`` exactly.

    Objects: the car is a square of half-side 0.25 m centred at (x, y) and rotated by θ (dynamic); every obstacle
    is a static square of side 1 m (``obstacles`` are their centres), in the order ``object_order`` gives. The
    centres can be a runtime parameter: ``pyrobocop.compile(car, parameters={"obstacles": car.obstacles})``, then
    ``compiled.solve(parameters={"obstacles": moved})`` drives around the moved obstacles without rebuilding.

    Objectives: minimise ``∫ (x − x_g)² + (y − y_g)² + (θ − θ_ref)² + v² + u0² + u1² dt`` while reaching the goal.

    Guess: the original's quarter-circle arc, α = (t_{T−1} − t_t)/t_{T−1}, position (2 − 2 sin(πα/2),
    2 cos(πα/2)), v = (1 − α) π/3, u = (2, 5), heading constant at the start's.

    Model quirks (docs/reference/original-quirks.md), reproduced with ``original=True``: ⚑ the kinematics
    ``ẋ = v sin θ``, ``ẏ = v cos θ`` and ⚑ vertices rotated by −θ, which together measure θ clockwise from the y axis
    (a compass heading); ⚑ the guess puts the element index t in place of the time t_t in α. The examples' poses
    are written in the original's convention; by default they are converted to the standard one with
    θ = π/2 − θ_original (start, goal and θ_ref), so both settings describe the same physical motion.
    """

    LABELS = {"x": ("x [m]", "y [m]", "θ [rad]", "v [m/s]"), "u": ("curvature [1/m]", "acceleration [m/s²]")}

    CAR_HALF_SIDE = 0.25
    OBSTACLE_HALF_SIDE = 0.5

    def __init__(self, *, start, goal, obstacles, object_order=None, T: int = 50, dt: float = 0.1,
                 target_heading: float = np.pi / 6, original: bool = False) -> None:
        self.T = int(T)
        self.dt = float(dt)
        self.original = bool(original)
        self.times = self.dt * np.arange(self.T + 1)
        self.x_start = np.asarray(start, dtype=float)
        self.x_goal = np.asarray(goal, dtype=float)
        self.target_heading = float(target_heading)
        #: obstacle centres (n_obstacles, 2); a runtime parameter of ``pyrobocop.compile`` moves them per solve
        self.obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 2)
        # object_order: the sequence of objects, "car" or an obstacle index (the original interleaves them).
        order = list(object_order) if object_order is not None else [*range(len(self.obstacles)), "car"]
        self._objects = order
        self.object_names = [("car" if o == "car" else f"obstacle {o}") for o in order]
        self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc = 4, 0, 2, 0, 0

    def get_info(self):
        return self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc, self.T, self.times, 0, 0

    def bounds(self, t):
        inf = np.inf
        lb = np.array([-inf] * 8 + [-np.pi / 3, -10.0])
        ub = np.array([inf] * 8 + [np.pi / 3, 10.0])
        return lb, ub

    def bounds_finaltime(self):
        return self.x_goal.copy(), self.x_goal.copy()

    def initialcondition(self):
        return self.x_start.copy()

    def initialpoint(self, t):
        t_last = self.times[self.T - 1]
        now = float(t) if self.original else self.times[t]  # ⚑ the original uses the index as a time
        alpha = (t_last - now) / t_last
        v = (1.0 - alpha) * np.pi / 3
        theta = self.x_start[2]
        x = np.array([2.0 - 2.0 * np.sin(np.pi * alpha / 2), 2.0 * np.cos(np.pi * alpha / 2), theta, v])
        xdot = np.array([v * np.cos(theta), v * np.sin(theta), 0.0, 0.0])
        return x, xdot, np.zeros(0), np.array([2.0, 5.0])

    def objective(self, t, x, xdot, y, u, params):
        xg, yg = self.x_goal[0], self.x_goal[1]
        return ((x[0] - xg) ** 2 + (x[1] - yg) ** 2 + (x[2] - self.target_heading) ** 2 + x[3] ** 2
                + u[0] ** 2 + u[1] ** 2)

    def constraint(self, c, t, x, xdot, y, u, params):
        if self.original:  # ⚑ heading measured from the y axis
            vx, vy = x[3] * np.sin(x[2]), x[3] * np.cos(x[2])
        else:
            vx, vy = x[3] * np.cos(x[2]), x[3] * np.sin(x[2])
        c[0] = -xdot[0] + vx
        c[1] = -xdot[1] + vy
        c[2] = -xdot[2] + u[0] * x[3]
        c[3] = -xdot[3] + u[1]

    # ---- objects -------------------------------------------------------------------------------------------------
    def get_objects_info(self):
        return len(self._objects), [o == "car" for o in self._objects], [4] * len(self._objects)

    def get_object_vertices(self, verts, ind, x, xdot, y, u):
        obj = self._objects[ind]
        if obj == "car":
            verts[:, :] = square((x[0], x[1]), self.CAR_HALF_SIDE, x[2], clockwise=self.original)
        else:
            verts[:, :] = square(self.obstacles[obj], self.OBSTACLE_HALF_SIDE)


def _pose(x: float, y: float, heading_original: float, v: float, original: bool) -> tuple[float, ...]:
    """A pose given in the original's compass convention, in the model's convention."""
    return x, y, heading_original if original else np.pi / 2 - heading_original, v


def car_one_obstacle(T: int = 50, dt: float = 0.1, original: bool = False) -> CarObstacles:
    """From (0, 0) heading up to (3, 3) heading right (original's poses (0, 0, 0, 0) → (3, 3, π/2, 0)), past one
    obstacle centred at (2, 2); T = 50, dt = 0.1."""
    return CarObstacles(start=_pose(0.0, 0.0, 0.0, 0.0, original), goal=_pose(3.0, 3.0, np.pi / 2, 0.0, original),
                        obstacles=[(2.0, 2.0)], object_order=[0, "car"], T=T, dt=dt,
                        target_heading=_pose(0, 0, np.pi / 3, 0, original)[2], original=original)


def car_two_obstacles(T: int = 60, dt: float = 0.1, original: bool = False) -> CarObstacles:
    """From (1, 4) heading up into the 0.7 m gap between obstacles centred at (2, 1.65) and (2, 3.35), ending at
    (2, 2.5) heading right (original's poses (1, 4, 0, 0) → (2, 2.5, π/2, 0)); T = 60, dt = 0.1."""
    return CarObstacles(start=_pose(1.0, 4.0, 0.0, 0.0, original), goal=_pose(2.0, 2.5, np.pi / 2, 0.0, original),
                        obstacles=[(2.0, 1.65), (2.0, 3.35)], object_order=[0, "car", 1], T=T, dt=dt,
                        target_heading=_pose(0, 0, np.pi / 3, 0, original)[2], original=original)


def _plots(solution, problem, out_dir, gif=False):
    from ..viz.collision import collision_plots

    # the original's θ is a compass heading (clockwise from the y axis), the standard one counter-clockwise from x
    heading = (lambda x: np.pi / 2 - x[2]) if problem.original else (lambda x: x[2])
    return collision_plots(solution, problem, out_dir, gif=gif, heading=heading, reversing=lambda x: x[3] < -1e-3)


EXAMPLES = [
    Example(
        name="car_obstacle",
        description="Kinematic car from (0, 0) heading up to (3, 3) heading right, around one square obstacle "
                    "(T = 50).",
        factory=car_one_obstacle,
        scheme=Radau(1),
        coarse=MappingProxyType({"T": 25, "dt": 0.2}),
        plots=_plots,
    ),
    Example(
        name="car_two_obstacles",
        description="Kinematic car from (1, 4) heading up into the 0.7 m gap between two square obstacles (T = 60).",
        factory=car_two_obstacles,
        scheme=Radau(1),
        coarse=MappingProxyType({"T": 30, "dt": 0.2}),
        plots=_plots,
    ),
]
