"""IPOPT through ``casadi.nlpsol``: one solver object per option set, warm starts, timings and iteration history."""

from __future__ import annotations

import math
import numbers
import time
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import casadi as ca
import numpy as np

from ..errors import IncompatibleOptionsError, SolveInterrupted
from .interrupt import SigintWatch
from .problem import NLP
from .status import Status

#: pyrobocop's defaults; any key in ``ipopt_options`` overrides them.
DEFAULT_OPTIONS: Mapping[str, Any] = {"tol": 1e-6}

@dataclass(frozen=True)
class Ipopt:
    """IPOPT, named explicitly: ``solve(solver=Ipopt())`` uses IPOPT for one solve of a problem compiled with another
    solver (a compiled problem's default, ``solver=None``, is IPOPT already). Its options are ``ipopt_options``."""

    name = "IPOPT"


def check_options(options: Any) -> dict[str, Any]:
    """``options`` as a dict of IPOPT options, after the checks IPOPT itself does not make: a mapping with string
    keys and no NaN or infinite numbers (IPOPT accepts ``tol = nan`` and then never converges, or stops at once)."""
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise IncompatibleOptionsError(
            f"ipopt_options must be a mapping of IPOPT option names to values; got {type(options).__name__}")
    for key, value in options.items():
        if not isinstance(key, str):
            raise IncompatibleOptionsError(f"ipopt_options: option names are strings; got {key!r}")
        if isinstance(value, numbers.Real) and not isinstance(value, bool) and not math.isfinite(value):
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


@dataclass(frozen=True, eq=False)
class IpoptResult:
    """What one IPOPT run returned: the last iterate (also on failure), multipliers, status and timings.

    ``wall_s`` is the wall time of the IPOPT call itself (the solver's buffer evaluation); ``stats`` IPOPT's
    statistics of the run, from which ``internal_s``, ``eval_s`` and ``history`` are computed on first use."""

    z: np.ndarray
    f: float
    g: np.ndarray
    lam_z: np.ndarray
    lam_g: np.ndarray
    status: Status
    return_status: str
    iterations: int
    wall_s: float
    stats: Mapping[str, Any]
    evals_before: float = 0.0  # the solver's evaluation timers before this run (they add up over its runs)

    @cached_property
    def eval_s(self) -> float:
        """Wall time spent evaluating functions and derivatives in this run (the ``t_wall_nlp_*`` statistics)."""
        return _evaluations(self.stats) - self.evals_before

    @cached_property
    def internal_s(self) -> float:
        """IPOPT's own work (linear algebra, line search): the call's wall time minus the evaluations."""
        return max(float(self.stats.get("t_wall_total", self.wall_s)) - self.eval_s, 0.0)

    @cached_property
    def history(self) -> dict[str, np.ndarray]:
        """Per-iteration ``mu``, ``obj``, ``inf_pr`` and ``inf_du``."""
        iterations = self.stats.get("iterations", {})
        return {k: np.asarray(iterations[k], dtype=float) for k in ("mu", "obj", "inf_pr", "inf_du")
                if k in iterations}


def _evaluations(stats: Mapping[str, Any]) -> float:
    return sum(float(v) for k, v in stats.items() if k.startswith("t_wall_nlp"))


@dataclass
class SolveInputs:
    """The numbers a solve takes that change without rebuilding: the variable bounds (the initial state and the
    final-state bounds live there) and the runtime part of the NLP parameters q."""

    lbz: np.ndarray
    ubz: np.ndarray
    runtime: np.ndarray

    @classmethod
    def of(cls, nlp: NLP) -> SolveInputs:
        """The NLP's own bounds and the declared defaults of its runtime values."""
        return cls(nlp.lbz, nlp.ubz, nlp.q_value[nlp.n_strategy_q:])


