"""Compile once, solve many: the transcribed NLP, its derivatives and IPOPT kept for re-solves with new numbers.

What may change between solves without re-tracing or rebuilding anything:

* the initial state and the final-state bounds: they are variable bounds, IPOPT inputs of every run;
* runtime parameters and references: attributes of the problem object declared at compile time, traced as NLP
  parameters (``transcription/runtime.py``), also where ``get_object_vertices`` reads them (obstacle geometry: a
  cold start then recomputes the collision variables of its guess, and the collision report measures, against the
  solve's own obstacles);
* the starting point: a previous solution (primal and dual), as is or shifted by whole elements (``warm.py``).

Without a previous solution a solve starts where ``solve`` would: the state guess ``InitialPoint`` picks and the
start rules' IPOPT options (``nlp/start.py``), chosen once at compile time for the class's own x(t0) (a new ``x0``
replaces only the initial state of that guess).

IPOPT options are fixed when CasADi builds a solver, so one solver is built per distinct option set (cold, warm,
a reformulation's stages) and reused by every later solve with that set; ``solver_builds`` counts them.
"""

from __future__ import annotations

import dataclasses
import logging
import threading
import time
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

import casadi as ca
import numpy as np

from .. import pipeline
from .._logging import detail_level
from .._validate import real_array
from ..collision import wrap as collision_pass
from ..collision.wrap import CollisionOptions
from ..complementarity.base import GapIndex, Reformulation
from ..complementarity.options import WARM_OPTIONS
from ..errors import IncompatibleOptionsError, ProblemDefinitionError, SolveInterrupted
from ..nlp.ipopt import IpoptSolver, SolveInputs, check_options
from ..nlp.solver import SolverChoice, check_solver
from ..nlp.start import plain_retry, retries_plain
from ..protocol.adapter import NUMERIC
from ..protocol.interface import ProblemProtocol
from ..results.solution import Solution
from ..transcription.fesd import FESD
from ..transcription.initial import InitialPoint
from ..transcription.layout import Trajectories
from ..transcription.paths import Tracing
from ..transcription.schemes import Scheme
from .lean import LeanSolution
from .numeric import Numbers, Reread, check_reads, numeric_reads
from .stale import Fingerprint
from .warm import WarmStart, check_fits, fit_sizes, shift_maps, shifted

log = logging.getLogger("pyrobocop")


