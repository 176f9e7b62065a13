"""URDF -> CasADi dynamics against Pinocchio: inverse dynamics, mass matrix and link poses at random states to 1e-10,
on small URDFs written here (a double pendulum, a 3-link arm with a prismatic, a continuous and a fixed joint and
rotated inertial frames, the bundled 7-joint chain) and on example-robot-data's arms when that package is installed.
"""

from __future__ import annotations

import numpy as np
import pytest

from pyrobocop.errors import ProblemDefinitionError
from pyrobocop.robots.arm import bundled_urdf
from pyrobocop.robots.dynamics import Dynamics, Payload
from pyrobocop.robots.urdf import example_robot_data, load_urdf

DOUBLE_PENDULUM = """<robot name="double_pendulum">
  <link name="world"/>
  <link name="upper"><inertial><origin xyz="0 0 -0.5"/><mass value="1.0"/>
    <inertia ixx="0.0834" ixy="0" ixz="0" iyy="0.0834" iyz="0" izz="0.001"/></inertial></link>
  <link name="lower"><inertial><origin xyz="0 0 -0.4"/><mass value="0.8"/>
    <inertia ixx="0.043" ixy="0" ixz="0" iyy="0.043" iyz="0" izz="0.0008"/></inertial></link>
  <joint name="shoulder" type="revolute"><parent link="world"/><child link="upper"/><origin xyz="0 0 2"/>
    <axis xyz="1 0 0"/><limit lower="-3.14" upper="3.14" effort="20" velocity="10"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="lower"/><origin xyz="0 0 -1"/>
    <axis xyz="1 0 0"/><limit lower="-3.14" upper="3.14" effort="20" velocity="10"/></joint>
</robot>"""

THREE_LINK = """<robot name="three_link">
  <link name="base"><inertial><mass value="5"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
  <link name="l1"><inertial><origin xyz="0.1 0.02 -0.3" rpy="0.3 0.2 0.1"/><mass value="1.3"/>
    <inertia ixx="0.03" ixy="0.001" ixz="0.002" iyy="0.04" iyz="0.003" izz="0.02"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0 0 -0.25" rpy="0 0.5 0"/><mass value="0.7"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.005"/></inertial></link>
  <link name="tool"><inertial><origin xyz="0.05 0 0"/><mass value="0.3"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="l3"><inertial><origin xyz="0 0.1 0"/><mass value="0.5"/>
    <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.004"/></inertial></link>
  <joint name="j1" type="continuous"><parent link="base"/><child link="l1"/><origin xyz="0 0 1" rpy="0.1 0 0.3"/>
    <axis xyz="0 1 0"/><limit effort="10" velocity="5"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 -0.5" rpy="0 0.4 0"/>
    <axis xyz="1 1 0"/><limit lower="-3" upper="3" effort="10" velocity="5"/></joint>
  <joint name="jt" type="fixed"><parent link="l2"/><child link="tool"/><origin xyz="0 0.1 -0.5" rpy="0.2 0 0"/></joint>
  <joint name="j3" type="prismatic"><parent link="tool"/><child link="l3"/><origin xyz="0.1 0 0" rpy="0 0 0.5"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="100" velocity="1"/></joint>
</robot>"""

ROBOT_DATA = [("panda_description/urdf/panda.urdf", ("panda_finger_joint1", "panda_finger_joint2")),
              ("ur_description/urdf/ur3_robot.urdf", ()), ("ur_description/urdf/ur5_robot.urdf", ()),
              ("ur_description/urdf/ur10_robot.urdf", ()), ("z1_description/urdf/z1.urdf", ()),
              ("xarm_description/urdf/xarm7.urdf", ()), ("so_arm_description/urdf/so101.urdf", ()),
              ("double_pendulum_description/urdf/double_pendulum.urdf", ()),
              ("double_pendulum_description/urdf/double_pendulum_continuous.urdf", ()),
              ("double_pendulum_description/urdf/double_pendulum_simple.urdf", ())]


