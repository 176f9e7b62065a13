"""A task of a batch study and what it produced.

A ``Task`` is one independent unit of work: solve a problem built by a factory (``Task.problem``), solve a
registered example (``Task.example``), or call any function that returns an ``Outcome`` or a ``Solution``
(``Task.call``). Its ``key`` is a hash of its inputs (what is run, the arguments, scheme, options, seed), so the
same task in another run, process or machine has the same key and a store can tell that it is already done.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import json
import logging
import os
import pickle
import time
import traceback
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import numpy as np

#: outcome status of a task: the solve succeeded, it ended without success (IPOPT's status says why), the task
#: raised (or its result could not be stored), the process running it died (segfault, out of memory, os._exit), or
#: it ran past its time limit (``Task.timeout_s``) and its worker was ended
SOLVED, FAILED, ERROR, CRASHED, TIMEOUT = "solved", "failed", "error", "crashed", "timeout"
STATUSES = (SOLVED, FAILED, ERROR, CRASHED, TIMEOUT)


@dataclass(frozen=True, eq=False)
class Outcome:
    """What one task produced: ``status`` (one of ``STATUSES``), the solver's status name, objective, iterations,
    wall time of the task [s], the error text (traceback or how the worker died), JSON-able ``values``, numeric
    ``arrays`` (stored), and ``payload``: any object handed to the caller of this run only (never stored; for a
    task that raised, the exception)."""

    status: str
    solver_status: str = ""
    objective: float = float("nan")
    iterations: int = 0
    wall_s: float = 0.0
    error: str = ""
    values: Mapping[str, Any] = field(default_factory=dict)
    arrays: Mapping[str, np.ndarray] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()
    payload: Any = None


def outcome_from_solution(solution: Any, *, values: Mapping[str, Any] | None = None,
                          arrays: Mapping[str, np.ndarray] | None = None, payload: Any = None) -> Outcome:
    """An ``Outcome`` from a ``Solution``: solved or failed by its status, its objective and iterations, the
    arrays ``times``, ``x``, ``y``, ``u``, ``p`` (plus ``arrays``) and ``values`` (plus the complementarity
    residual, the largest violation and the build / solve wall times)."""
    s = solution.stats
    base_values = {"complementarity_residual": float(solution.complementarity_residual),
                   "max_violation": float(solution.max_violation), "wall_build_s": float(s.wall_build_s),
                   "wall_solve_s": float(s.wall_solve_s)}
    base_arrays = {name: np.asarray(getattr(solution, name)) for name in ("times", "x", "y", "u", "p")}
    return Outcome(status=SOLVED if solution.success else FAILED, solver_status=solution.status.name,
                   objective=float(solution.objective), iterations=int(solution.iterations),
                   values={**base_values, **(values or {})}, arrays={**base_arrays, **(arrays or {})},
                   payload=payload if payload is not None else solution)


@dataclass(frozen=True, eq=False)
class Task:
    """One unit of a study. Build it with ``Task.problem``, ``Task.example`` or ``Task.call``.

    ``kind`` is ``"problem"``, ``"example"`` or ``"call"``; ``target`` the factory, example name or function;
    ``args`` its keyword arguments; ``scheme``, ``ipopt_options`` and ``seed`` what the solve uses (``seed`` is
    passed to the factory or function as ``seed=`` when not None); ``label`` names the task in progress lines,
    warnings and errors; ``timeout_s`` its time limit in seconds (None: ``run_batch``'s ``task_timeout_s``), past
    which its worker is ended and the task recorded as ``TIMEOUT``. ``key`` is the hash of everything but the label
    and the time limit.
    """

    kind: str
    target: Any
    args: Mapping[str, Any] = field(default_factory=dict)
    scheme: Any = None
    ipopt_options: Mapping[str, Any] = field(default_factory=dict)
    seed: int | None = None
    label: str = ""
    timeout_s: float | None = None

    @classmethod
    def problem(cls, factory: Callable[..., Any] | str, args: Mapping[str, Any] | None = None, *, scheme: Any = None,
                ipopt_options: Mapping[str, Any] | None = None, seed: int | None = None,
                label: str | None = None, timeout_s: float | None = None) -> Task:
        """Solve ``factory(**args[, seed=seed])`` with ``scheme`` and ``ipopt_options``. ``factory`` is a callable
        or its import path ``"package.module:name"``."""
        return cls._make("problem", factory, args, scheme, ipopt_options, seed, label, timeout_s)

    @classmethod
    def example(cls, name: str, args: Mapping[str, Any] | None = None, *, scheme: Any = None,
                ipopt_options: Mapping[str, Any] | None = None, seed: int | None = None,
                label: str | None = None, timeout_s: float | None = None) -> Task:
        """Solve the registered example ``name`` (``pyrobocop examples``) as ``pyrobocop solve`` does: its factory
        with ``args``, its scheme and IPOPT options unless given, its own ``run`` when it has one."""
        from ..examples.registry import get_example

        get_example(name)  # an unknown name fails here, with the known names
        return cls._make("example", name, args, scheme, ipopt_options, seed, label, timeout_s)

    @classmethod
    def call(cls, fn: Callable[..., Any] | str, args: Mapping[str, Any] | None = None, *, seed: int | None = None,
             label: str | None = None, timeout_s: float | None = None) -> Task:
        """Call ``fn(**args[, seed=seed])``; it returns an ``Outcome`` or a ``Solution``."""
        return cls._make("call", fn, args, None, None, seed, label, timeout_s)

    @classmethod
    def _make(cls, kind, target, args, scheme, ipopt_options, seed, label, timeout_s=None) -> Task:
        if not (isinstance(target, str) or callable(target)):
            raise TypeError(f"Task.{kind}: expected a callable or an import path 'module:name'; got {target!r}")
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer))):
            raise TypeError(f"Task.{kind}: seed must be an integer or None; got {seed!r}")
        args = dict(args or {})
        task = cls(kind=kind, target=target, args=args, scheme=scheme, ipopt_options=dict(ipopt_options or {}),
                   seed=None if seed is None else int(seed), label=label or "",
                   timeout_s=check_timeout(timeout_s, f"Task.{kind}"))
        if not task.label:
            object.__setattr__(task, "label", f"{_reference(target)}({_short_args(args, seed)})")
        return task

    def inputs(self) -> dict[str, Any]:
        """The task's inputs as JSON-able data (what the key hashes)."""
        return {"kind": self.kind, "target": _reference(self.target), "args": canonical(self.args),
                "scheme": None if self.scheme is None else repr(self.scheme),
                "ipopt_options": canonical(self.ipopt_options), "seed": self.seed}

    @property
    def key(self) -> str:
        return hashlib.sha256(_text(self.inputs()).encode()).hexdigest()[:24]


def check_timeout(value: Any, where: str) -> float | None:
    """A time limit in seconds: None or a finite number > 0."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not np.isfinite(value) or value <= 0:
        raise ValueError(f"{where}: timeout_s must be a finite number of seconds > 0 or None; got {value!r}")
    return float(value)


def canonical(value: Any) -> Any:
    """``value`` as JSON-able data that identifies it, the same in every process: numbers, strings, lists, dicts
    with text keys as themselves; a dict with other keys as ``{"__dict__": [[key, value], ...]}`` (so ``{1: "a"}``
    and ``{"1": "a"}`` differ) and a set as ``{"__set__": [...]}``, both sorted by their canonical JSON (never by
    ``hash``, which differs between processes for text); arrays as lists with dtype and shape, dataclasses and enums
    by type and fields, functions by import path and a hash of their code. Lists and tuples are the same sequence."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    if isinstance(value, np.ndarray):
        return {"__array__": value.dtype.str, "shape": list(value.shape), "data": canonical(value.tolist())}
    if isinstance(value, Mapping):
        if all(isinstance(k, str) and not (k.startswith("__") and k.endswith("__")) for k in value):
            return {k: canonical(v) for k, v in sorted(value.items())}
        items = [[canonical(k), canonical(v)] for k, v in value.items()]
        return {"__dict__": sorted(items, key=lambda kv: _text(kv[0]))}
    if isinstance(value, (set, frozenset)):
        return {"__set__": sorted((canonical(v) for v in value), key=_text)}
    if isinstance(value, (list, tuple, range)):
        return [canonical(v) for v in value]
    if isinstance(value, Enum):
        return {"__enum__": f"{type(value).__module__}.{type(value).__qualname__}", "name": value.name}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {"__type__": f"{type(value).__module__}.{type(value).__qualname__}",
                **{f.name: canonical(getattr(value, f.name)) for f in dataclasses.fields(value)}}
    if callable(value):
        return _reference(value)
    try:  # anything else by the hash of its pickle (stable for plain objects of importable classes)
        digest = hashlib.sha256(pickle.dumps(value, protocol=4)).hexdigest()[:16]
    except (pickle.PicklingError, TypeError, AttributeError) as exc:
        raise TypeError(f"cannot identify a {type(value).__name__} for a task key ({value!r}): pass numbers, "
                        "strings, lists, dicts, arrays, dataclasses or importable functions") from exc
    return {"__pickle__": f"{type(value).__module__}.{type(value).__qualname__}", "sha256": digest}


def _text(data: Any) -> str:
    return json.dumps(data, sort_keys=True, separators=(",", ":"))


def _reference(target: Any) -> str:
    """An import path ``module:qualname`` for callables (with a hash of the code for lambdas and local
    functions, whose names are not unique); strings as given."""
    if isinstance(target, str):
        return target
    module = getattr(target, "__module__", None) or type(target).__module__
    qualname = getattr(target, "__qualname__", None)
    if qualname is None:  # an instance of a callable class, a functools.partial, ...
        return f"{type(target).__module__}:{type(target).__qualname__}{json.dumps(_state(target), sort_keys=True)}"
    ref = f"{module}:{qualname}"
    code = getattr(target, "__code__", None)
    if code is not None and ("<" in qualname):
        digest = hashlib.sha256(code.co_code + repr(code.co_consts).encode()).hexdigest()[:12]
        ref += f"#{digest}"
    return ref


def _state(obj: Any) -> Any:
    import functools

    if isinstance(obj, functools.partial):
        return {"func": _reference(obj.func), "args": canonical(obj.args), "keywords": canonical(obj.keywords)}
    return canonical(getattr(obj, "__dict__", {}))


def _short_args(args: Mapping[str, Any], seed: int | None) -> str:
    parts = [f"{k}={v!r}" for k, v in args.items() if isinstance(v, (int, float, str, bool))]
    if seed is not None:
        parts.append(f"seed={seed}")
    text = ", ".join(parts)
    return text if len(text) <= 60 else text[:57] + "..."


def resolve(target: Any) -> Callable[..., Any]:
    """The callable for ``target`` (an import path ``"package.module:name"`` or the callable itself)."""
    if callable(target):
        return target
    module, sep, name = str(target).partition(":")
    if not sep or not module or not name:
        raise ValueError(f"expected an import path 'package.module:name'; got {target!r}")
    try:
        obj: Any = importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if not exc.name or not module.startswith(exc.name):  # a module the user's module imports: its own error
            raise
        raise ModuleNotFoundError(
            f"{target!r}: no module named {exc.name!r} in this process (working directory {os.getcwd()}); it must "
            f"be importable where the task runs: `pyrobocop batch run` looks in the working directory first, as "
            f"`python -m` does; a Dask worker imports it in its own process: install it there or upload it with "
            f"Client.upload_file({exc.name.split('.')[0] + '.py'!r})", name=exc.name) from None
    for part in name.split("."):
        obj = getattr(obj, part)
    if not callable(obj):
        raise TypeError(f"{target!r} is a {type(obj).__name__}, not a callable")
    return obj


def execute(task: Task) -> Outcome:
    """Run ``task`` here and now: never raises for what the task does; a raising task is an ``ERROR`` outcome
    with its traceback. Python warnings and pyrobocop's log warnings are collected, prefixed with the task's label
    (the caller re-issues them, so a warning from a worker says which task it belongs to)."""
    start = time.perf_counter()
    logger, handler = logging.getLogger("pyrobocop"), _Collect()
    propagate = logger.propagate
    logger.addHandler(handler)
    logger.propagate = False
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                outcome = _run(task)
            except Exception as exc:  # noqa: BLE001 - the task's own failure: recorded, the study carries on
                outcome = Outcome(status=ERROR, error="".join(traceback.format_exception(exc)).strip(),
                                  payload=exc)
    finally:
        logger.removeHandler(handler)
        logger.propagate = propagate
    texts = tuple(f"{task.label}: {w.category.__name__}: {w.message}" for w in caught)
    texts += tuple(f"{task.label}: {r.name}: {r.getMessage()}" for r in handler.records)
    return dataclasses.replace(outcome, wall_s=time.perf_counter() - start, warnings=outcome.warnings + texts)


class _Collect(logging.Handler):
    """Keeps the warnings (and worse) logged by pyrobocop while a task runs; passes the rest (progress lines) on to
    the root logger's handlers as usual."""

    def __init__(self) -> None:
        super().__init__(logging.DEBUG)
        self.records: list[logging.LogRecord] = []

    def emit(self, record: logging.LogRecord) -> None:
        if record.levelno >= logging.WARNING:
            self.records.append(record)
        else:
            logging.getLogger().handle(record)


def _run(task: Task) -> Outcome:
    from .._solve import solve

    seed = {} if task.seed is None else {"seed": task.seed}
    if task.kind == "call":
        result = resolve(task.target)(**task.args, **seed)
    elif task.kind == "problem":
        problem = resolve(task.target)(**task.args, **seed)
        result = solve(problem, task.scheme, ipopt_options=dict(task.ipopt_options))
    elif task.kind == "example":
        result = _run_example(task, seed)
    else:
        raise ValueError(f"unknown task kind {task.kind!r}")
    if isinstance(result, Outcome):
        return result
    if hasattr(result, "stats") and hasattr(result, "status"):
        return outcome_from_solution(result)
    raise TypeError(f"task {task.label}: {_reference(task.target)} returned a {type(result).__name__}; expected an "
                    "Outcome or a Solution")


def _run_example(task: Task, seed: Mapping[str, int]) -> Any:
    from .._solve import solve
    from ..examples.registry import get_example

    example = get_example(task.target)
    if example.run is not None:
        extra = {"scheme": task.scheme} if task.scheme is not None else {}
        return example.run(**task.args, **seed, **extra)
    options = {**example.ipopt_options, **task.ipopt_options}
    return solve(example.factory(**task.args, **seed), task.scheme or example.scheme, ipopt_options=options,
                 **example.solve_kwargs)