class CompiledProblem:
    """A problem transcribed, differentiated and handed to IPOPT once; ``solve`` re-solves it with new numbers.

    Build it with ``pyrobocop.compile``. The problem object must not change what the NLP baked in (its sizes, its
    grid, anything its methods can see: attributes of the instance and its classes, the lists, dicts, arrays and
    objects they hold, the methods themselves; ``stale.py``): ``solve`` checks and raises
    ``StaleCompiledProblem``; declare such values as runtime ``parameters`` or compile again. A runtime parameter
    read by ``bounds``, ``initialpoint``, ``initialcondition``, ``bounds_finaltime``, ``bounds_params`` or
    ``initialpoint_params`` is followed: those methods are evaluated again for each solve's value (``numeric.py``).

    With ``fesd=FESD(...)`` every solve (cold, warm, ``resolve``) runs the homotopy and polish ``pyrobocop.solve``
    runs with it, and its result's times are the solved element boundaries; see ``compile_problem`` for what is
    refused with it.

    Threads: a compiled problem may be shared by threads; its solves run one at a time (``lock``, held by
    ``solve``, ``resolve``, ``shift`` and the results' diagnostics), since they share the IPOPT solvers and their
    buffers. For solves in parallel, compile one problem per thread (``batch.cache.worker_cache`` does that per
    worker thread).
    """

    _compared_by_identity = True  # by a compiled problem's staleness check (parametric/stale.py)

    def __init__(self, problem: ProblemProtocol, scheme: Scheme | str | None = None, *,
                 complementarity: Reformulation | None = None, collision: CollisionOptions | float | None = None,
                 ipopt_options: Mapping[str, Any] | None = None,
                 parameters: Mapping[str, Any] | None = None, references: Mapping[str, Any] | None = None,
                 verbose: bool = False, complementarity_tol: float = 1e-6, tracing: Tracing | None = None,
                 initial_point: InitialPoint | None = None, solver: SolverChoice | None = None,
                 fesd: FESD | None = None) -> None:
        start = time.perf_counter()
        self.solver = check_solver(solver)
        if fesd is not None:
            check_fesd_solver(self.solver, "compile")
            if references:
                # a reference is one value per collocation point of the nominal grid (or a function of its
                # times); with FESD the points move with the solved element lengths
                raise IncompatibleOptionsError(
                    f"compile(fesd=..., references={sorted(references)!r}): runtime references are values at the "
                    "nominal grid's collocation points, which FESD moves (the element lengths are variables); "
                    "declare them as parameters or compile without fesd")
        complementarity_tol = pipeline.check_tolerance(complementarity_tol)
        ipopt_options = check_options(ipopt_options)
        built = pipeline.build(problem, scheme, complementarity=complementarity, collision=collision,
                               parameters=parameters, references=references, tracing=tracing, fesd=fesd)
        #: the FESD options the NLP was built with (None: the fixed grid)
        self.fesd = fesd
        pipeline.check_initial_point(built.nlp)
        runtime = built.nlp.transcription.runtime
        wrapped = isinstance(built.problem, collision_pass.CollisionAvoidance)
        reads = numeric_reads(problem, runtime, built.nlp.transcription.spec.T)
        check_reads(problem, reads or {}, runtime, wrapped)
        # the numeric methods to evaluate per solve and the names they read (None: all, reads could not be watched)
        followed = {} if wrapped else None if reads is None else {m: n for m, n in reads.items() if m in NUMERIC}
        check_runtime_used(built.nlp, problem, {d.name for d in runtime.parameters} if followed is None else
                           set().union(*followed.values()))
        self.problem, self.built, self.nlp = problem, built, built.nlp
        #: one solve at a time: the solvers, IPOPT's buffers and the start memo are shared by every solve
        self.lock = threading.RLock()
        begin = pipeline.start(built, initial_point)
        self.start, self._z_start = begin.choice, begin.z0
        #: the start rules' options (``nlp/start.py``), as ``solve`` applies them: for IPOPT's cold solves
        self.start_options = begin.adapted
        self._strategy = begin.strategy
        self.options = MappingProxyType(dict(ipopt_options or {}))  # read-only: solvers are looked up by it
        self.verbose, self.complementarity_tol = verbose, complementarity_tol
        self.solver_builds = 0
        self._solvers: dict[tuple, tuple[IpoptSolver, tuple]] = {}
        self._solver_memo: dict[tuple, IpoptSolver] = {}  # the same solvers by the arguments as given
        self._shift_maps: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        spec, layout = self.spec, self.nlp.transcription.layout
        b = layout.parts["B"]
        self._final_index = spec.n_d + (spec.T - 1) * layout.n_e + np.arange(b.start, b.stop)
        self.collocation_times = self.nlp.transcription.grid[2].copy()
        self._sizes = fit_sizes(self.nlp)
        self._default_runtime = self.runtime.values()
        self._default_runtime.setflags(write=False)
        #: the numeric methods that read runtime parameters, evaluated per solve (``numeric.py``); None: none do
        self.reread = None if followed == {} or not self.runtime.parameters else Reread(self, followed)
        self._numbers = Numbers.of(spec, self.nlp.lbz, self.nlp.ubz, self._z_start) if self.reread is None else \
            self.reread.numbers(self._default_runtime)
        self._pending_build_s = time.perf_counter() - start
        self._fingerprint = Fingerprint.of(problem, self.runtime.names)
        #: where each trajectory sits in z (``LeanSolution`` reads them with one fancy-indexing pass each)
        self.z_index = Trajectories(*(None if a is None else np.asarray(a).astype(np.intp) for a in
                                      dataclasses.astuple(layout.unpack(np.arange(layout.n, dtype=float)))))
        self.gap_index = GapIndex(spec, self.z_index.y, layout.n) if spec.n_cc and spec.pairs is not None else None
        wrapped = built.problem
        #: the obstacle geometry reads runtime values (then cold starts and reports follow each solve's values)
        self.moves_objects = isinstance(wrapped, collision_pass.CollisionAvoidance) and wrapped.objects.reads_data
        self._start_memo: tuple[bytes, np.ndarray] | None = None

    @property
    def spec(self):
        """The ``ProblemSpec`` the NLP was built from."""
        return self.nlp.transcription.spec

    @property
    def runtime(self):
        """The declared runtime parameters and references (``RuntimeData``)."""
        return self.nlp.transcription.runtime

    @property
    def times(self) -> np.ndarray:
        """The nominal element boundaries (T+1,); with FESD a solve's own are its ``Solution.times``."""
        return np.asarray(self.spec.times, dtype=float)

    # ---- solving ------------------------------------------------------------------------------------------------
    def solve(self, *, x0: Any = None, final_bounds: tuple[Any, Any] | None = None,
              parameters: Mapping[str, Any] | None = None, references: Mapping[str, Any] | None = None,
              initial_guess: Solution | LeanSolution | WarmStart | None = None,
              ipopt_options: Mapping[str, Any] | None = None, diagnostics: bool = True,
              solver: Any = None) -> Solution:
        """Solve with new numbers; anything not given takes the compiled problem's own value.

        ``x0`` (n_d,): the initial state (replaces ``initialcondition()``), inside ``bounds(0)``.
        ``final_bounds``: ``(lb, ub)`` on x(tf), each (n_d,), ±inf for free (replaces ``bounds_finaltime()``).
        ``parameters`` / ``references``: values of the declared runtime names (``RuntimeData.values``: a reference
        is per collocation point ``(T, K, ...)``, per element ``(T, ...)``, constant, or a function of the time).
        ``initial_guess``: a previous ``Solution`` / ``LeanSolution`` or a ``WarmStart`` (``shift``) of this compiled
        problem; the solve then starts from its primal-dual point with IPOPT's warm-start options (``WARM_OPTIONS``:
        small bound pushes, ``mu_init`` 1e-6, adaptive mu; the compiled and per-solve ``ipopt_options`` override
        them). ``ipopt_options``: merged over the compiled ones for this solve (a new option set builds one more
        solver). ``diagnostics=False``: skip the complementarity report and, when the solve succeeded, the named
        violations (``success``, ``status`` and the residuals are always set).
        ``solver``: ``Fatrop()`` or ``RTI(...)`` for this solve instead of the compiled problem's own (None: that).
        ``resolve`` takes the same arguments and returns the lean result without building the Solution.
        Threads: one solve at a time per compiled problem (``lock``); see the class docstring.
        """
        with self.lock:
            try:
                lean = self.resolve(x0=x0, final_bounds=final_bounds, parameters=parameters, references=references,
                                    initial_guess=initial_guess, ipopt_options=ipopt_options, solver=solver)
            except SolveInterrupted as stop:  # Ctrl-C: as ``pyrobocop.solve``, the interrupt carries the last iterate
                stop.solution = stop.solution.to_solution(diagnostics)
                raise
            return lean.to_solution(diagnostics)

    def resolve(self, *, x0: Any = None, final_bounds: tuple[Any, Any] | None = None,
                parameters: Mapping[str, Any] | None = None, references: Mapping[str, Any] | None = None,
                initial_guess: Solution | LeanSolution | WarmStart | None = None,
                ipopt_options: Mapping[str, Any] | None = None, solver: Any = None) -> LeanSolution:
        """``solve`` for a controller: the same solve, the same checks, returning a ``LeanSolution`` (the status,
        objective, iterations and complementarity residual at once, the trajectories when first read). Ctrl-C
        raises ``SolveInterrupted`` whose ``.solution`` is the LeanSolution of the last iterate."""
        with self.lock:
            return self._resolve(x0, final_bounds, parameters, references, initial_guess, ipopt_options, solver)

    def _resolve(self, x0: Any, final_bounds: tuple[Any, Any] | None, parameters: Mapping[str, Any] | None,
                 references: Mapping[str, Any] | None, initial_guess: Any, ipopt_options: Mapping[str, Any] | None,
                 solver: Any) -> LeanSolution:
        self._fingerprint.check(self.problem)
        runtime = self._default_runtime if _empty(parameters) and _empty(references) else \
            self.runtime.values(parameters, references, self.collocation_times)
        numbers = self._numbers if self.reread is None or runtime is self._default_runtime else \
            self.reread.numbers(runtime)
        nlp, n_d = self.nlp, self.spec.n_d
        lbz, ubz = numbers.lbz, numbers.ubz  # read-only: IPOPT's buffers are written again only for other bounds
        if final_bounds is not None:
            lbz, ubz = lbz.copy(), ubz.copy()
            lbz[self._final_index], ubz[self._final_index] = self._final_bounds(final_bounds, numbers.spec)
        if x0 is not None:
            x0 = self._initial_state(x0, numbers)
        inputs = SolveInputs(lbz=lbz, ubz=ubz, runtime=runtime, x0=x0)
        lam_z0 = lam_g0 = None
        warm = initial_guess is not None
        if warm:
            check_fits(self._sizes, initial_guess)
            pipeline.check_guess_finite(nlp, initial_guess)
            z0, lam_z0, lam_g0 = np.array(initial_guess.z, dtype=float), initial_guess.lam_z, initial_guess.lam_g
        else:
            # with numeric methods that read runtime values, the start follows the solve's values too
            z0 = self._cold_start(runtime) if self.reread is None else numbers.z_start.copy()
        if x0 is not None:
            z0[:n_d] = x0
        backend = self.solver if solver is None else check_solver(solver)
        if self.fesd is not None and solver is not None:
            check_fesd_solver(backend, "solve")
        build_s, self._pending_build_s = self._pending_build_s, 0.0
        make_solver = _SolverMaker(self, ipopt_options, warm, inputs, backend)
        strategy = self._strategy
        try:
            if strategy is not None:
                results, history = strategy.run(nlp, make_solver, z0=z0, lam_z0=lam_z0, lam_g0=lam_g0,
                                                tol=self.complementarity_tol)
            else:
                results, history = [make_solver().solve(z0=z0, lam_z0=lam_z0, lam_g0=lam_g0)], None
        except SolveInterrupted as stop:  # the interrupt carries the last iterate
            stop.solution = LeanSolution(self, [stop.result], None, inputs, build_s + make_solver.build_s, warm)
            raise
        lean = LeanSolution(self, results, history, inputs, build_s + make_solver.build_s, warm)
        if make_solver.adapted and retries_plain(lean.status):
            lean = self._plain_retry(lean, z0, ipopt_options, inputs, backend)
        return lean

    def _plain_retry(self, failed: LeanSolution, z0: np.ndarray, ipopt_options: Mapping[str, Any] | None,
                     inputs: SolveInputs, backend: SolverChoice | None) -> LeanSolution:
        """A cold solve that failed with the start rules' options solved again without them, as ``solve`` does
        (``nlp/start.retries_plain``); the retry is kept when it succeeds, and recorded in ``start_retry``."""
        log.log(detail_level(), "%s: %s with the start rules' options; solving again with IPOPT's plain start",
                self.spec.name, failed.status.name)
        retry = plain_retry(failed.status, failed.iterations, failed.wall_solve_s)
        make_solver = _SolverMaker(self, ipopt_options, False, inputs, backend, plain=True)
        strategy = self.built.strategy
        try:
            if strategy is not None:
                results, history = strategy.run(self.nlp, make_solver, z0=z0, tol=self.complementarity_tol)
            else:
                results, history = [make_solver().solve(z0=z0)], None
        except SolveInterrupted as stop:
            stop.solution = LeanSolution(self, [stop.result], None, inputs, make_solver.build_s, False)
            raise
        plain = LeanSolution(self, results, history, inputs, failed.build_s + make_solver.build_s, False)
        kept = plain if plain.success else failed
        kept.start_retry = {**retry, "status": plain.status.name, "kept": "plain" if plain.success else "adapted"}
        return kept

    def point_data(self, runtime: np.ndarray | None) -> np.ndarray | None:
        """The data vector w of every collocation point (T, K, n_point) for the runtime values ``runtime`` (None:
        the declared defaults) when the obstacle geometry reads them (None otherwise: the compiled geometry is the
        solve's)."""
        if not self.moves_objects:
            return None
        return self.runtime.point_values(self._default_runtime if runtime is None else runtime)

    def _cold_start(self, runtime: np.ndarray) -> np.ndarray:
        """The compiled start ``_z_start``; when the geometry reads runtime values that differ from the defaults,
        with the collision variables recomputed for the solve's geometry from the same state guess (as
        ``CollisionOptions.guess`` says), so the start is consistent with the obstacles of that solve."""
        if runtime is self._default_runtime or not self.moves_objects:
            return self._z_start.copy()
        key = runtime.tobytes()
        if self._start_memo is None or self._start_memo[0] != key:
            wrapped, data = self.built.problem, self.runtime.point_values(runtime)
            # guess row t is element t at its end (row T: the final time): the data of each element's last point
            rows_data = np.concatenate([data[:, -1], data[-1:, -1]])
            rows = wrapped.extend_guess(wrapped.user_rows(self.start.guess), rows_data)
            self._start_memo = (key, self.nlp.transcription.layout.guess(rows))
        return self._start_memo[1].copy()

    def shift(self, guess: Solution | WarmStart, elements: int = 1) -> WarmStart:
        """``guess`` moved ``elements`` elements earlier (receding horizon); the last elements repeat the old last
        one. Pass the result as ``initial_guess`` together with the new ``x0``."""
        if self.fesd is not None:
            raise IncompatibleOptionsError(
                "shift: the problem was compiled with fesd=FESD(...), whose element lengths are variables, so "
                "moving a guess by whole elements does not move it by a known time; warm-start from the previous "
                "Solution as it is (initial_guess=solution) or compile without fesd")
        if isinstance(elements, bool) or not isinstance(elements, (int, np.integer)) \
                or not 0 <= elements < self.spec.T:
            raise ProblemDefinitionError(
                f"shift(elements={elements!r}): expected an integer 0..T-1 = {self.spec.T - 1}")
        check_fits(self._sizes, guess)
        with self.lock:
            if elements not in self._shift_maps:
                self._shift_maps[elements] = shift_maps(self.nlp, int(elements))
            maps = self._shift_maps[elements]
        return shifted(maps, guess)

    # ---- input checks -------------------------------------------------------------------------------------------
    def _state(self, value: Any, what: str, allow_inf: bool) -> np.ndarray:
        n_d = self.spec.n_d
        arr = real_array(value, what).reshape(-1)  # a complex entry or a string is named, not converted
        if arr.size != n_d:
            raise ProblemDefinitionError(
                f"{what} has {arr.size} entries (shape {np.shape(value)}); expected n_d = {n_d}")
        bad = np.flatnonzero(np.isnan(arr) if allow_inf else ~np.isfinite(arr))
        if bad.size:
            raise ProblemDefinitionError(f"{what}[{int(bad[0])}] is {arr[bad[0]]}; expected a finite number"
                                         + (" or ±inf" if allow_inf else ""))
        return arr

    def _initial_state(self, value: Any, numbers: Numbers) -> np.ndarray:
        if isinstance(value, np.ndarray) and value.shape == numbers.x0_range[0].shape and value.dtype == float:
            # a re-solve's usual case, compared as Python floats (a few numpy operations cost more right after an
            # IPOPT run): finite (NaN and ±inf fail) and inside bounds(0)
            for v, lo, hi in zip(value.tolist(), *numbers.x0_lists):
                if not lo <= v <= hi:
                    break
            else:
                return value
        x0 = self._state(value, "x0", allow_inf=False)
        spec = numbers.spec
        lo, hi = spec.lb[0, : spec.n_d], spec.ub[0, : spec.n_d]
        out = np.flatnonzero((x0 < lo) | (x0 > hi))
        if out.size:
            i = int(out[0])
            raise ProblemDefinitionError(
                f"x0[{i}] = {float(x0[i])!r} is outside bounds(0) [{float(lo[i])!r}, {float(hi[i])!r}]")
        return x0

    def _final_bounds(self, value: Any, spec: Any) -> tuple[np.ndarray, np.ndarray]:
        if not isinstance(value, (tuple, list)) or len(value) != 2:
            raise ProblemDefinitionError(f"final_bounds must be a pair (lb, ub); got {type(value).__name__}")
        lb, ub = (self._state(v, f"final_bounds {n}", allow_inf=True) for v, n in zip(value, ("lb", "ub")))
        if self.nlp.transcription.scheme.shares_end_state:  # x(tf) is also the last collocation state
            lb, ub = np.maximum(lb, spec.lb[spec.T - 1, : spec.n_d]), np.minimum(ub, spec.ub[spec.T - 1, : spec.n_d])
        bad = np.flatnonzero(lb > ub)
        if bad.size:
            i = int(bad[0])
            raise ProblemDefinitionError(
                f"final_bounds: no value of x[{i}] lies in the given [{float(value[0][i])!r}, {float(value[1][i])!r}] "
                f"and in bounds({spec.T - 1}) [{float(spec.lb[spec.T - 1, i])!r}, {float(spec.ub[spec.T - 1, i])!r}]")
        return lb, ub


