"""The barrier link: delta follows IPOPT's mu iteration by iteration inside one IPOPT run (paper choices iii, iv).

CasADi fixes the NLP parameters for the whole run, so the live delta enters through an MX wrapper around the SX
NLP: ``f, g = core(z, delta(q))`` where ``delta`` is a ``casadi.Callback`` returning the current value. An
``iteration_callback`` reads IPOPT's mu after every iteration (``solver.stats()["iterations"]["mu"][-1]``, which
CasADi fills in before calling it) and updates the value with ``BarrierLinked.update``. The node takes the unused
NLP parameter as input (CasADi folds zero-input calls into constants) and declares zero derivatives. Both callbacks
hold their state in one ``_Link`` object, built once per NLP and rule (``_wrapped``) and reset at every run, so
a compiled problem re-solves without rebuilding IPOPT.

IPOPT caches the constraint values of an iterate by x, so the last iterate was checked with the delta of the
last-but-one iteration. When it violates the rows with the last delta (by more than ``POLISH_TOL``), a short
warm-started solve with delta fixed at that value follows (``BarrierLinked(polish=False)`` skips it; the original
had no such step).
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import signal
import threading
from collections.abc import Iterator
from typing import Any
from weakref import WeakKeyDictionary

import casadi as ca
import numpy as np

from ..errors import SolveInterrupted
from ..nlp.callback import IterationCallback
from ..nlp.ipopt import IpoptSolver
from ..nlp.problem import NLP
from ..nlp.status import Status
from .base import relaxation_excess
from .delta import BarrierLinked
from .options import SOLVE_OPTIONS, WARM_OPTIONS

#: Violation of the relaxation rows, with the final delta, above which the polish solve runs.
POLISH_TOL = 1e-8

log = logging.getLogger(__name__)


class _Link:
    """Mutable state of one barrier-linked run: the delta in force and its per-iteration history."""

    def __init__(self, rule: BarrierLinked) -> None:
        self.rule = rule
        self.delta = rule.first
        self.history: list[float] = []
        self.solver: IpoptSolver | None = None  # its stats() give IPOPT's mu during the run
        #: the Ctrl-C received during the run (``_interrupts_deferred``)
        self.interrupted: KeyboardInterrupt | None = None


class _LiveDelta(ca.Callback):
    """An MX node ``delta(q)`` whose value is the delta in force, with zero derivatives.

    It takes the (unused) NLP parameter as input: CasADi folds zero-input calls into constants.
    """

    def __init__(self, link: _Link) -> None:
        ca.Callback.__init__(self)
        self.link = link
        self.construct("live_delta", {})

    def get_n_in(self) -> int:
        return 1

    def get_n_out(self) -> int:
        return 1

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(1, 1)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(1, 1)

    def eval(self, arg: Any) -> list[ca.DM]:
        return [ca.DM(self.link.delta)]

    def has_forward(self, nfwd: int) -> bool:
        return True

    def get_forward(self, nfwd: int, name: str, inames, onames, opts) -> ca.Function:
        return _zero_derivative(nfwd, name, inames, onames, opts)

    def has_reverse(self, nadj: int) -> bool:
        return True

    def get_reverse(self, nadj: int, name: str, inames, onames, opts) -> ca.Function:
        return _zero_derivative(nadj, name, inames, onames, opts)


def _zero_derivative(n: int, name: str, inames, onames, opts) -> ca.Function:
    """(q, delta, seeds) -> zeros: the derivative of ``_LiveDelta`` in either direction."""
    args = [ca.MX.sym("q"), ca.MX.sym("delta"), ca.MX.sym("seed", 1, n)]
    return ca.Function(name, args, [ca.MX(1, n)], inames, onames, opts)


class _Follower(IterationCallback):
    """IPOPT's iteration callback: after iteration k, delta_k = max(floor, min(delta_{k-1}, scale * mu_k))."""

    def __init__(self, link: _Link, nx: int, ng: int, npar: int) -> None:
        self.link = link
        super().__init__("delta_follows_mu", nx, ng, npar)

    def after_iteration(self) -> bool:
        """Follow mu; ask IPOPT to stop after a Ctrl-C."""
        link = self.link
        if link.interrupted is not None:
            return True
        mu = float(link.solver.stats()["iterations"]["mu"][-1])
        link.delta = link.rule.update(link.delta, mu)
        link.history.append(link.delta)
        return False


