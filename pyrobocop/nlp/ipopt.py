"""IPOPT through ``casadi.nlpsol``: one solver object per option set, warm starts, timings and iteration history."""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from .._validate import is_real
from ..errors import IncompatibleOptionsError, SolveInterrupted
from .problem import NLP
from .solver import SolveInputs, Solver, SolverChoice, SolveResult
from .status import Status

#: pyrobocop's defaults; any key in ``ipopt_options`` overrides them.
DEFAULT_OPTIONS: Mapping[str, Any] = {"tol": 1e-6}

@dataclass(frozen=True)
class Ipopt(SolverChoice):
    """IPOPT, named explicitly: ``solve(solver=Ipopt())`` uses IPOPT for one solve of a problem compiled with another
    solver (a compiled problem's default, ``solver=None``, is IPOPT already). Its options are ``ipopt_options``."""

    name = "IPOPT"
    is_ipopt = True

    def solver(self, nlp: NLP, ipopt_options: Mapping[str, Any], verbose: bool = False,
               inputs: SolveInputs | None = None, **kwargs: Any) -> IpoptSolver:
        return IpoptSolver(nlp, ipopt_options, verbose=verbose, inputs=inputs, **kwargs)


def check_options(options: Any) -> dict[str, Any]:
    """``options`` as a dict of IPOPT options, after the checks IPOPT itself does not make: a mapping with string
    keys and no NaN or infinite numbers (IPOPT accepts ``tol = nan`` and then never converges, or stops at once)."""
    if options is None:
        return {}
    if type(options) is not dict and not isinstance(options, Mapping):  # dict first: abc checks are slow
        raise IncompatibleOptionsError(
            f"ipopt_options must be a mapping of IPOPT option names to values; got {type(options).__name__}")
    for key, value in options.items():
        if not isinstance(key, str):
            raise IncompatibleOptionsError(f"ipopt_options: option names are strings; got {key!r}")
        if is_real(value) and not math.isfinite(value):
            raise IncompatibleOptionsError(f"ipopt_options[{key!r}] = {value!r}: IPOPT options must be finite")
    return dict(options)


def rejected_option(options: Mapping[str, Any]) -> str | None:
    """The first option of ``options`` IPOPT refuses (unknown name or a value outside its range), found by building
    a one-variable solver per option; None when each is accepted on its own."""
    x = ca.SX.sym("x")
    for key, value in options.items():
        try:
            ca.nlpsol("probe", "ipopt", {"x": x, "f": x ** 2},
                      {"ipopt": {"print_level": 0, "sb": "yes", key: value}, "print_time": False})
        except RuntimeError:
            return key
    return None


_NLPSOL_IN, _NLPSOL_OUT = tuple(ca.nlpsol_in()), tuple(ca.nlpsol_out())


#: The solver-neutral result under its first name (FATROP and RTI return it too).
IpoptResult = SolveResult


