"""Distances between the objects of a solved problem, computed from the vertices (not from the NLP's variables)."""

from __future__ import annotations

import dataclasses
import logging
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..protocol.adapter import read_info
from .objects import ObjectSet
from .wrap import CollisionAvoidance

log = logging.getLogger("pyrobocop")


@dataclass(frozen=True, eq=False)
class CollisionDistances:
    """Distances of every object pair at every collocation point.

    ``distances`` (T, K, n_pairs) in problem units (0 when two polytopes overlap); ``times`` (T, K) the collocation
    times in seconds (physical time); ``pairs`` the pair labels; ``closest`` (T, K, n_pairs, 2, dim) the closest
    points (object i, object j).
    """

    times: np.ndarray
    distances: np.ndarray
    pairs: tuple[str, ...]
    closest: np.ndarray

    @property
    def min_distance(self) -> float:
        return float(self.distances.min()) if self.distances.size else float("inf")

    @property
    def min_per_pair(self) -> np.ndarray:
        return self.distances.min(axis=(0, 1)) if self.distances.size else np.zeros(0)

    def worst(self) -> str:
        """``collision slider–obstacle 0 @ element 12, point 1: distance 0.0199``."""
        if not self.distances.size:
            return "no object pairs"
        t, k, p = np.unravel_index(int(np.argmin(self.distances)), self.distances.shape)
        return f"collision {self.pairs[p]} @ element {t}, point {k + 1}: distance {self.distances[t, k, p]:.6g}"


def objects_of(problem: Any, n_d: int) -> tuple[ObjectSet, int, int]:
    if isinstance(problem, CollisionAvoidance):
        return problem.objects, problem.spec.n_a, problem.spec.n_u
    _, n_a, n_u, *_ = read_info(problem)
    return ObjectSet(problem, n_d, n_a, n_u), n_a, n_u


def collision_distances(solution: Any, problem: Any, data: np.ndarray | None = None) -> CollisionDistances:
    """Distance of every object pair of ``problem`` (the user's class or its wrapper) at every collocation point of
    ``solution``, from the vertices ``get_object_vertices`` gives at the solution's x, xdot, y and u (the points
    where the collision rows are imposed; for explicit Euler the state is the element's start state x[t]).

    ``data`` (T, K, n_point): the runtime values the geometry of a compiled problem's solve read at every point
    (``CompiledProblem.solve`` passes its own); None: the problem object's own geometry (a wrapper's declared
    defaults)."""
    n_d = solution.x.shape[1]
    objects, n_a, n_u = objects_of(problem, n_d)
    T, K = solution.collocation_times.shape
    P = len(objects.pairs)
    dist = np.zeros((T, K, P))
    closest = np.zeros((T, K, P, 2, objects.dim))
    explicit = str(getattr(solution, "scheme", "")).startswith("ExplicitEuler")
    states = np.repeat(solution.x[:-1, None, :], K, axis=1) if explicit else solution.x_points
    for t in range(T):
        for k in range(K):
            point = (states[t, k], solution.xdot[t, k], solution.y[t, k, :n_a], solution.u[t, k, :n_u])
            w = None if data is None else data[t, k]
            for p, pair in enumerate(objects.pairs):
                _, _, c = objects.closest(pair, *point, w)
                dist[t, k, p] = c.distance
                closest[t, k, p] = (c.p, c.q)
    return CollisionDistances(times=np.asarray(solution.physical_collocation_times, dtype=float), distances=dist,
                              pairs=tuple(p.label for p in objects.pairs), closest=closest)


def annotate(solution: Any, problem: Any, data: np.ndarray | None = None) -> Any:
    """``solution`` with ``report["collision"]`` (distances of every pair at every point) when ``problem`` is a
    ``CollisionAvoidance``; unchanged otherwise. ``data`` (T, K, n_point): the runtime values of the solve at every
    collocation point (None: the declared defaults). A successful solve closer than the margin is logged loudly."""
    if not isinstance(problem, CollisionAvoidance):
        return solution
    d = collision_distances(solution, problem, data)
    margin = problem.options.margin
    labels = [p.label for p in problem.pairs]
    report = {
        "margin": margin, "formulation": type(problem.options.formulation).__name__,
        "min_distance": d.min_distance, "worst": d.worst(),
        "min_distance_per_pair": {lab: float(v) for lab, v in zip(labels, d.min_per_pair, strict=True)},
        # per pair: T*K values, point fastest then element (the order of solution.collocation_times.ravel())
        "distance": {lab: d.distances[:, :, i].ravel().tolist() for i, lab in enumerate(labels)},
        "variables": {p.label: f"y[{p.y.start}:{p.y.stop}]" + (f", u[{p.u.start}:{p.u.stop}]" if p.block.n_u else "")
                      for p in problem.pairs},
    }
    if solution.success and d.distances.size and d.min_distance < margin - 1e-6:
        log.warning("%s: %s, below the margin %g", problem.spec.name, d.worst(), margin)
    return dataclasses.replace(solution, report={**solution.report, "collision": report})
