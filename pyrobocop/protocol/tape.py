"""Record a call of user code as a tape of operations instead of building CasADi SX: cheap traces per point.

Where user code needs the float time (``np.interp(float(t), ...)``), it is called once per collocation point.
Tracing each call with ``Scalar``s builds SX nodes, a CasADi ``Function`` and its instruction list; recording it
costs about a tenth of that. ``Recorded`` is a ``Scalar`` whose operations (everything goes through
``Scalar._make``: arithmetic, comparisons, numpy ufuncs, ``np.where``) append ``(fn, operand refs)`` to the call's
``Tape`` instead of calling ``fn`` on SX. A ref is a node (an input, or the result of an earlier operation) or a
constant (a number the user code computed, e.g. the looked-up value).

``Tape.emit`` applies the same functions to the same operands, with SX inputs, in bulk (``emit.py``: one SX call
per group of like operations): with the recorded constants it builds exactly the SX graph the ``Scalar`` trace
builds; with some constants replaced by SX symbols it is the
element function of a group of points whose tapes have the same ``key`` (same operations, different constants;
``transcription/grouping.py``). Replaying a group's function at a point's own constants is the same arithmetic as
that point's trace, so the result is exact.

What a tape cannot hold raises ``Unrecordable`` and the caller traces with ``Scalar``s instead: a recorded value
handed to a CasADi function (``__SX__``) or mixed with an SX, a value kept from another call, a non-numeric
constant.
"""

from __future__ import annotations

import contextlib
import gc
import threading
from collections.abc import Callable, Iterator, Sequence
from numbers import Real
from typing import Any

import casadi as ca
import numpy as np

from . import trace
from .emit import emit, emit_in_order
from .scalar import _UNARY, Scalar, _unwrap, add_operators
from .schedule import Schedule

#: tapes of at most this many operations are emitted node by node in their order (``emit.emit_in_order``): for a
#: float-time call of small user code, sorting and gathering with numpy costs more than its few nodes
#: (BENCHMARKS.md, "Numbers behind the code's choices")
SHORT_TAPE = 100
#: longer tapes too, where their schedule has fewer operations than this per step (group or sums): a step's numpy
#: and SX calls then cost more than its operations made one by one (BENCHMARKS.md, "Numbers behind the code's
#: choices")
BULK_STEP = 12


#: every (fn, arity) recorded so far, its index the code ``Tape.codes`` holds (shared by all tapes; appended to only)
OP_KINDS: list[tuple[Callable, int]] = []
_KIND_CODES: dict[tuple[Callable, int], int] = {}
_KINDS_LOCK = threading.Lock()


def op_kind(fn: Callable, arity: int) -> int:
    """The code of operations ``fn`` of ``arity`` operands (``OP_KINDS[code] == (fn, arity)``)."""
    code = _KIND_CODES.get((fn, arity))
    if code is None:
        with _KINDS_LOCK:
            code = _KIND_CODES.get((fn, arity))
            if code is None:
                code = _KIND_CODES[(fn, arity)] = len(OP_KINDS)
                OP_KINDS.append((fn, arity))
    return code


class Unrecordable(TypeError):
    """User code did something a tape cannot record (the message says what)."""


class _Recording(threading.local):
    """The tape of the call of user code being recorded in this thread (None outside one): per thread, since
    threads of one process (a Dask worker) may build problems at the same time."""

    tape: Tape | None = None


_recording = _Recording()


@contextlib.contextmanager
def without_gc() -> Iterator[None]:
    """Python's cyclic garbage collector paused (if it runs): a recording allocates one tuple and one ``Recorded``
    per operation and keeps them all, so the collector's passes over the growing heap find nothing to free and
    cost a large share of a long recording (BENCHMARKS.md, "Numbers behind the code's choices"). The collector is
    only re-enabled by the context that paused it (threads recording at the same time leave it to the first)."""
    paused = gc.isenabled()
    if paused:
        gc.disable()
    try:
        yield
    finally:
        if paused:
            gc.enable()


