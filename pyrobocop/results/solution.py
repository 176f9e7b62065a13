"""The typed result of a solve."""

from __future__ import annotations

import json
import logging
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..errors import SolveFailed
from ..nlp.status import Status
from .diagnostics import Violation

log = logging.getLogger("pyrobocop")

SCHEMA_VERSION = 1

_ARRAYS = ("times", "x", "x_points", "xdot", "y", "u", "collocation_times", "p", "z", "lam_z", "lam_g")


def to_json(value):
    """``json.dumps`` default for numpy scalars and arrays (reports hold them)."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


@dataclass(frozen=True)
class Stats:
    """Timings (seconds), sizes and per-iteration histories of a solve.

    ``ipopt_internal_s`` is IPOPT's own work (linear algebra, line search); ``ipopt_eval_s`` the time spent
    evaluating functions and derivatives. ``history`` holds per-iteration arrays (``mu``, ``obj``, ``inf_pr``,
    ``inf_du`` and, for barrier-linked complementarity, ``delta``).
    """

    wall_build_s: float
    wall_solve_s: float
    ipopt_internal_s: float
    ipopt_eval_s: float
    n_variables: int
    n_constraints: int
    symbolic_time: bool
    solves: int = 1
    history: dict[str, np.ndarray] = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class Solution:
    """Trajectories and outcome of ``pyrobocop.solve``. Shapes: T elements, K points per element.

    ``x`` (T+1, n_d) holds the states at element boundaries (``x[0]`` = x(t0), ``x[-1]`` = x(tf)), ``x_points``,
    ``xdot``, ``y`` and ``u`` (T, K, n) the values at the collocation points ``collocation_times`` (T, K). For
    minimum-time problems written with the protocol's recipe, times are the normalised ones the class declares.
    A failed solve still carries its last iterate; ``success`` is False and ``status`` says why.
    """

    success: bool
    status: Status
    objective: float
    iterations: int
    times: np.ndarray
    x: np.ndarray
    x_points: np.ndarray
    xdot: np.ndarray
    y: np.ndarray
    u: np.ndarray
    collocation_times: np.ndarray
    p: np.ndarray
    complementarity_residual: float
    stats: Stats
    max_violation: float = 0.0
    violations: tuple[Violation, ...] = ()
    problem: str = ""
    scheme: str = ""
    z: np.ndarray = field(default_factory=lambda: np.zeros(0))
    lam_z: np.ndarray = field(default_factory=lambda: np.zeros(0))
    lam_g: np.ndarray = field(default_factory=lambda: np.zeros(0))
    report: dict = field(default_factory=dict)

    def raise_for_status(self) -> Solution:
        """Raise ``SolveFailed`` (carrying this solution) unless the solve succeeded; return self otherwise."""
        if not self.success:
            raise SolveFailed(self)
        return self

    def summary(self) -> str:
        """A few lines for people: status, objective, iterations, timings, worst violations."""
        s = self.stats
        lines = [
            f"{self.problem} [{self.scheme}]: {self.status.name} ({'success' if self.success else 'FAILED'})",
            f"  {self.status.message}",
            f"  objective {self.objective:.10g}   iterations {self.iterations}   "
            f"complementarity residual {self.complementarity_residual:.3g}   max violation {self.max_violation:.3g}",
            f"  build {s.wall_build_s:.3f} s   solve {s.wall_solve_s:.3f} s   (IPOPT internal {s.ipopt_internal_s:.3f} s,"
            f" function evaluations {s.ipopt_eval_s:.3f} s)   {s.n_variables} variables, {s.n_constraints} rows",
        ]
        if self.p.size:
            lines.append(f"  parameters p = {np.array2string(self.p, precision=6)}")
        lines += [f"  violation: {v}" for v in self.violations]
        return "\n".join(lines)

    def metadata(self) -> dict:
        """JSON-serialisable scalars of this solution (what ``summary.json`` holds)."""
        stats = asdict(self.stats)
        stats.pop("history")
        return {
            "schema_version": SCHEMA_VERSION, "problem": self.problem, "scheme": self.scheme,
            "success": self.success, "status": self.status.name, "message": self.status.message,
            "objective": self.objective, "iterations": self.iterations,
            "complementarity_residual": self.complementarity_residual, "max_violation": self.max_violation,
            "violations": [asdict(v) for v in self.violations], "stats": stats, "report": self.report,
            "final_state": self.x[-1].tolist(), "parameters": self.p.tolist(),
        }

    def save(self, path: str | Path) -> Path:
        """Write arrays and metadata to one ``.npz`` file; ``Solution.load`` reads it back."""
        path = Path(path)
        arrays = {name: getattr(self, name) for name in _ARRAYS}
        arrays.update({f"history_{k}": v for k, v in self.stats.history.items()})
        np.savez_compressed(path, metadata=np.array(json.dumps(self.metadata(), default=to_json)), **arrays)
        return path if path.suffix == ".npz" else path.with_name(path.name + ".npz")

    @classmethod
    def load(cls, path: str | Path) -> Solution:
        with np.load(Path(path), allow_pickle=False) as data:
            meta = json.loads(str(data["metadata"]))
            if meta.get("schema_version") != SCHEMA_VERSION:
                raise ValueError(f"{path}: schema version {meta.get('schema_version')!r}; "
                                 f"this pyrobocop reads version {SCHEMA_VERSION}")
            arrays = {name: data[name] for name in _ARRAYS}
            history = {k[len("history_"):]: data[k] for k in data.files if k.startswith("history_")}
        stats = Stats(**meta["stats"], history=history)
        return cls(
            success=meta["success"], status=Status[meta["status"]], objective=meta["objective"],
            iterations=meta["iterations"], complementarity_residual=meta["complementarity_residual"],
            stats=stats, max_violation=meta["max_violation"],
            violations=tuple(Violation(**v) for v in meta["violations"]), problem=meta["problem"],
            scheme=meta["scheme"], report=meta["report"], **arrays,
        )
