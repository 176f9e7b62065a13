"""Vertex matrices of common shapes, for ``get_object_vertices``. Entries may be floats or CasADi symbols."""

from __future__ import annotations

import numpy as np


def square(centre, half_side: float, theta=0.0, *, clockwise: bool = False) -> np.ndarray:
    """Corners (3 x 4 object array, z = 0) of a square of half-side ``half_side`` centred at ``centre = (x, y)``,
    rotated by ``theta`` about z (counter-clockwise; ``clockwise=True`` rotates by −θ). Corner k sits at angle
    (2k + 1)π/4 + θ from the centre, k = 0..3 (counter-clockwise order)."""
    d = np.sqrt(2.0) * half_side
    turn = -theta if clockwise else theta
    V = np.empty((3, 4), dtype=object)
    for col, k in enumerate((1, 3, 5, 7)):
        angle = k * np.pi / 4 + turn
        V[0, col] = centre[0] + d * np.cos(angle)
        V[1, col] = centre[1] + d * np.sin(angle)
        V[2, col] = 0.0
    return V


def box(centre, half_sizes) -> np.ndarray:
    """Corners (3 x 8 object array) of an axis-aligned box centred at ``centre = (x, y, z)`` with half-sizes
    ``(hx, hy, hz)``."""
    V = np.empty((3, 8), dtype=object)
    col = 0
    for sx in (-1.0, 1.0):
        for sy in (-1.0, 1.0):
            for sz in (-1.0, 1.0):
                V[:, col] = (centre[0] + sx * half_sizes[0], centre[1] + sy * half_sizes[1],
                             centre[2] + sz * half_sizes[2])
                col += 1
    return V
