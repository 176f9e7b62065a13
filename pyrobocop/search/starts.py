"""The starting points of a multi-start search, reproducible from a seed.

Start 0 is the problem's own start (the class's guess as ``solve`` chooses it). Start i >= 1 draws from
``numpy.random.default_rng((seed, i))``, so each start depends only on the seed and its index (not on which worker
or in which order it runs):

* odd i, *perturbed*: the guess rows plus ``perturbation`` times a normal draw times each variable's scale (its
  bound range where both bounds are finite, else ``max(1, |guess|)``);
* even i, *uniform*: a uniform draw inside the bounds for variables whose bounds are finite, perturbed otherwise.

Every draw is clipped into the bounds. The guess rows are the user's (T+1, n_w), one value per element as
``initialpoint`` gives them; for a collision-wrapped problem the collision variables are computed from each drawn
state (``CollisionAvoidance.extend_guess``), as for the class's guess.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from ..collision import wrap as collision_pass

Kind = Literal["guess", "perturbed", "uniform"]


def kind_of(index: int) -> Kind:
    return "guess" if index == 0 else ("perturbed" if index % 2 else "uniform")


def start_rows(spec, rows: np.ndarray, index: int, perturbation: float, seed: int) -> np.ndarray:
    """Start ``index``'s guess rows (user's problem ``spec``, base rows ``rows`` (T+1, n_w))."""
    if index == 0:
        return rows.copy()
    rng = np.random.default_rng((int(seed), int(index)))
    lb, ub = spec.lb, spec.ub
    finite = np.isfinite(lb) & np.isfinite(ub)
    low, width = np.where(finite, lb, 0.0), np.where(finite, ub, 0.0) - np.where(finite, lb, 0.0)
    scale = np.where(finite, width, np.maximum(1.0, np.abs(rows)))
    out = rows + perturbation * scale * rng.standard_normal(rows.shape)
    if kind_of(index) == "uniform":
        out = np.where(finite, low + rng.uniform(size=rows.shape) * width, out)
    return np.clip(out, lb, ub)


def start_z(compiled, index: int, perturbation: float, seed: int) -> np.ndarray:
    """The decision vector of start ``index`` for a ``CompiledProblem``."""
    wrapped = compiled.built.problem
    is_wrapped = isinstance(wrapped, collision_pass.CollisionAvoidance)
    base = wrapped.user_rows(compiled.start.guess) if is_wrapped else compiled.start.guess
    user_spec = wrapped.spec if is_wrapped else compiled.spec
    rows = start_rows(user_spec, base, index, perturbation, seed)
    if is_wrapped:
        rows = wrapped.extend_guess(rows)
    return compiled.nlp.transcription.layout.guess(rows)
