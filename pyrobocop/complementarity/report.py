"""Per-pair complementarity report: product per pair and point, which side of each pair is active, and (when the
problem class names them) the contact modes along the trajectory.

A problem class may define two optional pyrobocop extras (not part of the PyRoboCOP protocol):
``complementarity_names() -> list[str]`` (one name per pair) and ``complementarity_modes(y, u) -> (T, K) strings``
(y (T, K, n_a), u (T, K, n_u): e.g. "sticking", "slipping left" for pushing).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..protocol.adapter import has_method, read_problem
from ..protocol.spec import ProblemSpec
from .base import _gap_data

log = logging.getLogger(__name__)

#: A gap at or below this counts as zero (that side of the pair is active).
GAP_TOL = 1e-3
#: Text lines listed per section of ``summary``.
MAX_LINES = 12


@dataclass(frozen=True, eq=False)
class ComplementarityReport:
    """Gaps, products and active sides of every pair at every collocation point.

    ``gap1``, ``gap2``, ``product`` (T, K, n_cc); ``active`` (T, K, n_cc) strings: ``"first"`` (gap1 <= gap_tol,
    the first variable sits at its bound), ``"second"``, ``"both"`` (biactive) or ``"neither"`` (complementarity
    violated: both gaps above gap_tol). ``modes`` (T, K) strings from the problem's ``complementarity_modes`` or
    None. ``names`` are the pair labels, ``sides`` the names of the two sides of each pair (e.g. ``("y1 = lb",
    "y2 = lb")``), ``tol`` the product tolerance used by ``violations``.
    """

    names: tuple[str, ...]
    sides: tuple[tuple[str, str], ...]
    collocation_times: np.ndarray
    gap1: np.ndarray
    gap2: np.ndarray
    product: np.ndarray
    active: np.ndarray
    modes: np.ndarray | None
    gap_tol: float
    tol: float

    @property
    def n_pairs(self) -> int:
        return len(self.names)

    @property
    def residual(self) -> float:
        """Largest product over pairs and points (``Solution.complementarity_residual``)."""
        return float(max(self.product.max(), 0.0)) if self.product.size else 0.0

    def per_element(self) -> np.ndarray:
        """Largest product of each pair in each element, (T, n_cc)."""
        return self.product.max(axis=1) if self.product.size else np.zeros((self.product.shape[0], 0))

    def violations(self) -> list[str]:
        """``pair i (yA ⊥ yB) @ element t, point k: product p`` for every product above ``tol``, worst first."""
        flat = self.product.reshape(-1)
        order = np.argsort(-flat)
        T, K, n = self.product.shape
        out = []
        for i in order:
            if flat[i] <= self.tol:
                break
            t, k, p = np.unravel_index(int(i), (T, K, n))
            out.append(f"{self.names[p]} @ element {t}, point {k + 1}: product {flat[i]:.3g}")
        return out

    def mode_runs(self) -> list[tuple[str, int, int]]:
        """Contact modes as runs ``(mode, first element, last element)``; an element whose points disagree is
        ``"a/b"``. Empty without ``modes``."""
        if self.modes is None or not self.modes.size:
            return []
        per = ["/".join(dict.fromkeys(str(m) for m in row)) for row in self.modes]
        runs: list[tuple[str, int, int]] = []
        for t, mode in enumerate(per):
            if runs and runs[-1][0] == mode:
                runs[-1] = (mode, runs[-1][1], t)
            else:
                runs.append((mode, t, t))
        return runs

    def summary(self, max_lines: int = MAX_LINES) -> str:
        """A few lines for people: residual, per pair the worst product and the active sides, the modes."""
        if not self.n_pairs:
            return ""
        T, K, _ = self.product.shape
        lines = [f"complementarity: {self.n_pairs} pair(s) x {T * K} point(s), residual {self.residual:.3g} "
                 f"(gap <= {self.gap_tol:g} counts as active)"]
        for p, name in enumerate(self.names):
            prod = self.product[..., p]
            t, k = np.unravel_index(int(np.argmax(prod)), prod.shape)
            sides = self.active[..., p].reshape(-1)
            label = {"first": self.sides[p][0], "second": self.sides[p][1], "both": "both",
                     "neither": "NEITHER"}
            counts = ", ".join(f"{label[s]} at {int(np.sum(sides == s))}" for s in ("first", "second", "both",
                                                                                      "neither") if np.any(sides == s))
            lines.append(f"  {name}: max product {prod[t, k]:.3g} @ element {t}, point {k + 1}; active: {counts}")
        bad = self.violations()
        if bad:
            lines.append(f"  {len(bad)} product(s) above {self.tol:g}:")
            lines += [f"    {v}" for v in bad[:max_lines]]
        runs = self.mode_runs()
        if runs:
            lines.append(f"  modes ({len(runs)} run(s) over {T} elements):")
            shown = [f"    elements {a}-{b}: {m}" if a != b else f"    element {a}: {m}" for m, a, b in runs]
            lines += shown[:max_lines] + ([f"    ... {len(runs) - max_lines} more"] if len(runs) > max_lines else [])
        return "\n".join(lines)

    def table(self) -> str:
        """One line per element: the largest product of each pair and its active side (at that point)."""
        T, K, n = self.product.shape
        lines = ["element  " + "  ".join(f"{name:>28s}" for name in self.names) + ("  mode" if self.modes is not None
                                                                                   else "")]
        for t in range(T):
            cells = []
            for p in range(n):
                k = int(np.argmax(self.product[t, :, p]))
                side = {"first": self.sides[p][0], "second": self.sides[p][1]}.get(self.active[t, k, p],
                                                                                    self.active[t, k, p])
                cells.append(f"{self.product[t, k, p]:>12.3g} {side:>15s}")
            mode = f"  {'/'.join(dict.fromkeys(self.modes[t]))}" if self.modes is not None else ""
            lines.append(f"{t:7d}  " + "  ".join(cells) + mode)
        return "\n".join(lines)

    def to_dict(self, max_items: int = 50) -> dict:
        """JSON-serialisable digest (what ``Solution.report["complementarity"]`` holds)."""
        return {
            "residual": self.residual, "tol": self.tol, "gap_tol": self.gap_tol,
            "pairs": [
                {"name": name, "max_product": float(self.product[..., p].max(initial=0.0)),
                 "sides": list(self.sides[p]),
                 "active": {s: int(np.sum(self.active[..., p] == s)) for s in ("first", "second", "both", "neither")}}
                for p, name in enumerate(self.names)
            ],
            "violations": self.violations()[:max_items],
            "modes": [[m, a, b] for m, a, b in self.mode_runs()[:max_items]],
            "text": self.summary(),
        }


def build_report(spec: ProblemSpec, y: np.ndarray, u: np.ndarray, collocation_times: np.ndarray | None = None,
                 gap_tol: float = GAP_TOL, tol: float = 1e-6) -> ComplementarityReport:
    """The report of trajectories ``y`` (T, K, n_a) and ``u`` (T, K, n_u) of ``spec``'s problem.

    Extra columns of y beyond ``spec.n_a`` (variables a wrapper appended) are ignored with their pairs.
    """
    T, K = y.shape[:2]
    y = y[..., : spec.n_a]
    names = tuple(_names(spec))
    if not names:
        empty = np.zeros((T, K, 0))
        return ComplementarityReport(names, (), _times(spec, collocation_times, T, K), empty, empty, empty,
                                     empty.astype(str), None, gap_tol, tol)
    Y = y.reshape(T * K, spec.n_a).T
    gaps = []
    for var, bnd in ((spec.pairs.var1, spec.pairs.bnd1), (spec.pairs.var2, spec.pairs.bnd2)):
        sign, bound = _gap_data(spec, var, bnd, K)
        gaps.append((sign * (Y[var] - bound)).T.reshape(T, K, -1))
    g1, g2 = gaps
    z1, z2 = g1 <= gap_tol, g2 <= gap_tol
    active = np.where(z1 & z2, "both", np.where(z1, "first", np.where(z2, "second", "neither")))
    pairs = spec.pairs
    sides = tuple((f"{pairs.name(pairs.var1[i])} = {'ub' if pairs.bnd1[i] else 'lb'}",
                   f"{pairs.name(pairs.var2[i])} = {'ub' if pairs.bnd2[i] else 'lb'}") for i in range(len(pairs)))
    return ComplementarityReport(names, sides, _times(spec, collocation_times, T, K), g1, g2, g1 * g2, active,
                                 _modes(spec, y, u, T, K), gap_tol, tol)


def complementarity_report(solution: Any, problem: Any, gap_tol: float = GAP_TOL,
                           tol: float = 1e-6) -> ComplementarityReport:
    """The per-pair report of ``solution`` (a ``Solution``) for ``problem`` (the problem object it solved).

    ``report.summary()`` is a few lines of text (empty without pairs), ``report.table()`` one line per element,
    ``report.product`` / ``report.active`` the arrays.
    """
    spec = problem if isinstance(problem, ProblemSpec) else read_problem(problem)
    return build_report(spec, solution.y, solution.u, solution.collocation_times, gap_tol=gap_tol, tol=tol)


def _names(spec: ProblemSpec) -> list[str]:
    if spec.pairs is None:
        return []
    labels = [spec.pairs.label(i) for i in range(len(spec.pairs))]
    if has_method(spec.user, "complementarity_names"):
        try:
            extra = [str(n) for n in spec.user.complementarity_names()]
        except Exception as exc:  # noqa: BLE001 - an optional pretty-printing hook must not break a report
            log.warning("%s.complementarity_names() failed (%s); using the pair indices", spec.name, exc)
            extra = []
        labels = [f"{lab}: {extra[i]}" if i < len(extra) else lab for i, lab in enumerate(labels)]
    return labels


def _modes(spec: ProblemSpec, y: np.ndarray, u: np.ndarray, T: int, K: int) -> np.ndarray | None:
    if not has_method(spec.user, "complementarity_modes"):
        return None
    try:
        modes = np.asarray(spec.user.complementarity_modes(y, u), dtype=str)
    except Exception as exc:  # noqa: BLE001 - an optional pretty-printing hook must not break a report
        log.warning("%s.complementarity_modes() failed (%s); no modes in the report", spec.name, exc)
        return None
    if modes.shape != (T, K):
        log.warning("%s.complementarity_modes() returned shape %s; expected (T, K) = %s", spec.name, modes.shape,
                    (T, K))
        return None
    return modes


def _times(spec: ProblemSpec, collocation_times: np.ndarray | None, T: int, K: int) -> np.ndarray:
    if collocation_times is not None:
        return np.asarray(collocation_times, dtype=float)
    return np.repeat(np.asarray(spec.times[:-1], dtype=float)[:, None], K, axis=1)