class Tape:
    """The operations of one call of user code: ``ops[k] = (fn, ref, ...)``, a ref ``r >= 0`` a node (an input
    ``r < n_inputs``, else the result of ``ops[r - n_inputs]``), ``r < 0`` the constant ``constants[~r]``;
    ``outputs`` the refs of the returned values."""

    __slots__ = ("_ops", "_schedule", "codes", "constants", "extra", "first", "levels", "n_inputs", "open", "outputs",
                 "second", "time_seen")

    def __init__(self, n_inputs: int) -> None:
        self.n_inputs = n_inputs
        self.levels: list[int] = [0] * n_inputs  # of every node: inputs 0, an operation 1 + its deepest operand's
        # the operations as recorded, by column (numpy reads lists of ints at C speed; a tuple per operation cost
        # the recording a sixth of its time): the code of each one's (fn, arity) (``OP_KINDS``), its first and
        # second ref (0 where it has none), and the refs of operations of another arity than 1 or 2 (``extra``:
        # position -> all its refs); ``ops`` puts them together
        self.codes: list[int] = []
        self.first: list[int] = []
        self.second: list[int] = []
        self.extra: dict[int, tuple[int, ...]] = {}
        self._ops: list[tuple] = []
        self.constants: list[float] = []
        self.outputs: tuple[int, ...] = ()
        self.time_seen = False  # a symbolic time input was hashed, printed or formatted (not an operation)
        self.open = True  # recording: False once the call of user code returned
        self._schedule: Schedule | None = None

    def _ref(self, value: Any) -> int:
        """The ref of an operand or returned value: a node of this tape (inputs are shared by all tapes, as the SX
        trace shares its symbols) or a new constant."""
        if type(value) is Recorded or type(value) is RecordedTime:
            if value.tape is not self and value.tape is not None:
                raise Unrecordable("a recorded value kept from another call of user code")
            return value.index
        if type(value) is not float:
            if not isinstance(value, (Real, np.bool_)):
                raise Unrecordable(f"an operand of type {type(value).__name__}")
            value = float(value)
        self.constants.append(value)
        return ~(len(self.constants) - 1)

    def finish(self, values: Sequence) -> None:
        """Close the tape with the returned ``values`` (recorded scalars, numbers, size-1 arrays of them)."""
        self.outputs = tuple(v.index if isinstance(v, Recorded) and v.tape is self else
                             self._ref(v.reshape(-1)[0] if isinstance(v, np.ndarray) and v.size == 1 else v)
                             for v in values)

    def __getstate__(self) -> dict:
        """The codes as (fn, arity): ``OP_KINDS`` is this process's (a tape unpickled elsewhere gets that one's)."""
        state = {k: getattr(self, k) for k in self.__slots__ if k not in ("_ops", "_schedule")}
        state["codes"] = [OP_KINDS[c] for c in self.codes]
        return state

    def __setstate__(self, state: dict) -> None:
        for k, v in state.items():
            setattr(self, k, v)
        self.codes = [op_kind(fn, arity) for fn, arity in state["codes"]]
        self._ops, self._schedule = [], None

    @property
    def ops(self) -> list[tuple]:
        """``ops[k] = (fn, ref, ...)``: operation k, put together from the columns (made once per length)."""
        n = len(self.codes)
        if len(self._ops) != n:
            kinds = OP_KINDS
            fns = [kinds[c][0] for c in self.codes]
            ops = list(zip(fns, self.first, self.second))
            odd = {c for c in set(self.codes) if kinds[c][1] != 2}
            if odd:
                extra = self.extra
                for k in [k for k, c in enumerate(self.codes) if c in odd]:
                    ops[k] = (fns[k], *extra[k]) if k in extra else (fns[k], self.first[k])
            self._ops = ops
        return self._ops

    @property
    def key(self) -> tuple:
        """Equal for two tapes exactly when they differ at most in the values of their constants (the codes name
        (fn, arity) one to one)."""
        return (self.n_inputs, tuple(self.codes), tuple(self.first), tuple(self.second), tuple(self.extra.items()),
                self.outputs)

    @property
    def schedule(self) -> Schedule:
        """The operations by dependency level and function (``emit.py``), made once; with the sums found only for
        a tape that is closed and longer than ``SHORT_TAPE`` (a short one is emitted in order)."""
        if self._schedule is None:
            sums = not self.open and len(self.codes) > SHORT_TAPE
            self._schedule = Schedule(self.n_inputs, None, self.levels, len(self.constants),
                                      self.outputs if sums else None,
                                      (self.codes, self.first, self.second, OP_KINDS, self.extra))
        return self._schedule

    def uses(self, ref: int) -> bool:
        """True when some operation has node ``ref`` (an input) as an operand."""
        return bool(self.schedule.uses[ref])

    def emit(self, inputs: ca.SX, constants: Sequence) -> ca.SX:
        """The SX column of the outputs with the inputs the entries of the column ``inputs`` and the constants
        ``constants`` (numbers or SX scalars, in order); the same graph as ``replay``, built in bulk."""
        if self.in_order:
            return emit_in_order(self.n_inputs, self.ops, inputs, constant_column(constants), self.outputs)
        return emit(self.schedule, inputs, constant_column(constants), self.outputs)

    @property
    def in_order(self) -> bool:
        """True when ``emit`` makes the nodes one by one in the tape's order: a short tape, or one whose schedule
        has fewer than ``BULK_STEP`` operations per step (a few SX calls per operation either way, and the
        schedule's gathers cost more)."""
        n_ops = len(self.codes)
        return n_ops <= SHORT_TAPE or len(self.schedule.steps) * BULK_STEP > n_ops

    def evaluate(self, inputs: np.ndarray, constants: Sequence[float] | None = None) -> np.ndarray:
        """The outputs at numeric ``inputs`` (n_inputs, S), computed with numpy: (len(outputs), S)."""
        return self.schedule.evaluate(np.asarray(inputs, dtype=float), np.asarray(
            self.constants if constants is None else constants, dtype=float), self.outputs)

    def replay(self, inputs: Sequence, constants: Sequence) -> list:
        """The outputs, with the inputs and constants (numbers or SX scalars, in order) replaced by ``inputs`` and
        ``constants``."""
        nodes = list(inputs)
        for fn, *refs in self.ops:
            nodes.append(fn(*[nodes[r] if r >= 0 else constants[~r] for r in refs]))
        return [nodes[r] if r >= 0 else constants[~r] for r in self.outputs]


