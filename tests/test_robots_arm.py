"""The arm reaching around a table (examples/arm_reach.py) on a coarse grid, checked independently: the link boxes'
corners from a forward kinematics written here with numpy (from the URDF's joints), their distance to the table
from a small QP solved with scipy, the target from the same kinematics, and the dynamics rows against Pinocchio's
inverse dynamics when it is installed."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

import pyrobocop
from pyrobocop.errors import ProblemDefinitionError
from pyrobocop.examples.arm_reach import GOAL, MARGIN, TABLE
from pyrobocop.robots.arm import ArmProblem, ArmTask, Obstacle, Target, bundled_urdf, solve_ik
from pyrobocop.robots.dynamics import Dynamics
from pyrobocop.robots.urdf import load_urdf

from .coarse import solved


@pytest.fixture(scope="module")
def reach():
    return solved("arm_reach")  # the coarse solve test_examples.py makes, shared in one session


def _rodrigues(axis, angle):
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def _numpy_poses(model, q):
    """Every link's (R, p) in the root frame: homogeneous transforms chained along the URDF's joints."""
    values = dict(zip(model.moving, q, strict=True))
    poses = {model.root: (np.eye(3), np.zeros(3))}
    for j in model.joints:
        r_p, p_p = poses[j.parent]
        r = r_p @ j.origin.rotation
        p = p_p + r_p @ j.origin.translation
        if j.type in ("revolute", "continuous"):
            r = r @ _rodrigues(j.axis, values[j.name])
        elif j.type == "prismatic":
            p = p + r @ j.axis * values[j.name]
        poses[j.child] = (r, p)
    return poses


def _qp_distance(v1, v2):
    """min |V1 a − V2 b| over the two simplices (SLSQP)."""
    n1, n2 = v1.shape[1], v2.shape[1]

    def f(z):
        w = v1 @ z[:n1] - v2 @ z[n1:]
        return w @ w, np.concatenate([2 * v1.T @ w, -2 * v2.T @ w])

    cons = [{"type": "eq", "fun": lambda z: z[:n1].sum() - 1, "jac": lambda z: np.r_[np.ones(n1), np.zeros(n2)]},
            {"type": "eq", "fun": lambda z: z[n1:].sum() - 1, "jac": lambda z: np.r_[np.zeros(n1), np.ones(n2)]}]
    z0 = np.r_[np.full(n1, 1 / n1), np.full(n2, 1 / n2)]
    res = minimize(f, z0, jac=True, bounds=[(0, 1)] * (n1 + n2), constraints=cons, method="SLSQP",
                   options={"ftol": 1e-15, "maxiter": 500})
    return float(np.sqrt(max(res.fun, 0.0)))


def test_reach_solves_to_the_target_in_minimum_time(reach):
    problem, sol = reach
    assert sol.success, sol.status
    model = problem.model
    r, p = _numpy_poses(model, sol.x[-1, :problem.n])[problem.tool[0]]
    np.testing.assert_allclose(p + r @ np.asarray(problem.tool[1]), GOAL, atol=1e-6)
    np.testing.assert_allclose(sol.x[-1, problem.n:], 0.0, atol=1e-7)  # at rest
    np.testing.assert_allclose(sol.x[0, :problem.n], problem.q0, atol=1e-9)
    tf = float(sol.p[0])
    assert sol.objective == pytest.approx(tf + problem.task.torque_weight * tf * np.mean(
        np.sum((sol.u[:, 0, :problem.n] / problem.effort_scale) ** 2, axis=1)), rel=1e-6)
    lim = model.limits()
    assert np.all(np.abs(sol.u[:, 0, :problem.n]) <= lim["effort"] + 1e-6)
    assert np.all(sol.x[:, :problem.n] >= lim["lower"] - 1e-7) and np.all(sol.x[:, :problem.n] <= lim["upper"] + 1e-7)


def test_every_link_box_keeps_the_margin_from_the_table(reach):
    problem, sol = reach
    table = TABLE.vertices()
    worst = np.inf
    for q in sol.x[:, :problem.n]:
        poses = _numpy_poses(problem.model, q)
        for box in problem.task.link_boxes:
            r, p = poses[box.link]
            corners = r @ box.box().vertices() + p[:, None]
            worst = min(worst, _qp_distance(corners, table))
    assert worst >= MARGIN - 1e-6
    assert worst <= MARGIN + 1e-3  # the table is in the way: the margin is active somewhere


def test_dynamics_rows_against_pinocchio(reach):
    """Implicit Euler on τ = t/t_f: τ_k = ID(q_{k+1}, q̇_{k+1}, (q̇_{k+1} − q̇_k)/(h t_f)) with Pinocchio's ID."""
    pin = pytest.importorskip("pinocchio", reason="Pinocchio (pip install pin) is the oracle")
    problem, sol = reach
    pm = pin.buildModelFromXML(bundled_urdf().read_text())
    data = pm.createData()
    n, tf, h = problem.n, float(sol.p[0]), np.diff(sol.times)
    for k in range(len(h)):
        q, qd = sol.x[k + 1, :n], sol.x[k + 1, n:]
        qdd = (qd - sol.x[k, n:]) / (h[k] * tf)
        np.testing.assert_allclose(pin.rnea(pm, data, q, qd, qdd), sol.u[k, 0, :n], atol=1e-5 * 87)
        np.testing.assert_allclose((q - sol.x[k, :n]) / h[k], tf * qd, atol=1e-6)


