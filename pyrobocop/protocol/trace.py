"""Call the user's methods on CasADi SX values and normalise what comes back.

User code receives 1-D numpy object arrays of SX scalars (as in the original) and numpy functions on them stay
symbolic. A Python branch on a symbolic value raises inside CasADi; it is re-raised here naming the method and
pointing to ``casadi.if_else`` / ``np.where`` / ``np.fmax``.
"""

from __future__ import annotations

from contextlib import contextmanager
from typing import Any

import casadi as ca
import numpy as np

from ..errors import ProblemDefinitionError

_BRANCH_HINT = (
    "a Python `if`, `max`, `min`, `int` or comparison on a symbolic value cannot be traced; "
    "write it with casadi.if_else(cond, a, b), np.where, np.fmax / np.fmin instead "
    "(branches on the float time t are fine)"
)


class SymbolicBranchError(ProblemDefinitionError):
    """User code branched on a symbolic value."""


def object_array(v: ca.SX) -> np.ndarray:
    """A (n,) numpy object array of the SX scalars of column ``v``."""
    n = v.shape[0]
    out = np.empty(n, dtype=object)
    for i in range(n):
        out[i] = v[i]
    return out


def params_argument(p: ca.SX) -> Any:
    """``[]`` when there are no parameters, else an (n_p, 1) object array, as the original passes them."""
    if p.shape[0] == 0:
        return []
    return object_array(p).reshape(-1, 1)


def to_sx(value: Any, method: str, what: str) -> ca.SX:
    """One scalar entry returned by user code as a 1x1 SX."""
    if isinstance(value, np.ndarray):
        if value.size != 1:
            raise ProblemDefinitionError(f"{method}: {what} has shape {value.shape}; expected a scalar")
        value = value.reshape(-1)[0]
    try:
        sx = ca.SX(value)
    except (NotImplementedError, TypeError, RuntimeError) as exc:
        raise ProblemDefinitionError(
            f"{method}: {what} is {type(value).__name__} {value!r}; expected a number or a CasADi expression ({exc})"
        ) from None
    if sx.shape != (1, 1):
        raise ProblemDefinitionError(f"{method}: {what} has shape {sx.shape}; expected a scalar")
    return sx


@contextmanager
def legacy_numpy_mode():
    """numpy functions on SX keep CasADi's legacy results (what the original's classes expect), silently."""
    get = getattr(ca.GlobalOptions, "getNumpyMode", None)
    if get is None:
        yield
        return
    previous = get()
    ca.GlobalOptions.setNumpyMode(-1)
    try:
        yield
    finally:
        ca.GlobalOptions.setNumpyMode(previous)


def _call(method: str, fn, *args):
    try:
        with legacy_numpy_mode():
            return fn(*args)
    except RuntimeError as exc:
        if "truth value" in str(exc) or "symbolic" in str(exc).lower():
            raise SymbolicBranchError(f"{method}: {_BRANCH_HINT}. CasADi said: {exc}") from exc
        raise


class _Unwritten(float):
    """The value ``c`` is pre-filled with: 0.0 like the original's (so ``c[i] += ...`` still works), but a row that
    still holds it after the call was never written, and is reported instead of becoming ``0 = 0``."""

    __slots__ = ()


def constraint_rows(user: Any, t: Any, x: ca.SX, xdot: ca.SX, y: ca.SX, u: ca.SX, p: ca.SX, n_rows: int,
                    where: str = "") -> ca.SX:
    """The ``n_rows`` residuals of ``constraint`` as an SX column; in-place and returning variants both work."""
    method = f"constraint{where}"
    c = np.empty((n_rows, 1), dtype=object)
    c[:] = _Unwritten(0.0)
    args = (t, object_array(x), object_array(xdot), object_array(y), object_array(u), params_argument(p))
    returned = _call(method, user.constraint, c, *args)
    if returned is not None and returned is not c:
        out = np.asarray(returned, dtype=object)
        if out.size != n_rows:
            raise ProblemDefinitionError(
                f"{method} returned {out.size} residuals (shape {out.shape}); expected n_d + n_a - n_cc = {n_rows}"
            )
        c = out.reshape(n_rows, 1)
    if c.shape != (n_rows, 1):
        raise ProblemDefinitionError(
            f"{method} replaced the residual array by one of shape {c.shape}; expected ({n_rows}, 1): "
            "write into c in place (c[i] = ...)"
        )
    unwritten = [i for i in range(n_rows) if type(c[i, 0]) is _Unwritten]
    if unwritten:
        raise ProblemDefinitionError(
            f"{method} left residual row(s) {unwritten} of {n_rows} unwritten: write every row in place "
            "(c[i] = ... or c[0:k, 0] = ...) or return the residuals; `c = ...` only rebinds a local name, and an "
            "unwritten row would silently become 0 = 0"
        )
    return ca.vertcat(*[to_sx(c[i, 0], method, f"residual row {i}") for i in range(n_rows)])


def objective_term(user: Any, t: Any, x: ca.SX, xdot: ca.SX, y: ca.SX, u: ca.SX, p: ca.SX,
                   where: str = "") -> ca.SX:
    """The Lagrange integrand returned by ``objective`` as a 1x1 SX."""
    method = f"objective{where}"
    args = (t, object_array(x), object_array(xdot), object_array(y), object_array(u), params_argument(p))
    return to_sx(_call(method, user.objective, *args), method, "the returned value")


def mayer_term(user: Any, x0: ca.SX, xf: ca.SX, p: ca.SX, flat: bool = False) -> ca.SX:
    """``objective_mayer(x0, xf, params)`` with x0 = x(t0) and xf = x(tf), each an (n_d, 1) object array as the
    original passes them, or flat (n,) arrays when the class asks for ``Conventions(flat_mayer=True)``."""
    method = "objective_mayer"
    if flat:
        args = (object_array(x0), object_array(xf), object_array(p))
    else:
        args = (object_array(x0).reshape(-1, 1), object_array(xf).reshape(-1, 1), params_argument(p))
    return to_sx(_call(method, user.objective_mayer, *args), method, "the returned value")


def values(user_fn: Any, method: str, *args: Any) -> ca.SX:
    """A user function of the new methods (flat object-array arguments) returning a value or a sequence of values,
    as an SX column."""
    returned = _call(method, user_fn, *args)
    if isinstance(returned, (ca.SX, ca.MX, ca.DM)):
        items = [returned[i] for i in range(returned.numel())]
    else:
        items = list(np.asarray(returned, dtype=object).reshape(-1))
    return ca.vertcat(*[to_sx(v, method, f"value {i}") for i, v in enumerate(items)]) if items else ca.SX(0, 1)