class _SolverMaker:
    """The ``make_solver`` of one solve (what a reformulation's ``run`` calls): the compiled problem's solver for
    the merged option set, built the first time it is asked for, with this solve's inputs.

    Precedence: a reformulation's ``defaults`` < IPOPT's warm-start options (warm solves) or the start rules'
    options (cold IPOPT solves) < the compiled options < this solve's ``ipopt_options`` < a reformulation's
    ``overrides``."""

    def __init__(self, compiled: CompiledProblem, ipopt_options: Mapping[str, Any] | None, warm: bool,
                 inputs: SolveInputs, backend: SolverChoice | None, plain: bool = False) -> None:
        """``plain``: without the start rules' options (the retry of a cold solve that failed with them)."""
        #: ``backend``: the solver choice it builds with (None: IPOPT; ``complementarity.base.solver_choice``)
        self.compiled, self.inputs, self.warm, self.backend, self.build_s = compiled, inputs, warm, backend, 0.0
        self.ipopt_options = check_options(ipopt_options)
        start = compiled.start_options
        #: the start rules' options apply to this solve (a cold IPOPT solve; they set some option)
        self.adapted = not plain and not warm and backend is None and start is not None and start.changes

    def __call__(self, overrides: Mapping[str, Any] | None = None, defaults: Mapping[str, Any] | None = None,
                 **kwargs: Any) -> IpoptSolver:
        compiled = self.compiled
        try:  # the arguments as given: a re-solve finds its solver without sorting and printing the options
            memo = (self.backend, self.warm, self.adapted, tuple(self.ipopt_options.items()),
                    tuple(defaults.items()) if defaults else (), tuple(overrides.items()) if overrides else (),
                    _identity(kwargs) if kwargs else ())
            solver = compiled._solver_memo.get(memo)
        except TypeError:  # an unhashable option value
            memo = solver = None
        if solver is None:
            solver = self._solver(overrides, defaults, kwargs)
            if memo is not None:
                compiled._solver_memo[memo] = solver
        solver.inputs = self.inputs
        return solver

    def _solver(self, overrides: Mapping[str, Any] | None, defaults: Mapping[str, Any] | None,
                kwargs: dict[str, Any]) -> IpoptSolver:
        compiled = self.compiled
        options = {**compiled.options, **self.ipopt_options}
        if self.warm:
            options = {**WARM_OPTIONS, **options}
        elif self.adapted:
            options = {**compiled.start_options.ipopt, **options}  # IPOPT's options only: FATROP has no such ones
        merged = {**(defaults or {}), **options, **(overrides or {})}
        key = (repr(sorted(merged.items())), _identity(kwargs), self.backend)
        if key not in compiled._solvers:
            t = time.perf_counter()
            solver = IpoptSolver(compiled.nlp, merged, verbose=compiled.verbose, **kwargs) if self.backend is None \
                else self.backend.solver(compiled.nlp, merged, verbose=compiled.verbose, **kwargs)
            self.build_s += time.perf_counter() - t
            # the entry keeps the objects whose ids make the key alive
            compiled._solvers[key] = (solver, tuple(kwargs.values()))
            compiled.solver_builds += 1
        return compiled._solvers[key][0]


