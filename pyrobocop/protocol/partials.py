"""The local partial derivatives of each operation a tape records, for the derivative sweeps of ``hessian.py``.

``rule(fn, args, f, need)`` gives the first partials of ``f = fn(*args)`` (on SX columns of like operations) and its
nonzero second partials; ``SIGNS`` are the linear operations (sums and differences, taken as linear combinations),
``FLAT`` the piecewise constant ones (zero derivatives almost everywhere, as CasADi's), ``RULED`` the others with a
rule. An operation in none of them raises ``Unsupported``.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Sequence

import casadi as ca
import numpy as np

from .scalar import _UNARY


class Unsupported(ValueError):
    """The tape's derivatives are not built here (the message says why): an operation without a rule, or sweeps
    estimated to cost more than CasADi's."""


SIGNS: dict[Callable, tuple[float, ...]] = {operator.add: (1.0, 1.0), operator.sub: (1.0, -1.0),
                                            operator.neg: (-1.0,), operator.pos: (1.0,)}
#: piecewise constant: zero derivatives (almost everywhere, as CasADi's)
FLAT = {ca.sign, ca.floor, ca.ceil, ca.lt, ca.le, ca.gt, ca.ge, ca.eq, ca.ne, ca.logic_and, ca.logic_or,
        ca.logic_not}

def _constant_value(b: ca.SX) -> np.ndarray | None:
    """The numbers of a column of SX constants, or None when an entry is symbolic."""
    if not b.is_constant():
        return None
    return np.asarray(ca.DM(b), dtype=float).reshape(-1)


def rule(fn: Callable, args: list[ca.SX], f: ca.SX, need: Sequence[bool]
          ) -> tuple[list, dict[tuple[int, int], ca.SX | float]]:
    """First partials (one per operand; SX columns, floats, or None for zero) and the nonzero second partials
    ``{(s, t): value}`` (s <= t) of ``f = fn(*args)`` on columns; ``need[s]``: operand s has a nonzero tangent
    (the partials of the others are not made)."""
    if fn in SIGNS:
        return list(SIGNS[fn]), {}
    if fn in FLAT:
        return [None] * len(args), {}
    if fn is operator.mul:
        a, b = args
        return [b, a], ({(0, 1): 1.0} if need[0] and need[1] else {})
    if fn is operator.truediv:
        a, b = args
        second: dict = {}
        if need[1]:
            second[(1, 1)] = 2 * f / (b * b)
            if need[0]:
                second[(0, 1)] = -1 / (b * b)
        return [1 / b, -f / b if need[1] else None], second
    if fn is ca.power:
        a, b = args
        exponent = _constant_value(b) if not need[1] else None
        if exponent is not None and np.all(exponent == 2.0):
            return [2 * a, None], {(0, 0): 2.0}
        if exponent is not None and np.all(exponent == 1.0):
            return [1.0, None], {}
        first = [b * a ** (b - 1), f * ca.log(a) if need[1] else None]
        second = {(0, 0): b * (b - 1) * a ** (b - 2)}
        if need[1]:
            second[(1, 1)] = f * ca.log(a) ** 2
            if need[0]:
                second[(0, 1)] = a ** (b - 1) * (1 + b * ca.log(a))
        return first, second
    (a,) = args if len(args) == 1 else (None,)
    if a is None:
        raise Unsupported(f"no derivative rule for {getattr(fn, '__name__', fn)!r} of {len(args)} operands")
    if fn is ca.exp:
        return [f], {(0, 0): f}
    if fn is ca.log:
        return [1 / a], {(0, 0): -1 / (a * a)}
    if fn is ca.sqrt:
        return [0.5 / f], {(0, 0): -0.25 / (f * a)}
    if fn is ca.sin:
        return [ca.cos(a)], {(0, 0): -f}
    if fn is ca.cos:
        return [-ca.sin(a)], {(0, 0): -f}
    if fn is ca.tan:
        d = 1 + f * f
        return [d], {(0, 0): 2 * f * d}
    if fn is ca.tanh:
        d = 1 - f * f
        return [d], {(0, 0): -2 * f * d}
    if fn is ca.sinh:
        return [ca.cosh(a)], {(0, 0): f}
    if fn is ca.cosh:
        return [ca.sinh(a)], {(0, 0): f}
    if fn is ca.atan:
        d = 1 / (1 + a * a)
        return [d], {(0, 0): -2 * a * d * d}
    if fn in (ca.asin, ca.acos):
        d = 1 / ca.sqrt(1 - a * a)
        d = d if fn is ca.asin else -d
        return [d], {(0, 0): a * d * d * d}
    if fn is ca.asinh:
        d = 1 / ca.sqrt(1 + a * a)
        return [d], {(0, 0): -a * d * d * d}
    if fn is ca.acosh:
        d = 1 / ca.sqrt(a * a - 1)
        return [d], {(0, 0): -a * d * d * d}
    if fn is ca.atanh:
        d = 1 / (1 - a * a)
        return [d], {(0, 0): 2 * a * d * d}
    if fn is ca.expm1:
        return [f + 1], {(0, 0): f + 1}
    if fn is ca.log1p:
        d = 1 / (1 + a)
        return [d], {(0, 0): -d * d}
    if fn is ca.log10:
        d = 1 / (a * math.log(10.0))
        return [d], {(0, 0): -d / a}
    if fn is ca.erf:
        d = (2 / math.sqrt(math.pi)) * ca.exp(-a * a)
        return [d], {(0, 0): -2 * a * d}
    if fn is ca.fabs:
        return [ca.sign(a)], {}
    if fn is _UNARY["square"]:
        return [2 * a], {(0, 0): 2.0}
    if fn is _UNARY["reciprocal"]:
        return [-f * f], {(0, 0): 2 * f * f * f}
    if fn is _UNARY["conjugate"]:
        return [1.0], {}
    raise Unsupported(f"no derivative rule for {getattr(fn, '__name__', fn)!r}")


def square(a):
    """The kind of ``x * x`` (one operand): its partials are those of a square."""
    return a * a


#: the operations ``rule`` differentiates other than ``SIGNS`` and ``FLAT``
RULED = {operator.mul, operator.truediv, ca.power, ca.exp, ca.log, ca.sqrt, ca.sin, ca.cos, ca.tan, ca.tanh,
         ca.sinh, ca.cosh, ca.atan, ca.asin, ca.acos, ca.asinh, ca.acosh, ca.atanh, ca.expm1, ca.log1p, ca.log10,
         ca.erf, ca.fabs, _UNARY["square"], _UNARY["reciprocal"], _UNARY["conjugate"]}
