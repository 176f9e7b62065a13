"""A ``RobotModel`` written as MuJoCo's MJCF: the same bodies, inertias, joints and limits, a torque motor per joint,
the link boxes as collision geoms and static obstacle boxes.

Bodies are the moving joints' bodies of ``Dynamics`` (links welded by fixed joints merged, as in the equations), so
MuJoCo integrates exactly the model the optimiser uses (``tests/test_robots_mujoco.py`` compares MuJoCo's
accelerations with ``Dynamics.forward``). Contacts: arm geoms touch obstacles and the floor, never each other
(``contype``/``conaffinity``), neighbouring link boxes overlap by design. A body MuJoCo would reject (zero mass on
a moving joint) gets 1e-9 kg and 1e-12 kg m².
"""

from __future__ import annotations

from collections.abc import Sequence
from xml.sax.saxutils import quoteattr

import numpy as np

from .arm import LinkBox, Obstacle
from .dynamics import Dynamics, Payload
from .urdf import RobotModel, rpy_matrix

MIN_MASS, MIN_INERTIA = 1e-9, 1e-12


def quaternion(r: np.ndarray) -> np.ndarray:
    """(w, x, y, z) of a rotation matrix (Shepperd's method, the largest diagonal term first)."""
    t = np.trace(r)
    if t > 0:
        s = 2.0 * np.sqrt(1.0 + t)
        q = [0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s]
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + r[i, i] - r[j, j] - r[k, k])
        q = [0.0, 0.0, 0.0, 0.0]
        q[0] = (r[k, j] - r[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (r[j, i] + r[i, j]) / s
        q[1 + k] = (r[k, i] + r[i, k]) / s
    quat = np.array(q)
    return quat / np.linalg.norm(quat)


def _v(values) -> str:
    return " ".join(f"{float(v):.12g}" for v in np.asarray(values, dtype=float).reshape(-1))


def to_mjcf(model: RobotModel, link_boxes: Sequence[LinkBox] = (), obstacles: Sequence[Obstacle] = (), *,
            timestep: float = 0.002, integrator: str = "implicitfast", payload: Payload | None = None,
            payload_mass: float = 0.0, gravity=(0.0, 0.0, -9.81), floor: bool = True) -> str:
    """MJCF text of ``model`` (see the module docstring). ``payload``: a point mass of ``payload_mass`` [kg] added
    to its link (a model error for a plant); ``timestep`` [s] and ``integrator`` are MuJoCo's options."""
    dyn = Dynamics(model, gravity, payload)
    boxes_by_body: dict[int, list[tuple[str, np.ndarray, np.ndarray, np.ndarray]]] = {}
    for k, lb in enumerate(link_boxes):
        index, pose = dyn.link_body[model.check_link(lb.link, "to_mjcf")]
        box = lb.box()
        rot, pos = pose.rotation @ box.pose.rotation, pose.rotation @ box.pose.translation + pose.translation
        boxes_by_body.setdefault(index, []).append((f"{lb.link}_box{k}", pos, rot, box.half_extents))
    children: dict[int, list[int]] = {}
    for i, b in enumerate(dyn.bodies):
        children.setdefault(b.parent, []).append(i)
    lines = [f'<mujoco model={quoteattr(model.name)}>',
             f'  <option timestep="{timestep:.12g}" integrator="{integrator}" gravity="{_v(gravity)}"/>',
             '  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>',
             '  <visual><global offwidth="960" offheight="720"/></visual>',
             '  <asset><texture name="grid" type="2d" builtin="checker" rgb1=".85 .85 .85" rgb2=".75 .75 .75" '
             'width="256" height="256"/><material name="grid" texture="grid" texrepeat="8 8"/>'
             '<texture type="skybox" builtin="gradient" rgb1=".95 .95 .97" rgb2=".7 .75 .82" width="64" '
             'height="64"/></asset>',
             '  <worldbody>',
             '    <light pos="1 -1 3" dir="-0.3 0.3 -1" diffuse="0.8 0.8 0.8"/>']
    if floor:
        lines.append('    <geom name="floor" type="plane" size="2 2 0.05" material="grid" contype="0" '
                     'conaffinity="1"/>')
    for obs in obstacles:
        lines.append(f'    <geom name={quoteattr(obs.name)} type="box" pos="{_v(obs.center)}" '
                     f'quat="{_v(quaternion(rpy_matrix(obs.rpy)))}" size="{_v(obs.half_extents)}" '
                     'rgba="0.6 0.45 0.3 1" contype="0" conaffinity="1"/>')
    for name, pos, rot, half in boxes_by_body.get(-1, []):
        lines.append(f'    <geom name={quoteattr(name)} type="box" pos="{_v(pos)}" quat="{_v(quaternion(rot))}" '
                     f'size="{_v(half)}" rgba="0.5 0.5 0.55 1" contype="0" conaffinity="0"/>')

    def body(i: int, indent: str) -> None:
        b = dyn.bodies[i]
        joint = model.joint(b.joint)
        lines.append(f'{indent}<body name={quoteattr(joint.child)} pos="{_v(b.pre.translation)}" '
                     f'quat="{_v(quaternion(b.pre.rotation))}">')
        ine = b.inertial
        extra = [] if payload is None or dyn.link_body[payload.link][0] != i else [payload]
        mass, com, inertia = ine.mass, ine.com, ine.inertia
        for p in extra:  # merge the point mass (parallel-axis theorem)
            _, pose = dyn.link_body[p.link]
            c = pose.rotation @ np.asarray(p.offset, dtype=float) + pose.translation
            total = mass + payload_mass
            new_com = (mass * com + payload_mass * c) / total
            d0, d1 = com - new_com, c - new_com
            inertia = (inertia + mass * (d0 @ d0 * np.eye(3) - np.outer(d0, d0))
                       + payload_mass * (d1 @ d1 * np.eye(3) - np.outer(d1, d1)))
            mass, com = total, new_com
        if mass < MIN_MASS:
            mass, inertia = MIN_MASS, MIN_INERTIA * np.eye(3)
        inertia = inertia + MIN_INERTIA * np.eye(3) * (np.linalg.eigvalsh(inertia).min() < MIN_INERTIA)
        full = [inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]]
        lines.append(f'{indent}  <inertial pos="{_v(com)}" mass="{mass:.12g}" fullinertia="{_v(full)}"/>')
        kind = "slide" if b.kind == "prismatic" else "hinge"
        limited = "" if b.kind == "continuous" or not np.isfinite(joint.lower) else (
            f' range="{joint.lower:.12g} {joint.upper:.12g}"')
        lines.append(f'{indent}  <joint name={quoteattr(b.joint)} type="{kind}" axis="{_v(b.axis)}"{limited}/>')
        for name, pos, rot, half in boxes_by_body.get(i, []):
            lines.append(f'{indent}  <geom name={quoteattr(name)} type="box" pos="{_v(pos)}" '
                         f'quat="{_v(quaternion(rot))}" size="{_v(half)}" rgba="0.9 0.55 0.1 1" contype="1" '
                         'conaffinity="0"/>')
        for child in children.get(i, []):
            body(child, indent + "  ")
        lines.append(f"{indent}</body>")

    for i in children.get(-1, []):
        body(i, "    ")
    lines.append("  </worldbody>")
    lines.append("  <actuator>")
    for b in dyn.bodies:
        joint = model.joint(b.joint)
        limit = f' ctrlrange="{-joint.effort:.12g} {joint.effort:.12g}"' if np.isfinite(joint.effort) else ""
        lines.append(f'    <motor name={quoteattr(b.joint)} joint={quoteattr(b.joint)} gear="1"{limit}/>')
    lines += ["  </actuator>", "</mujoco>", ""]
    return "\n".join(lines)
