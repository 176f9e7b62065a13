"""Solve every ordered sequence of modes up to a length and rank them by objective.

Each sequence is an independent NLP, one task of ``pyrobocop.batch.run_batch`` (local worker processes). Every
sequence comes back: a solve that fails keeps its IPOPT status and is listed after the successful ones, never
dropped. Exceptions raised by user code (a bug, not an infeasible sequence) reach the caller unchanged once the
other sequences are done; warnings from the workers name the sequence they belong to.
"""

from __future__ import annotations

import itertools
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validate import is_integer
from ..batch import CRASHED, ERROR, Outcome, Task, outcome_from_solution, run_batch
from ..nlp.status import Status
from ..transcription.schemes import Scheme
from .results import ModeSequenceSolution
from .solve import solve_mode_sequence
from .spec import Mode, ModeSequence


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
        durations = [", ".join(f"{d:.4g}" for d in r.durations) for r in shown]
        dwidth = max([len(d) for d in durations] + [len("durations [s]")])
        lines = [f"{'rank':>4}  {'sequence':<{width}}  {'objective':>11}  {'durations [s]':<{dwidth}}  {'iter':>5}  "
                 f"{'wall s':>7}  status"]
        for rank, (r, d) in enumerate(zip(shown, durations, strict=True), start=1):
            label = str(rank) if r.success else "-"
            lines.append(f"{label:>4}  {' -> '.join(r.sequence):<{width}}  {r.objective:>11.6g}  {d:<{dwidth}}  "
                         f"{r.iterations:>5}  {r.wall_s:>7.3f}  {r.status.name}")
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


def solve_sequence(modes: tuple[Mode, ...], indices: tuple[int, ...], sequence_options: dict, scheme: Scheme | None,
                   ipopt_options: dict) -> Outcome:
    """One task of the enumeration: solve the sequence ``modes[i] for i in indices``."""
    sequence = ModeSequence(modes=tuple(modes[i] for i in indices), **sequence_options)
    start = time.perf_counter()
    msol = solve_mode_sequence(sequence, scheme, ipopt_options=ipopt_options)
    wall = time.perf_counter() - start
    result = SequenceResult(sequence=sequence.mode_names, indices=tuple(indices), status=msol.status,
                            objective=float(msol.objective), durations=msol.durations, iterations=msol.iterations,
                            wall_s=wall, solution=msol)
    return outcome_from_solution(msol.solution, values={"durations": msol.durations.tolist()}, payload=result)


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
        if not is_integer(value) or value < least:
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
    if not is_integer(workers) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1; got {workers!r}")
    workers = int(min(workers, len(sequences)))
    tasks = [Task.call(solve_sequence, {"modes": modes, "indices": tuple(seq),
                                        "sequence_options": dict(sequence_options), "scheme": scheme,
                                        "ipopt_options": dict(ipopt_options or {})},
                       label=f"sequence {' -> '.join(modes[i].name for i in seq)}") for seq in sequences]
    batch = run_batch(tasks, workers=0 if workers == 1 else workers, progress=False)
    for record in batch.records:
        if record.status == ERROR and isinstance(record.payload, BaseException):
            raise record.payload  # a bug in user code, not an infeasible sequence
        if record.status in (ERROR, CRASHED):
            raise RuntimeError(f"{record.label}: {record.status}: {record.error}")
    results = [record.payload for record in batch.records]
    return EnumerationResult(results=tuple(sorted(results, key=_rank_key)), wall_s=batch.wall_s, workers=workers)