def _pin_model(pin, source: str, locked=(), from_file: bool = False):
    model = pin.buildModelFromUrdf(source) if from_file else pin.buildModelFromXML(source)
    if locked:
        model = pin.buildReducedModel(model, [model.getJointId(n) for n in locked], pin.neutral(model))
    return model


def _pin_q(pin_model, names, q):
    """Pinocchio's configuration of our joint values (a continuous joint is (cos, sin) there)."""
    out = pin_model.neutralConfiguration.copy() if hasattr(pin_model, "neutralConfiguration") else None
    out = np.zeros(pin_model.nq) if out is None else out
    for name, value in zip(names, q, strict=True):
        joint = pin_model.joints[pin_model.getJointId(name)]
        if joint.nq == 2:
            out[joint.idx_q:joint.idx_q + 2] = np.cos(value), np.sin(value)
        else:
            out[joint.idx_q] = value
    return out


def _compare(source: str, locked=(), from_file: bool = False, states: int = 4) -> None:
    pin = pytest.importorskip("pinocchio", reason="Pinocchio (pip install pin) is the oracle")
    model = load_urdf(source, locked={n: 0.0 for n in locked})
    dyn = Dynamics(model)
    pm = _pin_model(pin, source, locked, from_file)
    pdata = pm.createData()
    assert pm.nv == model.n
    # our q order (breadth-first) against Pinocchio's velocity indices
    v_index = np.array([pm.joints[pm.getJointId(n)].idx_v for n in model.moving])
    rng = np.random.default_rng(7)
    for _ in range(states):
        q, qd, qdd = rng.uniform(-1.5, 1.5, size=(3, model.n))
        qp = _pin_q(pm, model.moving, q)
        qdp, qddp = np.zeros(pm.nv), np.zeros(pm.nv)
        qdp[v_index], qddp[v_index] = qd, qdd
        tau = np.array(dyn.inverse(q, qd, qdd)).ravel()
        np.testing.assert_allclose(tau, pin.rnea(pm, pdata, qp, qdp, qddp)[v_index], rtol=0, atol=1e-10)
        mass = pin.crba(pm, pdata, qp)
        mass = np.triu(mass) + np.triu(mass, 1).T
        np.testing.assert_allclose(np.array(dyn.mass_matrix(q)), mass[np.ix_(v_index, v_index)], rtol=0, atol=1e-10)
        np.testing.assert_allclose(np.array(dyn.bias(q, qd)).ravel(),
                                   pin.nonLinearEffects(pm, pdata, qp, qdp)[v_index], rtol=0, atol=1e-10)
        pin.framesForwardKinematics(pm, pdata, qp)
        for link in model.links:
            if not pm.existFrame(link, pin.FrameType.BODY):
                continue
            frame = pdata.oMf[pm.getFrameId(link, pin.FrameType.BODY)]
            p, r = dyn.link_pose(link)(q)
            np.testing.assert_allclose(np.array(p).ravel(), frame.translation, rtol=0, atol=1e-10)
            np.testing.assert_allclose(np.array(r), frame.rotation, rtol=0, atol=1e-10)


@pytest.mark.parametrize("urdf", [DOUBLE_PENDULUM, THREE_LINK], ids=["double_pendulum", "three_link"])
def test_small_urdfs_against_pinocchio(urdf):
    _compare(urdf)


def test_bundled_chain_against_pinocchio():
    _compare(bundled_urdf("chain7").read_text())


@pytest.mark.parametrize("relative,locked", ROBOT_DATA, ids=[r.split("/")[-1] for r, _ in ROBOT_DATA])
def test_example_robot_data_arms_against_pinocchio(relative, locked):
    try:
        path = example_robot_data(relative)
    except ImportError as exc:
        pytest.skip(str(exc))
    _compare(str(path), locked, from_file=True, states=2)