def constant_column(constants: Sequence) -> ca.SX:
    """The SX column of a tape's constants: numbers and SX scalars (a group's data symbols), as its emission and
    its derivatives (``hessian.py``) take them."""
    if isinstance(constants, np.ndarray) and constants.dtype != object:
        return ca.SX(ca.DM(constants.astype(float).reshape(-1, 1)))
    symbolic = [i for i, v in enumerate(constants) if isinstance(v, ca.SX)]
    numbers = np.array([np.nan if isinstance(v, ca.SX) else float(v) for v in constants], dtype=float)
    column = ca.SX(ca.DM(numbers.reshape(-1, 1)))
    if symbolic:
        column[symbolic] = ca.vertcat(*[constants[i] for i in symbolic])
    return column


class Recorded(Scalar):
    """A symbolic scalar whose operations are recorded on a ``Tape``: node ``index`` of ``tape`` (None: an input).
    It is its own ``sx`` (the operand ``Scalar`` methods hand to ``_make``)."""

    __slots__ = ("index", "tape")

    def __init__(self, tape: Tape | None, index: int) -> None:  # no SX behind a recorded value
        self.tape, self.index = tape, index

    @property
    def sx(self) -> Recorded:  # type: ignore[override]
        return self

    @staticmethod
    def _make(fn, *operands) -> Recorded:
        tape = _recording.tape
        if tape is None:
            raise Unrecordable("a recorded value used outside the call of user code that received it")
        refs = tuple(map(tape._ref, operands))
        if not 1 <= len(refs) <= 2:
            tape.extra[len(tape.codes)] = refs
        tape.codes.append(op_kind(fn, len(refs)))
        tape.first.append(refs[0] if refs else 0)
        tape.second.append(refs[1] if len(refs) > 1 else 0)
        levels = tape.levels
        levels.append(1 + max([levels[r] for r in refs if r >= 0], default=0))
        return Recorded(tape, len(levels) - 1)

    def __SX__(self) -> ca.SX:  # CasADi's conversion protocol
        raise Unrecordable("a recorded value passed to a CasADi function")

    def __array_function__(self, func, types, args, kwargs):
        if func is np.interp:  # a CasADi interpolant of a recorded value (scalar.py)
            raise Unrecordable("np.interp of a recorded value")
        return super().__array_function__(func, types, args, kwargs)

    def __repr__(self) -> str:
        return f"Recorded(#{self.index})"


_new = object.__new__


def _operator(fn: Callable) -> tuple[Callable, Callable]:
    """A Python operator of recorded values, recorded directly (the hot path of recording user code)."""

    code = op_kind(fn, 2)

    def method(reflected: bool) -> Callable:
        def record(self: Recorded, other: Any) -> Any:
            tape = self.tape  # each call's inputs belong to its tape (cheaper than the thread's current tape)
            if tape is None or not tape.open:
                return Recorded._make(fn, self, other)  # records on the current tape, or raises the reason
            kind = type(other)
            if kind is Recorded and other.tape is tape:
                ref = other.index
            elif kind is float or kind is int or isinstance(other, float):  # np.float64 is a float
                constants = tape.constants
                ref = ~len(constants)
                constants.append(other if kind is float else float(other))
            else:
                o = _unwrap(other)
                if o is NotImplemented:
                    return NotImplemented
                ref = tape._ref(o)
            levels, index = tape.levels, self.index
            tape.codes.append(code)
            if reflected:
                tape.first.append(ref)
                tape.second.append(index)
            else:
                tape.first.append(index)
                tape.second.append(ref)
            level = levels[index]
            if ref >= 0 and levels[ref] > level:
                level = levels[ref]
            node = len(levels)  # one level per node: the new node's index
            levels.append(level + 1)
            result = _new(Recorded)  # without a call of __init__ (a Python frame per operation)
            result.tape, result.index = tape, node
            return result

        return record

    return method(False), method(True)


