"""Belt drive unit (docs/examples/bdu.md):
both subtasks on their coarse grids, the belt and pulley physics, the targets,
the model's definition (sizes, guess, scenarios) and the figures."""

from __future__ import annotations

import numpy as np
import pytest

import pyrobocop as P
from pyrobocop.examples.bdu import BDUHook, BDUStretch, G
from pyrobocop.examples.registry import all_examples, get_example

#: A belt or pulley force counts as "on" above this [N] (the forces at the solution are 0.4-3.2 N).
FORCE_TOL = 1e-3
#: Slack below which the belt counts as taut [m].
SLACK_TOL = 1e-5


def solve(name, **kwargs):
    example = get_example(name)
    problem = example.factory(**{**dict(example.coarse), **kwargs})
    sol = P.solve(problem, example.scheme, ipopt_options=dict(example.ipopt_options), **dict(example.solve_kwargs))
    return problem, sol


@pytest.fixture(scope="module")
def hook():
    return solve("bdu_hook")


@pytest.fixture(scope="module")
def stretch():
    return solve("bdu_stretch")


def test_registered_with_coarse_grids_and_labels():
    examples = all_examples()
    for name, T in (("bdu_hook", 40), ("bdu_stretch", 20)):
        example = examples[name]
        assert dict(example.coarse) == {"T": T}
        assert example.plots is not None
        problem = example.factory(**example.coarse)
        n_d, n_a, n_u = problem.get_info()[:3]
        names = problem.get_variable_names()
        assert (len(names["x"]), len(names["y"]), len(names["u"])) == (n_d, n_a, n_u)


def test_sizes_and_grids_keep_the_horizon():
    for cls, sizes, T, dt in ((BDUHook, (12, 5, 3, 0, 2), 200, 0.03), (BDUStretch, (18, 3, 6, 0, 1), 50, 0.02)):
        info = cls().get_info()
        assert info[:5] == sizes and info[5] == T
        np.testing.assert_allclose(np.diff(info[6]), dt)
        coarse = cls(T=20).get_info()[6]
        assert len(coarse) == 21 and coarse[-1] == pytest.approx(info[6][-1])


def test_scenarios():
    assert BDUHook(scenario=4).L0 == BDUHook(scenario="4").L0 == 0.2418
    assert BDUHook().initialcondition()[2] == 0.4825 and BDUHook(scenario="4").initialcondition()[2] == 0.5825
    assert BDUStretch(scenario=4).L0 == pytest.approx(0.2418 - 0.03)
    np.testing.assert_allclose(BDUStretch(scenario=3).centre, [0.45484, 0.23, 0.305])
    # y0* = (‖p1* − pc‖ − L0) k, and the belt force's lower bound is y0*/2
    s = BDUStretch()
    assert s.y0_target == pytest.approx((np.hypot(0.16, 0.02) - (0.1418 - 0.03)) * 63.34)
    assert s.bounds(0)[0][36] == pytest.approx(s.y0_target / 2)
    with pytest.raises(ValueError, match="scenario"):
        BDUHook(scenario="5")
    with pytest.raises(ValueError, match="scenario"):
        BDUStretch(scenario=5)


@pytest.mark.parametrize("cls", [BDUHook, BDUStretch])
def test_residuals_are_finite_at_the_guess(cls):
    """The belt direction divides by ‖p1 − p2‖ (‖p1 − pc‖): nonzero at the guess and at x(0)."""
    problem = cls(T=5)
    n_d, n_a, n_u, _, n_cc = problem.get_info()[:5]
    for x in (problem.initialpoint(0)[0], problem.initialcondition()):
        c = np.zeros((n_d + n_a - n_cc, 1), dtype=object)
        problem.constraint(c, 0.0, x, np.zeros(n_d), np.zeros(n_a), np.zeros(n_u), [])
        assert np.all(np.isfinite(c.astype(float)))


@pytest.mark.parametrize("name", ["bdu_hook", "bdu_stretch"])
def test_solves_on_coarse_grid(name, hook, stretch):
    _, sol = hook if name == "bdu_hook" else stretch
    assert sol.success, sol.status
    assert sol.complementarity_residual <= 1e-6
    assert sol.max_violation <= 1e-6