def check_fesd_solver(backend: SolverChoice | None, where: str) -> None:
    """FESD's solves are IPOPT's: its homotopy stages, polish and cross-complementarity rows were built and
    measured with IPOPT only; FATROP's stage-wise form and the RTI's single SQP step would solve something else."""
    if backend is not None:
        raise IncompatibleOptionsError(
            f"{where}(solver={backend!r}) with fesd=FESD(...): switch detection runs IPOPT's homotopy and the "
            f"polish on the active sets, which {backend.name} does not run; use solver=None (IPOPT) or compile "
            "without fesd")


def _empty(values: Any) -> bool:
    """No runtime values given (None or an empty mapping): the declared defaults, without checking them again."""
    return values is None or (type(values) is dict or isinstance(values, Mapping)) and not values


def _identity(kwargs: Mapping[str, Any]) -> tuple:
    """A hashable key for a solver's non-option arguments: the identity of each object (of each value of a dict),
    so the same callbacks and expressions find the same solver."""
    return tuple((k, tuple((kk, id(vv)) for kk, vv in v.items()) if isinstance(v, Mapping) else id(v))
                 for k, v in sorted(kwargs.items()))


def check_runtime_used(nlp: Any, problem: Any, followed: set[str] = frozenset()) -> None:
    """Every declared runtime name must reach the NLP, or be ``followed`` (read by a numeric method a re-solve
    evaluates again, ``numeric.py``). A value read only where pyrobocop takes numbers once (``get_objects_info``,
    ...) would otherwise be ignored by every re-solve."""
    runtime = nlp.transcription.runtime
    if not runtime.names:
        return
    q = nlp.q[nlp.n_strategy_q:]
    used = np.array(ca.which_depends(ca.vertcat(nlp.f, nlp.g), q, 1, False), dtype=bool)
    n_p, n_r = runtime.n_parameters, runtime.n_reference
    for d in runtime.parameters:
        if d.name in followed:
            continue
        entries = used[d.start: d.start + d.size]
        _report_unused(d.name, "parameter", entries, problem)
    per_point = used[n_p:].reshape(-1, n_r) if n_r else np.zeros((0, 0), dtype=bool)
    for d in runtime.references:
        _report_unused(d.name, "reference", per_point[:, d.start: d.start + d.size].any(axis=0), problem)