def test_fixed_horizon_reach_without_obstacles_is_an_ordinary_problem():
    """A fixed 1 s reach of the 7-joint chain: a point target at t = 0.5, a final target with the tool pointing
    down; compiles, re-solves from another start, and both reach the targets."""
    model = load_urdf(bundled_urdf())
    dyn = Dynamics(model)
    q0 = solve_ik(dyn, "tcp", (0.4, -0.2, 0.5), [0.0, 0.5, 0, -1.5, 0, 1.5, 0])
    task = ArmTask(q0=tuple(q0), horizon=1.0, T=10, targets=(Target("tcp", (0.4, 0.2, 0.5), time=0.5),
                                                              Target("tcp", (0.3, 0.0, 0.6), z_axis=(0, 0, -1))))
    compiled = pyrobocop.compile(ArmProblem(model, task), pyrobocop.Radau(1))
    for start in (np.concatenate([q0, np.zeros(7)]), np.concatenate([q0 + 0.05, np.zeros(7)])):
        sol = compiled.solve(x0=start)
        assert sol.success
        r, p = _numpy_poses(model, sol.x[-1, :7])["tcp"]
        np.testing.assert_allclose(p, (0.3, 0.0, 0.6), atol=1e-6)
        np.testing.assert_allclose(r[:, 2], (0, 0, -1), atol=1e-6)  # the tool points down
        element = int(np.argmin(np.abs(sol.times - 0.5)))  # the point target at t = 0.5 (an element end)
        np.testing.assert_allclose(_numpy_poses(model, sol.x[element, :7])["tcp"][1], (0.4, 0.2, 0.5), atol=1e-6)
        assert sol.names["x"][0] == "joint1" and sol.units["u"][0] == "N m"


def test_task_errors_name_the_field():
    model = load_urdf(bundled_urdf())
    with pytest.raises(ProblemDefinitionError, match=r"ArmTask.q0 has 3 entries; expected one per moving joint \(7"):
        ArmProblem(model, ArmTask(q0=(0.0, 0.0, 0.0)))
    with pytest.raises(ProblemDefinitionError, match="ArmTask.q0 is outside the joint limits of joint2"):
        ArmProblem(model, ArmTask(q0=(0.0, 3.0, 0, 0, 0, 0, 0)))
    with pytest.raises(ProblemDefinitionError, match="Target: the robot 'chain7' has no link 'gripper'"):
        ArmProblem(model, ArmTask(q0=(0.0,) * 7, targets=(Target("gripper", (0, 0, 1)),)))
    with pytest.raises(ProblemDefinitionError, match=r"get_object_pairs\(\): entry 0 pairs two static objects"):
        class Static(ArmProblem):
            def _get_object_pairs(self):
                return [(1, 2)]
        from pyrobocop.robots.arm import LinkBox
        pyrobocop.solve(Static(model, ArmTask(q0=(0.0,) * 7, T=2, link_boxes=(LinkBox("link4", (0.05,) * 3),),
                                              obstacles=(Obstacle("a", (1, 0, 0), (0.1,) * 3),
                                                         Obstacle("b", (-1, 0, 0), (0.1,) * 3)))))


def test_panda_reach_keeps_the_margin():
    """The registered ``arm_reach_panda`` on its coarse grid: example-robot-data's Franka Panda (its own URDF, user
    boxes around the links) reaches the target at rest, and every box keeps the margin from the table, by the
    forward kinematics and QP distance written here; skipped, naming the extra, without example-robot-data."""
    problem, sol = solved("arm_reach_panda")
    assert sol.success, sol.status
    assert problem.model.name == "panda" and problem.n == 7
    table = TABLE.vertices()
    worst = min(_qp_distance(_corners(problem, box, q), table) for q in sol.x[:, :problem.n]
                for box in problem.task.link_boxes)
    assert MARGIN - 1e-6 <= worst <= MARGIN + 1e-3  # kept, and active: the table is in the way
    r, p = _numpy_poses(problem.model, sol.x[-1, :problem.n])[problem.tool[0]]
    np.testing.assert_allclose(p + r @ np.asarray(problem.tool[1]), GOAL, atol=1e-6)
    np.testing.assert_allclose(sol.x[-1, problem.n:], 0.0, atol=1e-7)  # at rest
    lim = problem.model.limits()
    assert np.all(np.abs(sol.u[:, 0, :problem.n]) <= lim["effort"] + 1e-6)


def _corners(problem, box, q):
    r, p = _numpy_poses(problem.model, q)[box.link]
    return r @ box.box().vertices() + p[:, None]
