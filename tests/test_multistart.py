"""Multi-start: a problem with two known local optima, where the class's guess finds the worse one; the search
finds both, clusters them, returns the better, and gives the same answer in-process, on 2 local workers and on a
Dask LocalCluster."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

import pyrobocop
from pyrobocop.errors import IncompatibleOptionsError


class DoubleWell:
    """x' = u from x(0) = 0 on [0, 1], J = ∫ u² dt + k W(x(1)) with W(x) = (x² - 1)² + a x.

    The optimal control is constant, u = x(1), which implicit Euler integrates exactly, so the discrete problem is
    min_x j(x) = x² + k W(x): two local minima, near x = -1 (better for a > 0) and x = +1; the class's guess goes
    to +1."""

    def __init__(self, k=10.0, a=0.3, T=10):
        self.k, self.a, self.T = k, a, T

    def get_info(self):
        return 1, 0, 1, 0, 0, self.T, np.linspace(0, 1, self.T + 1), 0, 0

    def bounds(self, t):
        return np.r_[-2.0, -np.inf, -5.0], np.r_[2.0, np.inf, 5.0]

    def initialpoint(self, t):
        return np.array([t / self.T]), np.zeros(1), [], np.ones(1)

    def initialcondition(self):
        return np.zeros(1)

    def objective(self, t, x, xdot, y, u, p):
        return u[0] ** 2

    def objective_mayer(self, x0, xf, p):
        x = xf[0]
        return self.k * ((x * x - 1.0) ** 2 + self.a * x)

    def constraint(self, c, t, x, xdot, y, u, p):
        c[0] = xdot[0] - u[0]


def local_minima(k=10.0, a=0.3):
    """The minima of j(x) = x² + k((x² - 1)² + a x): roots of j' = 2x + k(4x(x² - 1) + a) with j'' > 0."""
    def dj(x):
        return 2 * x + k * (4 * x * (x * x - 1) + a)

    roots = [brentq(dj, -2, -0.5), brentq(dj, 0.5, 2)]
    return [(x, x * x + k * ((x * x - 1) ** 2 + a * x)) for x in roots]


def test_multistart_finds_the_better_optimum_the_class_guess_misses():
    (x_left, j_left), (_x_right, j_right) = local_minima()
    guess = pyrobocop.solve(DoubleWell())
    assert guess.success and guess.objective == pytest.approx(j_right, abs=1e-6)
    r = pyrobocop.multistart(DoubleWell(), n=8, seed=0)
    assert len(r.optima) == 2 and sum(o.count for o in r.optima) == 8
    assert r.optima[0].objective == pytest.approx(j_left, abs=1e-6)
    assert r.optima[1].objective == pytest.approx(j_right, abs=1e-6)
    assert r.starts[0].optimum == 1  # the class's guess
    assert r.best.success and r.best.objective == pytest.approx(j_left, abs=1e-6)
    assert r.best.x[-1, 0] == pytest.approx(x_left, abs=1e-5)
    assert "2 distinct local optima" in r.table()


def test_starts_are_reproducible_from_the_seed_and_bad_arguments_are_named():
    a = pyrobocop.multistart(DoubleWell(), n=4, seed=3)
    b = pyrobocop.multistart(DoubleWell(), n=4, seed=3)
    assert [(s.objective, s.iterations) for s in a.starts] == [(s.objective, s.iterations) for s in b.starts]
    with pytest.raises(IncompatibleOptionsError, match="n=0"):
        pyrobocop.multistart(DoubleWell(), n=0)
    with pytest.raises(IncompatibleOptionsError, match="perturbation"):
        pyrobocop.multistart(DoubleWell(), perturbation=-1.0)


def _key(result):
    return ([(s.status, s.objective, s.iterations, s.optimum) for s in result.starts],
            [(o.objective, o.starts) for o in result.optima], result.best.objective)


@pytest.mark.slow
def test_the_same_answer_in_process_on_two_workers_and_on_dask(tmp_path):
    here = pyrobocop.multistart(DoubleWell(), n=8, seed=0)
    local = pyrobocop.multistart(DoubleWell(), n=8, seed=0, workers=2, store=tmp_path / "ms.sqlite")
    assert local.backend == "local" and _key(local) == _key(here)
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  host="127.0.0.1") as cluster:
        remote = pyrobocop.multistart(DoubleWell(), n=8, seed=0, scheduler=cluster.scheduler_address)
    assert remote.backend == "dask" and _key(remote) == _key(here)


def test_the_command_line_keeps_the_best_of_n_starts(tmp_path):
    import json

    from pyrobocop.cli.main import main

    assert main(["solve", "pendulum", "--coarse", "--quiet", "--no-plots", "--starts", "3", "--out",
                 str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    ms = summary["report"]["multistart"]
    assert ms["starts"] == 3 and summary["objective"] == pytest.approx(min(o["objective"] for o in ms["optima"]))
    assert main(["solve", "pendulum", "--starts", "0", "--out", str(tmp_path / "z")]) == 2


def test_a_method_changed_on_the_class_is_searched_again_not_from_the_worker_cache():
    """The compiled problem is cached per worker under a key made from the problem's pickle, which a method replaced
    on the class leaves as it was: the search after the change equals a fresh search of the changed problem (k = 5:
    the minima of x² + 5 W(x)), instead of failing as stale."""
    class Changing(DoubleWell):
        pass

    problem = Changing()
    assert pyrobocop.multistart(problem, n=4, seed=0).best.objective == pytest.approx(local_minima()[0][1], abs=1e-6)

    def softer(self, x0, xf, p):
        x = xf[0]
        return 5.0 * ((x * x - 1.0) ** 2 + self.a * x)

    Changing.objective_mayer = softer
    again = pyrobocop.multistart(problem, n=4, seed=0)
    fresh = pyrobocop.multistart(DoubleWell(k=5.0), n=4, seed=0)
    assert all(s.success for s in again.starts)
    assert [o.objective for o in again.optima] == pytest.approx([o.objective for o in fresh.optima], abs=1e-8)
    assert sorted(o.objective for o in again.optima) == pytest.approx(sorted(j for _, j in local_minima(k=5.0)),
                                                                       abs=1e-6)
