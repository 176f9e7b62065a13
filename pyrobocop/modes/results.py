"""Results of a mode-sequence solve, per mode and in physical time.

``split_by_mode`` works on any ``Solution`` of a problem written with the protocol's recipe (normalised time on
[0, M], mode m on [m, m+1], its duration the parameter p[m]), whether built by ``ModeSequence`` or written by hand.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..nlp.status import Status
from ..results.solution import Solution


@dataclass(frozen=True, eq=False)
class ModeTrajectory:
    """One mode of a solved sequence, in physical time (seconds from the start of the sequence).

    ``times`` (N+1,) are the mode's element boundaries, ``x`` (N+1, n_d) the states there (``x[0]`` at the switch
    into the mode, ``x[-1]`` at the switch out of it); ``collocation_times`` (N, K), ``x_points``, ``xdot``
    (physical rates), ``y`` and ``u`` (N, K, n) at the collocation points, restricted to the mode's own algebraic
    variables and controls. ``elements`` are the element indices of the underlying ``Solution``.
    """

    name: str
    position: int
    start: float
    duration: float
    elements: range
    times: np.ndarray
    x: np.ndarray
    collocation_times: np.ndarray
    x_points: np.ndarray
    xdot: np.ndarray
    y: np.ndarray
    u: np.ndarray

    @property
    def end(self) -> float:
        return self.start + self.duration


@dataclass(frozen=True, eq=False)
class ModeSequenceSolution:
    """A solved mode sequence: ``durations`` (M,) in seconds, ``switch_times`` (M+1,) from 0 to the total time,
    ``modes`` one ``ModeTrajectory`` per position, and ``times`` (T+1,) / ``x`` (T+1, n_d) over the whole sequence in
    physical time. ``solution`` is the underlying ``Solution`` in normalised time (τ ∈ [0, M]).
    """

    solution: Solution
    mode_names: tuple[str, ...]
    durations: np.ndarray
    switch_times: np.ndarray
    modes: tuple[ModeTrajectory, ...]
    times: np.ndarray
    x: np.ndarray

    @property
    def success(self) -> bool:
        return self.solution.success

    @property
    def status(self) -> Status:
        return self.solution.status

    @property
    def objective(self) -> float:
        return self.solution.objective

    @property
    def iterations(self) -> int:
        return self.solution.iterations

    @property
    def total_time(self) -> float:
        return float(self.durations.sum())

    def raise_for_status(self) -> ModeSequenceSolution:
        """Raise ``SolveFailed`` unless the solve succeeded; return self otherwise."""
        self.solution.raise_for_status()
        return self

    def summary(self) -> str:
        """The underlying solve's summary followed by one line per mode."""
        lines = [self.solution.summary(), f"  mode sequence: {' -> '.join(self.mode_names)}, "
                                          f"total time {self.total_time:.6g} s"]
        for m in self.modes:
            lines.append(f"    mode {m.position + 1} {m.name!r}: {m.duration:.6g} s  [{m.start:.6g}, {m.end:.6g}] s, "
                         f"{len(m.elements)} elements")
        return "\n".join(lines)


def physical_time(tau: np.ndarray, durations: np.ndarray) -> np.ndarray:
    """Physical time of the normalised times ``tau`` on [0, M] (mode m on [m, m+1]) for the mode ``durations``."""
    tau = np.asarray(tau, dtype=float)
    durations = np.asarray(durations, dtype=float).reshape(-1)
    M = durations.size
    switch = np.concatenate([[0.0], np.cumsum(durations)])
    m = np.clip(np.floor(tau - 1e-12), 0, M - 1).astype(int)
    return switch[m] + durations[m] * (tau - m)


def split_by_mode(solution: Solution, mode_names: Sequence[str] | None = None,
                  n_a: Sequence[int] | None = None, n_u: Sequence[int] | None = None) -> ModeSequenceSolution:
    """Cut ``solution`` (normalised time on [0, M], durations in ``p[:M]``) into its modes, in physical time.

    M is read from the grid (``times[-1]``, an integer). ``n_a`` / ``n_u`` restrict each mode's ``y`` / ``u`` to its
    own variables (default: all columns).
    """
    tau = np.asarray(solution.times, dtype=float)
    M = int(round(tau[-1]))
    if M < 1 or abs(tau[-1] - M) > 1e-9 or abs(tau[0]) > 1e-12:
        raise ValueError(f"a mode-sequence solution spans [0, M] with an integer M; this one spans "
                         f"[{tau[0]}, {tau[-1]}]")
    if solution.p.size < M:
        raise ValueError(f"the solution has {solution.p.size} parameters; a sequence of {M} modes needs its "
                         f"durations in p[:{M}]")
    names = tuple(mode_names) if mode_names is not None else tuple(f"mode {m + 1}" for m in range(M))
    if len(names) != M:
        raise ValueError(f"{len(names)} mode names for a solution of {M} modes")
    durations = np.asarray(solution.p[:M], dtype=float).copy()
    switch = np.concatenate([[0.0], np.cumsum(durations)])
    mid = 0.5 * (tau[:-1] + tau[1:])
    element_mode = np.floor(mid).astype(int)
    if np.any(tau[:-1] < element_mode - 1e-9) or np.any(tau[1:] > element_mode + 1 + 1e-9):
        raise ValueError("an element straddles a mode switch: mode switches must fall on element boundaries")

    modes = []
    for m in range(M):
        idx = np.flatnonzero(element_mode == m)
        if idx.size == 0:
            raise ValueError(f"mode {names[m]!r} has no elements")
        e0, e1 = int(idx[0]), int(idx[-1]) + 1
        na = solution.y.shape[2] if n_a is None else int(n_a[m])
        nu = solution.u.shape[2] if n_u is None else int(n_u[m])
        colloc = switch[m] + durations[m] * (solution.collocation_times[e0:e1] - m)
        modes.append(ModeTrajectory(
            name=names[m], position=m, start=float(switch[m]), duration=float(durations[m]), elements=range(e0, e1),
            times=switch[m] + durations[m] * (tau[e0: e1 + 1] - m), x=solution.x[e0: e1 + 1].copy(),
            collocation_times=colloc, x_points=solution.x_points[e0:e1].copy(),
            xdot=solution.xdot[e0:e1] / durations[m], y=solution.y[e0:e1, :, :na].copy(),
            u=solution.u[e0:e1, :, :nu].copy(),
        ))
    times = physical_time(tau, durations)
    times[-1] = switch[-1]
    return ModeSequenceSolution(solution=solution, mode_names=names, durations=durations, switch_times=switch,
                                modes=tuple(modes), times=times, x=solution.x.copy())
