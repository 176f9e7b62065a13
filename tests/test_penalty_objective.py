"""With a complementarity ``Penalty``, ``Solution.objective`` is the problem's own objective and ``penalty`` the
penalty term, in the summary, ``summary.json`` and the saved file too (the solver minimised their sum)."""

from __future__ import annotations

import json

import pytest

import pyrobocop as P

from .mpcc_problems import Scholtes3


def test_penalty_is_reported_apart_from_the_objective(tmp_path):
    """min ½((a − 1)² + (b − 1)²) + w·a·b with w = 1/2 (one element of length 1: the quadrature weight is 1) is
    convex with its minimum at a = b = 1/(1 + w) = 2/3: the objective is (1/3)² = 1/9, the penalty w·4/9 = 2/9.
    The products (4/9) exceed complementarity_tol, so the status says so."""
    sol = P.solve(Scholtes3(), complementarity=P.Penalty(weight=0.5))
    assert sol.y[0, 0] == pytest.approx([2 / 3, 2 / 3], abs=1e-6)
    assert sol.objective == pytest.approx(1 / 9, rel=1e-6)
    assert sol.penalty == pytest.approx(2 / 9, rel=1e-6)
    assert sol.status is P.Status.COMPLEMENTARITY_VIOLATED
    assert "objective 0.111111" in sol.summary() and "penalty 0.222222" in sol.summary()
    meta = sol.metadata()
    assert meta["objective"] == pytest.approx(1 / 9, rel=1e-6) and meta["penalty"] == pytest.approx(2 / 9, rel=1e-6)
    back = P.Solution.load(sol.save(tmp_path / "s"))
    assert back.objective == sol.objective and back.penalty == sol.penalty
    json.dumps(meta)  # JSON-safe


def test_compiled_solves_split_the_objective_too():
    compiled = P.compile(Scholtes3(), complementarity=P.Penalty(weight=0.5))
    lean = compiled.resolve()
    assert lean.objective == pytest.approx(1 / 9, rel=1e-6) and lean.penalty == pytest.approx(2 / 9, rel=1e-6)
    full = lean.to_solution()
    assert full.objective == lean.objective and full.penalty == lean.penalty


def test_without_a_penalty_there_is_none():
    sol = P.solve(Scholtes3(), complementarity=P.Homotopy())
    assert sol.success and sol.objective == pytest.approx(0.5, abs=1e-6) and sol.penalty is None
    assert "penalty" not in sol.summary() and sol.metadata()["penalty"] is None
