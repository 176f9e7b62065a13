"""The one validation module: numbers that are not bools, vectors as the protocol allows them."""

from __future__ import annotations

import numpy as np
import pytest

import pyrobocop
from pyrobocop._validate import is_finite_real, is_integer, is_real, vector
from pyrobocop.errors import ProblemDefinitionError


@pytest.mark.parametrize(("value", "real", "integer", "finite"), [
    (1, True, True, True), (2.5, True, False, True), (np.float32(2.5), True, False, True),
    (np.int64(3), True, True, True), (float("nan"), True, False, False), (float("inf"), True, False, False),
    (True, False, False, False), (np.bool_(True), False, False, False), ("1", False, False, False),
    (None, False, False, False), (1 + 0j, False, False, False),
])
def test_number_predicates(value, real, integer, finite):
    assert (is_real(value), is_integer(value), is_finite_real(value)) == (real, integer, finite)


def test_vector_flattens_numbers_columns_and_rows_only():
    np.testing.assert_array_equal(vector(2.0, "x"), [2.0])
    np.testing.assert_array_equal(vector(np.ones((3, 1)), "x", 3), np.ones(3))
    np.testing.assert_array_equal(vector([[1, 2]], "x", 2), [1.0, 2.0])
    with pytest.raises(ProblemDefinitionError, match=r"^bounds\(0\) returned lb of shape \(2, 2\); expected a vector$"):
        vector(np.ones((2, 2)), "bounds(0) returned lb")
    with pytest.raises(ProblemDefinitionError, match=r"^guess of length 2; expected 3$"):
        vector([1, 2], "guess", 3)
    with pytest.raises(ProblemDefinitionError, match=r"^guess that is not numeric: 'a'"):
        vector("a", "guess")


@pytest.mark.parametrize("make", [lambda: pyrobocop.Radau(True), lambda: pyrobocop.Penalty(weight=True),
                                  lambda: pyrobocop.PerPair(delta=True)])
def test_a_bool_is_not_taken_for_a_number(make):
    with pytest.raises((ValueError, pyrobocop.IncompatibleOptionsError)):
        make()


def test_numpy_numbers_are_taken_where_numbers_are_expected():
    assert pyrobocop.Radau(np.int64(2)).degree == 2
    assert pyrobocop.Penalty(weight=np.float32(10.0)).weight == 10.0
