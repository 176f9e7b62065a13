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

SCHEMA_VERSION = 2
#: Older files this version still reads (version 1 had no names, units or physical times).
_READABLE = (1, 2)

_ARRAYS = ("times", "x", "x_points", "xdot", "y", "u", "collocation_times", "p", "z", "lam_z", "lam_g")
_TIME_ARRAYS = ("physical_times", "physical_collocation_times")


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
    build_path: str = ""  # which build path and why, e.g. "grouped (2 structures, 3 data columns)"

    history: dict[str, np.ndarray] = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class Solution:
    """Trajectories and outcome of ``pyrobocop.solve``. Shapes: T elements, K points per element.

    ``x`` (T+1, n_d) holds the states at element boundaries (``x[0]`` = x(t0), ``x[-1]`` = x(tf)), ``x_points``,
    ``xdot``, ``y`` and ``u`` (T, K, n) the values at the collocation points ``collocation_times`` (T, K). For
    minimum-time problems written with the protocol's recipe, times are the normalised ones the class declares;
    ``physical_times`` (T+1) and ``physical_collocation_times`` (T, K) are the same instants in seconds, from the
    class's ``physical_time(t, params)`` (equal to the normalised ones without it).
    ``names`` and ``units`` map ``x``, ``y``, ``u``, ``p`` to one string per variable (``get_variable_names()`` /
    ``get_variable_units()``, else ``x[0]``... and ``""``); ``added`` counts the trailing columns of ``y`` and ``u``
    that the package appended (collision avoidance), which are not the user's variables.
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
    names: dict = field(default_factory=dict)
    units: dict = field(default_factory=dict)
    added: dict = field(default_factory=lambda: {"y": 0, "u": 0})
    physical_times: np.ndarray | None = None
    physical_collocation_times: np.ndarray | None = None

    def __post_init__(self) -> None:
        # solutions built without names (older files, hand-made ones) get the defaults
        sizes = {"x": self.x.shape[1], "y": self.y.shape[2], "u": self.u.shape[2], "p": self.p.size}
        names = {k: list(self.names.get(k, [f"{k}[{i}]" for i in range(n)])) for k, n in sizes.items()}
        units = {k: list(self.units.get(k, [""] * n)) for k, n in sizes.items()}
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "units", units)
        if self.physical_times is None:
            object.__setattr__(self, "physical_times", np.asarray(self.times, dtype=float).copy())
        if self.physical_collocation_times is None:
            object.__setattr__(self, "physical_collocation_times",
                               np.asarray(self.collocation_times, dtype=float).copy())

    def label(self, key: str, i: int) -> str:
        """``name [unit]`` of variable i of ``key`` (``x``, ``y``, ``u``, ``p``)."""
        unit = self.units[key][i]
        return f"{self.names[key][i]} [{unit}]" if unit else self.names[key][i]

    @property
    def final_time(self) -> float:
        """The physical final time t_f in seconds."""
        return float(self.physical_times[-1])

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
        t0, tf = float(self.physical_times[0]), float(self.physical_times[-1])
        scaled = not np.allclose(self.physical_times, self.times)
        lines.append(f"  time [{t0:.6g}, {tf:.6g}] s" + (" (physical time; the grid is normalised)" if scaled else ""))
        if self.p.size:
            lines.append("  parameters " + ", ".join(f"{self.names['p'][i]} = {v:.6g}" + (
                f" {self.units['p'][i]}" if self.units["p"][i] else "") for i, v in enumerate(self.p)))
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
            "names": self.names, "units": self.units, "added": self.added,
            "initial_time": float(self.physical_times[0]), "final_time": float(self.physical_times[-1]),
        }

    def save(self, path: str | Path) -> Path:
        """Write arrays and metadata to one ``.npz`` file; ``Solution.load`` reads it back."""
        path = Path(path)
        arrays = {name: getattr(self, name) for name in _ARRAYS + _TIME_ARRAYS}
        arrays.update({f"history_{k}": v for k, v in self.stats.history.items()})
        np.savez_compressed(path, metadata=np.array(json.dumps(self.metadata(), default=to_json)), **arrays)
        return path if path.suffix == ".npz" else path.with_name(path.name + ".npz")

    @classmethod
    def load(cls, path: str | Path) -> Solution:
        with np.load(Path(path), allow_pickle=False) as data:
            meta = json.loads(str(data["metadata"]))
            if meta.get("schema_version") not in _READABLE:
                raise ValueError(f"{path}: schema version {meta.get('schema_version')!r}; "
                                 f"this pyrobocop reads versions {list(_READABLE)}")
            arrays = {name: data[name] for name in _ARRAYS}
            arrays.update({name: data[name] for name in _TIME_ARRAYS if name in data.files})
            history = {k[len("history_"):]: data[k] for k in data.files if k.startswith("history_")}
        stats = Stats(**meta["stats"], history=history)
        return cls(
            success=meta["success"], status=Status[meta["status"]], objective=meta["objective"],
            iterations=meta["iterations"], complementarity_residual=meta["complementarity_residual"],
            stats=stats, max_violation=meta["max_violation"],
            violations=tuple(Violation(**v) for v in meta["violations"]), problem=meta["problem"],
            scheme=meta["scheme"], report=meta["report"], names=meta.get("names", {}), units=meta.get("units", {}),
            added=meta.get("added", {"y": 0, "u": 0}), **arrays,
        )
