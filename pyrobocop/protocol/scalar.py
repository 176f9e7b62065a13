"""The symbolic scalars user code receives: CasADi SX scalars that behave like the original's ADOL-C ``adouble``s.

A bare ``casadi.SX`` takes over numpy arithmetic (``numpy_array * sx`` becomes a CasADi column), so code written for
ADOL-C such as ``c[0:12, 0] = (x[0:3] - x[3:6]) / np.linalg.norm(x[0:3] - x[3:6]) * y[0]`` or ``B4 * (-y[1])``
fails. ``Scalar`` wraps one SX scalar and is closed under arithmetic; with a numpy array it stays an element, so
numpy broadcasts elementwise into object arrays, as with ``adouble``. numpy ufuncs (``np.sin``, ``np.arctan2``,
``np.fmax``, comparisons, ...) and ``np.where`` on scalars delegate to CasADi; CasADi functions accept a ``Scalar``
directly (``__SX__``). A Python ``if`` on a ``Scalar`` raises ``SymbolicTruthError``; ``float()`` (``math.sin``, an
assignment into a float array) raises ``SymbolicNumberError``, where a bare SX would silently give NaN.
"""

from __future__ import annotations

import operator
from typing import Any

import casadi as ca
import numpy as np


class SymbolicTruthError(RuntimeError):
    """``bool()`` of a symbolic value: user code branched on a state, control or parameter."""


class SymbolicNumberError(TypeError):
    """``float()`` / ``int()`` of a symbolic value: ``math.*``, or an assignment into a float array."""


def _unwrap(value: Any) -> Any:
    """The SX (or number) behind ``value``; NotImplemented for what is not a scalar."""
    if type(value) is float:
        return value
    if isinstance(value, Scalar):
        return value.sx
    if isinstance(value, (int, float, np.number)) and not isinstance(value, (bool, np.bool_)):
        return float(value)
    if isinstance(value, (bool, np.bool_)):
        return float(value)
    if isinstance(value, ca.SX) and value.shape == (1, 1):
        return value
    if isinstance(value, np.ndarray) and value.shape == ():
        return _unwrap(value[()])
    return NotImplemented


def _wrap(value: Any) -> Any:
    return Scalar(value) if isinstance(value, ca.SX) else value


def _binary(op):
    def method(self, other):
        o = _unwrap(other)
        return NotImplemented if o is NotImplemented else self._make(op, self.sx, o)

    def reflected(self, other):
        o = _unwrap(other)
        return NotImplemented if o is NotImplemented else self._make(op, o, self.sx)

    return method, reflected


#: Python's operators on a symbolic scalar: ``__name__`` (and ``__rname__`` where reflected) -> the function
OPERATORS = {"add": (operator.add, True), "sub": (operator.sub, True), "mul": (operator.mul, True),
             "truediv": (operator.truediv, True), "pow": (ca.power, True), "mod": (ca.fmod, True),
             "lt": (ca.lt, False), "le": (ca.le, False), "gt": (ca.gt, False), "ge": (ca.ge, False),
             "eq": (ca.eq, False), "ne": (ca.ne, False)}
UNARY_OPERATORS = {"neg": operator.neg, "abs": ca.fabs}

_UNARY = {
    "sin": ca.sin, "cos": ca.cos, "tan": ca.tan, "arcsin": ca.asin, "arccos": ca.acos, "arctan": ca.atan,
    "sinh": ca.sinh, "cosh": ca.cosh, "tanh": ca.tanh, "arcsinh": ca.asinh, "arccosh": ca.acosh,
    "arctanh": ca.atanh, "exp": ca.exp, "expm1": ca.expm1, "log": ca.log, "log10": ca.log10, "log1p": ca.log1p,
    "sqrt": ca.sqrt, "square": lambda a: a * a, "absolute": ca.fabs, "fabs": ca.fabs, "negative": operator.neg,
    "positive": operator.pos, "sign": ca.sign, "floor": ca.floor, "ceil": ca.ceil, "logical_not": ca.logic_not,
    "conjugate": lambda a: a, "reciprocal": lambda a: 1.0 / a, "erf": ca.erf,
}
_BINARY = {
    "add": operator.add, "subtract": operator.sub, "multiply": operator.mul, "true_divide": operator.truediv,
    "divide": operator.truediv, "power": ca.power, "float_power": ca.power, "arctan2": ca.atan2, "hypot": ca.hypot,
    "fmax": ca.fmax, "maximum": ca.fmax, "fmin": ca.fmin, "minimum": ca.fmin, "greater": ca.gt,
    "greater_equal": ca.ge, "less": ca.lt, "less_equal": ca.le, "equal": ca.eq, "not_equal": ca.ne,
    "logical_and": ca.logic_and, "logical_or": ca.logic_or, "fmod": ca.fmod, "mod": ca.fmod, "copysign": ca.copysign,
}
_FUNCTIONS = {**_UNARY, **_BINARY}


def _box(value: Any) -> Any:
    """A 0-d object array holding ``value`` when it is a Scalar (numpy would dispatch back to it otherwise)."""
    if isinstance(value, Scalar):
        out = np.empty((), dtype=object)
        out[()] = value
        return out
    return value


def _apply(fn, *args):
    """``fn`` on the values behind ``args``, made into a symbolic scalar of the kind of the first symbolic one."""
    for a in args:
        if isinstance(a, Scalar):
            return a._make(fn, *[b.sx if isinstance(b, Scalar) else b for b in args])
    return _wrap(fn(*args))


def _elementwise(fn, args):
    """``fn`` over broadcast numpy arguments, element by element, into an object array (or one scalar)."""
    ufunc = np.frompyfunc(lambda *a: _apply(fn, *a), len(args), 1)
    return ufunc(*[_box(a) for a in args])