class _Wrapped:
    """The MX problem with the live delta and its two callbacks, for one NLP and one rule."""

    def __init__(self, nlp: NLP, rule: BarrierLinked) -> None:
        self.link = link = _Link(rule)
        core = ca.Function("core", [nlp.z, nlp.q], [nlp.f, nlp.g])
        z = ca.MX.sym("z", nlp.z.shape[0])
        q = ca.MX.sym("q", nlp.q.shape[0])
        self.live = _LiveDelta(link)
        # q[0] is delta, the rest the runtime values
        f, g = core(z, ca.vertcat(self.live(q[0]), ca.reshape(q[1:q.shape[0]], q.shape[0] - 1, 1)))
        self.follower = _Follower(link, nlp.z.shape[0], nlp.g.shape[0], nlp.q.shape[0])
        self.problem = {"x": z, "f": f, "g": g, "p": q}


_WRAPPED: WeakKeyDictionary[NLP, dict[BarrierLinked, _Wrapped]] = WeakKeyDictionary()


def _wrapped(nlp: NLP, rule: BarrierLinked) -> _Wrapped:
    per_rule = _WRAPPED.setdefault(nlp, {})
    if rule not in per_rule:
        per_rule[rule] = _Wrapped(nlp, rule)
    wrapped = per_rule[rule]
    wrapped.link.delta, wrapped.link.history, wrapped.link.interrupted = rule.first, [], None
    return wrapped


@contextlib.contextmanager
def _interrupts_deferred(link: _Link) -> Iterator[None]:
    """Ctrl-C during the run is recorded in ``link.interrupted`` instead of raised, and the follower stops IPOPT at
    the end of the iteration (``SolveInterrupted`` follows, like any interrupted solve).

    Python runs a SIGINT handler in the next Python code it executes, here mostly the callbacks IPOPT calls at every
    evaluation: raised there, the ``KeyboardInterrupt`` becomes an evaluation error (IPOPT cuts its step and goes on,
    the Ctrl-C lost) or, left pending, makes the next callback fail with a ``RuntimeError``. The handler in force is
    still called (a handler that does not raise keeps its meaning); only a ``KeyboardInterrupt`` it raises is held.
    Outside the main thread (signals go to the main thread) nothing changes."""
    previous = signal.getsignal(signal.SIGINT)
    if not callable(previous) or threading.current_thread() is not threading.main_thread():
        yield
        return

    def hold(signum: int, frame: Any) -> None:
        try:
            previous(signum, frame)
        except KeyboardInterrupt as stop:
            link.interrupted = stop

    signal.signal(signal.SIGINT, hold)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def barrier_linked_run(nlp: NLP, make_solver, rule: BarrierLinked, z0=None, lam_z0=None, lam_g0=None,
                       overrides: dict[str, Any] | None = None):
    """One IPOPT run of ``nlp`` (whose parameter q[0] is delta) with delta following mu; history gains ``delta``."""
    wrapped = _wrapped(nlp, rule)
    link = wrapped.link
    # calc_lam_p: the parameter multipliers (unused) would evaluate the callbacks once more after IPOPT stopped,
    # which fails while a Ctrl-C that CasADi's own signal check raised is still pending
    solver = make_solver(overrides, defaults={} if rule.original else dict(SOLVE_OPTIONS),
                         casadi_options={"iteration_callback": wrapped.follower, "calc_lam_p": False},
                         problem=wrapped.problem)
    link.solver = solver
    # Keep the callbacks alive as long as the solver (CasADi holds only weak references to Python callbacks).
    solver.callbacks = (wrapped.live, wrapped.follower)
    with _interrupts_deferred(link):
        result = solver.solve(z0=z0, q=np.array([link.delta]), lam_z0=lam_z0, lam_g0=lam_g0)
    if link.interrupted is not None:  # IPOPT stopped at the follower's request (or finished first)
        raise SolveInterrupted(dataclasses.replace(result, status=Status.INTERRUPTED)) from link.interrupted
    history = dict(result.history)
    history["delta"] = np.asarray(link.history, dtype=float)
    history["solve"] = np.zeros(len(link.history))
    results = [result]
    if rule.polish and result.status.success and relaxation_excess(nlp, result.z, solver.full_q([link.delta])) \
            > POLISH_TOL:
        log.debug("barrier link: last iterate violates the rows with delta = %g; polishing", link.delta)
        polish = make_solver(overrides, defaults=dict(WARM_OPTIONS)).solve(
            z0=result.z, q=np.array([link.delta]), lam_z0=result.lam_z, lam_g0=result.lam_g)
        results.append(polish)
        extra = dict(polish.history)
        n = len(next(iter(extra.values()))) if extra else polish.iterations + 1
        extra["delta"] = np.full(n, link.delta)
        extra["solve"] = np.ones(n)
        history = {k: np.concatenate([history[k], extra[k]]) for k in history if k in extra}
    return results, history
