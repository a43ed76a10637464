"""Pinocchio's dynamics as named CasADi functions, built once per model.

The ``pin`` wheel on PyPI has no ``pinocchio.casadi``, so this module transcribes
the recursive Newton-Euler algorithm (and forward kinematics, centre of mass and
joint wrenches) by walking a Pinocchio model: its joint placements, joint axes
and body inertias. It is generic over revolute joints and is checked against
numeric Pinocchio in the tests. ``pinocchio.casadi`` (conda-forge builds) is
not used even where it is importable.

All functions take the payload mass ``m_load`` [kg], a point mass held at the
grip frame, and ``f_grip`` [N], an external force on the hand at the grip,
expressed in the world frame (x forward, y left, z up).
"""

from __future__ import annotations

import functools
import hashlib
from collections.abc import Sequence

import casadi as ca
import numpy as np

from liftsim.body import spatial as sp
from liftsim.body.model import GRAVITY, POINT_NAMES
from liftsim.errors import ModelError


def joint_axis(joint: object) -> np.ndarray:
    """Unit rotation axis of a 1-dof revolute Pinocchio joint, in its own frame.

    Read from the joint's motion subspace, so every revolute flavour (RX, RY, RZ,
    unaligned) is handled alike; anything with a linear part is refused.
    """
    if joint.nq != 1 or joint.nv != 1:
        raise ModelError(f"joint type {joint.shortname()} is not supported: nq = nv = 1 needed")
    jdata = joint.createData()
    joint.calc(jdata, np.zeros(1))
    motion = np.array(jdata.S, dtype=float).reshape(6)
    if np.linalg.norm(motion[:3]) > 1e-12 or np.linalg.norm(motion[3:]) < 1e-12:
        raise ModelError(f"joint type {joint.shortname()} is not revolute")
    return motion[3:] / np.linalg.norm(motion[3:])


def _placement(se3: object) -> sp.Pair:
    return ca.SX(ca.DM(np.array(se3.rotation))), ca.SX(ca.DM(np.array(se3.translation)))


