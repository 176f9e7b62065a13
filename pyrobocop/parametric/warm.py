"""Warm starts for a compiled problem: a previous solution's primal-dual point, as is or shifted in time.

Shifting by m elements (receding horizon) moves every element's variables, bound multipliers and row multipliers m
elements earlier; the last m elements repeat the old last one. The index maps are computed once per NLP and m, so a
shift costs one fancy-indexing pass over z, lam_z and lam_g.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import IncompatibleOptionsError
from ..nlp.problem import NLP


@dataclass(frozen=True, eq=False)
class WarmStart:
    """A starting point in the layout of one NLP: decision vector ``z``, bound multipliers ``lam_z`` and row
    multipliers ``lam_g`` (a ``Solution`` carries the same three arrays)."""

    z: np.ndarray
    lam_z: np.ndarray
    lam_g: np.ndarray


def fit_sizes(nlp: NLP) -> dict[str, int]:
    """The lengths a starting point for ``nlp`` has (``check_fits``)."""
    n_z, n_g = int(nlp.z.shape[0]), int(nlp.g.shape[0])
    return {"z": n_z, "lam_z": n_z, "lam_g": n_g}


def check_fits(sizes: dict[str, int], guess: object) -> None:
    """``guess`` (a Solution, LeanSolution or WarmStart) has the lengths ``sizes`` (``fit_sizes``), or an
    ``IncompatibleOptionsError`` says which."""
    for name, size in sizes.items():
        value = getattr(guess, name, None)
        if value is None or (value.size if isinstance(value, np.ndarray) else np.size(value)) != size:
            got = "missing" if value is None else f"of length {np.size(value)}"
            raise IncompatibleOptionsError(
                f"initial_guess.{name} is {got}; this compiled problem expects {size} entries (a solution of another "
                "problem, scheme or complementarity reformulation?)")


def shift_maps(nlp: NLP, elements: int) -> tuple[np.ndarray, np.ndarray]:
    """Source indices ``(z_src, g_src)``: entry i of the shifted z (lam_z) is entry ``z_src[i]`` of the old one,
    row i of the shifted lam_g is row ``g_src[i]`` of the old one."""
    tr = nlp.transcription
    layout, spec = tr.layout, tr.spec
    T, n_d, n_e = spec.T, spec.n_d, layout.n_e
    src_elem = np.minimum(np.arange(T) + elements, T - 1)
    b_end = layout.parts["B"]
    start_state = n_d + (elements - 1) * n_e + np.arange(b_end.start, b_end.stop) if elements else np.arange(n_d)
    blocks = (n_d + src_elem[:, None] * n_e + np.arange(n_e)[None, :]).reshape(-1)
    params = np.arange(layout.n - spec.n_p, layout.n)
    z_src = np.concatenate([start_state, blocks, params]).astype(np.int64)
    g_src, offset = [], 0
    for block in nlp.blocks:
        where = {(int(e), int(p), int(i)): offset + r
                 for r, (e, p, i) in enumerate(zip(block.element, block.point, block.index, strict=True))}
        later = np.minimum(block.element + elements, T - 1)
        g_src.extend(where.get((int(e), int(p), int(i)), offset + r)
                     for r, (e, p, i) in enumerate(zip(later, block.point, block.index, strict=True)))
        offset += len(block)
    return z_src, np.asarray(g_src, dtype=np.int64)


def shifted(maps: tuple[np.ndarray, np.ndarray], guess: object) -> WarmStart:
    """``guess`` (Solution, LeanSolution or WarmStart) moved by the elements ``maps`` were made for."""
    z_src, g_src = maps
    return WarmStart(z=np.asarray(guess.z)[z_src], lam_z=np.asarray(guess.lam_z)[z_src],
                     lam_g=np.asarray(guess.lam_g)[g_src])