def _unary(fn: Callable) -> Callable:
    """``-v``, ``abs(v)`` of a recorded value, recorded directly."""

    code = op_kind(fn, 1)

    def record(self: Recorded) -> Recorded:
        tape = self.tape
        if tape is None or not tape.open:
            return Recorded._make(fn, self)  # records on the current tape, or raises the reason
        levels, index = tape.levels, self.index
        tape.codes.append(code)
        tape.first.append(index)
        tape.second.append(0)
        result = _new(Recorded)
        result.tape, result.index = tape, len(levels)
        levels.append(levels[index] + 1)
        return result

    return record


add_operators(Recorded, _operator, _unary)
# the methods numpy calls on object-array elements (np.exp(array) -> element.exp()), recorded directly
for _name, _fn in _UNARY.items():
    setattr(Recorded, _name, _unary(_fn))


class RecordedTime(Recorded):
    """The symbolic time as a recorded input: operations on it are recorded like any other; hashing, printing or
    formatting it marks the tape (``Tape.time_seen``), so that a trace that never looked at t is known to be the
    trace at every float time."""

    __slots__ = ()

    def _seen(self) -> None:
        if self.tape is not None:
            self.tape.time_seen = True

    def __hash__(self) -> int:
        self._seen()
        return object.__hash__(self)

    def __repr__(self) -> str:
        self._seen()
        return "t"

    __str__ = __repr__

    def __format__(self, spec: str) -> str:
        self._seen()
        return "t"


class Recorder:
    """Records ``constraint`` and ``objective`` of ``user`` at float (or probe) times, one ``RecordedPoint`` per
    call, on shared inputs ``(x, xdot, y, u, p)`` of ``sizes`` (flattened in that order); with ``time=True`` the
    time is a further input (the last), passed as a ``RecordedTime`` when the call's time is None."""

    def __init__(self, user: Any, sizes: Sequence[int], n_rows: int, time: bool = False) -> None:
        self.user, self.n_rows, self.n_inputs = user, n_rows, int(sum(sizes)) + int(time)
        self.sizes, self.time = tuple(int(k) for k in sizes), time

    def _inputs(self, tape: Tape) -> list[np.ndarray]:
        """Fresh input columns (x, xdot, y, u, p) of recorded values of ``tape``."""
        columns, i = [], 0
        for k in self.sizes:
            column = np.empty(k, dtype=object)
            for j in range(k):
                column[j] = Recorded(tape, i + j)
            columns.append(column)
            i += k
        return columns

    def __call__(self, t: Any) -> RecordedPoint:
        tape, previous = Tape(self.n_inputs), _recording.tape
        if t is None:
            if not self.time:
                raise ValueError("a symbolic time needs Recorder(..., time=True)")
            t = RecordedTime(tape, self.n_inputs - 1)
        columns = self._inputs(tape)
        _recording.tape = tape
        paused = gc.isenabled()  # as ``without_gc``, inline: a float-time call of user code may be a few operations
        if paused:
            gc.disable()
        try:
            # user code is called directly: any error makes the caller trace with SX scalars, which reports it
            rows = trace.constraint_entries(self.user, trace.point_arguments(t, columns, np.ndarray.copy),
                                            self.n_rows, call=_direct)
            cost = self.user.objective(*trace.point_arguments(t, columns, np.ndarray.copy))
        finally:
            if paused:
                gc.enable()
            _recording.tape = previous
            tape.open = False
        tape.finish([*rows, cost])
        return RecordedPoint(tape)


def _direct(method: str, fn: Callable, *args: Any) -> Any:
    return fn(*args)


class RecordedPoint:
    """One recorded call: outputs the residuals then the integrand; ``constants`` its constants (``call``
    replays it)."""

    __slots__ = ("constants", "tape")

    def __init__(self, tape: Tape) -> None:
        self.tape, self.constants = tape, np.asarray(tape.constants, dtype=float)

    @property
    def key(self) -> tuple:
        return self.tape.key

    def call(self, constants: Sequence) -> Callable[..., tuple[ca.SX, ca.SX]]:
        """The point function ``(x, xdot, y, u, p, *ignored) -> (residual column, integrand)`` (SX columns) of this
        tape with ``constants`` (numbers or SX scalars)."""

        def point(*columns: ca.SX) -> tuple[ca.SX, ca.SX]:
            out = self.tape.emit(ca.vertcat(*columns[:5]), constants)
            return out[:-1], out[-1]

        return point
