"""Call the user's methods on symbolic values and normalise what comes back.

User code receives 1-D numpy object arrays of ``scalar.Scalar`` (CasADi SX scalars with the numpy behaviour of the
original's ADOL-C scalars). A Python branch on a symbolic value is re-raised naming the method and pointing to
``casadi.if_else`` / ``np.where`` / ``np.fmax``; any other error CasADi or numpy raises on a symbolic value becomes a
``ProblemDefinitionError`` naming the method and the user's file and line. Exceptions the user's code raises itself
pass through unchanged.
"""

from __future__ import annotations

import os
import traceback
from contextlib import contextmanager
from typing import Any

import casadi as ca
import numpy as np

from ..errors import ProblemDefinitionError, PyRoboCOPError
from .scalar import SymbolicNumberError, SymbolicTruthError, wrap_array, wrap_time

_BRANCH_HINT = (
    "a Python `if`, `max`, `min`, `int` or comparison on a symbolic value cannot be traced; "
    "write it with casadi.if_else(cond, a, b), np.where, np.fmax / np.fmin instead "
    "(branches on the float time t are fine)"
)
#: How CasADi says that a bare SX was used as a bool.
_CASADI_TRUTH = "Cannot compute the truth value of a CasADi"
#: Frames in these folders are the tracing machinery, not the user's code.
_MACHINERY = tuple(os.path.dirname(m.__file__) for m in (ca, np)) + (os.path.dirname(__file__),)


class SymbolicBranchError(ProblemDefinitionError):
    """User code branched on a symbolic value."""


def object_array(v: ca.SX) -> np.ndarray:
    """A (n,) numpy object array of the symbolic scalars (``Scalar``) of column ``v``."""
    return wrap_array(v)


def params_argument(p: ca.SX) -> Any:
    """``[]`` when there are no parameters, else an (n_p, 1) object array, as the original passes them."""
    return _params(object_array(p))


def _params(p: np.ndarray) -> Any:
    return [] if p.size == 0 else p.reshape(-1, 1)


def point_arguments(t: Any, columns: tuple, wrap=object_array) -> tuple:
    """The arguments ``(t, x, xdot, y, u, params)`` of ``constraint``/``objective`` (after ``c``) from the columns
    ``(x, xdot, y, u, p)``, each made a fresh (n,) object array by ``wrap`` (user code may write into them)."""
    x, xdot, y, u, p = columns
    return (wrap_time(t), wrap(x), wrap(xdot), wrap(y), wrap(u), _params(wrap(p)))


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


@contextmanager
def bound_attributes(target: Any, values: dict[str, Any]):
    """Set attributes of ``target`` to ``values`` (runtime symbols) for the duration of a trace, then restore them."""
    saved = {name: getattr(target, name) for name in values}
    try:
        for name, value in values.items():
            setattr(target, name, value)
        yield
    finally:
        for name, value in saved.items():
            setattr(target, name, value)


def _user_line(exc: BaseException) -> str:
    """``file:line`` of the innermost frame of ``exc``'s traceback outside CasADi, numpy and this package's tracing."""
    frames = [f for f in traceback.extract_tb(exc.__traceback__) if not f.filename.startswith(_MACHINERY)]
    return f"{frames[-1].filename}:{frames[-1].lineno}" if frames else "an unknown line"


def _raised_by_tracing(exc: BaseException) -> bool:
    """True when CasADi or numpy (not a ``raise`` in user code) raised ``exc`` on a symbolic value."""
    frames = traceback.extract_tb(exc.__traceback__)
    if frames and frames[-1].filename.startswith(_MACHINERY):
        return True
    text = str(exc)
    return "CasADi" in text or "casadi" in text or "SX" in text


def call_user(method: str, fn, *args, hint: str = _BRANCH_HINT):
    """``fn(*args)`` on symbolic arguments; tracing failures become ``ProblemDefinitionError``s naming ``method``
    and the user's line (``hint`` says what to do about a branch on a symbolic value)."""
    try:
        with legacy_numpy_mode():
            return fn(*args)
    except PyRoboCOPError:
        raise
    except SymbolicTruthError as exc:
        raise SymbolicBranchError(f"{method}: {hint} (at {_user_line(exc)})") from exc
    except SymbolicNumberError as exc:
        raise ProblemDefinitionError(f"{method} at {_user_line(exc)}: {exc}") from exc
    except (RuntimeError, TypeError, ValueError, NotImplementedError, IndexError) as exc:
        if _CASADI_TRUTH in str(exc):
            raise SymbolicBranchError(f"{method}: {hint} (at {_user_line(exc)}). CasADi said: {exc}") from exc
        if not _raised_by_tracing(exc):
            raise
        raise ProblemDefinitionError(
            f"{method}: {type(exc).__name__} on symbolic values at {_user_line(exc)}: {exc}"
        ) from exc


def casadi_entries(value: ca.SX | ca.MX | ca.DM) -> np.ndarray:
    """A CasADi matrix as a numpy array of its shape: numbers for a DM (or an MX without symbols), ``Scalar``s for
    an SX. An MX of symbols cannot be a residual: the values user code receives are SX."""
    if isinstance(value, ca.MX):
        if value.is_valid_input() or ca.symvar(value):
            raise TypeError(f"an MX expression of MX symbols ({value}) cannot be traced: user code receives SX values "
                            "(call a casadi.Function on them, or build the expression from them)")
        value = ca.evalf(value)
    if isinstance(value, ca.DM):
        return np.array(value.full(), dtype=object)
    out = np.empty(value.shape, dtype=object)
    for i in range(value.shape[0]):
        for j in range(value.shape[1]):
            out[i, j] = wrap_time(value[i, j])
    return out


