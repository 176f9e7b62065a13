"""Rigid-body dynamics of a ``RobotModel`` as CasADi functions: recursive Newton-Euler (inverse dynamics), the mass
matrix, the bias forces and the forward kinematics of any link.

Written from Featherstone's spatial-vector formulation (*Rigid Body Dynamics Algorithms*, 2008, ch. 5), with 3-vectors
instead of 6x6 matrices so that the SX graphs stay small. Motion vectors are (ω, v) with v the velocity of the body
frame's origin, forces (n, f) with n the moment about that origin, both in body coordinates; the base accelerates
by −gravity (the usual trick that puts gravity into every body's acceleration). Links joined by ``fixed`` joints are
merged into one body (masses, centres of mass and inertias combined, as Pinocchio does). A ``Payload`` is a point
mass at a fixed place on a link whose value is a symbolic input, entering the equations linearly.

``tests/test_robots_dynamics.py`` checks every function against Pinocchio at random states.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from .urdf import Inertial, Pose, RobotModel

GRAVITY = (0.0, 0.0, -9.81)


@dataclass(frozen=True)
class Payload:
    """A point mass on ``link`` at ``offset`` (3,) in the link frame [m]; its mass is an input of the functions."""

    link: str
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True, eq=False)
class _Body:
    """One moving joint and the links welded to its child: ``pre`` places the joint frame in the parent body's
    frame (constant), ``inertial`` the merged inertia in the body frame."""

    joint: str
    kind: str
    axis: np.ndarray
    parent: int  # index of the parent body, -1 for the fixed base
    pre: Pose
    inertial: Inertial


def _merge(parts: list[tuple[Pose, Inertial]]) -> Inertial:
    """The inertia of links (poses in one frame) welded together, in that frame."""
    mass = sum(i.mass for _, i in parts)
    if mass == 0:
        return Inertial.zero()
    coms = [p.rotation @ i.com + p.translation for p, i in parts]
    com = np.sum([i.mass * c for (_, i), c in zip(parts, coms, strict=True)], axis=0) / mass
    inertia = np.zeros((3, 3))
    for (p, i), c in zip(parts, coms, strict=True):
        d = c - com
        inertia += p.rotation @ i.inertia @ p.rotation.T + i.mass * (d @ d * np.eye(3) - np.outer(d, d))
    return Inertial(mass, com, inertia)


def _skew_rotation(axis: np.ndarray, q) -> ca.SX:
    """Rodrigues' rotation by ``q`` about the unit ``axis``; exact zeros where the axis is a coordinate axis."""
    k = ca.SX(np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]]))
    return ca.SX.eye(3) + ca.sin(q) * k + (1 - ca.cos(q)) * ca.mtimes(k, k)