class Dynamics:
    """CasADi dynamics of a fixed-base, revolute-joint Pinocchio model.

    Build one per model with :func:`dynamics_for`; every ``casadi.Function`` is
    built on first use and then reused.

    Args:
        model: a ``pinocchio.Model`` whose joints are all revolute
        grip_frame: name of the frame where the payload and ``f_grip`` act
        point_frames: names of the frames whose kinematics are wanted
    """

    def __init__(self, model: object, grip_frame: str, point_frames: Sequence[str]) -> None:
        self.model = model
        self.nq = int(model.nq)
        if model.nv != self.nq or model.njoints != self.nq + 1:
            raise ModelError("only models of 1-dof revolute joints are supported")
        self.axes = [None] + [joint_axis(model.joints[i]) for i in range(1, model.njoints)]
        self.parents = [int(p) for p in model.parents]
        self.point_frames = tuple(point_frames)
        self.grip_frame = grip_frame
        grip = model.frames[model.getFrameId(grip_frame)]
        self.grip_joint = int(grip.parentJoint)
        self.grip_point = np.array(grip.placement.translation)

    @functools.cached_property
    def fingerprint(self) -> str:
        """A hash of the body's numbers: joint placements, inertias, frames, limits.

        Equal fingerprints mean equal dynamics expressions, which is what lets a
        built problem be stored and reused (:mod:`liftsim.ocp.kernel_store`).
        """
        m = self.model
        digest = hashlib.sha256()
        parts = [np.asarray(self.parents, dtype=float)]
        for i in range(m.njoints):
            inertia = m.inertias[i]
            parts += [m.jointPlacements[i].homogeneous, np.atleast_1d(inertia.mass),
                      inertia.lever, inertia.inertia]
        for frame in m.frames:
            digest.update(f"{frame.name}:{int(frame.parentJoint)}".encode())
            parts.append(frame.placement.homogeneous)
        parts += [m.lowerPositionLimit, m.upperPositionLimit, m.velocityLimit]
        for part in parts:
            digest.update(np.ascontiguousarray(part, dtype=np.float64).tobytes())
        digest.update(f"{self.grip_frame}|{','.join(self.point_frames)}".encode())
        return digest.hexdigest()

    # -- the walk -----------------------------------------------------------------
    def _forward(self, q: ca.SX, v: ca.SX, a: ca.SX, base_acc: ca.SX) -> dict:
        """Forward pass: placements, spatial velocities and accelerations per joint."""
        model = self.model
        zero = ca.SX.zeros(3)
        lim = [None] * model.njoints  # parent <- joint placement
        omi = [None] * model.njoints  # world <- joint placement
        vel = [None] * model.njoints
        acc = [None] * model.njoints
        omi[0] = (ca.SX.eye(3), zero)
        vel[0] = (zero, zero)
        acc[0] = (base_acc, zero)
        for i in range(1, model.njoints):
            k = i - 1
            axis = ca.SX(ca.DM(self.axes[i]))
            fixed = _placement(model.jointPlacements[i])
            lim[i] = sp.compose(fixed, (sp.axis_rotation(self.axes[i], q[k]), zero))
            parent = self.parents[i]
            omi[i] = sp.compose(omi[parent], lim[i])
            joint_vel = (zero, axis * v[k])
            vel[i] = sp.add(sp.motion_act_inv(lim[i], vel[parent]), joint_vel)
            acc[i] = sp.add(
                sp.add(sp.motion_act_inv(lim[i], acc[parent]), (zero, axis * a[k])),
                sp.motion_cross(vel[i], joint_vel),
            )
        return {"lim": lim, "omi": omi, "vel": vel, "acc": acc}

    def _wrenches(self, q: ca.SX, v: ca.SX, a: ca.SX, m_load: ca.SX, f_grip: ca.SX) -> list:
        """Backward pass: the wrench each joint transmits to its subtree, in its frame."""
        model = self.model
        fwd = self._forward(q, v, a, ca.SX(ca.DM([0.0, 0.0, GRAVITY])))
        forces: list = [None] * model.njoints
        for i in range(1, model.njoints):
            inertia = model.inertias[i]
            forces[i] = sp.add(
                sp.inertia_times(
                    inertia.mass, ca.DM(np.array(inertia.lever)), ca.DM(np.array(inertia.inertia)),
                    fwd["acc"][i],
                ),
                sp.force_cross(
                    fwd["vel"][i],
                    sp.inertia_times(
                        inertia.mass, ca.DM(np.array(inertia.lever)),
                        ca.DM(np.array(inertia.inertia)), fwd["vel"][i],
                    ),
                ),
            )
        # The load is a point mass at the grip: its inertia adds to the hand's body.
        j = self.grip_joint
        r = ca.DM(self.grip_point)
        zero3 = ca.DM.zeros(3, 3)
        load_momentum = sp.inertia_times(m_load, r, zero3, fwd["vel"][j])
        load = sp.add(
            sp.inertia_times(m_load, r, zero3, fwd["acc"][j]),
            sp.force_cross(fwd["vel"][j], load_momentum),
        )
        # The external force acts at the grip; it relieves the joints.
        f_local = ca.mtimes(fwd["omi"][j][0].T, f_grip)
        external = (f_local, ca.cross(r, f_local))
        forces[j] = sp.add(sp.add(forces[j], load), sp.scale(external, -1.0))
        for i in range(model.njoints - 1, 0, -1):
            parent = self.parents[i]
            if parent > 0:
                forces[parent] = sp.add(forces[parent], sp.force_act(fwd["lim"][i], forces[i]))
        return forces

    # -- named functions ------------------------------------------------------------
    def _symbols(self) -> tuple[ca.SX, ...]:
        n = self.nq
        return (ca.SX.sym("q", n), ca.SX.sym("v", n), ca.SX.sym("a", n),
                ca.SX.sym("m_load"), ca.SX.sym("f_grip", 3))

    @functools.cached_property
    def rnea(self) -> ca.Function:
        """``tau = rnea(q, v, a, m_load, f_grip)``: joint torques [N m]."""
        q, v, a, m_load, f_grip = self._symbols()
        forces = self._wrenches(q, v, a, m_load, f_grip)
        tau = ca.vertcat(*[
            ca.dot(ca.DM(self.axes[i]), forces[i][1]) for i in range(1, self.model.njoints)
        ])
        return ca.Function("rnea", [q, v, a, m_load, f_grip], [tau],
                           ["q", "v", "a", "m_load", "f_grip"], ["tau"])

    @functools.cached_property
    def joint_wrenches(self) -> ca.Function:
        """``W = joint_wrenches(q, v, a, m_load, f_grip)``: wrenches through the joints.

        Column i of the 6 x n result is the wrench (force [N]; moment [N m]) joint i
        transmits to its subtree, in joint i's frame, like ``pinocchio.Data.f``.
        """
        q, v, a, m_load, f_grip = self._symbols()
        forces = self._wrenches(q, v, a, m_load, f_grip)
        wrench = ca.horzcat(*[ca.vertcat(*forces[i]) for i in range(1, self.model.njoints)])
        return ca.Function("joint_wrenches", [q, v, a, m_load, f_grip], [wrench],
                           ["q", "v", "a", "m_load", "f_grip"], ["wrench"])

    @functools.cached_property
    def joint_placements(self) -> ca.Function:
        """``(R, p) = joint_placements(q)``: world placement of every joint frame.

        ``R`` is 3 x 3n (rotations side by side), ``p`` is 3 x n [m].
        """
        q = ca.SX.sym("q", self.nq)
        zero = ca.SX.zeros(self.nq)
        fwd = self._forward(q, zero, zero, ca.SX.zeros(3))
        rot = ca.horzcat(*[fwd["omi"][i][0] for i in range(1, self.model.njoints)])
        pos = ca.horzcat(*[fwd["omi"][i][1] for i in range(1, self.model.njoints)])
        return ca.Function("joint_placements", [q], [rot, pos], ["q"], ["R", "p"])

    @functools.cached_property
    def points(self) -> ca.Function:
        """``(p, pd, pdd) = points(q, v, a)``: kinematics of the point frames.

        World position [m], velocity [m/s] and classical acceleration [m/s^2],
        each 3 x len(point_frames).
        """
        q, v, a, _, _ = self._symbols()
        fwd = self._forward(q, v, a, ca.SX.zeros(3))
        cols: tuple[list, list, list] = ([], [], [])
        for name in self.point_frames:
            frame = self.model.frames[self.model.getFrameId(name)]
            j = int(frame.parentJoint)
            r = ca.DM(np.array(frame.placement.translation))
            rot, pos = fwd["omi"][j]
            cols[0].append(pos + ca.mtimes(rot, r))
            if j == 0:
                cols[1].append(ca.SX.zeros(3))
                cols[2].append(ca.SX.zeros(3))
                continue
            cols[1].append(ca.mtimes(rot, sp.point_velocity(fwd["vel"][j], r)))
            cols[2].append(
                ca.mtimes(rot, sp.point_classical_acceleration(fwd["vel"][j], fwd["acc"][j], r))
            )
        return ca.Function("points", [q, v, a], [ca.horzcat(*c) for c in cols],
                           ["q", "v", "a"], ["p", "pd", "pdd"])

    @functools.lru_cache(maxsize=8)  # noqa: B019 - one Dynamics per model, kept for its life
    def positions(self, names: tuple[str, ...]) -> ca.Function:
        """``p = positions(q)``: world positions (3 x len(names)) of some point frames [m]."""
        q = ca.SX.sym("q", self.nq)
        zero = ca.SX.zeros(self.nq)
        fwd = self._forward(q, zero, zero, ca.SX.zeros(3))
        cols = []
        for name in names:
            frame = self.model.frames[self.model.getFrameId(name)]
            rot, pos = fwd["omi"][int(frame.parentJoint)]
            cols.append(pos + ca.mtimes(rot, ca.DM(np.array(frame.placement.translation))))
        return ca.Function("positions_" + "_".join(names), [q], [ca.horzcat(*cols)], ["q"], ["p"])

    @functools.cached_property
    def com(self) -> ca.Function:
        """``(c_body, c_total) = com(q, m_load)``: centres of mass in the world frame [m].

        ``c_body`` is the whole body's (feet included), ``c_total`` adds the load.
        """
        q = ca.SX.sym("q", self.nq)
        m_load = ca.SX.sym("m_load")
        zero = ca.SX.zeros(self.nq)
        fwd = self._forward(q, zero, zero, ca.SX.zeros(3))
        moment = ca.SX.zeros(3)
        total = 0.0
        for i in range(self.model.njoints):
            inertia = self.model.inertias[i]
            rot, pos = fwd["omi"][i]
            moment += inertia.mass * (pos + ca.mtimes(rot, ca.DM(np.array(inertia.lever))))
            total += inertia.mass
        rot, pos = fwd["omi"][self.grip_joint]
        grip = pos + ca.mtimes(rot, ca.DM(self.grip_point))
        body = moment / total
        with_load = (moment + m_load * grip) / (total + m_load)
        return ca.Function("com", [q, m_load], [body, with_load], ["q", "m_load"],
                           ["c_body", "c_total"])


@functools.lru_cache(maxsize=64)
def _cached(key: tuple, model: object, grip: str, points: tuple[str, ...]) -> Dynamics:
    del key
    return Dynamics(model, grip, points)


def dynamics_for(human: object) -> Dynamics:
    """Return the (cached) :class:`Dynamics` of a :class:`~liftsim.model.HumanModel`."""
    return _cached((human.height, human.mass), human.model, "grip", POINT_NAMES)
