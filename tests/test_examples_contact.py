"""The contact examples (pushing, pendulum with soft walls, VBP LCS 1-7) on their coarse grids, their model
switches, and the pushing figures."""

from __future__ import annotations

import numpy as np
import pytest

import pyrobocop as P
from pyrobocop.examples.pendulum_softwalls import PendulumSoftWalls
from pyrobocop.examples.pushing import PlanarPushing
from pyrobocop.examples.registry import all_examples, get_example
from pyrobocop.examples.vbp import DATA, VBPExample

CONTACT = ["pushing", "pushing_goal_0_0.5_pi", "pushing_goal_0_0_pi", "pendulum_softwalls",
           "vbp1", "vbp2", "vbp3", "vbp4", "vbp6", "vbp7"]


def solve_coarse(name, **kwargs):
    example = get_example(name)
    problem = example.factory(**example.coarse)
    return problem, P.solve(problem, example.scheme, ipopt_options=dict(example.ipopt_options),
                            **{**dict(example.solve_kwargs), **kwargs})


def test_contact_examples_are_registered():
    names = all_examples()
    assert set(CONTACT) <= set(names)
    assert "vbp5" not in names  # not defined by the original
    for name in CONTACT:
        assert names[name].coarse, name


@pytest.mark.parametrize("name", CONTACT)
def test_contact_example_solves_on_coarse_grid(name):
    problem, sol = solve_coarse(name)
    assert sol.success, f"{name}: {sol.status}"
    assert sol.complementarity_residual <= 1e-6
    assert sol.max_violation <= 1e-6
    assert "complementarity" in sol.report


def test_pushing_reaches_goal_and_respects_friction():
    problem, sol = solve_coarse("pushing_goal_0_0.5_pi")
    np.testing.assert_allclose(sol.x[-1, :3], [0.0, 0.5, np.pi], atol=1e-6)
    fn, ft = sol.u[..., 0], sol.u[..., 1]
    assert np.all(np.abs(ft) <= 0.3 * fn + 1e-6)  # inside the friction cone
    rate = sol.y[..., 2] - sol.y[..., 3]
    slipping = np.abs(rate) > 1e-4
    pushing = fn > 1e-4
    # slipping under a normal force happens only on the edge of the cone, in the direction of f_t
    edge = np.abs(np.abs(ft) - 0.3 * fn) <= 1e-4
    assert np.all(edge[slipping & pushing])
    assert np.all(np.sign(rate[slipping & pushing]) == np.sign(ft[slipping & pushing]))
    report = P.complementarity_report(sol, problem)
    modes = {m for m, _, _ in report.mode_runs()}
    assert modes <= {"sticking", "slipping left", "slipping right", "no force"} and len(modes) >= 2


def test_pushing_lookahead_switch():
    """original=True evaluates the wrench at the one-step look-ahead contact point (quirk ⚑)."""
    x, y, u = np.array([0.0, 0.0, 0.3, 0.2]), np.array([0.0, 0.0, 0.4, 0.1]), np.array([0.5, 0.1])
    plain = PlanarPushing(T=10).twist(x, y, u)
    lookahead = PlanarPushing(T=10, original=True).twist(x, y, u)
    shifted = PlanarPushing(T=10).twist(x + np.array([0, 0, 0, 1.0 * (0.4 - 0.1)]), y, u)  # dt = 1
    np.testing.assert_allclose(lookahead, shifted)
    assert not np.allclose(plain, lookahead)


def wall_acceleration(problem, theta, force_right):
    """ω̇ caused by the right wall's force alone at angle θ (u = 0, ω = 0, gravity removed)."""
    c = np.zeros((4, 1), dtype=object)
    x, xdot, y, u = np.array([theta, 0.0]), np.zeros(2), np.array([0.0, force_right, 0.0, 0.0]), np.zeros(1)
    problem.constraint(c, 0.0, x, xdot, y, u, [])
    gravity = -problem.m * problem.g * problem.l * np.sin(theta) / problem.I
    return float(c[1, 0]) - gravity


def test_pendulum_softwalls_walls_push_back():
    """Tip in the right wall (θ < π): the wall's force must raise θ (move the tip back to −x); the original's
    term lowers it (quirk ⚑, original=True)."""
    theta = np.pi - 0.25
    assert 0.5 * np.sin(theta) > 0.1  # the tip is past the right wall at x = +d
    assert wall_acceleration(PendulumSoftWalls(), theta, 1.0) > 0
    assert wall_acceleration(PendulumSoftWalls(original=True), theta, 1.0) < 0
    problem, sol = solve_coarse("pendulum_softwalls")
    assert np.all(sol.y[..., 2:] >= -1e-8)  # both gaps open or closed, never negative
    assert PendulumSoftWalls(original=True).I == pytest.approx(0.1 * 9.81 * 0.5**2)
    assert PendulumSoftWalls().I == pytest.approx(0.1 * 0.5**2)


def test_pendulum_softwalls_original_driver_runs():
    """The original's driver: explicit Euler with the penalty, weight frozen at 10 (compl 2, compladapt 1)."""
    from pyrobocop.complementarity import from_original

    sol = P.solve(PendulumSoftWalls(T=50, original=True), P.ExplicitEuler(), complementarity=from_original(2, 1),
                  complementarity_tol=1e-3)
    assert sol.success, sol.status


def test_vbp_data_and_missing_example_5():
    with pytest.raises(ValueError, match="example 5 is not defined by the original"):
        VBPExample(5)
    assert sorted(DATA) == [1, 2, 3, 4, 6, 7]
    seven = VBPExample(7)
    assert seven.T == 10_000 and seven.times[-1] == 10.0
    assert VBPExample(3).get_info()[:5] == (2, 4, 2, 0, 2)


def test_vbp2_matches_the_original_objective():
    """VBP-2 at the original's grid (T = 1000): the original reports 0.816085672 (docs/reference/baselines.md)."""
    sol = P.solve(VBPExample(2))
    assert sol.success
    assert sol.objective == pytest.approx(0.816085672, abs=2e-5)


def test_pushing_plots(tmp_path):
    problem, sol = solve_coarse("pushing")
    example = get_example("pushing")
    paths = example.plots(sol, problem, tmp_path, gif=True)
    assert [p.name for p in paths] == ["pushing_path.png", "pushing_contact.png", "pushing.gif"]
    assert all(p.stat().st_size > 1000 for p in paths)


def test_vbp7_full_size_solves_in_under_2_gb():
    """VBP-7 at the original's size (T = 10,000): the original exhausted 24 GB before its first iteration."""
    import json
    import subprocess
    import sys

    code = ("import json, resource, pyrobocop as P\n"
            "from pyrobocop.examples.vbp import VBPExample\n"
            "s = P.solve(VBPExample(7))\n"
            "print(json.dumps({'success': s.success, 'residual': s.complementarity_residual,\n"
            "                  'rss_mb': resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600, check=True)
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result["success"] and result["residual"] <= 1e-6
    assert result["rss_mb"] < 2048
