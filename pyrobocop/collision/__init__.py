"""Collision avoidance between polytopes: a problem → problem pass applied before transcription."""

from .distance import ClosestPoints, polytope_distance
from .polytope import MinimumDistance, SeparatingHyperplane
from .report import CollisionDistances, collision_distances
from .wrap import CollisionAvoidance, CollisionOptions, with_collision_avoidance

__all__ = ["ClosestPoints", "CollisionAvoidance", "CollisionDistances", "CollisionOptions", "MinimumDistance",
           "SeparatingHyperplane", "collision_distances", "polytope_distance", "with_collision_avoidance"]