def _report_unused(name: str, kind: str, entries: np.ndarray, problem: Any) -> None:
    if entries.size and not entries.any():  # an empty value (size 0) has nothing to read
        raise ProblemDefinitionError(
            f"runtime {kind} {name!r}: no row or objective term of {type(problem).__name__} depends on it, so a "
            f"re-solve with a new value would change nothing. Runtime values take effect where constraint, objective, "
            f"objective_mayer, the optional row methods and get_object_vertices read them, and (parameters) where "
            f"bounds, initialpoint, initialcondition, bounds_finaltime, bounds_params or initialpoint_params read "
            f"them; get_objects_info and the other methods are read once")


def compile_problem(problem: ProblemProtocol, scheme: Scheme | str | None = None, *,
                    complementarity: Reformulation | None = None, collision: CollisionOptions | float | None = None,
                    ipopt_options: Mapping[str, Any] | None = None,
                    parameters: Mapping[str, Any] | None = None, references: Mapping[str, Any] | None = None,
                    verbose: bool = False, complementarity_tol: float = 1e-6, tracing: Tracing | None = None,
                    initial_point: InitialPoint | None = None, solver: SolverChoice | None = None,
                    fesd: FESD | None = None) -> CompiledProblem:
    """Transcribe, differentiate and reformulate ``problem`` once (``pyrobocop.compile``).

    Arguments as for ``solve`` (``tracing``: a ``Tracing``; ``initial_point``: an ``InitialPoint``, the start of
    every solve without ``initial_guess``, chosen here as ``solve`` chooses it), plus ``parameters`` and
    ``references``: attributes of ``problem`` (name -> default value) traced as NLP parameters instead of
    constants, set per solve with ``CompiledProblem.solve(parameters=..., references=...)``. A parameter is one
    value for the horizon (a mass, a goal pose), a reference one value per collocation point (the default gives its
    shape at one point). ``constraint``, ``objective``,
    ``objective_mayer`` and ``get_object_vertices`` see CasADi symbols of the declared shape in those attributes
    while they are traced (``objective_mayer`` sees a reference's value at the last point), so obstacle positions
    can be runtime values. A parameter may also be read by ``bounds``, ``initialpoint``, ``initialcondition``,
    ``bounds_finaltime``, ``bounds_params`` and ``initialpoint_params``, which each solve then evaluates again with its
    value (``numeric.py``); ``get_objects_info`` and the other methods are read once, and what cannot be followed is
    refused by name.
    ``solver``: None (IPOPT), ``Fatrop()`` (FATROP on the stage-wise form, ``nlp/fatrop.py``) or ``RTI(...)`` (one
    SQP step per solve, ``nlp/rti.py``); ``CompiledProblem.solve(solver=...)`` overrides it per solve.
    ``fesd``: ``FESD(...)``, finite elements with switch detection, as for ``solve`` (docs/fesd.md): every solve,
    cold or warm, ``solve`` or ``resolve``, runs the same homotopy and polish as ``pyrobocop.solve(...,
    fesd=...)`` and its result's ``times`` / ``collocation_times`` are the solved ones (``report["switches"]`` the
    switches). Refused with it (``IncompatibleOptionsError``): ``solver=Fatrop()`` / ``RTI(...)`` (at compile
    time or per solve), runtime ``references`` (values at the nominal grid's points, which FESD moves), ``shift``
    and ``MPCController`` (both advance by whole elements of known length).
    """
    return CompiledProblem(problem, scheme, complementarity=complementarity, collision=collision,
                           ipopt_options=ipopt_options, parameters=parameters, references=references,
                           verbose=verbose, complementarity_tol=complementarity_tol, tracing=tracing,
                           initial_point=initial_point, solver=solver, fesd=fesd)
