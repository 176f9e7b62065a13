"""Transcription schemes: frozen objects carrying their configuration.

``Radau(K)`` is Radau IIA collocation (``Radau(1)`` is implicit Euler), ``Legendre(K)`` is Gauss-Legendre
collocation (``Legendre(1)`` is the implicit midpoint rule), ``ExplicitEuler()`` evaluates the DAE at the
element's start. Coefficients are computed from the polynomials on first use.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .._validate import is_integer
from .coefficients import Coefficients, coefficients_for, gauss_legendre_nodes, radau_iia_nodes

MAX_DEGREE = 5


def _check_degree(name: str, degree: object) -> None:
    if not is_integer(degree) or not 1 <= degree <= MAX_DEGREE:
        raise ValueError(f"{name}(degree) needs an integer degree in 1..{MAX_DEGREE}; got {degree!r}")


@dataclass(frozen=True, repr=False)
class Scheme:
    """Base of all schemes. ``degree`` is the number K of collocation points per element."""

    degree: int = 1

    #: True when the last collocation point is the element's end (states shared with the next element).
    shares_end_state = True
    #: True when the DAE is evaluated at the element's start state (explicit Euler).
    explicit = False

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.degree})" if not self.explicit else f"{type(self).__name__}()"

    @cached_property
    def coefficients(self) -> Coefficients:
        raise NotImplementedError

    @property
    def tau(self) -> np.ndarray:
        return self.coefficients.tau

    @property
    def n_interior_states(self) -> int:
        """State columns stored per element besides the shared end state."""
        return self.degree - 1 if self.shares_end_state else self.degree


@dataclass(frozen=True, repr=False)
class Radau(Scheme):
    """Radau IIA collocation of degree K (order 2K-1 at element ends); K = 1 is implicit Euler."""

    def __post_init__(self) -> None:
        _check_degree("Radau", self.degree)

    @cached_property
    def coefficients(self) -> Coefficients:
        return coefficients_for(radau_iia_nodes(self.degree))


@dataclass(frozen=True, repr=False)
class Legendre(Scheme):
    """Gauss-Legendre collocation of degree K (order 2K at element ends); K = 1 is the midpoint rule."""

    shares_end_state = False

    def __post_init__(self) -> None:
        _check_degree("Legendre", self.degree)

    @cached_property
    def coefficients(self) -> Coefficients:
        return coefficients_for(gauss_legendre_nodes(self.degree))


@dataclass(frozen=True, repr=False)
class ExplicitEuler(Scheme):
    """Explicit Euler: ``F(x_t, (x_{t+1} - x_t)/h, y_t, u_t) = 0`` evaluated at ``times[t]``."""

    explicit = True

    def __post_init__(self) -> None:
        if self.degree != 1:
            raise ValueError(f"ExplicitEuler has one point per element; got degree {self.degree!r}")

    @cached_property
    def coefficients(self) -> Coefficients:
        # The DAE sits at tau = 0; the derivative is the forward difference over the element.
        c = coefficients_for(np.array([1.0]))
        return Coefficients(tau=np.array([0.0]), D=c.D, w=c.w, end=c.end)


def parse_scheme(text: str) -> Scheme:
    """``"radau"``, ``"radau:3"``, ``"legendre:2"``, ``"explicit"`` (case-insensitive) -> the scheme object, as the
    command line's ``--scheme`` writes it; a ``ValueError`` says what is accepted."""
    name, _, degree = text.strip().lower().partition(":")
    builders = {"radau": Radau, "legendre": Legendre}
    expected = f"expected radau[:K], legendre[:K] (K = 1..{MAX_DEGREE} collocation points, default 1) or explicit"
    if name in ("explicit", "explicit-euler", "euler") and not degree:
        return ExplicitEuler()
    if name in builders and (not degree or degree.isdigit()):
        try:
            return builders[name](int(degree) if degree else 1)
        except ValueError:
            pass
    raise ValueError(f"{text!r}: {expected}")

