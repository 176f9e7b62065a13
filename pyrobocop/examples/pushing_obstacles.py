"""Planar pushing with slipping among square obstacles (docs/examples/pushing-obstacles.md): contact and collision
in one NLP.

The model is ``PlanarPushing`` of ``pushing.py`` (not duplicated here); these subclasses add the objects (the slider
and static square obstacles) and, for the minimum-time scenarios, the final time as a parameter (the protocol's
minimum-time recipe, docs/reference/protocol.md). Written from the problem definition, not from the original's code.
"""

from __future__ import annotations

import functools
from types import MappingProxyType

import numpy as np

from ..collision.shapes import square
from ..collision.wrap import CollisionOptions
from ..transcription.schemes import Radau
from .pushing import HALF_SIDE, MU, PlanarPushing, scene
from .registry import Example

OBSTACLE_HALF_SIDE = 0.05


class PushingObstacles(PlanarPushing):
    """``PlanarPushing`` (fixed 10 s horizon, quadratic tracking objective) with static square obstacles.

    Objects, in order: obstacle 0, the slider (dynamic), obstacle 1, 2, … (the repo's order). Obstacles are
    squares of half-side 0.05 m centred at ``obstacles``; the slider is the 0.09 m square centred at (x, y) and
    rotated by θ. ``solve`` keeps every slider–obstacle pair at least the collision margin (0.02 m) apart.

    Model quirks (⚑, docs/reference/original-quirks.md), reproduced with ``original=True``: the slider's vertices
    rotate by −θ (its dynamics rotate by +θ, so the drawn and the collision polytope turn the wrong way), and the
    parent's one-step look-ahead of the contact point. Default: vertices rotate by +θ.
    """

    def __init__(self, goal=(0.5, 0.5, 0.0), obstacles=((0.5, 0.62), (0.5, 0.38)), T: int = 100,
                 dt: float | None = None, *, original: bool = False) -> None:
        super().__init__(goal=goal, T=T, dt=dt, original=original)
        self.obstacles = tuple(np.asarray(c, dtype=float).reshape(2) for c in obstacles)
        n = len(self.obstacles)
        self._objects = [0, "slider", *range(1, n)] if n else ["slider"]
        self.object_names = ["slider" if o == "slider" else f"obstacle {o}" for o in self._objects]

    def get_objects_info(self):
        return len(self._objects), [o == "slider" for o in self._objects], [4] * len(self._objects)

    def get_object_vertices(self, verts, ind, x, xdot, y, u):
        obj = self._objects[ind]
        if obj == "slider":
            verts[:, :] = square((x[0], x[1]), HALF_SIDE, x[2], clockwise=self.original)
        else:
            verts[:, :] = square(self.obstacles[obj], OBSTACLE_HALF_SIDE)


class MinimumTimePushingObstacles(PushingObstacles):
    """Reach ``goal`` in minimum time among obstacles (the user guide's listing, docs/examples/pushing-obstacles.md).

    Minimum-time recipe: p = (t_f,) ∈ [0.01, 100] (guess 10); normalised grid τ = t/t_f ∈ [0, 1] with T elements;
    the differential rows are ``−dx/dτ + t_f f(x, y, u)``; no Lagrange term; ``objective_mayer = t_f``. Bounds,
    friction pairs and x(0) = 0 as ``PlanarPushing``; x(t_f) = goal with s ∈ [−0.5, 0.5]; guess zeros. Note that the
    ẋ bounds apply to dx/dτ (as in the guide's listing).

    ⚑ ``original=True`` also sets the look-ahead step to the guide's ``dt = 0.2`` (a time step in seconds used in a
    problem whose grid is normalised).
    """

    def __init__(self, goal=(0.45, 0.4, 1.5 * np.pi), obstacles=((0.30, 0.4), (0.55, 0.4)), T: int = 200, *,
                 original: bool = False) -> None:
        super().__init__(goal=goal, obstacles=obstacles, T=T, dt=0.2 if original else 1.0 / T, original=original)
        self.n_p = 1
        self.times = np.arange(self.T + 1) / self.T

    def bounds_params(self):
        return np.array([0.01]), np.array([100.0])

    def initialpoint_params(self):
        return np.array([10.0])

    def objective(self, t, x, xdot, y, u, params):
        return 0.0

    def labels(self):
        return {**self.LABELS, "p": ("t_f [s]",)}

    def objective_mayer(self, x0, xf, params):
        return params[0][0]

    def physical_time(self, t, params):
        """Seconds: the grid is τ = t/t_f."""
        return t * params[0]

    def constraint(self, c, t, x, xdot, y, u, params):
        tf = params[0][0]
        vx, vy, w = self.twist(x, y, u)
        c[0] = -xdot[0] + tf * vx
        c[1] = -xdot[1] + tf * vy
        c[2] = -xdot[2] + tf * w
        c[3] = -xdot[3] + tf * (y[2] - y[3])
        c[4] = y[0] - u[1] - MU * u[0]
        c[5] = y[1] + u[1] - MU * u[0]