def test_forward_dynamics_inverts_inverse_dynamics():
    """M⁻¹(τ − b) of the functions gives back the accelerations inverse dynamics was given, with a payload."""
    model = load_urdf(THREE_LINK)
    dyn = Dynamics(model, payload=Payload("tool", (0.1, 0.0, -0.05)))
    rng = np.random.default_rng(3)
    q, qd, qdd = rng.normal(size=(3, model.n))
    tau = np.array(dyn.inverse(q, qd, qdd, 1.7)).ravel()
    np.testing.assert_allclose(dyn.forward(q, qd, tau, 1.7), qdd, rtol=0, atol=1e-11)


def test_payload_is_a_point_mass_on_the_link():
    """A payload of mass m at a point equals a URDF whose link carries that point mass (Pinocchio-free check:
    the payload is merged into the tool link's inertia by hand)."""
    offset = np.array([0.1, 0.0, -0.05])
    dyn = Dynamics(load_urdf(THREE_LINK), payload=Payload("tool", tuple(offset)))
    # tool link: mass 0.3 at (0.05, 0, 0); add 1.2 kg at offset -> mass 1.5 at the mass-weighted centre
    com = (0.3 * np.array([0.05, 0, 0]) + 1.2 * offset) / 1.5
    d1, d2 = np.array([0.05, 0, 0]) - com, offset - com
    inertia = 0.001 * np.eye(3) + 0.3 * (d1 @ d1 * np.eye(3) - np.outer(d1, d1)) + 1.2 * (
        d2 @ d2 * np.eye(3) - np.outer(d2, d2))
    heavy = THREE_LINK.replace(
        '<link name="tool"><inertial><origin xyz="0.05 0 0"/><mass value="0.3"/>\n'
        '    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>',
        f'<link name="tool"><inertial><origin xyz="{com[0]} {com[1]} {com[2]}"/><mass value="1.5"/>'
        f'<inertia ixx="{inertia[0, 0]}" ixy="{inertia[0, 1]}" ixz="{inertia[0, 2]}" iyy="{inertia[1, 1]}" '
        f'iyz="{inertia[1, 2]}" izz="{inertia[2, 2]}"/>')
    assert heavy != THREE_LINK
    reference = Dynamics(load_urdf(heavy))
    rng = np.random.default_rng(5)
    q, qd, qdd = rng.normal(size=(3, 3))
    np.testing.assert_allclose(np.array(dyn.inverse(q, qd, qdd, 1.2)), np.array(reference.inverse(q, qd, qdd)),
                               rtol=0, atol=1e-12)


def test_urdf_errors_name_the_element():
    with pytest.raises(ProblemDefinitionError, match="joint 'j' has type 'floating'"):
        load_urdf('<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="floating">'
                  '<parent link="a"/><child link="b"/></joint></robot>')
    with pytest.raises(ProblemDefinitionError, match="names link 'c', which is not defined"):
        load_urdf('<robot name="r"><link name="a"/><joint name="j" type="fixed"><parent link="a"/>'
                  '<child link="c"/></joint></robot>')
    with pytest.raises(ProblemDefinitionError, match=r"joint .j. origin xyz: expected 3 finite numbers, got .0 1."):
        load_urdf('<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="fixed">'
                  '<origin xyz="0 1"/><parent link="a"/><child link="b"/></joint></robot>')
    with pytest.raises(ProblemDefinitionError, match="has no <limit>"):
        load_urdf('<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="revolute">'
                  '<parent link="a"/><child link="b"/></joint></robot>')
    with pytest.raises(ProblemDefinitionError, match="has <mimic>"):
        load_urdf(THREE_LINK.replace('<axis xyz="0 0 1"/>', '<axis xyz="0 0 1"/><mimic joint="j2"/>'))
    with pytest.raises(ProblemDefinitionError, match="locked names unknown joints"):
        load_urdf(THREE_LINK, locked={"nope": 0.0})


def test_limits_and_units_come_from_the_file():
    model = load_urdf(THREE_LINK)
    lim = model.limits()
    assert model.moving == ("j1", "j2", "j3")
    np.testing.assert_array_equal(lim["lower"], [-np.inf, -3, -1])
    np.testing.assert_array_equal(lim["effort"], [10, 10, 100])
    assert model.units()[2] == ("m", "m/s", "N") and model.units()[0] == ("rad", "rad/s", "N m")