def flat_entries(value: Any) -> list:
    """The entries of a returned value, in order: CasADi matrices (column-major), sequences and arrays of them."""
    if isinstance(value, (ca.SX, ca.MX, ca.DM)):
        return casadi_entries(value).reshape(-1, order="F").tolist()
    if isinstance(value, (list, tuple)) or (isinstance(value, np.ndarray) and value.dtype == object):
        return [e for item in (value.reshape(-1).tolist() if isinstance(value, np.ndarray) else value)
                for e in flat_entries(item)]
    if isinstance(value, np.ndarray):
        return value.reshape(-1).tolist()
    return [value]


class Residuals(np.ndarray):
    """The array ``c`` user code writes its residuals into: an (n, 1) object array that also takes CasADi
    matrices (``c[2:4] = rnea(q, qd, qdd) - u``, an SX column), entry by entry."""

    def __setitem__(self, key: Any, value: Any) -> None:
        if isinstance(value, (ca.SX, ca.MX, ca.DM)):
            entries = casadi_entries(value)
            target = np.ndarray.__getitem__(self, key)
            shape = target.shape if isinstance(target, np.ndarray) else ()
            if entries.size == int(np.prod(shape)):
                entries = entries.reshape(shape, order="F") if shape else entries.reshape(-1)[0]
            value = entries
        np.ndarray.__setitem__(self, key, value)


class _Unwritten(float):
    """The value ``c`` is pre-filled with: 0.0 like the original's (so ``c[i] += ...`` still works), but a row that
    still holds it after the call was never written, and is reported instead of becoming ``0 = 0``."""

    __slots__ = ()


_UNWRITTEN = _Unwritten(0.0)

def constraint_rows(user: Any, t: Any, x: ca.SX, xdot: ca.SX, y: ca.SX, u: ca.SX, p: ca.SX, n_rows: int,
                    where: str = "") -> ca.SX:
    """The ``n_rows`` residuals of ``constraint`` as an SX column; in-place and returning variants both work."""
    method = f"constraint{where}"
    entries = constraint_entries(user, point_arguments(t, (x, xdot, y, u, p)), n_rows, method)
    return ca.vertcat(*[to_sx(v, method, f"residual row {i}") for i, v in enumerate(entries)])


def constraint_entries(user: Any, args: tuple, n_rows: int, method: str = "constraint", call=call_user) -> list:
    """The ``n_rows`` residual entries ``constraint(c, *args)`` wrote into ``c`` (or returned), checked: every row
    written, the right count and shape. ``call(method, fn, *args)`` calls the user's method."""
    c = np.empty((n_rows, 1), dtype=object).view(Residuals)
    c[:] = _UNWRITTEN
    returned = call(method, user.constraint, c, *args)
    if returned is not None and returned is not c:
        try:
            out = np.array(flat_entries(returned) if not isinstance(returned, Residuals) else returned, dtype=object)
        except TypeError as exc:  # an MX of symbols
            raise ProblemDefinitionError(f"{method} returned {type(returned).__name__}: {exc}") from None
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
    entries = np.asarray(c)[:, 0].tolist()
    unwritten = [i for i, v in enumerate(entries) if type(v) is _Unwritten]
    if unwritten:
        raise ProblemDefinitionError(
            f"{method} left residual row(s) {unwritten} of {n_rows} unwritten: write every row in place "
            "(c[i] = ... or c[0:k, 0] = ...) or return the residuals; `c = ...` only rebinds a local name, and an "
            "unwritten row would silently become 0 = 0"
        )
    return entries


def objective_term(user: Any, t: Any, x: ca.SX, xdot: ca.SX, y: ca.SX, u: ca.SX, p: ca.SX,
                   where: str = "") -> ca.SX:
    """The Lagrange integrand returned by ``objective`` as a 1x1 SX."""
    method = f"objective{where}"
    returned = call_user(method, user.objective, *point_arguments(t, (x, xdot, y, u, p)))
    return to_sx(returned, method, "the returned value")


def mayer_term(user: Any, x0: ca.SX, xf: ca.SX, p: ca.SX, flat: bool = False) -> ca.SX:
    """``objective_mayer(x0, xf, params)`` with x0 = x(t0) and xf = x(tf), each an (n_d, 1) object array as the
    original passes them, or flat (n,) arrays when the class asks for ``Conventions(flat_mayer=True)``."""
    method = "objective_mayer"
    if flat:
        args = (object_array(x0), object_array(xf), object_array(p))
    else:
        args = (object_array(x0).reshape(-1, 1), object_array(xf).reshape(-1, 1), params_argument(p))
    return to_sx(call_user(method, user.objective_mayer, *args), method, "the returned value")


def values(user_fn: Any, method: str, *args: Any) -> ca.SX:
    """A user function of the new methods (flat object-array arguments) returning a value or a sequence of values,
    as an SX column."""
    returned = call_user(method, user_fn, *args)
    if isinstance(returned, (ca.SX, ca.MX, ca.DM)):
        items = [returned[i] for i in range(returned.numel())]
    else:
        items = list(np.asarray(returned, dtype=object).reshape(-1))
    return ca.vertcat(*[to_sx(v, method, f"value {i}") for i, v in enumerate(items)]) if items else ca.SX(0, 1)
