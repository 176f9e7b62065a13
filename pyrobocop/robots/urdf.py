"""A URDF file read into a rigid-body model: links, joints, inertias, limits and collision boxes.

Parsed with ``xml.etree`` (no dependency). Supported: one kinematic tree (every link has at most one parent joint,
one root), joints ``fixed``, ``revolute``, ``continuous`` and ``prismatic`` with ``<origin xyz rpy>``, ``<axis>``
(normalised; default x) and ``<limit lower upper effort velocity>``; ``<inertial>`` with ``<origin xyz rpy>``,
``<mass>`` and ``<inertia>`` (about the centre of mass, in the inertial frame). ``floating`` and ``planar`` joints
and ``<mimic>`` raise a ``ProblemDefinitionError`` (the arms this package models are fixed-base and fully actuated).
Collision geometry (``box``, ``cylinder``, ``sphere``) is kept as boxes (a cylinder's and a sphere's bounding box)
for obstacle avoidance and drawing; meshes are skipped (give ``LinkBox``es of your own, see ``arm.py``).

Units are the URDF's: metres, radians, kilograms, newtons and newton-metres.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Literal, cast

import numpy as np

from ..errors import ProblemDefinitionError

JointType = Literal["fixed", "revolute", "continuous", "prismatic"]
MOVING: tuple[JointType, ...] = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True, eq=False)
class Pose:
    """A rigid transform: ``rotation`` (3, 3) and ``translation`` (3,); maps child coordinates to parent ones."""

    rotation: np.ndarray
    translation: np.ndarray

    @staticmethod
    def identity() -> Pose:
        return Pose(np.eye(3), np.zeros(3))

    @staticmethod
    def from_xyz_rpy(xyz, rpy) -> Pose:
        return Pose(rpy_matrix(rpy), np.asarray(xyz, dtype=float).reshape(3))

    def compose(self, other: Pose) -> Pose:
        """``self ∘ other``: first ``other`` (child of self's child), then ``self``."""
        return Pose(self.rotation @ other.rotation, self.rotation @ other.translation + self.translation)

    def matrix(self) -> np.ndarray:
        out = np.eye(4)
        out[:3, :3], out[:3, 3] = self.rotation, self.translation
        return out


def rpy_matrix(rpy) -> np.ndarray:
    """URDF's fixed-axis roll-pitch-yaw: ``R = Rz(yaw) Ry(pitch) Rx(roll)``."""
    r, p, y = (float(v) for v in np.asarray(rpy, dtype=float).reshape(3))
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


@dataclass(frozen=True, eq=False)
class Inertial:
    """Mass [kg], centre of mass ``com`` (3,) in the link frame [m], rotational inertia ``inertia`` (3, 3) about the
    centre of mass in link-frame axes [kg m²]."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray

    @staticmethod
    def zero() -> Inertial:
        return Inertial(0.0, np.zeros(3), np.zeros((3, 3)))


@dataclass(frozen=True, eq=False)
class Box:
    """A box on a link: centre pose in the link frame and half extents (3,) [m]."""

    pose: Pose
    half_extents: np.ndarray

    def vertices(self) -> np.ndarray:
        """The 8 corners (3, 8) in the link frame."""
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float).T
        return self.pose.rotation @ (signs * self.half_extents[:, None]) + self.pose.translation[:, None]


@dataclass(frozen=True, eq=False)
class Link:
    name: str
    inertial: Inertial
    boxes: tuple[Box, ...]


@dataclass(frozen=True, eq=False)
class Joint:
    """A joint: ``origin`` places the joint (= child link) frame in the parent link frame at q = 0; ``axis`` a unit
    vector in the joint frame. Limits are ±inf where the file gives none (``continuous`` has no position limits)."""

    name: str
    type: JointType
    parent: str
    child: str
    origin: Pose
    axis: np.ndarray
    lower: float
    upper: float
    effort: float
    velocity: float


@dataclass(frozen=True, eq=False)
class RobotModel:
    """A fixed-base kinematic tree. ``joints`` are in topological order (every joint after its parent's);
    ``moving`` are the names of the revolute, continuous and prismatic joints in that order: the generalised
    coordinates q, one per moving joint."""

    name: str
    root: str
    links: dict[str, Link]
    joints: tuple[Joint, ...]

    @property
    def moving(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints if j.type in MOVING)

    @property
    def n(self) -> int:
        return len(self.moving)

    def joint(self, name: str) -> Joint:
        for j in self.joints:
            if j.name == name:
                return j
        raise KeyError(f"{self.name}: no joint {name!r} (joints: {', '.join(j.name for j in self.joints)})")

    def check_link(self, link: str, what: str) -> str:
        if link not in self.links:
            raise ProblemDefinitionError(f"{what}: the robot {self.name!r} has no link {link!r} "
                                         f"(links: {', '.join(self.links)})")
        return link

    def limits(self) -> dict[str, np.ndarray]:
        """Per moving joint: ``lower``, ``upper`` [rad or m], ``velocity`` [rad/s or m/s], ``effort`` [N m or N]."""
        js = [self.joint(n) for n in self.moving]
        return {k: np.array([getattr(j, k) for j in js], dtype=float) for k in ("lower", "upper", "velocity",
                                                                                  "effort")}

    def units(self) -> tuple[tuple[str, str, str], ...]:
        """Per moving joint: the units of q, q̇ and the effort."""
        return tuple(("m", "m/s", "N") if self.joint(n).type == "prismatic" else ("rad", "rad/s", "N m")
                     for n in self.moving)


def _floats(text: str | None, n: int, default: float, where: str) -> np.ndarray:
    if text is None:
        return np.full(n, default)
    try:
        values = np.array([float(v) for v in text.split()])
    except ValueError:
        raise ProblemDefinitionError(f"URDF {where}: expected {n} numbers, got {text!r}") from None
    if values.shape != (n,) or not np.all(np.isfinite(values)):
        raise ProblemDefinitionError(f"URDF {where}: expected {n} finite numbers, got {text!r}")
    return values


def _pose(element: ET.Element | None, where: str) -> Pose:
    if element is None:
        return Pose.identity()
    return Pose.from_xyz_rpy(_floats(element.get("xyz"), 3, 0.0, f"{where} origin xyz"),
                             _floats(element.get("rpy"), 3, 0.0, f"{where} origin rpy"))


def _attr(element: ET.Element, name: str, where: str, default: float | None = None) -> float:
    text = element.get(name)
    if text is None:
        if default is None:
            raise ProblemDefinitionError(f"URDF {where}: missing attribute {name!r}")
        return default
    try:
        return float(text)
    except ValueError:
        raise ProblemDefinitionError(f"URDF {where}: attribute {name}={text!r} is not a number") from None


def _inertial(element: ET.Element | None, where: str) -> Inertial:
    if element is None:
        return Inertial.zero()
    pose = _pose(element.find("origin"), f"{where} inertial")
    mass_el, inertia_el = element.find("mass"), element.find("inertia")
    mass = 0.0 if mass_el is None else _attr(mass_el, "value", f"{where} mass")
    if mass < 0:
        raise ProblemDefinitionError(f"URDF {where}: mass {mass} < 0")
    if inertia_el is None:
        inertia = np.zeros((3, 3))
    else:
        i = {k: _attr(inertia_el, k, f"{where} inertia", 0.0) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        inertia = np.array([[i["ixx"], i["ixy"], i["ixz"]], [i["ixy"], i["iyy"], i["iyz"]],
                            [i["ixz"], i["iyz"], i["izz"]]])
    # the inertial frame may be rotated: express the inertia in link axes
    return Inertial(mass, pose.translation, pose.rotation @ inertia @ pose.rotation.T)


def _boxes(link: ET.Element, where: str) -> tuple[Box, ...]:
    out = []
    for collision in link.findall("collision"):
        pose = _pose(collision.find("origin"), f"{where} collision")
        geometry = collision.find("geometry")
        if geometry is None:
            continue
        if (box := geometry.find("box")) is not None:
            half = _floats(box.get("size"), 3, 0.0, f"{where} box size") / 2
        elif (cyl := geometry.find("cylinder")) is not None:  # bounding box, axis along z
            r, length = _attr(cyl, "radius", f"{where} cylinder"), _attr(cyl, "length", f"{where} cylinder")
            half = np.array([r, r, length / 2])
        elif (sphere := geometry.find("sphere")) is not None:
            half = np.full(3, _attr(sphere, "radius", f"{where} sphere"))
        else:
            continue  # meshes: not modelled (see the module docstring)
        out.append(Box(pose, half))
    return tuple(out)


def load_urdf(source: str | Path, locked: Mapping[str, float] | None = None) -> RobotModel:
    """The robot of a URDF file path or of URDF text (a string starting with ``<``).

    ``locked``: joints held at a value (e.g. a gripper's fingers), which become fixed joints (their ``<mimic>``
    is then ignored)."""
    locked = dict(locked or {})
    text = str(source)
    if text.lstrip().startswith("<"):
        where, xml = "string", text
    else:
        path = Path(source)
        if not path.is_file():
            raise ProblemDefinitionError(f"load_urdf: no such file {path}")
        where, xml = str(path), path.read_text()
    try:
        root = ET.fromstring(xml)
    except ET.ParseError as exc:
        raise ProblemDefinitionError(f"load_urdf({where}): not valid XML ({exc})") from None
    if root.tag != "robot":
        raise ProblemDefinitionError(f"load_urdf({where}): the root element is <{root.tag}>, expected <robot>")
    links = {}
    for el in root.findall("link"):
        name = el.get("name")
        if not name:
            raise ProblemDefinitionError(f"load_urdf({where}): a <link> has no name")
        if name in links:
            raise ProblemDefinitionError(f"load_urdf({where}): link {name!r} is defined twice")
        links[name] = Link(name, _inertial(el.find("inertial"), f"link {name!r}"), _boxes(el, f"link {name!r}"))
    joints: dict[str, Joint] = {}
    for el in root.findall("joint"):
        name, kind = el.get("name"), el.get("type")
        w = f"joint {name!r}"
        if name is None:
            raise ProblemDefinitionError(f"load_urdf({where}): a <joint> has no name")
        if kind not in ("fixed", *MOVING):
            raise ProblemDefinitionError(f"load_urdf({where}): {w} has type {kind!r}; supported: fixed, revolute, "
                                         "continuous, prismatic (fixed-base arms)")
        if el.find("mimic") is not None and name not in locked:
            raise ProblemDefinitionError(f"load_urdf({where}): {w} has <mimic>, which is not supported")
        parent, child = el.find("parent"), el.find("child")
        if parent is None or child is None:
            raise ProblemDefinitionError(f"load_urdf({where}): {w} lacks <parent> or <child>")
        p, c = parent.get("link"), child.get("link")
        for link in (p, c):
            if link not in links:
                raise ProblemDefinitionError(f"load_urdf({where}): {w} names link {link!r}, which is not defined")
        assert p is not None and c is not None  # both are keys of links
        axis_el = el.find("axis")
        # URDF's default axis is x
        axis = np.array([1.0, 0.0, 0.0]) if axis_el is None else _floats(axis_el.get("xyz"), 3, 0.0, f"{w} axis")
        if kind != "fixed" and np.linalg.norm(axis) == 0:
            raise ProblemDefinitionError(f"load_urdf({where}): {w} has a zero axis")
        axis = axis / np.linalg.norm(axis) if np.linalg.norm(axis) else axis
        limit = el.find("limit")
        lower, upper, effort, velocity = -np.inf, np.inf, np.inf, np.inf
        if limit is not None:
            effort = _attr(limit, "effort", f"{w} limit", np.inf)
            velocity = _attr(limit, "velocity", f"{w} limit", np.inf)
            if kind != "continuous":
                lower, upper = _attr(limit, "lower", f"{w} limit", 0.0), _attr(limit, "upper", f"{w} limit", 0.0)
        if kind in ("revolute", "prismatic") and limit is None:
            raise ProblemDefinitionError(f"load_urdf({where}): {w} ({kind}) has no <limit> (URDF requires one)")
        if lower > upper:
            raise ProblemDefinitionError(f"load_urdf({where}): {w} has lower limit {lower} > upper {upper}")
        if c in {j.child for j in joints.values()}:
            raise ProblemDefinitionError(f"load_urdf({where}): link {c!r} has two parent joints (not a tree)")
        origin = _pose(el.find("origin"), w)
        if name in locked:
            value = float(locked.pop(name))
            if kind == "prismatic":
                motion = Pose(np.eye(3), axis * value)
            elif kind == "fixed":
                raise ProblemDefinitionError(f"load_urdf({where}): locked names {w}, which is fixed already")
            else:
                k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
                motion = Pose(np.eye(3) + math.sin(value) * k + (1 - math.cos(value)) * k @ k, np.zeros(3))
            origin, kind = origin.compose(motion), "fixed"
        joints[name] = Joint(name, cast(JointType, kind), p, c, origin, axis, lower, upper, effort, velocity)
    if locked:
        raise ProblemDefinitionError(f"load_urdf({where}): locked names unknown joints {sorted(locked)}")
    children = {j.child for j in joints.values()}
    roots = [name for name in links if name not in children]
    if len(roots) != 1:
        raise ProblemDefinitionError(f"load_urdf({where}): expected one root link, found {roots}")
    ordered, frontier = [], [roots[0]]
    while frontier:  # breadth-first from the root: parents before children
        link = frontier.pop(0)
        for j in joints.values():
            if j.parent == link:
                ordered.append(j)
                frontier.append(j.child)
    if len(ordered) != len(joints):
        raise ProblemDefinitionError(f"load_urdf({where}): the joints do not form one tree (a cycle?)")
    return RobotModel(root.get("name", "robot"), roots[0], links, tuple(ordered))


def example_robot_data(relative: str) -> Path:
    """A file of the ``example-robot-data`` wheel (its robots folder), e.g.
    ``"panda_description/urdf/panda.urdf"``; ``ImportError`` when the package is not installed."""
    from importlib import metadata

    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        raise ImportError("example-robot-data is not installed (pip install example-robot-data, a 131 MB wheel)"
                          ) from None
    path = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))) / relative
    if not path.is_file():
        raise ImportError(f"example-robot-data {dist.version} has no {relative}")
    return path
