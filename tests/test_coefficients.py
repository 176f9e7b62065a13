"""Collocation nodes, weights and derivative matrices against their defining properties."""

import numpy as np
import pytest

from pyrobocop import ExplicitEuler, Legendre, Radau

DEGREES = range(1, 6)


@pytest.mark.parametrize("K", DEGREES)
def test_radau_quadrature_exact_to_degree_2K_minus_2(K):
    c = Radau(K).coefficients
    assert c.tau[-1] == 1.0
    for q in range(2 * K - 1):
        assert np.dot(c.w, c.tau**q) == pytest.approx(1.0 / (q + 1), abs=1e-14)
    q = 2 * K - 1
    assert abs(np.dot(c.w, c.tau**q) - 1.0 / (q + 1)) > 1e-8  # not exact beyond: the degree is sharp


@pytest.mark.parametrize("K", DEGREES)
def test_legendre_quadrature_exact_to_degree_2K_minus_1(K):
    c = Legendre(K).coefficients
    for q in range(2 * K):
        assert np.dot(c.w, c.tau**q) == pytest.approx(1.0 / (q + 1), abs=1e-14)
    q = 2 * K
    assert abs(np.dot(c.w, c.tau**q) - 1.0 / (q + 1)) > 1e-8


@pytest.mark.parametrize("scheme", [Radau(K) for K in DEGREES] + [Legendre(K) for K in DEGREES])
def test_derivative_matrix_differentiates_polynomials_exactly(scheme):
    c = scheme.coefficients
    K = scheme.degree
    nodes = np.concatenate(([0.0], c.tau))
    for q in range(K + 1):  # the collocation polynomial has degree K
        values = nodes**q
        expected = q * c.tau ** (q - 1) if q else np.zeros(K)
        np.testing.assert_allclose(values @ c.D, expected, atol=1e-12)
        assert np.dot(c.end, values) == pytest.approx(1.0, abs=1e-12)  # l_j(1) interpolates at 1


def test_known_closed_forms():
    np.testing.assert_allclose(Radau(2).coefficients.tau, [1 / 3, 1.0], atol=1e-15)
    np.testing.assert_allclose(Radau(2).coefficients.w, [0.75, 0.25], atol=1e-15)
    np.testing.assert_allclose(Radau(2).coefficients.D, [[-2, 2], [1.5, -4.5], [0.5, 2.5]], atol=1e-13)
    s6 = np.sqrt(6.0)
    # the true middle Radau-3 root is (4 + sqrt 6)/10 = 0.6449490, not the original's typed-in 0.6444949
    np.testing.assert_allclose(Radau(3).coefficients.tau, [(4 - s6) / 10, (4 + s6) / 10, 1.0], atol=1e-15)
    np.testing.assert_allclose(Radau(3).coefficients.w, [(16 - s6) / 36, (16 + s6) / 36, 1 / 9], atol=1e-15)
    np.testing.assert_allclose(Legendre(2).coefficients.tau, [0.5 - np.sqrt(3) / 6, 0.5 + np.sqrt(3) / 6],
                               atol=1e-15)
    np.testing.assert_allclose(Legendre(1).coefficients.end, [-1.0, 2.0], atol=1e-15)
    np.testing.assert_allclose(ExplicitEuler().coefficients.D, [[-1.0], [1.0]])


@pytest.mark.parametrize("bad", [0, 6, 2.5, "3", True])
def test_degree_outside_range_is_refused(bad):
    with pytest.raises(ValueError, match=r"Radau\(degree\) needs an integer degree in 1\.\.5"):
        Radau(bad)
    with pytest.raises(ValueError, match=r"Legendre\(degree\) needs an integer degree in 1\.\.5"):
        Legendre(bad)


def test_schemes_are_frozen_and_hashable():
    assert Radau(3) == Radau(3) and hash(Radau(3)) == hash(Radau(3))
    assert Radau(1) != Legendre(1)
    with pytest.raises(AttributeError):
        Radau(2).degree = 3


def test_original_stored_roots_reproduce_the_original_weights():
    """The original's Radau-3 weights [0.376203, 0.512306, 0.111491] follow from its mistyped root 0.6444949."""
    from pyrobocop.transcription.original import OriginalRadau

    np.testing.assert_allclose(OriginalRadau(3).coefficients.w, [0.376203, 0.512306, 0.111491], atol=1e-6)
    exact = Radau(3).coefficients.w
    assert np.max(np.abs(OriginalRadau(3).coefficients.w - exact)) > 1e-4
