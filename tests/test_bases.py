"""The families' abstract bases: a new solver or reformulation fills in the base and runs where the bundled do."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
import pytest

import pyrobocop
from pyrobocop.complementarity import Reformulation
from pyrobocop.nlp import RTI, Fatrop, Ipopt, IpoptResult, IpoptSolver, Solver, SolverChoice, SolveResult
from pyrobocop.nlp.backend import MappedSolver
from pyrobocop.nlp.solver import check_solver

from .toys import DoubleIntegratorLQR


@dataclass(frozen=True)
class TightIpopt(SolverChoice):
    """A solver choice of its own: IPOPT with a tighter tolerance, counting the solvers it builds."""

    name: ClassVar[str] = "tight IPOPT"
    built: list = field(default_factory=list, compare=False)  # not part of the hash: the cache key

    def solver(self, nlp, ipopt_options, verbose=False, inputs=None, **kwargs) -> Solver:
        self.built.append(nlp)
        return IpoptSolver(nlp, {**ipopt_options, "tol": 1e-12}, verbose=verbose, inputs=inputs, **kwargs)


def test_bundled_families_derive_from_their_bases():
    for option in (pyrobocop.PerPair(), pyrobocop.PerElement(), pyrobocop.Penalty(), pyrobocop.Homotopy()):
        assert isinstance(option, Reformulation)
    for choice in (Ipopt(), Fatrop(), RTI()):
        assert isinstance(choice, SolverChoice)
    assert issubclass(IpoptSolver, Solver) and issubclass(MappedSolver, Solver)
    assert IpoptResult is SolveResult


def test_a_base_without_its_methods_cannot_be_instantiated():
    class NoRun(Reformulation):
        def build(self, tr):
            raise AssertionError

    class NoSolver(SolverChoice):
        name = "none"

    for cls in (NoRun, NoSolver):
        with pytest.raises(TypeError, match="abstract"):
            cls()


def test_check_solver_takes_any_solver_choice_and_names_what_it_refuses():
    assert check_solver(None) is None and check_solver(Ipopt()) is None
    fatrop = Fatrop()
    assert check_solver(fatrop) is fatrop
    with pytest.raises(pyrobocop.IncompatibleOptionsError,
                       match=r"solver='ipopt': expected None or pyrobocop.Ipopt\(\) \(IPOPT\), pyrobocop.Fatrop"):
        check_solver("ipopt")


def test_a_new_solver_choice_runs_a_compiled_problem():
    problem = DoubleIntegratorLQR(T=10)
    reference = pyrobocop.solve(problem)
    choice = TightIpopt()
    compiled = pyrobocop.compile(problem, solver=choice)
    sol = compiled.solve()
    assert sol.success and len(choice.built) == 1 and choice.built[0] is compiled.nlp
    # the same optimum as the default IPOPT solve, to the default tolerance; the tight one reaches it more closely
    assert sol.objective == pytest.approx(reference.objective, rel=1e-6)
    np.testing.assert_allclose(sol.u, reference.u, atol=1e-5)
