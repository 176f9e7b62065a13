"""The NLP handed to IPOPT: ``min f(z; q)  s.t.  lbg <= g(z; q) <= ubg,  lbz <= z <= ubz``.

``q`` are NLP parameters that change between solves without rebuilding anything: first the reformulation's own
(for instance a complementarity relaxation delta), then the transcription's runtime values (``Transcription.runtime``:
declared attributes of the user's object, see ``transcription/runtime.py``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import casadi as ca
import numpy as np

from ..transcription.assemble import Transcription
from ..transcription.blocks import RowBlock


@dataclass(frozen=True, eq=False)
class NLP:
    transcription: Transcription
    f: ca.SX
    blocks: tuple[RowBlock, ...]
    lbz: np.ndarray
    ubz: np.ndarray
    z0: np.ndarray
    q: ca.SX = field(default_factory=lambda: ca.SX(0, 1))
    q_value: np.ndarray = field(default_factory=lambda: np.zeros(0))
    extra_objective: ca.SX | float = 0.0  # the terms a reformulation adds: f = transcription.objective + this
    #: FESD's cross-complementarity terms (``complementarity/cross.py``): products that must vanish too
    cross: ca.SX | None = None

    def __post_init__(self) -> None:
        # read-only: solvers write the NLP's own bounds into IPOPT's buffers once and rely on them not changing
        for bounds in (self.lbz, self.ubz):
            bounds.setflags(write=False)

    @property
    def z(self) -> ca.SX:
        return self.transcription.z

    @property
    def n_strategy_q(self) -> int:
        """Entries of q that belong to the reformulation (the rest are the runtime values)."""
        return int(self.q.shape[0]) - self.transcription.runtime.n

    @cached_property
    def g(self) -> ca.SX:
        return ca.vertcat(*[b.expr for b in self.blocks]) if self.blocks else ca.SX(0, 1)

    @cached_property
    def lbg(self) -> np.ndarray:
        return np.concatenate([b.lb for b in self.blocks]) if self.blocks else np.zeros(0)

    @cached_property
    def ubg(self) -> np.ndarray:
        return np.concatenate([b.ub for b in self.blocks]) if self.blocks else np.zeros(0)

    @cached_property
    def structure(self):
        """Per-element derivative assembly handed to IPOPT (``structured.StructuredNLP``), built once per NLP and
        shared by every solver object of a multi-solve strategy; None when the transcription has no element map."""
        from .structured import structured

        return structured(self)

    def row_label(self, i: int) -> str:
        """Name of row ``i`` of g in the problem's terms, e.g. ``constraint row 2 @ element 17, point 1``."""
        for block in self.blocks:
            if i < len(block):
                return block.label(i)
            i -= len(block)
        raise IndexError(i)

    @cached_property
    def _cross_fn(self) -> ca.Function | None:
        return None if self.cross is None or self.cross.numel() == 0 else ca.Function("cross", [self.z], [self.cross])

    def cross_residual(self, z: np.ndarray) -> float:
        """Largest FESD cross-complementarity term at ``z`` (0.0 without FESD; NaN when one is NaN)."""
        fn = self._cross_fn
        if fn is None:
            return 0.0
        values = np.asarray(fn(z), dtype=float).ravel()
        return float(max(values.max(), 0.0)) if not np.isnan(values).any() else float("nan")
    @property
    def has_extra_objective(self) -> bool:
        """Whether the reformulation adds objective terms (a complementarity ``Penalty``)."""
        extra = self.extra_objective
        return not (isinstance(extra, (int, float)) and extra == 0.0)

    @cached_property
    def _own_objective(self) -> ca.Function:
        return ca.Function("own_objective", [self.z, self.q], [self.transcription.objective])

    def split_objective(self, z: np.ndarray, f: float, runtime: np.ndarray | None = None) -> tuple[float, float]:
        """``(objective, extra)``: the problem's own objective (Lagrange and Mayer terms) at ``z`` and the
        reformulation's terms, ``f − objective``, where the solver's objective was ``f``; ``runtime``: the solve's
        runtime values (None: the declared defaults). Without extra terms ``(f, 0.0)``, nothing evaluated."""
        if not self.has_extra_objective:
            return f, 0.0
        q = self.q_value if runtime is None else np.concatenate([self.q_value[: self.n_strategy_q], runtime])
        own = float(self._own_objective(z, q))
        return own, f - own

    def functions(self) -> ca.Function:
        """``(z, q) -> (f, g)`` for numeric evaluation outside IPOPT."""
        return ca.Function("nlp_fg", [self.z, self.q], [self.f, self.g])


def build_nlp(tr: Transcription, blocks: tuple[RowBlock, ...] = (), objective: ca.SX | float = 0.0,
              q: ca.SX | None = None, q_value: np.ndarray | None = None,
              extra_bounds: tuple[np.ndarray, np.ndarray] | None = None) -> NLP:
    """Join the transcription with the rows, objective terms and parameters a reformulation adds."""
    lbz, ubz = tr.layout.bounds()
    q = ca.vertcat(q if q is not None else ca.SX(0, 1), tr.runtime.q)
    q_value = np.concatenate([np.zeros(0) if q_value is None else np.asarray(q_value, dtype=float).reshape(-1),
                              tr.runtime.values()])
    if extra_bounds is not None:
        lbz, ubz = np.maximum(lbz, extra_bounds[0]), np.minimum(ubz, extra_bounds[1])
    return NLP(transcription=tr, f=tr.objective + objective, blocks=tr.blocks + tr.extra_blocks + tuple(blocks),
               lbz=lbz, ubz=ubz, z0=tr.layout.guess(), q=q, q_value=q_value, extra_objective=objective)
