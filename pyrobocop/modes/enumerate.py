"""Solve every ordered sequence of modes up to a length and rank them by objective.

Each sequence is an independent NLP, so the solves run in worker processes (``concurrent.futures``). Every sequence
comes back: a solve that fails keeps its IPOPT status and is listed after the successful ones, never dropped.
Exceptions raised by user code (a bug, not an infeasible sequence) reach the caller unchanged.
"""

from __future__ import annotations

import itertools
import logging
import os
import pickle
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..nlp.status import Status
from ..transcription.schemes import Scheme
from .results import ModeSequenceSolution
from .sequence import Mode, ModeSequence, solve_mode_sequence

log = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class SequenceResult:
    """The outcome of one sequence: mode names and their positions in the given modes, status, objective,
    durations (s), IPOPT iterations, wall time of the solve (s), and the full solution."""

    sequence: tuple[str, ...]
    indices: tuple[int, ...]
    status: Status
    objective: float
    durations: np.ndarray
    iterations: int
    wall_s: float
    solution: ModeSequenceSolution

    @property
    def success(self) -> bool:
        return self.status.success

    @property
    def total_time(self) -> float:
        return float(self.durations.sum())

    def record(self) -> dict[str, Any]:
        """JSON-serialisable fields (no trajectories)."""
        return {"sequence": list(self.sequence), "success": self.success, "status": self.status.name,
                "objective": self.objective, "durations": self.durations.tolist(), "iterations": self.iterations,
                "wall_s": self.wall_s}


@dataclass(frozen=True, eq=False)
class EnumerationResult:
    """All sequences, ranked: successful ones by objective (ascending), then the failed ones with their status.

    ``wall_s`` is the wall time of the whole enumeration, ``workers`` the number of worker processes used
    (1 = solved in this process).
    """

    results: tuple[SequenceResult, ...]
    wall_s: float
    workers: int

    def __len__(self) -> int:
        return len(self.results)

    def __iter__(self):
        return iter(self.results)

    @property
    def best(self) -> SequenceResult | None:
        """The successful sequence with the lowest objective (None when none succeeded)."""
        return self.results[0] if self.results and self.results[0].success else None

    @property
    def solved(self) -> tuple[SequenceResult, ...]:
        return tuple(r for r in self.results if r.success)

    @property
    def failed(self) -> tuple[SequenceResult, ...]:
        return tuple(r for r in self.results if not r.success)

    def get(self, *names: str) -> SequenceResult:
        """The result of the sequence with these mode names."""
        for r in self.results:
            if r.sequence == tuple(names):
                return r
        raise KeyError(f"sequence {' -> '.join(names)} was not enumerated")

    def records(self) -> list[dict[str, Any]]:
        return [r.record() for r in self.results]

    def table(self, n: int | None = None) -> str:
        """A text table of the ``n`` best sequences (all by default) followed by every failed one."""
        shown = list(self.solved[:n] if n is not None else self.solved) + list(self.failed)
        width = max([len(" -> ".join(r.sequence)) for r in shown] + [8])
        lines = [f"{'rank':>4}  {'sequence':<{width}}  {'objective':>11}  {'durations [s]':<24} {'iter':>5} "
                 f"{'wall s':>7}  status"]
        for rank, r in enumerate(shown, start=1):
            durations = ", ".join(f"{d:.4g}" for d in r.durations)
            label = str(rank) if r.success else "-"
            lines.append(f"{label:>4}  {' -> '.join(r.sequence):<{width}}  {r.objective:>11.6g}  {durations:<24} "
                         f"{r.iterations:>5} {r.wall_s:>7.3f}  {r.status.name}")
        lines.append(f"{len(self.solved)} of {len(self.results)} sequences solved in {self.wall_s:.2f} s "
                     f"with {self.workers} worker process{'es' if self.workers != 1 else ''}")
        return "\n".join(lines)


def mode_sequences(n_modes: int, max_length: int, min_length: int = 1, repeats: bool = True
                   ) -> list[tuple[int, ...]]:
    """Every ordered sequence of mode indices with length in [min_length, max_length], shortest first.

    ``repeats=False`` leaves out sequences with the same mode twice in a row (they equal the shorter sequence
    with the durations added, up to the grid).
    """
    out = []
    for length in range(min_length, max_length + 1):
        for seq in itertools.product(range(n_modes), repeat=length):
            if repeats or all(a != b for a, b in zip(seq, seq[1:], strict=False)):
                out.append(seq)
    return out


# Worker state: the modes and the options of ModeSequence / solve, sent once per worker by the initializer.
_WORKER: dict[str, Any] = {}


def _init_worker(modes: tuple[Mode, ...], sequence_options: dict, scheme: Scheme | None, solve_options: dict
                 ) -> None:
    _WORKER.update(modes=modes, sequence_options=sequence_options, scheme=scheme, solve_options=solve_options)


