"""Every bundled example solved once on its coarse grid per test session, shared by the tests that need it (the
examples' own test, the figure checks, the robot tests). An example whose extra is not installed here
(``Example.requires``) is skipped with the reason naming what to install."""

from __future__ import annotations

import functools
from typing import Any

import pytest

import pyrobocop
from pyrobocop.examples.registry import all_examples

EXAMPLES = all_examples()


def available(name: str) -> Any:
    """The example ``name``; the calling test is skipped, naming the missing extra, when it cannot run here."""
    example = EXAMPLES[name]
    reason = example.unavailable()
    if reason:
        pytest.skip(reason)
    return example


@functools.cache
def solved(name: str) -> tuple[Any, Any]:
    """``(problem, solution)`` of example ``name`` on its coarse grid; the problem is built even when the example
    runs its own solve (``run``), since its figures need it."""
    example = available(name)
    kwargs = dict(example.coarse)
    if example.run is not None:
        return example.factory(**kwargs), example.run(**kwargs)
    problem = example.factory(**kwargs)
    return problem, pyrobocop.solve(problem, example.scheme, ipopt_options=dict(example.ipopt_options),
                                    **dict(example.solve_kwargs))