class Scalar:
    """One symbolic scalar (an SX of shape 1x1) with the numpy behaviour of the original's ADOL-C ``adouble``."""

    __slots__ = ("sx",)

    def __init__(self, sx: ca.SX) -> None:
        self.sx = sx

    @staticmethod
    def _make(fn, *operands) -> Any:
        """The symbolic scalar ``fn(*operands)`` (operands: the SX behind scalars, or numbers). Every operation goes
        through here, so a subclass can record operations instead of building SX (``protocol/tape.py``)."""
        return _wrap(fn(*operands))

    def __SX__(self) -> ca.SX:  # CasADi's conversion protocol
        return self.sx

    def __repr__(self) -> str:
        return f"Scalar({self.sx})"

    __hash__ = object.__hash__  # the operators (below) include __eq__

    def __pos__(self) -> Scalar:
        return self

    def __bool__(self) -> bool:
        raise SymbolicTruthError(f"the truth value of the symbolic expression {self.sx} is unknown while tracing")

    def __float__(self) -> float:
        raise SymbolicNumberError(
            f"the symbolic value {self.sx} has no number while tracing: `math.*` functions and assignments into float "
            "arrays (v = np.zeros(3); v[0] = x[0]) need numbers; use numpy functions (np.sin) and object arrays "
            "(np.zeros(3, dtype=object)) or lists"
        )

    __int__ = __index__ = __complex__ = __float__

    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        fn = _FUNCTIONS.get(ufunc.__name__)
        out = kwargs.pop("out", None)
        if fn is None or method != "__call__" or kwargs or (out is not None and len(out) != 1):
            return NotImplemented
        if len(inputs) == 1:  # np.sin(scalar): the input is this scalar
            result = self._make(fn, self.sx)
        elif all(_unwrap(a) is not NotImplemented for a in inputs):
            result = _apply(fn, *[_unwrap(a) if not isinstance(a, Scalar) else a for a in inputs])
        else:
            result = _elementwise(fn, inputs)
        if out is None:
            return result
        # an in-place operation (n[1] += u[0] on an object array): numpy asks for the result in ``out``
        target = out[0]
        if not isinstance(target, np.ndarray):
            return NotImplemented
        if target.dtype != object:
            self.__float__()  # raises: a float array cannot hold a symbolic value (the message says what to do)
        target[...] = result
        return target

    def __array_function__(self, func, types, args, kwargs):
        if func is np.where and len(args) == 3 and not kwargs:
            return _elementwise(ca.if_else, args)
        if func is np.interp and args and args[0] is self:
            table = _table(*args[1:], **kwargs)
            if table is not None:
                return self._make(table, self.sx)
        return func._implementation(*args, **kwargs)


def _table(xp: Any, fp: Any, left: Any = None, right: Any = None, period: Any = None) -> Any:
    """``np.interp(v, xp, fp, left, right)`` as a function of a symbolic ``v``: CasADi's linear interpolant inside
    the table, ``left`` / ``right`` (default the end values) outside, as numpy does; None for what numpy alone
    handles (a period, a table that is not numbers with strictly increasing finite xp)."""
    try:
        xp, fp = np.asarray(xp, dtype=float), np.asarray(fp, dtype=float)
        if (period is not None or xp.ndim != 1 or xp.shape != fp.shape or xp.size == 0
                or not np.all(np.isfinite(xp)) or np.any(np.diff(xp) <= 0)):
            return None
        lo, hi = float(fp[0] if left is None else left), float(fp[-1] if right is None else right)
    except (TypeError, ValueError):  # a symbolic or non-numeric table or end value
        return None
    first, last = float(xp[0]), float(xp[-1])
    if xp.size == 1:
        return lambda v: ca.if_else(v < first, lo, ca.if_else(v > last, hi, float(fp[0])))
    inside = ca.interpolant("np_interp", "linear", [xp.tolist()], fp.tolist())
    return lambda v: ca.if_else(v < first, lo, ca.if_else(v > last, hi, inside(v)))


def add_operators(cls: type, binary: Any, unary: Any) -> None:
    """Give ``cls`` the ``OPERATORS`` made by ``binary(fn) -> (method, reflected)`` and the ``UNARY_OPERATORS``
    made by ``unary(fn) -> method``."""
    for name, (fn, has_reflected) in OPERATORS.items():
        method, reflected = binary(fn)
        setattr(cls, f"__{name}__", method)
        if has_reflected:
            setattr(cls, f"__r{name}__", reflected)
    for name, fn in UNARY_OPERATORS.items():
        setattr(cls, f"__{name}__", unary(fn))


def _unary(fn):
    return lambda self: self._make(fn, self.sx)


add_operators(Scalar, _binary, _unary)

# numpy calls these methods on object-array elements (np.sin(object_array) -> element.sin()). They are methods of
# the class, not answers of a ``__getattr__``: numpy probes every value assigned into an array for
# ``__array_interface__`` & co., and a ``__getattr__`` made each probe a raised AttributeError (6 us per ``c[i] = v``)
for _name, _fn in _UNARY.items():
    setattr(Scalar, _name, lambda self, fn=_fn: _apply(fn, self))
for _name, _fn in _BINARY.items():
    setattr(Scalar, _name, lambda self, other, fn=_fn: _apply(fn, self, _unwrap(other)))


def wrap_array(v: ca.SX) -> np.ndarray:
    """A (n,) numpy object array of the ``Scalar``s of column ``v``."""
    n = v.shape[0]
    out = np.empty(n, dtype=object)
    for i in range(n):
        out[i] = Scalar(v[i])
    return out


def wrap_time(t: Any) -> Any:
    """The time argument: a float stays a float; a symbolic time becomes a ``Scalar``."""
    return Scalar(t) if isinstance(t, ca.SX) else t