#: The paper's scenario B (minimum time, goal with θ = 3π/2, obstacles beside the goal). The paper shows the
#: obstacles only in a figure; here they flank the goal 0.125 m to each side (0.03 m clear of the slider), for the
#: text's goal 0.02 m lower than the goal so that the start pose keeps 0.025 m from the right one.
PAPER_B_FIGURE = dict(goal=(0.45, -0.1, 1.5 * np.pi), obstacles=((0.325, -0.1), (0.575, -0.1)))
PAPER_B_TEXT = dict(goal=(-0.1, -0.1, 1.5 * np.pi), obstacles=((-0.225, -0.12), (0.025, -0.12)))

#: The guide's goal (0.45, 0.4, 3π/2) lies 0.005 m from the right obstacle: below the default margin of 0.02 m no
#: trajectory can end there (the original's "feasible" point relied on relaxed complementarity, see
#: bench/results_collision.md). The example keeps the guide's geometry and uses the largest round margin it admits.
GUIDE_MARGIN = 0.004


def _plots(solution, problem, out_dir, gif=False):
    """The pushing figures with the obstacles and their margin, and the slider–obstacle distances."""
    from pathlib import Path

    from ..viz.collision import plot_distances, save
    from ..viz.pushing import plot_pushing

    margin = solution.report.get("collision", {}).get("margin")
    obstacles = [np.array(square(c, OBSTACLE_HALF_SIDE)[:2].T, dtype=float) for c in problem.obstacles]
    names = [n for n in problem.object_names if n != "slider"]
    written = plot_pushing(solution, scene(problem, obstacles=obstacles, obstacle_names=names, margin=margin),
                           out_dir, gif=gif)
    distances = plot_distances(solution, problem, margin)
    return [*written, save(distances, Path(out_dir) / "collision_distances.png")]


def _solve_kwargs(margin: float = 0.02, homotopy: bool = False):
    """Measured in bench/bench_collision.py: on the fixed-horizon scenario the homotopy reaches a better local optimum
    (4.921 against 5.212) at the same cost; on the minimum-time ones delta linked to mu is 2-10x cheaper."""
    from ..complementarity import BarrierLinked, Homotopy, PerPair

    return MappingProxyType({"complementarity": Homotopy() if homotopy else PerPair(delta=BarrierLinked()),
                             "collision": CollisionOptions(margin=margin)})


def _scenario(cls, **fixed):
    return functools.partial(cls, **fixed)  # a partial keeps the signature (the CLI reads it)


EXAMPLES = [
    Example(
        name="pushing_obstacles",
        description="Pushing with slipping between two obstacles to (0.5, 0.5, 0) in 10 s (the repo's scenario and "
                    "the paper's scenario A).",
        factory=PushingObstacles, scheme=Radau(1), coarse=MappingProxyType({"T": 50}),
        solve_kwargs=_solve_kwargs(homotopy=True), plots=_plots,
    ),
    Example(
        name="pushing_obstacles_mintime",
        description="Minimum-time pushing between two obstacles to (0.45, 0.4, 3π/2), the user guide's scenario "
                    f"(margin {GUIDE_MARGIN}: the goal is 0.005 m from an obstacle).",
        factory=MinimumTimePushingObstacles, scheme=Radau(1), coarse=MappingProxyType({"T": 50}),
        solve_kwargs=_solve_kwargs(GUIDE_MARGIN), plots=_plots,
    ),
    Example(
        name="pushing_obstacles_paper_b",
        description="Minimum-time pushing to (0.45, −0.1, 3π/2) between two obstacles (the paper's scenario B, "
                    "goal of its figure).",
        factory=_scenario(MinimumTimePushingObstacles, **PAPER_B_FIGURE), scheme=Radau(1),
        coarse=MappingProxyType({"T": 50}), solve_kwargs=_solve_kwargs(), plots=_plots,
    ),
    Example(
        name="pushing_obstacles_paper_b_text",
        description="Minimum-time pushing to (−0.1, −0.1, 3π/2) between two obstacles (the paper's scenario B, "
                    "goal of its text).",
        factory=_scenario(MinimumTimePushingObstacles, **PAPER_B_TEXT), scheme=Radau(1),
        coarse=MappingProxyType({"T": 50}), solve_kwargs=_solve_kwargs(), plots=_plots,
    ),
]