class IpoptSolver:
    """A reusable IPOPT solver for one NLP and one option set (IPOPT options are fixed at construction).

    ``inputs`` (a ``SolveInputs``, replaceable between solves) supplies the bounds and the runtime values."""

    def __init__(self, nlp: NLP, ipopt_options: Mapping[str, Any] | None = None, verbose: bool = False,
                 casadi_options: Mapping[str, Any] | None = None, problem: Mapping[str, Any] | None = None,
                 use_structure: bool = True, inputs: SolveInputs | None = None) -> None:
        """``problem``: the ``{"x", "f", "g", "p"}`` expressions handed to ``nlpsol`` instead of the NLP's own SX ones
        (same sizes; for instance an MX wrapper that injects a live complementarity delta).
        ``use_structure``: assemble derivatives from per-element functions when the transcription allows it
        (see ``structured.py``); otherwise CasADi differentiates the expanded SX graph."""
        options = dict(DEFAULT_OPTIONS)
        if not verbose:
            options.update({"print_level": 0, "sb": "yes"})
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
        # converting 8 inputs and 6 outputs to and from DM on every call (measured: ~0.3 ms CPU of a 2 ms re-solve).
        self._buffer, self._run = self.solver.buffer()
        self._evals = 0.0  # the evaluation timers' total after the last run
        self._args = [np.zeros(self.solver.nnz_in(i)) for i in range(self.solver.n_in())]
        self._res = [np.zeros(self.solver.nnz_out(i)) for i in range(self.solver.n_out())]
        for i, a in enumerate(self._args):
            self._buffer.set_arg(i, memoryview(a))
        for i, a in enumerate(self._res):
            self._buffer.set_res(i, memoryview(a))
        self._in = dict(zip(_NLPSOL_IN, self._args, strict=True))
        self._out = dict(zip(_NLPSOL_OUT, self._res, strict=True))
        self._in["lbg"][:], self._in["ubg"][:] = nlp.lbg, nlp.ubg  # fixed for the NLP: written once
        self._n_own = nlp.n_strategy_q

    def stats(self) -> dict[str, Any]:
        """IPOPT's statistics of the current or last run (those of the buffer's memory, not ``self.solver.stats()``)."""
        return self._buffer.stats()

    def full_q(self, q: np.ndarray | None = None) -> np.ndarray:
        """All NLP parameters: the reformulation's ``q`` (its defaults when None) and the runtime values."""
        nlp = self.nlp
        own = nlp.q_value[: nlp.n_strategy_q] if q is None else np.asarray(q, dtype=float).reshape(-1)
        return np.concatenate([own, self.inputs.runtime])

    def solve(self, z0: np.ndarray | None = None, q: np.ndarray | None = None, lam_z0: np.ndarray | None = None,
              lam_g0: np.ndarray | None = None) -> IpoptResult:
        """One IPOPT run; ``q`` is the reformulation's part of the NLP parameters (see ``full_q``)."""
        nlp, inputs, args = self.nlp, self.inputs, self._in
        args["x0"][:] = nlp.z0 if z0 is None else z0
        args["lbx"][:], args["ubx"][:] = inputs.lbz, inputs.ubz
        p, n_own = args["p"], self._n_own
        p[:n_own] = nlp.q_value[:n_own] if q is None else np.ravel(q)
        p[n_own:] = inputs.runtime
        args["lam_x0"][:] = 0.0 if lam_z0 is None else lam_z0  # nlpsol's defaults for absent multipliers
        args["lam_g0"][:] = 0.0 if lam_g0 is None else lam_g0
        with SigintWatch() as sigint:
            start = time.perf_counter()
            try:
                self._run()
            except SystemError as exc:
                # A Python exception inside a callback (Ctrl-C, a failing user callback) stops IPOPT, which returns
                # normally with the last iterate in the buffers; the buffer call then reports the exception still
                # set. A plain call swallows it: do the same, the status below says why IPOPT stopped.
                if exc.__cause__ is None:
                    raise
            wall = time.perf_counter() - start
        stats = self.stats()
        # a re-used solver's evaluation timers count all its runs (its iteration count and total time do not)
        evals = _evaluations(stats)
        before, self._evals = (self._evals if evals >= self._evals else 0.0), evals
        return_status = str(stats.get("return_status", ""))
        status = Status.INTERRUPTED if sigint.seen else Status.from_ipopt(return_status)
        out = self._out
        z, f, g = out["x"].copy(), float(out["f"][0]), out["g"].copy()
        if not status.success:
            f, g = self.evaluate(z, p.copy())
        result = IpoptResult(z=z, f=f, g=g, lam_z=out["lam_x"].copy(), lam_g=out["lam_g"].copy(), status=status,
                             return_status=return_status, iterations=int(stats.get("iter_count", 0)), wall_s=wall,
                             stats=stats, evals_before=before)
        if sigint.seen:
            raise SolveInterrupted(result)
        return result

    def evaluate(self, z: np.ndarray, q: np.ndarray) -> tuple[float, np.ndarray]:
        """f and g at ``z`` with the solver's own functions. A run that did not finish normally (an exception, an
        invalid number, Ctrl-C) leaves CasADi's f and g outputs at 0.0, which would look like a feasible optimum."""
        f = float(self.solver.get_function("nlp_f")(z, q))
        g = np.asarray(self.solver.get_function("nlp_g")(z, q), dtype=float).ravel()
        return f, g
