"""Read a PyRoboCOP problem object once and turn it into a validated ``ProblemSpec``.

Optional methods are any callable attribute (methods, static methods, functions stored on the instance); public
methods whose names are one typo away from a protocol name draw a warning. Every returned value is checked for length
and consistency, and errors name the method, the element, what was expected and what came back.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import numbers
import warnings
from typing import Any

import numpy as np

from .._validate import real_array, vector
from ..errors import ProblemDefinitionError
from .extensions import read_conventions, read_extensions
from .naming import Naming, check_time_map, read_naming
from .spec import PairSpec, ProblemSpec

#: Bounds at or beyond this magnitude mean "free" (the original uses ±1e30).
INFINITE_BOUND = 1e19

REQUIRED = ("get_info", "bounds", "initialpoint", "initialcondition", "objective", "constraint")
OPTIONAL = ("bounds_finaltime", "bounds_params", "initialpoint_params", "get_complementarity_info", "objective_mayer",
            "get_objects_info", "get_object_vertices")
#: Names pyrobocop or the original also read (names and units, user derivatives the original's autodiff=0 used).
KNOWN = ("complementarity_names", "complementarity_modes", "object_names", "get_variable_names", "get_variable_units",
         "get_added_variables", "get_added_rows", "physical_time", "bounds_initialcondition", "boundary_constraints",
         "bounds_boundary_constraints", "path_constraints", "bounds_path_constraints", "get_point_constraints",
         "get_control_parameterisation", "get_conventions", "gradient", "jacobianstructure", "jacobian",
         "hessianstructure", "hessian")
#: difflib similarity above which a public method name is taken for a misspelt protocol name.
TYPO_CUTOFF = 0.85


def has_method(obj: Any, name: str) -> bool:
    """True when ``obj`` has a callable attribute ``name``: a method, a static method or a function set on the
    instance (the original accepted bound methods only, and silently ignored the other forms)."""
    return callable(getattr(obj, name, None))


def warn_misspelt(obj: Any) -> None:
    """Warn about public callables of ``obj`` whose names are close to a protocol name but not one of them
    (``bound_finaltime``, ``objective_meyer``): they would be silently ignored."""
    protocol = REQUIRED + OPTIONAL + KNOWN
    names = set(dir(type(obj))) | set(getattr(obj, "__dict__", {}))
    for name in sorted(names):
        if name.startswith("_") or name in protocol or not callable(getattr(obj, name, None)):
            continue
        close = difflib.get_close_matches(name, protocol, n=1, cutoff=TYPO_CUTOFF)
        if close:
            warnings.warn(
                f"{type(obj).__name__}.{name}() is not a protocol method; did you mean {close[0]}()? "
                f"As written it is never called", UserWarning, stacklevel=3,
            )


def _vector(value: Any, method: str, what: str, length: int | None = None) -> np.ndarray:
    """``value`` as a float vector, or a ``ProblemDefinitionError`` naming ``method`` and ``what``."""
    # None, strings and complex numbers are named first (NumPy would convert them into other numbers)
    return vector(real_array(value, f"{method}: {what}"), f"{method} returned {what}", length)


def _two(value: Any, method: str, names: str, count: int = 2) -> tuple:
    """``value`` as a tuple of ``count`` entries, or an error naming ``method`` and the expected ``names``."""
    sized = isinstance(value, (tuple, list)) or (isinstance(value, np.ndarray) and value.ndim > 0)
    if not sized or len(value) != count:
        got = f"{len(value)} values" if sized else type(value).__name__
        raise ProblemDefinitionError(f"{method} returned {got}; expected {names}")
    return tuple(value)


def _free(arr: np.ndarray) -> np.ndarray:
    out = arr.copy()
    out[out >= INFINITE_BOUND] = np.inf
    out[out <= -INFINITE_BOUND] = -np.inf
    return out


def _check_order(lb: np.ndarray, ub: np.ndarray, method: str, labels: list[str]) -> None:
    bad = np.flatnonzero(lb > ub)
    if bad.size:
        i = bad[0]
        raise ProblemDefinitionError(
            f"{method}: lower bound above upper bound for {labels[i]}: lb = {float(lb[i])!r} > ub = {float(ub[i])!r}"
        )
    nan = np.flatnonzero(np.isnan(lb) | np.isnan(ub))
    if nan.size:
        raise ProblemDefinitionError(f"{method}: NaN bound for {labels[nan[0]]}")


def _point_labels(naming: Naming) -> list[str]:
    names = naming.names
    return [*names["x"], *(naming.rate_name(i) for i in range(len(names["x"]))), *names["y"], *names["u"]]


def read_info(user: Any) -> tuple[int, int, int, int, int, int, np.ndarray]:
    """``user.get_info()`` validated: ``(n_d, n_a, n_u, n_p, n_cc, T, times)`` (see ``check_info``)."""
    return check_info(user.get_info())


def check_info(info: Any) -> tuple[int, int, int, int, int, int, np.ndarray]:
    """A ``get_info()`` 9-tuple validated: the sizes as ints, ``times`` a strictly increasing float vector of T + 1
    finite entries; a ``ProblemDefinitionError`` names the entry otherwise. Every reader of ``get_info`` outside
    ``read_problem`` (which calls it too) goes through here."""
    try:
        info = tuple(info)
    except TypeError:
        raise ProblemDefinitionError(f"get_info() returned {info!r}; expected a 9-tuple") from None
    if len(info) != 9:
        raise ProblemDefinitionError(
            f"get_info() returned {len(info)} values; expected 9: "
            "(n_d, n_a, n_u, n_p, n_cc, T, times, nnz_jac, nnz_hess)"
        )
    names = ("n_d", "n_a", "n_u", "n_p", "n_cc", "T")
    sizes = []
    for name, value in zip(names, info[:6]):
        integral = isinstance(value, (numbers.Integral, np.integer)) or (
            isinstance(value, (numbers.Real, np.floating)) and math.isfinite(value) and float(value).is_integer())
        if isinstance(value, (bool, np.bool_)) or not integral:
            raise ProblemDefinitionError(
                f"get_info() returned {name} = {value!r} ({type(value).__name__}); expected an integer")
        sizes.append(int(value))
    n_d, n_a, n_u, n_p, n_cc, T = sizes
    for name, value, least in (("n_d", n_d, 1), ("n_a", n_a, 0), ("n_u", n_u, 0), ("n_p", n_p, 0),
                               ("n_cc", n_cc, 0), ("T", T, 1)):
        if value < least:
            raise ProblemDefinitionError(f"get_info() returned {name} = {value}; expected an integer >= {least}")
    if 2 * n_cc > n_a:
        raise ProblemDefinitionError(
            f"get_info() returned n_cc = {n_cc} pairs but only n_a = {n_a} algebraic variables; "
            "each pair needs two algebraic variables (expected 2*n_cc <= n_a)"
        )
    times = _vector(info[6], "get_info()", "times")
    if times.size != T + 1:
        raise ProblemDefinitionError(f"get_info() returned times of length {times.size}; expected T+1 = {T + 1}")
    if not np.all(np.isfinite(times)):
        raise ProblemDefinitionError("get_info() returned times with NaN or inf entries")
    steps = np.diff(times)
    if np.any(steps <= 0):
        i = int(np.flatnonzero(steps <= 0)[0])
        raise ProblemDefinitionError(
            f"get_info() returned times that are not strictly increasing: "
            f"times[{i}] = {float(times[i])!r} >= times[{i + 1}] = {float(times[i + 1])!r} (element {i})"
        )
    return n_d, n_a, n_u, n_p, n_cc, T, times


def _read_pairs(user: Any, n_a: int, n_cc: int) -> PairSpec | None:
    if n_cc == 0:
        return None
    if not has_method(user, "get_complementarity_info"):
        raise ProblemDefinitionError(
            f"get_info() declares n_cc = {n_cc} complementarity pairs but the class has no get_complementarity_info()"
        )
    info = _two(user.get_complementarity_info(), "get_complementarity_info()",
                "4 arrays (cc_var1, cc_bnd1, cc_var2, cc_bnd2)", 4)
    arrays = []
    for name, value in zip(("cc_var1", "cc_bnd1", "cc_var2", "cc_bnd2"), info):
        arr = _vector(value, "get_complementarity_info()", name, n_cc)
        if not np.all(arr == np.round(arr)):
            raise ProblemDefinitionError(f"get_complementarity_info() returned non-integer {name} = {arr.tolist()}")
        arrays.append(arr.astype(int))
    var1, bnd1, var2, bnd2 = arrays
    for i in range(n_cc):
        label = f"pair {i}"
        for name, var in (("cc_var1", var1[i]), ("cc_var2", var2[i])):
            if not 0 <= var < n_a:
                raise ProblemDefinitionError(
                    f"get_complementarity_info(): {label} has {name} = {var}, outside the algebraic variables "
                    f"0..{n_a - 1}"
                )
        for name, bnd in (("cc_bnd1", bnd1[i]), ("cc_bnd2", bnd2[i])):
            if bnd not in (0, 1):
                raise ProblemDefinitionError(
                    f"get_complementarity_info(): {label} has {name} = {bnd}; expected 0 (lower) or 1 (upper)"
                )
        if var1[i] == var2[i]:
            raise ProblemDefinitionError(
                f"get_complementarity_info(): {label} pairs y{var1[i]} with itself"
            )
    used = np.concatenate([var1, var2])
    values, counts = np.unique(used, return_counts=True)
    if np.any(counts > 1):
        v = int(values[counts > 1][0])
        where = [i for i in range(n_cc) if v in (var1[i], var2[i])]
        raise ProblemDefinitionError(
            f"get_complementarity_info(): y{v} appears in more than one pair (pairs {where}); "
            "each algebraic variable may belong to one pair only"
        )
    return PairSpec(var1=var1, bnd1=bnd1, var2=var2, bnd2=bnd2)


#: the methods whose numbers ``read_numbers`` reads (the ``ProblemSpec`` fields they give)
NUMERIC = ("bounds", "initialpoint", "initialcondition", "bounds_finaltime", "bounds_params", "initialpoint_params")


def read_numbers(user: Any, n_d: int, n_a: int, n_u: int, n_p: int, T: int, naming: Naming,
                 short: bool) -> dict[str, np.ndarray]:
    """The numbers of ``NUMERIC``, validated: the ``ProblemSpec`` fields ``lb``, ``ub``, ``guess``, ``x_init``,
    ``lb_final``, ``ub_final``, ``lb_params``, ``ub_params``, ``guess_params`` (also what a compiled problem
    re-reads per solve when these methods read runtime values)."""
    n_w = 2 * n_d + n_a + n_u
    labels = _point_labels(naming)
    lb = np.empty((T + 1, n_w))
    ub = np.empty((T + 1, n_w))
    guess = np.zeros((T + 1, n_w))
    for t in range(T + 1):
        method = f"bounds({t})"
        value = _two(user.bounds(t), method, "a pair (lb, ub)")
        for arr, name, dest in ((value[0], "lb", lb), (value[1], "ub", ub)):
            vec = _vector(arr, method, name)
            if short and vec.size == n_w - n_d:
                vec = np.concatenate([vec[:n_d], np.full(n_d, np.inf if name == "ub" else -np.inf), vec[n_d:]])
            if vec.size != n_w:
                raise ProblemDefinitionError(
                    f"{method} returned {name} of length {vec.size}; expected 2*n_d + n_a + n_u = {n_w} "
                    f"in order [x, xdot, y, u]" + (f" or n_d + n_a + n_u = {n_w - n_d} in order [x, y, u]"
                                                   if short else "") + f" (element {t})"
                )
            dest[t] = _free(vec)
        _check_order(lb[t], ub[t], f"{method} (element {t})", labels)
        guess[t] = _read_guess(user, t, n_d, n_a, n_u, short)

    x_init = _vector(user.initialcondition(), "initialcondition()", "x(t0)", n_d)
    outside = np.flatnonzero((x_init < lb[0, :n_d]) | (x_init > ub[0, :n_d]) | ~np.isfinite(x_init))
    if outside.size:
        i = outside[0]
        raise ProblemDefinitionError(
            f"initialcondition() returned {naming.names['x'][i]} = {float(x_init[i])!r}, outside bounds(0) "
            f"[{float(lb[0, i])!r}, {float(ub[0, i])!r}]"
        )

    lb_final, ub_final = lb[T, :n_d].copy(), ub[T, :n_d].copy()
    if has_method(user, "bounds_finaltime"):
        value = _two(user.bounds_finaltime(), "bounds_finaltime()", "a pair (lbxf, ubxf)")
        lb_final = _free(_vector(value[0], "bounds_finaltime()", "lbxf", n_d))
        ub_final = _free(_vector(value[1], "bounds_finaltime()", "ubxf", n_d))
        _check_order(lb_final, ub_final, "bounds_finaltime()", list(naming.names["x"]))

    lb_p = ub_p = guess_p = np.zeros(0)
    if n_p > 0:
        for m in ("bounds_params", "initialpoint_params"):
            if not has_method(user, m):
                raise ProblemDefinitionError(f"get_info() declares n_p = {n_p} parameters but the class has no {m}()")
        value = _two(user.bounds_params(), "bounds_params()", "a pair (lbp, ubp)")
        lb_p = _free(_vector(value[0], "bounds_params()", "lbp", n_p))
        ub_p = _free(_vector(value[1], "bounds_params()", "ubp", n_p))
        _check_order(lb_p, ub_p, "bounds_params()", list(naming.names["p"]))
        guess_p = _vector(user.initialpoint_params(), "initialpoint_params()", "p0", n_p)
        if not np.all(np.isfinite(guess_p)):
            raise ProblemDefinitionError(f"initialpoint_params() returned p0 with NaN or inf: {guess_p.tolist()}")

    return {"lb": lb, "ub": ub, "guess": guess, "x_init": x_init, "lb_final": lb_final, "ub_final": ub_final,
            "lb_params": lb_p, "ub_params": ub_p, "guess_params": guess_p}


def read_problem(user: Any) -> ProblemSpec:
    """Probe ``user`` once, validate every returned value and return the frozen ``ProblemSpec``."""
    missing = [m for m in REQUIRED if not has_method(user, m)]
    if missing:
        raise ProblemDefinitionError(
            f"{type(user).__name__} lacks the required method(s) {', '.join(missing)} of the PyRoboCOP protocol"
        )
    warn_misspelt(user)
    n_d, n_a, n_u, n_p, n_cc, T, times = read_info(user)
    pairs = _read_pairs(user, n_a, n_cc)
    n_w = 2 * n_d + n_a + n_u
    naming = read_naming(user, {"x": n_d, "y": n_a, "u": n_u, "p": n_p}, has_method)
    if pairs is not None:
        pairs = dataclasses.replace(pairs, names=naming.names["y"])
    labels = _point_labels(naming)
    short = read_conventions(user, has_method).without_xdot  # [x, y, u] without the ignored xdot entries

    numbers = read_numbers(user, n_d, n_a, n_u, n_p, T, naming, short)
    lb, ub = numbers["lb"], numbers["ub"]
    guess_p = numbers["guess_params"]
    if pairs is not None:
        _check_pair_bounds(pairs, lb, ub, n_d)
    check_time_map(naming, times, guess_p)
    extensions = read_extensions(user, has_method, n_d=n_d, n_u=n_u, n_w=n_w, T=T, times=times, labels=labels)
    return ProblemSpec(
        user=user, name=type(user).__name__, n_d=n_d, n_a=n_a, n_u=n_u, n_p=n_p, n_cc=n_cc, T=T, times=times,
        **numbers,
        pairs=pairs, has_mayer=has_method(user, "objective_mayer"), naming=naming,
        extensions=extensions,
    )


def _read_guess(user: Any, t: int, n_d: int, n_a: int, n_u: int, short: bool = False) -> np.ndarray:
    method = f"initialpoint({t})"
    value = user.initialpoint(t)
    if short and isinstance(value, (tuple, list)) and len(value) == 3:  # (x0, y0, u0): xdot's guess is unused
        value = (value[0], np.zeros(n_d), value[1], value[2])
    if not isinstance(value, (tuple, list)) or len(value) != 4:
        raise ProblemDefinitionError(f"{method} returned {type(value).__name__}; expected (x0, xdot0, y0, u0)")
    parts = []
    for arr, name, n in zip(value, ("x0", "xdot0", "y0", "u0"), (n_d, n_d, n_a, n_u)):
        if n == 0:  # the original ignores y0 when n_a = 0 ([] , np.array([]) and np.array([0]) all occur)
            parts.append(np.zeros(0))
            continue
        vec = _vector(arr, method, name, n)
        if not np.all(np.isfinite(vec)):
            raise ProblemDefinitionError(f"{method} returned {name} with NaN or inf: {vec.tolist()} (element {t})")
        parts.append(vec)
    return np.concatenate(parts)


def _check_pair_bounds(pairs: PairSpec, lb: np.ndarray, ub: np.ndarray, n_d: int) -> None:
    """Every bound a pair measures its gap from must be finite at every element."""
    for i in range(len(pairs)):
        for var, bnd in ((pairs.var1[i], pairs.bnd1[i]), (pairs.var2[i], pairs.bnd2[i])):
            side = ub if bnd else lb
            values = side[:, 2 * n_d + var]
            bad = np.flatnonzero(~np.isfinite(values))
            if bad.size:
                raise ProblemDefinitionError(
                    f"get_complementarity_info(): {pairs.label(i)} measures y{var} from its "
                    f"{'upper' if bnd else 'lower'} bound, which bounds({bad[0]}) gives as {float(values[bad[0]])!r}; "
                    "a complementarity gap needs a finite bound"
                )
