"""The typed result of a solve."""

from __future__ import annotations

import json
import logging
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..errors import SolutionFileError, SolveFailed
from ..nlp.status import Status
from .archive import DEFAULT_MAX_BYTES, Member, read_npz
from .diagnostics import Violation
from .files import replacing
from .text import terminal_text

log = logging.getLogger("pyrobocop")

SCHEMA_VERSION = 2
#: Older files this version still reads (version 1 had no names, units or physical times).
_READABLE = (1, 2)

#: The arrays of ``solution.npz`` and their axes (T elements, K points per element, n_z NLP variables, n_g rows);
#: the physical times are absent from version-1 files.
_SCHEMA = {
    "times": Member(("T+1",)), "x": Member(("T+1", "n_d")), "x_points": Member(("T", "K", "n_d")),
    "xdot": Member(("T", "K", "n_d")), "y": Member(("T", "K", "n_a")), "u": Member(("T", "K", "n_u")),
    "collocation_times": Member(("T", "K")), "p": Member(("n_p",)), "z": Member(("n_z",)),
    "lam_z": Member(("n_z",)), "lam_g": Member(("n_g",)), "metadata": Member((), kinds="U"),
    "physical_times": Member(("T+1",), required=False),
    "physical_collocation_times": Member(("T", "K"), required=False),
}
_ARRAYS = tuple(name for name in _SCHEMA if name != "metadata")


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
    build_path: str = ""  # which build path and why, e.g. "grouped (2 structures, 3 data columns; recorded, ...)"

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
    With finite elements with switch detection (``solve(..., fesd=FESD())``) ``times`` and ``collocation_times`` are
    the solved element boundaries and points; ``report["switches"]`` holds the pairs' switch times and active sides
    (``results/switches.py``: exact boundaries with FESD, interpolated on a fixed grid).
    ``objective`` is the problem's own (its Lagrange and Mayer terms) at the returned point; with a complementarity
    ``Penalty`` (or FESD's step-equilibration cost), ``penalty`` is that term there (the solver minimised
    ``objective + penalty``), else None.
    ``example`` records the bundled example that produced the solution, ``{"name": ..., "arguments": {...}}``
    (set by ``pyrobocop solve``, empty otherwise): ``pyrobocop show`` rebuilds the example's figures from it.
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
    penalty: float | None = None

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
    example: dict = field(default_factory=dict)

    def raise_for_status(self) -> Solution:
        """Raise ``SolveFailed`` (carrying this solution) unless the solve succeeded; return self otherwise."""
        if not self.success:
            raise SolveFailed(self)
        return self

    def summary(self) -> str:
        """A few lines for people: status, objective, iterations, timings, worst violations."""
        s = self.stats
        lines = [
            f"{terminal_text(self.problem)} [{self.scheme}]: {self.status.name} "
            f"({'success' if self.success else 'FAILED'})",
            f"  {self.status.message}",
            f"  objective {self.objective:.10g}   iterations {self.iterations}   "
            f"complementarity residual {self.complementarity_residual:.3g}   max violation {self.max_violation:.3g}",
            f"  build {s.wall_build_s:.3f} s   solve {s.wall_solve_s:.3f} s   "
            f"(IPOPT internal {s.ipopt_internal_s:.3f} s,"
            f" function evaluations {s.ipopt_eval_s:.3f} s)   {s.n_variables} variables, {s.n_constraints} rows",
        ]
        if self.penalty is not None:
            lines.insert(3, f"  penalty {self.penalty:.10g} (a Penalty's or FESD's terms; the solver minimised "
                            f"objective + penalty = {self.objective + self.penalty:.10g})")
        if s.build_path:
            lines.append(f"  build path: {s.build_path}")
        t0, tf = float(self.physical_times[0]), float(self.physical_times[-1])
        scaled = not np.allclose(self.physical_times, self.times)
        lines.append(f"  time [{t0:.6g}, {tf:.6g}] s" + (" (physical time; the grid is normalised)" if scaled else ""))
        if self.p.size:
            lines.append("  parameters " + ", ".join(f"{self.names['p'][i]} = {v:.6g}" + (
                f" {self.units['p'][i]}" if self.units["p"][i] else "") for i, v in enumerate(self.p)))
        lines += [f"  violation: {terminal_text(str(v))}" for v in self.violations]
        return "\n".join(lines)

    def metadata(self) -> dict:
        """The scalars of this solution as plain Python values; ``summary.json`` holds them.

        Keys: ``schema_version``, ``problem``, ``scheme``, ``success``, ``status`` (a ``Status`` name),
        ``message``, ``objective`` (the problem's own), ``penalty`` (a ``Penalty``'s or FESD's term, else null),
        ``iterations``, ``complementarity_residual``, ``max_violation``,
        ``violations`` (``label``, ``amount``), ``stats`` (``Stats`` without ``history``), ``report``,
        ``final_state``, ``parameters``, ``names``, ``units``, ``added``, ``initial_time``, ``final_time``
        (physical, s), ``example`` (``name``, ``arguments``; empty when not from an example).
        Non-finite numbers (a NaN objective, an infinite violation) are NaN/inf here and ``null`` in
        ``summary.json``, which is strict JSON (``pyrobocop.results.files.write_json``).
        """
        stats = asdict(self.stats)
        stats.pop("history")
        return {
            "schema_version": SCHEMA_VERSION, "problem": self.problem, "scheme": self.scheme,
            "success": self.success, "status": self.status.name, "message": self.status.message,
            "objective": self.objective, "penalty": self.penalty, "iterations": self.iterations,
            "complementarity_residual": self.complementarity_residual, "max_violation": self.max_violation,
            "violations": [asdict(v) for v in self.violations], "stats": stats, "report": self.report,
            "final_state": self.x[-1].tolist(), "parameters": self.p.tolist(),
            "names": self.names, "units": self.units, "added": self.added,
            "initial_time": float(self.physical_times[0]), "final_time": float(self.physical_times[-1]),
            "example": self.example,
        }

    def save(self, path: str | Path) -> Path:
        """Write arrays and metadata to one ``.npz`` file (``.npz`` appended when missing), atomically and never
        through a symbolic link; returns the path written. ``Solution.load`` reads it back."""
        path = Path(path)
        path = path if path.suffix == ".npz" else path.with_name(path.name + ".npz")
        arrays = {name: getattr(self, name) for name in _ARRAYS}
        arrays.update({f"history_{k}": v for k, v in self.stats.history.items()})
        with replacing(path) as handle:
            np.savez_compressed(handle, metadata=np.array(json.dumps(self.metadata(), default=to_json)), **arrays)
        return path

    @classmethod
    def load(cls, path: str | Path, *, max_bytes: int = DEFAULT_MAX_BYTES) -> Solution:
        """Read a file written by ``save``. The file is untrusted: array headers are checked against the schema
        (shapes consistent with one another, at most ``max_bytes`` in all) before any data is read, then the
        metadata and its consistency with the arrays. Raises ``SolutionFileError`` (one line) on any defect."""
        arrays, dims = read_npz(path, _SCHEMA, optional_prefix="history_", max_bytes=max_bytes)
        try:
            return _from_arrays(arrays, dims)
        except SolutionFileError as exc:
            raise SolutionFileError(f"{path}: {exc}") from None


