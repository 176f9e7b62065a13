"""The complementarity report: active sides, residual, per-element table, violations and its JSON digest."""

from __future__ import annotations

import json

import numpy as np
import pytest

import pyrobocop as P

from .mpcc_problems import Scholtes3, TwoPairs


def test_report_sides_residual_and_json():
    problem = TwoPairs(T=3)
    sol = P.solve(problem, P.Radau(2))
    report = P.complementarity_report(sol, problem)
    assert report.residual == pytest.approx(sol.complementarity_residual)
    assert report.product.shape == (3, 2, 2)
    # a = 2 > 0, b = 0: the second side of pair 0 is active; c = 0: the first side of pair 1
    assert np.all(report.active[..., 0] == "second") and np.all(report.active[..., 1] == "first")
    assert report.sides == (("y0 = lb", "y1 = lb"), ("y2 = lb", "y3 = lb"))
    assert report.per_element().shape == (3, 2)
    assert report.violations() == []
    text = report.summary()
    assert "pair 0 (y0 ⊥ y1)" in text and "y1 = lb at 6" in text and "y2 = lb at 6" in text
    assert len(report.table().splitlines()) == 1 + 3
    digest = sol.report["complementarity"]
    assert digest["text"] == text and digest["pairs"][0]["active"]["second"] == 6
    json.dumps(sol.metadata())


def test_report_names_violations():
    sol = P.solve(Scholtes3(T=2), complementarity=P.PerPair(delta=1e-2))
    report = P.complementarity_report(sol, Scholtes3(T=2))
    assert report.violations()[0].startswith("pair 0 (y0 ⊥ y1) @ element ")
    assert "product(s) above 1e-06" in report.summary()


def test_report_without_pairs_is_empty():
    from pyrobocop.examples.pendulum import PendulumSwingUp

    sol = P.solve(PendulumSwingUp(T=5))
    assert P.complementarity_report(sol, PendulumSwingUp(T=5)).summary() == ""
    assert "complementarity" not in sol.report