def _solve_one(indices: tuple[int, ...]) -> SequenceResult:
    modes = _WORKER["modes"]
    sequence = ModeSequence(modes=tuple(modes[i] for i in indices), **_WORKER["sequence_options"])
    start = time.perf_counter()
    msol = solve_mode_sequence(sequence, _WORKER["scheme"], **_WORKER["solve_options"])
    wall = time.perf_counter() - start
    return SequenceResult(sequence=sequence.mode_names, indices=tuple(indices), status=msol.status,
                          objective=float(msol.objective), durations=msol.durations, iterations=msol.iterations,
                          wall_s=wall, solution=msol)


def _rank_key(r: SequenceResult) -> tuple:
    objective = r.objective if np.isfinite(r.objective) else np.inf
    return (0, objective, len(r.indices), r.indices) if r.success else (1, len(r.indices), r.indices)


def enumerate_mode_sequences(modes: Sequence[Mode], max_length: int, *, min_length: int = 1, repeats: bool = True,
                             workers: int | None = None, scheme: Scheme | None = None,
                             ipopt_options: dict | None = None, **sequence_options: Any) -> EnumerationResult:
    """Solve every ordered sequence of ``modes`` of length ``min_length..max_length`` and rank them.

    ``sequence_options`` are the ``ModeSequence`` keywords other than ``modes`` (``initial_state``,
    ``final_state`` or ``final_bounds``, ``elements`` per mode, ``time_weight``, ...); a mode's duration bounds and
    guess come from the ``Mode`` itself wherever it appears. ``workers``: worker processes (default: the machine's
    cores, ``os.cpu_count()``, but no more than there are sequences); ``workers=1`` solves in this process. With
    ``n`` modes there are ``n + n² + … + n^max_length`` sequences (``repeats=False``: no mode twice in a row).
    """
    modes = tuple(modes)
    if not modes:
        raise ValueError("enumerate_mode_sequences needs at least one mode; got an empty list")
    for name, value, least in (("max_length", max_length, 1), ("min_length", min_length, 1)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least:
            raise ValueError(f"{name} must be an integer >= {least}; got {value!r}")
    if min_length > max_length:
        raise ValueError(f"min_length = {min_length} exceeds max_length = {max_length}")
    if "modes" in sequence_options:
        raise TypeError("pass the modes as the first argument, not as modes=...")
    sequences = mode_sequences(len(modes), max_length, min_length, repeats)
    if not sequences:
        raise ValueError(f"no sequence of {len(modes)} mode(s) with length {min_length}..{max_length} "
                         "and repeats=False")
    # Bad input fails here, in the caller's process, before any solve: all modes together (same states), then
    # every sequence.
    ModeSequence(modes=modes, **sequence_options)
    for seq in sequences:
        ModeSequence(modes=tuple(modes[i] for i in seq), **sequence_options)
    if workers is None:
        workers = os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1; got {workers!r}")
    workers = int(min(workers, len(sequences)))
    solve_options = {"ipopt_options": dict(ipopt_options or {})}
    args = (modes, dict(sequence_options), scheme, solve_options)

    start = time.perf_counter()
    results: list[SequenceResult] = []

    def done(r: SequenceResult) -> None:
        results.append(r)
        outcome = f"objective {r.objective:.6g}" if r.success else f"did not solve: {r.status.name}"
        log.info("[%d/%d] %s: %s (%.1f s elapsed)", len(results), len(sequences), " -> ".join(r.sequence), outcome,
                 time.perf_counter() - start)

    if workers == 1:
        _init_worker(*args)
        try:
            for seq in sequences:
                done(_solve_one(seq))
        finally:
            _WORKER.clear()
    else:
        _check_picklable(args)
        with ProcessPoolExecutor(max_workers=workers, initializer=_init_worker, initargs=args) as pool:
            for r in pool.map(_solve_one, sequences):
                done(r)
    wall = time.perf_counter() - start
    return EnumerationResult(results=tuple(sorted(results, key=_rank_key)), wall_s=wall, workers=workers)


def _check_picklable(args: tuple) -> None:
    """Worker processes receive the modes by pickling (unless forked); say which part cannot be sent."""
    modes, sequence_options = args[0], args[1]
    for m in modes:
        try:
            pickle.dumps(m)
        except (pickle.PicklingError, AttributeError, TypeError) as exc:
            if _start_method() == "fork":
                return  # forked workers inherit the initializer's arguments without pickling
            raise ValueError(
                f"mode {m.name!r} cannot be sent to worker processes ({exc}); use module-level functions or "
                "instances of module-level classes for its callables, or workers=1"
            ) from exc
    try:
        pickle.dumps(sequence_options)
    except (pickle.PicklingError, AttributeError, TypeError) as exc:
        if _start_method() != "fork":
            raise ValueError(f"the sequence options cannot be sent to worker processes ({exc}); "
                             "use workers=1") from exc


def _start_method() -> str:
    import multiprocessing

    return multiprocessing.get_start_method(allow_none=False)