def _from_arrays(arrays: dict[str, np.ndarray], dims: dict[str, int]) -> Solution:
    """A ``Solution`` from the arrays ``read_npz`` returned, its metadata checked."""
    try:
        meta = json.loads(str(arrays.pop("metadata")))
    except ValueError as exc:
        raise SolutionFileError(f"its metadata is not JSON ({exc})") from None
    if not isinstance(meta, dict) or meta.get("schema_version") not in _READABLE:
        version = meta.get("schema_version") if isinstance(meta, dict) else None
        raise SolutionFileError(f"schema version {version!r}; this pyrobocop reads versions {list(_READABLE)}")
    history = {k[len("history_"):]: arrays.pop(k) for k in list(arrays) if k.startswith("history_")}
    try:
        status = Status[meta["status"]]
        stats = Stats(**meta["stats"], history=history)
        solution = Solution(
            success=meta["success"], status=status, objective=meta["objective"], iterations=meta["iterations"],
            complementarity_residual=meta["complementarity_residual"], stats=stats,
            max_violation=meta["max_violation"], violations=tuple(Violation(**v) for v in meta["violations"]),
            problem=meta["problem"], scheme=meta["scheme"], report=meta["report"], names=meta.get("names", {}),
            units=meta.get("units", {}), added=meta.get("added", {"y": 0, "u": 0}), example=meta.get("example", {}),
            penalty=meta.get("penalty"),
            **arrays,
        )
    except (KeyError, TypeError, AttributeError, ValueError) as exc:
        raise SolutionFileError(f"its metadata lacks or garbles a field ({type(exc).__name__}: {exc})") from None
    _check_consistent(solution, dims)
    return solution


