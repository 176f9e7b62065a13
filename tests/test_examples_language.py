"""The four peer-gallery examples written with the optional methods reproduce the peers' published optima."""

from __future__ import annotations

import numpy as np
import pytest

import pyrobocop
from pyrobocop.examples.brachistochrone import Brachistochrone
from pyrobocop.examples.cartpole_dymos import DymosCartPole
from pyrobocop.examples.goddard import GoddardRocket
from pyrobocop.examples.switching import analytic_optimum, run

TOL = {"tol": 1e-8}


def test_brachistochrone_final_time():
    sol = pyrobocop.solve(Brachistochrone(20), pyrobocop.Radau(3), ipopt_options=TOL).raise_for_status()
    assert sol.p[0] == pytest.approx(1.8016, abs=5e-5)  # dymos's published t_f
    assert sol.final_time == pytest.approx(sol.p[0], rel=1e-12)  # physical time in seconds
    np.testing.assert_allclose(sol.x[-1, :2], [10.0, 5.0], atol=1e-8)


def test_goddard_final_altitude():
    sol = pyrobocop.solve(GoddardRocket(100), pyrobocop.Radau(3), ipopt_options=TOL).raise_for_status()
    assert -sol.objective == pytest.approx(1.0128, abs=1e-4)  # COPS's published h(t_f)
    assert sol.x[-1, 2] == pytest.approx(0.6, abs=1e-9)  # all fuel burnt (boundary condition)


def test_dymos_cartpole_energy():
    # from the class's guess (dymos's start): dymos's optimum; the default start (the state held at x(t0), less
    # infeasible) finds a lower local optimum of the same discretisation
    sol = pyrobocop.solve(DymosCartPole(40), pyrobocop.Radau(3), ipopt_options=TOL,
                          initial_point=pyrobocop.InitialPoint(states="user")).raise_for_status()
    assert sol.objective == pytest.approx(58.83, abs=0.01)  # dymos, Radau 40 segments x 3 nodes
    default = pyrobocop.solve(DymosCartPole(40), pyrobocop.Radau(3), ipopt_options=TOL).raise_for_status()
    assert default.objective < sol.objective and default.max_violation < 1e-8
    assert sol.u[-1, -1, 0] == pytest.approx(0.0, abs=1e-8)  # f(t_f) = 0, the point constraint
    assert sol.collocation_times[-1, -1] == pytest.approx(2.0)


def test_switching_ocp_analytic_optimum():
    ts, J = analytic_optimum()
    sol = run(10)
    sol.raise_for_status()
    assert sol.objective == pytest.approx(J, rel=1e-7)
    assert sol.p[0] == pytest.approx(ts, rel=1e-6)
    assert sol.p.sum() == pytest.approx(2.0, abs=1e-9)  # the fixed total horizon
    assert sol.physical_times[-1] == pytest.approx(2.0, abs=1e-9)
    i_switch = int(np.argmin(np.abs(sol.physical_times - ts)))
    assert sol.x[i_switch, 0] == pytest.approx(0.0, abs=1e-9)  # the guard