class IpoptSolver(Solver):
    """A reusable IPOPT solver for one NLP and one option set (IPOPT options are fixed at construction).

    ``inputs`` (a ``SolveInputs``, replaceable between solves) supplies the bounds and the runtime values."""

    _compared_by_identity = True  # by a compiled problem's staleness check (parametric/stale.py)

    def __init__(self, nlp: NLP, ipopt_options: Mapping[str, Any] | None = None, verbose: bool = False,
                 casadi_options: Mapping[str, Any] | None = None, problem: Mapping[str, Any] | None = None,
                 use_structure: bool = True, inputs: SolveInputs | None = None) -> None:
        """``problem``: the ``{"x", "f", "g", "p"}`` expressions handed to ``nlpsol`` instead of the NLP's own SX ones
        (same sizes; for instance an MX wrapper that injects a live complementarity delta).
        ``use_structure``: assemble derivatives from per-element functions when the transcription allows it
        (see ``structured.py``); otherwise CasADi differentiates the expanded SX graph."""
        # IPOPT prints its banner once per solve call, so once per homotopy stage: never print it
        options = {**DEFAULT_OPTIONS, "sb": "yes"}
        if not verbose:
            options["print_level"] = 0
        options.update(ipopt_options or {})
        self.options = options
        self.nlp = nlp
        self.inputs = SolveInputs.of(nlp) if inputs is None else inputs
        opts = {"ipopt": options, "print_time": False, "error_on_fail": False}
        expressions = dict(problem) if problem is not None else {"x": nlp.z, "f": nlp.f, "g": nlp.g, "p": nlp.q}
        fast = nlp.structure if use_structure and problem is None else None
        if fast is not None:
            expressions = fast.problem
            opts.update(fast.options)
        opts.update(casadi_options or {})
        try:
            self.solver = ca.nlpsol("pyrobocop", "ipopt", expressions, opts)
        except RuntimeError as exc:
            key = rejected_option(options)
            if key is None:
                raise
            raise IncompatibleOptionsError(
                f"IPOPT rejects the option {key} = {options[key]!r} (an unknown name, or a value outside the "
                "option's range; IPOPT's option documentation lists both)"
            ) from exc
        # IPOPT reads its inputs from and writes its outputs to these arrays in place (a FunctionBuffer), which saves
        # converting 8 inputs and 6 outputs to and from DM on every call (a visible share of a millisecond re-solve).
        self._buffer, self._run = self.solver.buffer()
        self._last_stats: Mapping[str, Any] | None = None  # of the last run (its evaluation timers' totals)
        self._args = [np.zeros(self.solver.nnz_in(i)) for i in range(self.solver.n_in())]
        self._res = [np.zeros(self.solver.nnz_out(i)) for i in range(self.solver.n_out())]
        self._out = dict(zip(_NLPSOL_OUT, self._res, strict=True))
        for i, a in enumerate(self._args):
            self._buffer.set_arg(i, memoryview(a))
        for i, a in enumerate(self._res):
            self._buffer.set_res(i, memoryview(a))
        self._in = dict(zip(_NLPSOL_IN, self._args, strict=True))
        self._in["lbg"][:], self._in["ubg"][:] = nlp.lbg, nlp.ubg  # fixed for the NLP: written once
        self._n_own = nlp.n_strategy_q
        self._written: tuple[np.ndarray, np.ndarray] | None = None  # the read-only bounds last written in full
        self._x0_written, self._x0_size = False, 0  # the first bounds hold an x0, not the written bounds' own

    def stats(self) -> dict[str, Any]:
        """IPOPT's statistics of the current or last run (those of the buffer's memory, not ``self.solver.stats()``)."""
        return self._buffer.stats()

    def solve(self, z0: np.ndarray | None = None, q: np.ndarray | None = None, lam_z0: np.ndarray | None = None,
              lam_g0: np.ndarray | None = None) -> SolveResult:
        """One IPOPT run; ``q`` is the reformulation's part of the NLP parameters (see ``full_q``).

        Ctrl-C during the run raises ``SolveInterrupted`` carrying the last iterate: CasADi checks for signals once
        per iteration, a ``KeyboardInterrupt`` raised there (by Python's default SIGINT handler or the user's own)
        stops IPOPT, which returns with the last iterate in the buffers, and the buffer call reports the interrupt
        as the cause of a ``SystemError``. A handler that does not raise leaves IPOPT running."""
        nlp, inputs, args = self.nlp, self.inputs, self._in
        args["x0"][:] = nlp.z0 if z0 is None else z0
        self._write_bounds(inputs)
        p, n_own = args["p"], self._n_own
        p[:n_own] = nlp.q_value[:n_own] if q is None else np.ravel(q)
        p[n_own:] = inputs.runtime
        args["lam_x0"][:] = 0.0 if lam_z0 is None else lam_z0  # nlpsol's defaults for absent multipliers
        args["lam_g0"][:] = 0.0 if lam_g0 is None else lam_g0
        interrupted = False
        start = time.perf_counter()
        try:
            self._run()
        except SystemError as exc:
            # A Python exception inside a callback (Ctrl-C, a failing user callback) stops IPOPT, which returns
            # normally with the last iterate in the buffers; the buffer call then reports the exception still
            # set. A plain call swallows it: do the same, the status below says why IPOPT stopped.
            if exc.__cause__ is None:
                raise
            interrupted = isinstance(exc.__cause__, KeyboardInterrupt)
        end = time.perf_counter()
        stats = self.stats()
        stats_s, wall = time.perf_counter() - end, end - start
        return_status = str(stats.get("return_status", ""))
        status = Status.INTERRUPTED if interrupted else Status.from_ipopt(return_status)
        out = self._out
        z, f, g = out["x"].copy(), float(out["f"][0]), out["g"].copy()
        if not status.success:
            f, g = self.evaluate(z, p.copy())
        # a re-used solver's evaluation timers count all its runs: the result subtracts the previous run's
        result = SolveResult(z=z, f=f, g=g, lam_z=out["lam_x"].copy(), lam_g=out["lam_g"].copy(), status=status,
                             return_status=return_status, iterations=int(stats.get("iter_count", 0)), wall_s=wall,
                             stats=stats, stats_s=stats_s, stats_before=self._last_stats)
        self._last_stats = stats
        if interrupted:
            raise SolveInterrupted(result)
        return result

    def _write_bounds(self, inputs: SolveInputs) -> None:
        """``inputs``' bounds into IPOPT's input buffers; read-only bounds already written (the NLP's own, a
        controller's every re-solve) are not written again, only the initial state."""
        lbz, ubz, x0, args = inputs.lbz, inputs.ubz, inputs.x0, self._in
        lbx, ubx = args["lbx"], args["ubx"]
        written = self._written
        if written is None or written[0] is not lbz or written[1] is not ubz:
            lbx[:], ubx[:] = lbz, ubz
            self._written = None if lbz.flags.writeable or ubz.flags.writeable else (lbz, ubz)
        elif self._x0_written and x0 is None:
            n = self._x0_size
            lbx[:n], ubx[:n] = lbz[:n], ubz[:n]
        if x0 is not None:
            lbx[: x0.size] = ubx[: x0.size] = x0
            self._x0_size = x0.size
        self._x0_written = x0 is not None

    def evaluate(self, z: np.ndarray, q: np.ndarray) -> tuple[float, np.ndarray]:
        """f and g at ``z`` with the solver's own functions. A run that did not finish normally (an exception, an
        invalid number, Ctrl-C) leaves CasADi's f and g outputs at 0.0, which would look like a feasible optimum."""
        f = float(self.solver.get_function("nlp_f")(z, q))
        g = np.asarray(self.solver.get_function("nlp_g")(z, q), dtype=float).ravel()
        return f, g