def _check_consistent(s: Solution, dims: dict[str, int]) -> None:
    """The metadata agrees with itself and with the arrays (shapes were checked against each other already)."""
    types = {"success": (s.success, bool), "objective": (s.objective, (int, float)), "iterations": (s.iterations, int),
             "problem": (s.problem, str), "scheme": (s.scheme, str), "report": (s.report, dict),
             "example": (s.example, dict), "complementarity_residual": (s.complementarity_residual, (int, float)),
             "max_violation": (s.max_violation, (int, float)),
             "penalty": (s.penalty, (int, float, type(None))),
             "stats.n_variables": (s.stats.n_variables, int), "stats.n_constraints": (s.stats.n_constraints, int)}
    for name, (value, kind) in types.items():
        if not isinstance(value, kind) or (kind is not bool and isinstance(value, bool)):
            raise SolutionFileError(f"metadata {name} is {value!r}; expected {getattr(kind, '__name__', 'a number')}")
    problems = []
    if s.success != s.status.success:
        problems.append(f"success = {s.success} but status {s.status.name} means success = {s.status.success}")
    if dims["T+1"] != dims["T"] + 1:
        problems.append(f"{dims['T+1']} boundary times for {dims['T']} elements (expected T + 1)")
    if s.iterations < 0:
        problems.append(f"iterations = {s.iterations}")
    if s.z.size and s.z.size != s.stats.n_variables:
        problems.append(f"z has {s.z.size} entries but stats.n_variables = {s.stats.n_variables}")
    if s.lam_g.size and s.lam_g.size != s.stats.n_constraints:
        problems.append(f"lam_g has {s.lam_g.size} entries but stats.n_constraints = {s.stats.n_constraints}")
    if not (np.all(np.isfinite(s.times)) and np.all(np.diff(s.times) > 0)):
        problems.append("times are not finite and strictly increasing")
    if not (np.all(np.isfinite(s.physical_times)) and np.all(np.diff(s.physical_times) >= 0)):
        problems.append("physical_times are not finite and non-decreasing")
    sizes = {"x": dims["n_d"], "y": dims["n_a"], "u": dims["n_u"], "p": dims["n_p"]}
    for what in ("names", "units"):
        given = getattr(s, what)
        if set(given) != set(sizes) or any(len(given[k]) != n or not all(isinstance(v, str) for v in given[k])
                                           for k, n in sizes.items()):
            problems.append(f"{what} do not give one string per variable of x, y, u, p")
    if not (isinstance(s.added, dict) and all(isinstance(s.added.get(k), int) and 0 <= s.added[k] <= sizes[k]
                                              for k in ("y", "u"))):
        problems.append(f"added = {s.added!r}; expected counts of appended y and u columns")
    if problems:
        raise SolutionFileError("inconsistent: " + "; ".join(problems))
