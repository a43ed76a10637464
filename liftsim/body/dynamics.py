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
from collections.abc import Sequence

import casadi as ca
import numpy as np

from liftsim.body import spatial as sp
from liftsim.body.model import GRAVITY, POINT_NAMES
from liftsim.body.numbers import BodyNumbers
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


class Dynamics:
    """CasADi dynamics of a fixed-base, revolute-joint Pinocchio model.

    Build one per model with :func:`dynamics_for`; every ``casadi.Function`` is
    built on first use and then reused. The model's numbers (offsets, masses,
    inertias) are constants of the functions; :attr:`parametric` is the twin
    whose functions take them as a last input ``body`` instead
    (:mod:`liftsim.body.numbers`), the same for every subject of a template.

    Args:
        model: a ``pinocchio.Model`` whose joints are all revolute
        grip_frame: name of the frame where the payload and ``f_grip`` act
        point_frames: names of the frames whose kinematics are wanted
        parametric: whether the numbers are an input (see :attr:`parametric`)
    """

    def __init__(self, model: object, grip_frame: str, point_frames: Sequence[str],
                 parametric: bool = False) -> None:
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
        self.numbers = BodyNumbers(model, (*self.point_frames, grip_frame))
        self.is_parametric = parametric
        self._body = ca.SX.sym("body", self.numbers.size) if parametric else None
        self._nums = self.numbers.unpack(self._body)

    @functools.cached_property
    def parametric(self) -> Dynamics:
        """The twin whose functions take the body's numbers as a last input ``body``.

        Pass ``numbers.values`` of the subject's own :class:`Dynamics`; the twin of
        any subject of the same template gives the same functions
        (``numbers.template``).
        """
        if self.is_parametric:
            return self
        return Dynamics(self.model, self.grip_frame, self.point_frames, parametric=True)

    def _function(self, name: str, inputs: list, outputs: list, names_in: list[str],
                  names_out: list[str]) -> ca.Function:
        """A named function, with the ``body`` input last in the parametric twin."""
        if self._body is not None:
            inputs, names_in = [*inputs, self._body], [*names_in, "body"]
        return ca.Function(name, inputs, outputs, names_in, names_out)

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
            fixed = (ca.SX(ca.DM(np.array(model.jointPlacements[i].rotation))),
                     ca.SX(self._nums.translation[i]))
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
        nums = self._nums
        forces: list = [None] * model.njoints
        for i in range(1, model.njoints):
            body = (nums.mass[i], nums.lever[i], nums.inertia[i])
            forces[i] = sp.add(
                sp.inertia_times(*body, fwd["acc"][i]),
                sp.force_cross(fwd["vel"][i], sp.inertia_times(*body, fwd["vel"][i])),
            )
        # The load is a point mass at the grip: its inertia adds to the hand's body.
        j = self.grip_joint
        r = nums.frame[self.grip_frame]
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
        return self._function("rnea", [q, v, a, m_load, f_grip], [tau],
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
        return self._function("joint_wrenches", [q, v, a, m_load, f_grip], [wrench],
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
        return self._function("joint_placements", [q], [rot, pos], ["q"], ["R", "p"])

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
            r = self._nums.frame[name]
            rot, pos = fwd["omi"][j]
            cols[0].append(pos + ca.mtimes(rot, r))
            if j == 0:
                cols[1].append(ca.SX.zeros(3))
                cols[2].append(ca.SX.zeros(3))
                continue
            cols[1].append(ca.mtimes(rot, sp.point_velocity(fwd["vel"][j], r)))
            cols[2].append(_point_acceleration(fwd, j, r))
        return self._function("points", [q, v, a], [ca.horzcat(*c) for c in cols],
                              ["q", "v", "a"], ["p", "pd", "pdd"])

    @functools.cached_property
    def grip_acceleration(self) -> ca.Function:
        """``acc = grip_acceleration(q, v, a)``: the grip's classical acceleration [m/s^2].

        In the world frame (3 x 1): the acceleration of the payload. It comes
        from the RNEA's own forward pass (gravity as the base's acceleration,
        taken off at the end), so that a stage using both evaluates that pass
        once after common subexpressions are merged.
        """
        q, v, a, _, _ = self._symbols()
        gravity = ca.SX(ca.DM([0.0, 0.0, GRAVITY]))
        fwd = self._forward(q, v, a, gravity)
        acc = _point_acceleration(fwd, self.grip_joint, self._nums.frame[self.grip_frame])
        return self._function("grip_acceleration", [q, v, a], [acc - gravity],
                              ["q", "v", "a"], ["acc"])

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
            cols.append(pos + ca.mtimes(rot, self._frame_offset(name)))
        return self._function("positions_" + "_".join(names), [q], [ca.horzcat(*cols)],
                              ["q"], ["p"])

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
        nums = self._nums
        for i in range(self.model.njoints):
            rot, pos = fwd["omi"][i]
            moment += nums.mass[i] * (pos + ca.mtimes(rot, nums.lever[i]))
            total += nums.mass[i]
        rot, pos = fwd["omi"][self.grip_joint]
        grip = pos + ca.mtimes(rot, nums.frame[self.grip_frame])
        body = moment / total
        with_load = (moment + m_load * grip) / (total + m_load)
        return self._function("com", [q, m_load], [body, with_load], ["q", "m_load"],
                              ["c_body", "c_total"])

    def _frame_offset(self, name: str) -> ca.SX:
        """A frame's offset in its joint frame: a body number for the marked frames."""
        if name in self._nums.frame:
            return self._nums.frame[name]
        frame = self.model.frames[self.model.getFrameId(name)]
        return ca.DM(np.array(frame.placement.translation))

    @functools.cached_property
    def feet(self) -> ca.Function:
        """``(mass, com_x, heel_x, toe_x) = feet()``: the fixed base's numbers.

        Its mass [kg] and centre-of-mass x [m], and the x [m] of the frames
        ``heel`` and ``toe`` on it (the support of :mod:`liftsim.analysis.balance`).
        """
        xs = []
        for name in ("heel", "toe"):
            frame = self.model.frames[self.model.getFrameId(name)]
            if frame.parentJoint != 0:
                raise ModelError(f"frame {name!r} is not on the fixed base")
            xs.append(self._frame_offset(name)[0])
        outs = [ca.SX(self._nums.mass[0]), ca.SX(self._nums.lever[0][0]), ca.SX(xs[0]),
                ca.SX(xs[1])]
        return self._function("feet", [], outs, [], ["mass", "com_x", "heel_x", "toe_x"])


def _point_acceleration(fwd: dict, joint: int, offset: ca.SX) -> ca.SX:
    """World-frame classical acceleration of a point ``offset`` in ``joint``'s frame."""
    rot = fwd["omi"][joint][0]
    return ca.mtimes(rot, sp.point_classical_acceleration(fwd["vel"][joint], fwd["acc"][joint],
                                                          offset))


@functools.lru_cache(maxsize=64)
def _cached(key: tuple, model: object, grip: str, points: tuple[str, ...]) -> Dynamics:
    del key
    return Dynamics(model, grip, points)


def dynamics_for(human: object) -> Dynamics:
    """Return the (cached) :class:`Dynamics` of a :class:`~liftsim.model.HumanModel`."""
    return _cached((human.height, human.mass), human.model, "grip", POINT_NAMES)
