"""Solvers other than IPOPT behind the ``Solver`` interface (``solver.py``), so the reformulations and
``CompiledProblem`` run them unchanged: ``solve(z0, q, lam_z0, lam_g0) -> SolveResult`` in the transcription's z,
with ``inputs``.

A backend solves either the NLP as it is or its stage-wise form (``stagewise.py``); ``MappedSolver`` moves the
starting point, the bounds and the multipliers between the two and evaluates f and g of the *original* NLP at the
returned point, so a result reported as a success is checked against the rows it was built from.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from typing import Any

import casadi as ca
import numpy as np

from .._validate import is_real
from ..errors import IncompatibleOptionsError
from .problem import NLP
from .quiet import solver_output
from .solver import SolveInputs, Solver, SolveResult
from .stagewise import StagewiseNLP, stagewise
from .status import Status

#: A point reported as converged must satisfy the original rows and bounds to this (absolute) tolerance, else its
#: status becomes ``Status.NOT_FEASIBLE``.
FEASIBILITY_CHECK = 1e-5


class MappedSolver(Solver):
    """One ``casadi.nlpsol`` solver of ``plugin`` on ``nlp`` (``stage_wise``: on its stage-wise form).

    Subclasses give the plugin's options (``opts``) and read its status (``status_of``)."""

    plugin = ""

    def __init__(self, nlp: NLP, opts: Mapping[str, Any], *, stage_wise: bool,
                 inputs: SolveInputs | None = None, quiet: bool = True) -> None:
        """``quiet``: what the plugin prints while it is built and run goes to the log at DEBUG (``quiet.py``)."""
        self.nlp, self.quiet = nlp, quiet
        self.inputs = SolveInputs.of(nlp) if inputs is None else inputs
        self.stage: StagewiseNLP | None = stagewise(nlp) if stage_wise else None
        if self.stage is not None:
            s = self.stage
            problem = {"x": s.w, "f": s.f, "g": s.g, "p": nlp.q}
        else:
            problem = {"x": nlp.z, "f": nlp.f, "g": nlp.g, "p": nlp.q}
        with solver_output(quiet, self.plugin):
            self.solver = ca.nlpsol(f"pyrobocop_{self.plugin}", self.plugin, problem,
                                    {"print_time": False, "error_on_fail": False, **opts})
        self._fg = nlp.functions()

    def stats(self) -> dict[str, Any]:
        """The plugin's statistics of the last run; empty when CasADi cannot report them (sqpmethod with qpOASES
        raises when the start already passed its tests and no QP was solved), which gives ``Status.UNKNOWN``."""
        try:
            return self.solver.stats()
        except RuntimeError:
            return {}

    def run(self, p: np.ndarray, args: dict) -> Status | None:
        """Call the plugin (its outputs in ``self._out``); a subclass returns the status of a run that raised."""
        self._out = self.solver(p=p, **args)
        return None

    def status_of(self, stats: Mapping[str, Any]) -> Status:
        raise NotImplementedError

    def iterations_of(self, stats: Mapping[str, Any]) -> int:
        return int(stats.get("iter_count", 0))

    def solve(self, z0: np.ndarray | None = None, q: np.ndarray | None = None, lam_z0: np.ndarray | None = None,
              lam_g0: np.ndarray | None = None) -> SolveResult:
        nlp, inputs, s = self.nlp, self.inputs, self.stage
        p = self.full_q(q)
        z0 = nlp.z0 if z0 is None else np.asarray(z0, dtype=float)
        lam_z0 = np.zeros(nlp.z.shape[0]) if lam_z0 is None else np.asarray(lam_z0, dtype=float)
        lam_g0 = np.zeros(nlp.g.shape[0]) if lam_g0 is None else np.asarray(lam_g0, dtype=float)
        lbz, ubz = inputs.bounds()
        if s is None:
            args = dict(x0=z0, lbx=lbz, ubx=ubz, lbg=nlp.lbg, ubg=nlp.ubg, lam_x0=lam_z0, lam_g0=lam_g0)
        else:
            lbw, ubw = s.bounds(lbz, ubz)
            args = dict(x0=z0[s.w_src], lbx=lbw, ubx=ubw, lbg=s.lbg, ubg=s.ubg, lam_x0=s.lam_w(lam_z0),
                        lam_g0=s.lam_gw(lam_g0))
        start = time.perf_counter()
        with solver_output(self.quiet, self.plugin):
            failed = self.run(p, args)
        wall = time.perf_counter() - start
        if failed is not None:  # nothing came back: the start is the last iterate
            stats, status, x, lam_x, lam_g = {}, failed, z0, lam_z0, lam_g0
        else:
            stats = self.stats()
            out = self._out
            x, lam_x, lam_g = (np.asarray(out[k], dtype=float).ravel() for k in ("x", "lam_x", "lam_g"))
            if s is not None:
                x, lam_x, lam_g = x[s.z_src], s.lam_z(lam_x), s.lam_g(lam_g)
            status = self.status_of(stats)
        f, g = self.evaluate(x, p)
        if status.success and _violation(x, g, nlp, (lbz, ubz)) > FEASIBILITY_CHECK:
            status = Status.NOT_FEASIBLE
        return SolveResult(z=x, f=f, g=g, lam_z=lam_x, lam_g=lam_g, status=status,
                           return_status=str(stats.get("return_status", "")), iterations=self.iterations_of(stats),
                           wall_s=wall, stats=stats)

    def evaluate(self, z: np.ndarray, q: np.ndarray) -> tuple[float, np.ndarray]:
        """f and g of the original NLP at ``z``."""
        f, g = self._fg(z, q)
        return float(f), np.asarray(g, dtype=float).ravel()


def _violation(z: np.ndarray, g: np.ndarray, nlp: NLP, bounds: tuple[np.ndarray, np.ndarray]) -> float:
    rows = np.maximum(nlp.lbg - g, g - nlp.ubg)
    bounds = np.maximum(bounds[0] - z, z - bounds[1])
    return float(max(np.max(rows, initial=0.0), np.max(bounds, initial=0.0)))


def option_items(owner: str, options: Any) -> tuple[tuple[str, Any], ...]:
    """A solver's own options (a mapping or pairs) as sorted, hashable pairs; names must be strings, numbers
    finite."""
    items = tuple(sorted(options.items() if isinstance(options, Mapping) else options))
    for key, value in items:
        if not isinstance(key, str):
            raise IncompatibleOptionsError(f"{owner}: option names are strings; got {key!r}")
        if is_real(value) and not math.isfinite(value):
            raise IncompatibleOptionsError(f"{owner}[{key!r}] = {value!r}: must be finite")
    return items


def reject_extras(name: str, kwargs: Mapping[str, Any]) -> None:
    """The backends take the NLP's own expressions only; a reformulation that wraps them (the barrier link's
    live delta and iteration callback) needs IPOPT."""
    if kwargs:
        raise IncompatibleOptionsError(
            f"solver={name}: the complementarity reformulation needs IPOPT ({', '.join(sorted(kwargs))}: the "
            "barrier link follows IPOPT's mu); use a fixed delta, a Penalty or a Homotopy with this solver")