def test_hook_belt_force_only_when_taut(hook):
    """y0 = k·max(‖p1 − p2‖ − L0, 0) from the states: zero whenever the belt is slack, the spring force when taut."""
    problem, sol = hook
    x, y = sol.x_points[:, 0, :], sol.y[:, 0, :]  # Radau(1): one point per element
    length = np.linalg.norm(x[:, 0:3] - x[:, 3:6], axis=1)
    slack = length < problem.L0 - SLACK_TOL
    assert np.all(y[slack, 0] <= FORCE_TOL)
    np.testing.assert_allclose(y[:, 0], problem.k * np.clip(length - problem.L0, 0.0, None), atol=FORCE_TOL)


def test_hook_hooks_the_belt_on_the_pulley(hook):
    """The pulley pushes p2 only at the pulley bottom; p2 ends there, hooked, and p1 at its target, at rest, with the
    static balance belt force = pulley force + m2 g on p2. Tolerance: 1e-5 m on positions, 1e-4 m/s, FORCE_TOL."""
    problem, sol = hook
    x, y = sol.x_points[:, 0, :], sol.y[:, 0, :]
    distance = np.linalg.norm(x[:, 3:6] - problem.PB, axis=1)
    pushing = y[:, 1] > FORCE_TOL
    assert pushing.any() and np.all(distance[pushing] <= 1e-5)
    assert pushing[-1] and np.all(pushing[int(np.argmax(pushing)):])  # once hooked, it stays hooked
    np.testing.assert_allclose(sol.x[-1, 0:3], problem.p1_target, atol=1e-5)
    np.testing.assert_allclose(sol.x[-1, 3:6], problem.p2_target, atol=1e-5)
    np.testing.assert_allclose(sol.x[-1, 6:12], 0.0, atol=1e-4)
    assert y[-1, 0] == pytest.approx(y[-1, 1] + problem.m2 * G, abs=FORCE_TOL)
    assert np.all(np.abs(sol.x[:, 6:12]) <= 0.12 + 1e-6)


def test_stretch_reaches_the_target_with_the_belt_taut(stretch):
    """Scenario 1: p1 within 1 mm of p1*, the gripper angles within 0.01 rad of α*; the dummy keypoint p2 frozen;
    the belt force k·(‖p1 − pc‖ − L0) where taut, its floor y0*/2 where slack."""
    problem, sol = stretch
    np.testing.assert_allclose(sol.x[-1, 0:3], problem.p1_target, atol=1e-3)
    np.testing.assert_allclose(sol.x[-1, 12:15], problem.ALPHA_TARGET, atol=1e-2)
    np.testing.assert_allclose(sol.x[:, 3:6], np.repeat(problem.x0[None, 3:6], len(sol.x), axis=0), atol=1e-12)
    x, y = sol.x_points[:, 0, :], sol.y[:, 0, :]
    length = np.linalg.norm(x[:, 0:3] - problem.PC, axis=1)
    floor = problem.y0_target / 2
    expected = np.maximum(problem.k * (length - problem.L0), floor)
    np.testing.assert_allclose(y[:, 0], expected, atol=FORCE_TOL)
    assert np.all(np.abs(sol.u[..., 3]) <= 1e-9)  # axis-1 angular acceleration is fixed at 0


def test_stretch_other_scenarios_solve():
    for scenario in ("2", "3", "4"):
        _, sol = solve("bdu_stretch", scenario=scenario)
        assert sol.success and sol.complementarity_residual <= 1e-6, (scenario, sol.status)


def test_plots(hook, stretch, tmp_path):
    for (problem, sol), name in ((hook, "hook"), (stretch, "stretch")):
        paths = get_example(f"bdu_{name}").plots(sol, problem, tmp_path / name)
        assert [p.name for p in paths] == ["keypoints.png", "belt.png"]
        assert all(p.stat().st_size > 10_000 for p in paths)