class Dynamics:
    """The functions of ``model`` (gravity ``gravity`` in the root link's frame [m/s²]). With a ``payload`` every
    function that depends on inertia takes the payload mass [kg] as its last input.

    * ``inverse(q, qd, qdd[, m]) -> tau`` (n,): the joint forces that produce ``qdd``;
    * ``mass_matrix(q[, m]) -> M`` (n, n) and ``bias(q, qd[, m]) -> b`` (n,), with ``tau = M qdd + b``;
    * ``link_pose(link)``: a Function ``q -> (p (3,), R (3, 3))``, the link frame in the root frame;
    * ``forward(q, qd, tau[, m])``: numeric joint accelerations (a linear solve with the mass matrix, for
      simulation; optimisation uses ``inverse`` in implicit form).
    """

    def __init__(self, model: RobotModel, gravity=GRAVITY, payload: Payload | None = None) -> None:
        self.model, self.gravity, self.payload = model, np.asarray(gravity, dtype=float).reshape(3), payload
        if payload is not None:
            model.check_link(payload.link, "Payload")
        # which body every link belongs to, and its pose there
        where: dict[str, tuple[int, Pose]] = {model.root: (-1, Pose.identity())}
        bodies: list[dict] = []
        for j in model.joints:
            parent_body, parent_pose = where[j.parent]
            if j.type == "fixed":
                where[j.child] = (parent_body, parent_pose.compose(j.origin))
            else:
                bodies.append(dict(joint=j.name, kind=j.type, axis=j.axis, parent=parent_body,
                                   pre=parent_pose.compose(j.origin)))
                where[j.child] = (len(bodies) - 1, Pose.identity())
        parts: list[list[tuple[Pose, Inertial]]] = [[] for _ in bodies]
        for link, (b, pose) in where.items():
            if b >= 0:
                parts[b].append((pose, model.links[link].inertial))
        self.bodies = tuple(_Body(inertial=_merge(parts[i]), **b) for i, b in enumerate(bodies))
        self.link_body = where
        self.n = len(self.bodies)
        q, qd, qdd = (ca.SX.sym(s, self.n) for s in ("q", "qd", "qdd"))
        extra = [ca.SX.sym("m_payload")] if payload is not None else []
        m = extra[0] if extra else None
        names = ["q", "qd", "qdd"] + (["m_payload"] if extra else [])
        self.inverse = ca.Function("inverse_dynamics", [q, qd, qdd, *extra], [self._rnea(q, qd, qdd, m, True)],
                                   names, ["tau"])
        zero = ca.SX.zeros(self.n)
        columns = [self._rnea(q, zero, ca.SX(np.eye(self.n)[:, k]), m, False) for k in range(self.n)]
        self.mass_matrix = ca.Function("mass_matrix", [q, *extra], [ca.horzcat(*columns)], ["q", *names[3:]], ["M"])
        self.bias = ca.Function("bias", [q, qd, *extra], [self._rnea(q, qd, zero, m, True)],
                                ["q", "qd", *names[3:]], ["b"])
        self._poses: dict[str, ca.Function] = {}

    # -- kinematics -------------------------------------------------------------------------------------------
    def _relative(self, body: _Body, qi) -> tuple[ca.SX, ca.SX]:
        """(R, p): the body frame in its parent body's frame at joint value ``qi``."""
        r_pre, p_pre = ca.SX(body.pre.rotation), ca.SX(body.pre.translation)
        if body.kind == "prismatic":
            return r_pre, p_pre + ca.mtimes(r_pre, ca.SX(body.axis)) * qi
        return ca.mtimes(r_pre, _skew_rotation(body.axis, qi)), p_pre

    def _body_poses(self, q) -> list[tuple[ca.SX, ca.SX]]:
        out: list[tuple[ca.SX, ca.SX]] = []
        for i, body in enumerate(self.bodies):
            r_rel, p_rel = self._relative(body, q[i])
            if body.parent < 0:
                out.append((r_rel, p_rel))
            else:
                r_p, p_p = out[body.parent]
                out.append((ca.mtimes(r_p, r_rel), p_p + ca.mtimes(r_p, p_rel)))
        return out

    def link_pose(self, link: str) -> ca.Function:
        """``q -> (p, R)``: the frame of ``link`` in the root link's frame."""
        if link not in self._poses:
            self.model.check_link(link, "link_pose")
            q = ca.SX.sym("q", self.n)
            b, pose = self.link_body[link]
            if b < 0:
                r, p = ca.SX(pose.rotation), ca.SX(pose.translation)
            else:
                r_b, p_b = self._body_poses(q)[b]
                r, p = ca.mtimes(r_b, ca.SX(pose.rotation)), p_b + ca.mtimes(r_b, ca.SX(pose.translation))
            self._poses[link] = ca.Function(f"pose_{link}", [q], [p, r], ["q"], ["p", "R"])
        return self._poses[link]

    def points(self, link: str, points: np.ndarray) -> ca.Function:
        """``q -> P`` (3, k): the link-frame ``points`` (3, k) in the root frame."""
        q = ca.SX.sym("q", self.n)
        p, r = self.link_pose(link)(q)
        pts = np.asarray(points, dtype=float).reshape(3, -1)
        return ca.Function(f"points_{link}", [q], [ca.mtimes(r, ca.SX(pts)) + ca.repmat(p, 1, pts.shape[1])],
                           ["q"], ["P"])

    # -- dynamics ---------------------------------------------------------------------------------------------
    def _pieces(self, i: int, m_payload) -> list[tuple[Any, ca.SX, ca.SX]]:
        """Body ``i``'s inertia as (mass, com, rotational inertia about the com) pieces; the payload is one."""
        ine = self.bodies[i].inertial
        out: list[tuple[Any, ca.SX, ca.SX]] = [(ine.mass, ca.SX(ine.com), ca.SX(ine.inertia))] if ine.mass > 0 else []
        if self.payload is not None and m_payload is not None:
            b, pose = self.link_body[self.payload.link]
            if b == i:
                com = pose.rotation @ np.asarray(self.payload.offset, dtype=float) + pose.translation
                out.append((m_payload, ca.SX(com), ca.SX.zeros(3, 3)))
        return out

    def _rnea(self, q, qd, qdd, m_payload, with_gravity: bool) -> ca.SX:
        n = self.n
        w: list[ca.SX] = []
        v: list[ca.SX] = []
        dw: list[ca.SX] = []
        dv: list[ca.SX] = []
        n_f: list[ca.SX] = []
        f_f: list[ca.SX] = []
        rel: list[tuple[ca.SX, ca.SX]] = []
        gravity = ca.SX(-self.gravity if with_gravity else np.zeros(3))
        for i, body in enumerate(self.bodies):
            r_rel, p_rel = self._relative(body, q[i])
            rel.append((r_rel, p_rel))
            e = r_rel.T
            if body.parent < 0:
                wp, vp, dwp, dvp = ca.SX.zeros(3), ca.SX.zeros(3), ca.SX.zeros(3), gravity
            else:
                k = body.parent
                wp, vp, dwp, dvp = w[k], v[k], dw[k], dv[k]
            s_ang, s_lin = ((ca.SX.zeros(3), ca.SX(body.axis)) if body.kind == "prismatic"
                            else (ca.SX(body.axis), ca.SX.zeros(3)))
            wi = ca.mtimes(e, wp) + s_ang * qd[i]
            vi = ca.mtimes(e, vp + ca.cross(wp, p_rel)) + s_lin * qd[i]
            # a = X a_p + S qdd + v × (S qd)
            dwi = ca.mtimes(e, dwp) + s_ang * qdd[i] + ca.cross(wi, s_ang * qd[i])
            dvi = (ca.mtimes(e, dvp + ca.cross(dwp, p_rel)) + s_lin * qdd[i]
                   + ca.cross(vi, s_ang * qd[i]) + ca.cross(wi, s_lin * qd[i]))
            ni, fi = ca.SX.zeros(3), ca.SX.zeros(3)
            for mass, c, inertia in self._pieces(i, m_payload):
                # I a + v ×* (I v) for a piece of mass m at c with inertia inertia about c
                h_lin = mass * (vi - ca.cross(c, wi))
                h_ang = ca.mtimes(inertia, wi) + ca.cross(c, h_lin)
                a_lin = mass * (dvi - ca.cross(c, dwi))
                a_ang = ca.mtimes(inertia, dwi) + ca.cross(c, a_lin)
                ni = ni + a_ang + ca.cross(wi, h_ang) + ca.cross(vi, h_lin)
                fi = fi + a_lin + ca.cross(wi, h_lin)
            w.append(wi)
            v.append(vi)
            dw.append(dwi)
            dv.append(dvi)
            n_f.append(ni)
            f_f.append(fi)
        tau = [None] * n
        for i in reversed(range(n)):
            body = self.bodies[i]
            tau[i] = ca.dot(ca.SX(body.axis), f_f[i] if body.kind == "prismatic" else n_f[i])
            if body.parent >= 0:
                r_rel, p_rel = rel[i]
                f_parent = ca.mtimes(r_rel, f_f[i])
                n_f[body.parent] = n_f[body.parent] + ca.mtimes(r_rel, n_f[i]) + ca.cross(p_rel, f_parent)
                f_f[body.parent] = f_f[body.parent] + f_parent
        return ca.vertcat(*tau) if n else ca.SX(0, 1)

    def inputs(self, m_payload) -> list:
        """The trailing inputs of the inertia-dependent functions: [m] with a payload (a number or a symbol),
        [] without."""
        if self.payload is None:
            return []
        if m_payload is None:
            raise ValueError(f"Dynamics of {self.model.name!r} has a payload on {self.payload.link!r}: give its mass")
        return [m_payload]

    def forward(self, q, qd, tau, m_payload: float | None = None) -> np.ndarray:
        """Numeric joint accelerations ``M⁻¹ (tau − b)``."""
        extra = self.inputs(m_payload)
        mass = np.array(self.mass_matrix(q, *extra))
        return np.linalg.solve(mass, np.asarray(tau, dtype=float).reshape(-1)
                               - np.array(self.bias(q, qd, *extra)).reshape(-1))
