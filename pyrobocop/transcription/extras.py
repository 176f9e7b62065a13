"""The rows of the optional methods beyond the paper's protocol (boundary conditions, path and point constraints,
control parameterisations), all outside the element map: SX over z, differentiated with the complementarity rows."""

from __future__ import annotations

from ..protocol.spec import ProblemSpec
from .blocks import RowBlock
from .boundary import boundary_rows, point_constraint_rows
from .controls import control_rows
from .layout import ElementVariables
from .path_constraints import path_rows
from .points import point_values
from .schemes import Scheme


def extra_blocks(spec: ProblemSpec, scheme: Scheme, v: ElementVariables) -> tuple[RowBlock, ...]:
    ext = spec.extensions
    blocks = boundary_rows(spec, v)
    if ext.path is not None or ext.points or ext.controls is not None:
        pts = point_values(scheme, spec.times, v, spec.n_d)
        blocks += path_rows(spec, pts) + point_constraint_rows(spec, pts)
        blocks += control_rows(spec, pts, scheme.coefficients.tau, scheme.explicit)
    return tuple(b for b in blocks if len(b))
