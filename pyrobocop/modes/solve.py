"""Solving a ``ModeSequence``: its protocol problem (``ModeSequence.problem``), ``solve``, the result per mode."""

from __future__ import annotations

from typing import Any

from .._solve import solve
from ..transcription.schemes import Radau, Scheme
from .results import ModeSequenceSolution, split_by_mode
from .spec import ModeSequence


def solve_mode_sequence(sequence: ModeSequence, scheme: Scheme | None = None, **solve_options: Any
                        ) -> ModeSequenceSolution:
    """Solve ``sequence`` with ``pyrobocop.solve`` and return the result per mode in physical time.

    ``solve_options`` are passed to ``pyrobocop.solve`` (``ipopt_options=...``, ``verbose=...``). A solve that does
    not converge returns its last iterate with ``success=False`` (and a logged warning), as ``solve`` does.
    """
    if not isinstance(sequence, ModeSequence):
        raise TypeError(f"solve_mode_sequence needs a ModeSequence; got {type(sequence).__name__}")
    scheme = Radau(1) if scheme is None else scheme
    problem = sequence.problem(scheme)
    solution = solve(problem, scheme, **solve_options)
    return split_by_mode(solution, sequence.mode_names, n_a=[m.n_a for m in sequence.modes],
                         n_u=[m.n_u for m in sequence.modes])
