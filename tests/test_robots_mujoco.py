"""MuJoCo as the plant: the MJCF written from a URDF integrates the same equations (MuJoCo's accelerations against
``Dynamics.forward``), the plant keeps MuJoCo's state between steps, maps nq != nv, checks its sampling time, and a
closed loop of the arm against it runs (``pyrobocop mpc arm_mujoco``, shortened)."""

from __future__ import annotations

import numpy as np
import pytest

from pyrobocop.mpc import Plant, PlantStep
from pyrobocop.robots.arm import bundled_urdf, urdf_link_boxes
from pyrobocop.robots.dynamics import Dynamics, Payload
from pyrobocop.robots.mjcf import quaternion, to_mjcf
from pyrobocop.robots.urdf import load_urdf, rpy_matrix

mujoco = pytest.importorskip("mujoco", reason="MuJoCo is in the robotics extra: pip install '.[robotics]'")

from pyrobocop.mpc.mujoco import MuJoCoPlant  # noqa: E402 - after the skip

FREE_BOX = """<mujoco><option timestep="0.001"/><worldbody>
  <geom type="plane" size="2 2 0.1"/>
  <body name="box" pos="0 0 0.5"><freejoint/><geom type="box" size="0.1 0.1 0.1" mass="1"/></body>
</worldbody></mujoco>"""


def test_plant_step_needs_only_the_state_and_plant_is_checkable():
    step = PlantStep(x=np.zeros(2))
    assert step.states.size == 0 and step.y.size == 0 and step.kick is None and step.residual == 0.0
    assert isinstance(MuJoCoPlant(FREE_BOX, 0.01), Plant)
    assert not isinstance(object(), Plant)


def test_quaternion_of_rotations():
    rng = np.random.default_rng(0)
    for _ in range(20):
        r = rpy_matrix(rng.uniform(-3, 3, 3))
        mat = np.zeros(9)
        mujoco.mju_quat2Mat(mat, quaternion(r))
        np.testing.assert_allclose(mat.reshape(3, 3), r, atol=1e-12)


def test_mjcf_integrates_the_same_equations():
    """MuJoCo's q̈ (no contact, no damping) equals M⁻¹(τ − b) of the CasADi functions, payload included."""
    model = load_urdf(bundled_urdf())
    payload = Payload("hand", (0.0, 0.02, 0.1))
    xml = to_mjcf(model, urdf_link_boxes(model), payload=payload, payload_mass=0.8, floor=False)
    mj = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(mj)
    dyn = Dynamics(model, payload=payload)
    rng = np.random.default_rng(1)
    for _ in range(3):
        q, qd, tau = rng.uniform(-1, 1, (3, 7))
        data.qpos[:], data.qvel[:], data.ctrl[:] = q, qd, 5 * tau
        mujoco.mj_forward(mj, data)
        assert data.ncon == 0
        np.testing.assert_allclose(data.qacc, dyn.forward(q, qd, 5 * tau, 0.8), atol=1e-8)


def test_plant_keeps_its_state_maps_nq_ne_nv_and_checks_the_sampling_time():
    plant = MuJoCoPlant(FREE_BOX, 0.01)
    assert (plant.model.nq, plant.model.nv, plant.substeps) == (7, 6, 10)
    x0 = np.concatenate([[0, 0, 0.5, 1, 0, 0, 0], np.zeros(6)])
    first = plant.step(x0, np.zeros(0), 0.0)
    assert first.x.shape == (13,) and first.states.shape == (11, 13)
    # falling freely for 10 ms: z = 0.5 - g t²/2 up to MuJoCo's semi-implicit Euler (error g h t / 2)
    assert first.x[2] == pytest.approx(0.5 - 0.5 * 9.81 * 0.01**2, abs=9.81 * 0.001 * 0.01)
    second = plant.step(first.x, np.zeros(0), 0.01)
    assert plant.resets == 1  # the measurement it returned: MuJoCo's own state went on
    moved = second.x.copy()
    moved[0] += 0.3
    plant.step(moved, np.zeros(0), 0.02)
    assert plant.resets == 2  # another state: set from x
    with pytest.raises(ValueError, match="not a whole number of the model's timestep 0.001"):
        MuJoCoPlant(FREE_BOX, 0.0105)
    with pytest.raises(ValueError, match=r"the controller samples every 0.02 s but the plant was built for 0.01"):
        plant.check_sampling_time(0.02)
    with pytest.raises(ValueError, match=r"nq = 7, nv = 6 \(x has 12 entries; the default map expects nq \+ nv"):
        MuJoCoPlant(FREE_BOX, 0.01).step(np.zeros(12), np.zeros(0), 0.0)


def test_noise_enters_the_measurement_only():
    clean, noisy = MuJoCoPlant(FREE_BOX, 0.01), MuJoCoPlant(FREE_BOX, 0.01, noise_std=1e-3, seed=4)
    x = np.concatenate([[0, 0, 0.5, 1, 0, 0, 0], np.zeros(6)])
    xc, xn = x, x
    for k in range(5):
        a, b = clean.step(xc, np.zeros(0), 0.01 * k), noisy.step(xn, np.zeros(0), 0.01 * k)
        xc, xn = a.x, b.x
        np.testing.assert_allclose(b.states, a.states, atol=1e-15)  # the same true motion
    assert 1e-4 < np.abs(xn - xc).max() < 5e-3


def test_arm_closed_loop_against_mujoco():
    from pyrobocop.examples.mpc_arm import ArmMPC, summary

    settings = ArmMPC(duration=0.3)
    loop = settings.run()
    out = summary(loop)
    assert out["fallbacks"] == 0 and out["steps"] == 6
    _, q_goal = settings.poses()
    start = np.abs(loop.states[0, :7] - q_goal).sum()
    assert np.abs(loop.states[-1, :7] - q_goal).sum() < 0.6 * start  # on its way to the goal
